#pragma once
// The protocol's enum names as its JSON mapping spells them ("PLAYBACK_PLAYING",
// "ANCHOR_STARTED", "EMOTION_HAPPY") into the shared model's enums, without protobuf: each is
// its prefix and the model's own name in capitals, so the model's name tables are the only
// ones. Throws std::invalid_argument for a name that is none of them.
#include <string_view>

#include "common/animation/face_model.hpp"
#include "common/audio_anchor.hpp"

namespace avspeech::web {

PlaybackState playback_state_from_wire(std::string_view name);
AudioAnchor::Reason anchor_reason_from_wire(std::string_view name);
animation::Expression expression_from_wire(std::string_view name);

}  // namespace avspeech::web
