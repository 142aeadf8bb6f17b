// The engine's SSML path: check() on arbitrary text marked as SSML, then, if accepted, its
// synthesis with eSpeak NG to the end (at most a few seconds of audio: longer ones are
// cancelled). It must refuse with std::invalid_argument or finish; the timeline it hands over
// must be consistent (UtteranceTimeline::append throws otherwise).
#include <cstdint>
#include <cstdlib>
#include <future>
#include <string>

#include "common/data_files.hpp"
#include "common/timeline.hpp"
#include "common/speech_engine/synthesis/speech_engine.hpp"

namespace {

class Collect final : public avspeech::UtteranceConsumer {
 public:
  void on_timeline(avspeech::UtteranceId id, const avspeech::TimelineChunk& chunk) override {
    if (!timeline) timeline.emplace(id, 22050);
    timeline->append(chunk);  // throws on a chunk that does not continue the timeline
  }
  bool on_audio(avspeech::UtteranceId, std::span<const std::int16_t> samples, const std::atomic<bool>&) override {
    heard += samples.size();
    return heard < 22050 * 5;
  }
  void on_finished(avspeech::UtteranceId, const avspeech::SynthesisOutcome& outcome) override { done.set_value(outcome); }
  std::optional<avspeech::UtteranceTimeline> timeline;
  std::size_t heard = 0;
  std::promise<avspeech::SynthesisOutcome> done;
};

avspeech::SpeechEngine& engine() {
  static const avspeech::VisemeMapping mapping =
      avspeech::VisemeMapping::load(avspeech::find_data_file("visemes/espeak-ipa.json", AVSPEECH_SOURCE_DATA_DIR));
  static avspeech::SpeechEngine e(mapping, avspeech::SpeechEngine::Options{});
  return e;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 512) return 0;
  avspeech::SpeechRequest request;
  request.text.assign(reinterpret_cast<const char*>(data), size);
  request.ssml = true;
  try {
    engine().check(request);
  } catch (const std::invalid_argument&) {
    return 0;
  }
  auto consumer = std::make_shared<Collect>();
  auto finished = consumer->done.get_future();
  engine().enqueue(std::move(request), consumer);
  const auto outcome = finished.get();
  if (outcome.end == avspeech::SynthesisOutcome::End::failed && outcome.error.empty()) std::abort();
  return 0;
}
