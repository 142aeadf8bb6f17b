#pragma once
// What the engine hands its hosts as JSON (avspeech_engine.h: avs_engine_view_json,
// avs_engine_timeline_json): a frame's view, pose and overlay, and a timeline as the model
// knows it. Times and positions are numbers (int64 exactly as nlohmann writes them).
#include <nlohmann/json.hpp>

#include "client/core/frame_composer.hpp"
#include "client/core/overlay_text.hpp"

namespace avspeech::engine {

nlohmann::json view_json(const SpeechView& view, const Frame& frame, const display::OverlayText& overlay,
                         int sample_rate);
nlohmann::json timeline_json(const UtteranceTimeline& timeline);
nlohmann::json pose_names_json();

}  // namespace avspeech::engine
