#include "common/speech_engine/listen/reference_rendition.hpp"

#include <algorithm>

#include "common/speech_engine/synthesis/held_audio.hpp"
#include "common/speech_engine/synthesis/phoneme_aligner.hpp"
#include "common/speech_engine/synthesis/spectral_envelope.hpp"

namespace avspeech {
// (Named: the listen library is built in unity batches, where anonymous namespaces meet.)
namespace reference_rendition {

// Keeps the whole call's audio (the aligner's measurements look at it) and its refined events.
class Collector final : public EngineChunkHandler {
 public:
  Collector(PhonemeAligner& aligner, const SpectralEnvelope& envelope) : aligner_(aligner), audio_(envelope) {}

  bool on_chunk(const EngineChunk& chunk) override {
    audio_.append(chunk.audio);
    aligner_.add(chunk, audio_.produced(), &audio_, events_);
    return true;
  }

  ReferenceRendition finish(int sample_rate, std::string language) {
    aligner_.finish(audio_.produced(), &audio_, events_);
    ReferenceRendition r;
    r.sample_rate = sample_rate;
    const std::span<const std::int16_t> all = audio_.before(audio_.produced());
    r.audio.assign(all.begin(), all.end());
    r.events = std::move(events_);
    r.language = std::move(language);
    return r;
  }

  const HeldAudio& audio() const { return audio_; }

 private:
  PhonemeAligner& aligner_;
  HeldAudio audio_;
  std::vector<EngineEvent> events_;
};

// A pause starts where eSpeak NG's sound actually stops: its pause event lets a final
// consonant run on over up to ~50 ms of digital silence. The timeline builder moves it so
// for eSpeak NG's own timelines; the reference's pauses must already sit there, or the warp
// would carry the run-on over to the incoming audio, where that silence is not digital and
// the builder cannot find it. (The builder's rule: keep some of the sounding phoneme, and
// move only over silence long enough to be a pause.)
void pauses_where_silence_starts(std::vector<EngineEvent>& events, const HeldAudio& audio,
                                 const BoundaryTunables& rules, int sample_rate) {
  const SampleIndex min_silence = ms_to_samples(rules.pause_min_silence_ms, sample_rate);
  const SampleIndex min_sound = ms_to_samples(rules.pause_min_sound_ms, sample_rate);
  const EngineEvent* sounding = nullptr;  // the last phoneme with a sound
  SampleIndex word_start = -1;
  for (std::size_t i = 0; i < events.size(); ++i) {
    EngineEvent& e = events[i];
    if (e.type == EngineEvent::Type::word) word_start = e.sample;
    if (e.type != EngineEvent::Type::phoneme) continue;
    if (!e.name.empty()) {
      sounding = &e;
      continue;
    }
    if (!sounding) continue;
    SampleIndex floor = sounding->sample + std::max(sounding->closure, min_sound);
    if (word_start >= 0) floor = std::max(floor, word_start + min_sound);
    const SampleIndex silent_from = audio.trailing_silence_start(floor, e.sample);
    if (e.sample - silent_from >= min_silence) {
      // Words and marks just before the pause go no later than it.
      for (std::size_t j = i; j-- > 0 && events[j].type != EngineEvent::Type::phoneme;)
        events[j].sample = std::min(events[j].sample, silent_from);
      e.sample = silent_from;
    }
    sounding = nullptr;
  }
}

}  // namespace reference_rendition

ReferenceRendition render_reference(EspeakLibrary& library, const VisemeMapping& mapping, const SpeechRequest& request,
                                    const std::string& alternate_variant) {
  const auto render = [&](const std::string& variant) {
    const VoiceInfo& voice = library.configure(request, variant);
    const std::string language = voice.languages.empty() ? "" : voice.languages.front();
    const int rate = library.sample_rate();
    PhonemeAligner aligner = phoneme_aligner_for(mapping, language, rate);
    const SpectralEnvelope envelope(rate,
                                    static_cast<std::size_t>(ms_to_samples(mapping.boundaries().rise_window_ms, rate)));
    reference_rendition::Collector collector(aligner, envelope);
    library.synthesize(request.text, request.ssml, collector);
    ReferenceRendition r = collector.finish(rate, language);
    reference_rendition::pauses_where_silence_starts(r.events, collector.audio(), mapping.boundaries(), rate);
    return r;
  };
  ReferenceRendition r = render({});
  if (!alternate_variant.empty()) {
    ReferenceRendition alternate = render(alternate_variant);
    r.alternate_audio = std::move(alternate.audio);
    r.alternate_events = std::move(alternate.events);
    library.configure(request);  // the voice as it was asked for, for whoever comes next
  }
  return r;
}

}  // namespace avspeech
