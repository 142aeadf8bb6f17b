#include "common/speech_engine/listen/audio_utterance.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "common/speech_engine/listen/loudness_finder.hpp"
#include "common/speech_engine/listen/pcm_decoder.hpp"
#include "common/speech_engine/listen/phone_recognizer.hpp"
#include "common/speech_engine/listen/reference_rendition.hpp"
#include "common/speech_engine/listen/transcript_aligner.hpp"
#include "common/speech_engine/synthesis/held_audio.hpp"
#include "common/speech_engine/synthesis/prosody_tracker.hpp"
#include "common/speech_engine/synthesis/timeline_builder.hpp"

namespace avspeech {

std::string_view lip_source_name(LipSource source) {
  switch (source) {
    case LipSource::transcript: return "its transcript, aligned";
    case LipSource::recognition: return "phone recognition";
    case LipSource::loudness: break;
  }
  return "its loudness";
}

bool recognizer_knows_language(const std::string& voice) {
  return voice.empty() || voice.rfind("en", 0) == 0 || voice.find("/en") != std::string::npos ||
         voice.rfind("English", 0) == 0;
}

struct AudioUtterance::Finder {
  std::unique_ptr<PhonemeFinder> finder;
  LipSource source = LipSource::loudness;
  std::string language = "en-us";
  std::string text;  // the transcript, which word events point into
  bool ssml = false;
  const TranscriptAligner* aligner = nullptr;  // when source is transcript
};

AudioUtterance::AudioUtterance(AudioUtteranceOptions options) : options_(std::move(options)) {
  if (!options_.data) throw std::invalid_argument("AudioUtterance: no ListenData");
}

std::chrono::milliseconds look_ahead_for(const AudioInputSettings& settings, LipSource source,
                                         std::optional<std::chrono::milliseconds> asked) {
  if (asked) return *asked;
  switch (source) {
    case LipSource::transcript: return settings.look_ahead_transcript;
    case LipSource::recognition: return settings.look_ahead_recognition;
    case LipSource::loudness: break;
  }
  return settings.look_ahead_loudness;
}

SampleIndex AudioUtterance::finder_hold(std::chrono::milliseconds default_look_ahead, std::chrono::milliseconds lead,
                                        int rate) const {
  const auto hold = std::max(options_.settings.min_finder_hold, options_.look_ahead.value_or(default_look_ahead) - lead);
  return ms_to_samples(static_cast<double>(hold.count()), rate);
}

AudioUtterance::Finder AudioUtterance::make_finder(EngineThreadTools& tools) const {
  Finder f;
  const int rate = tools.sample_rate;
  if (options_.transcript) {
    if (options_.data->sample_rate != rate)
      throw std::logic_error("AudioUtterance: its ListenData is for " + std::to_string(options_.data->sample_rate) +
                             " Hz, the engine runs at " + std::to_string(rate));
    TranscriptAligner::Options aligner_options = options_.data->aligner;
    ReferenceRendition reference = render_reference(tools.library, tools.mapping, *options_.transcript,
                                                    aligner_options.tunables.alternate_variant);
    f.language = reference.language;
    f.text = options_.transcript->text;
    f.ssml = options_.transcript->ssml;
    aligner_options.hold =
        finder_hold(options_.settings.look_ahead_transcript, options_.settings.finder_lead_transcript, rate);
    auto aligner = std::make_unique<TranscriptAligner>(std::move(reference), std::move(aligner_options));
    f.aligner = aligner.get();
    f.finder = std::move(aligner);
    f.source = LipSource::transcript;
    return f;
  }
  if (options_.recognizer_language) {
    PhoneRecognizer::Options o;
    o.sample_rate = rate;
    o.hold = finder_hold(options_.settings.look_ahead_recognition, options_.settings.finder_lead_recognition, rate);
    o.data = options_.data->recognizer;
    o.decoders = options_.decoders;
    f.finder = std::make_unique<PhoneRecognizer>(o);
    f.source = LipSource::recognition;
    return f;
  }
  f.finder = std::make_unique<LoudnessFinder>(options_.settings.loudness, rate);
  return f;
}

SynthesisOutcome AudioUtterance::run(EngineThreadTools& tools, UtteranceId id, UtteranceConsumer& consumer,
                                     const std::atomic<bool>& cancelled) {
  AudioStream& stream = *options_.stream;
  // However it ends, the stream is read no more: later pieces are refused.
  struct EndStream {
    AudioStream& s;
    ~EndStream() { s.end(); }
  } end_stream{stream};

  const int rate = tools.sample_rate;
  const AudioInputSettings& settings = options_.settings;
  Finder found = make_finder(tools);
  PhonemeFinder& finder = *found.finder;
  VoiceInfo voice;
  voice.name = "audio";
  voice.languages = {found.language};
  consumer.on_started(id, rate, voice);

  TimelineBuilder builder(tools.mapping, found.language, found.text, found.ssml, rate);
  LoudnessFinder coarse(settings.loudness, rate);  // for what the look-ahead cannot wait for
  HeldAudio held(tools.envelope);
  ProsodyTracker* prosody = tools.prosody;
  if (prosody) prosody->restart();
  PcmDecoder decoder(stream.format(), rate);

  const std::chrono::milliseconds wait = look_ahead_for(settings, found.source, options_.look_ahead);
  const SampleIndex look_ahead = options_.paced_by_playback ? ms_to_samples(static_cast<double>(wait.count()), rate) : 0;
  const auto low_water = static_cast<std::size_t>(ms_to_samples(settings.low_water.count(), rate));
  const SampleIndex forced_step = std::max<SampleIndex>(1, ms_to_samples(settings.forced_step.count(), rate));
  SynthesisOutcome outcome;
  outcome.end = SynthesisOutcome::End::cancelled;
  SampleIndex forced = 0, forced_to = 0;  // samples given the loudness's phonemes, and how far
  bool playing = false;  // the look-ahead has been waited for
  std::string bytes;
  std::vector<std::int16_t> samples;
  std::vector<EngineEvent> events;

  const auto deliver = [&](TimelineChunk chunk) {
    if (prosody) chunk.prosody = prosody->take_before(chunk.end);
    const bool empty = chunk.end == chunk.begin && chunk.phonemes.empty() && chunk.words.empty() &&
                       chunk.sentences.empty() && chunk.marks.empty();
    if (empty && !chunk.final) return true;
    consumer.on_timeline(id, chunk);
    const std::span<const std::int16_t> audio = held.before(chunk.end);
    const bool keep_going = audio.empty() || consumer.on_audio(id, audio, cancelled);
    held.release(chunk.end);
    return keep_going;
  };
  // Events up to `until` to the builder, and the chunk that becomes final to the consumer.
  const auto release = [&](SampleIndex until) {
    const SampleIndex measured = prosody ? prosody->ready_before() : std::numeric_limits<SampleIndex>::max();
    return deliver(builder.add(events, until, &held, measured));
  };

  for (bool more = true; more;) {
    if (cancelled) return outcome;
    bytes.clear();
    more = stream.take(bytes, settings.take_wait);
    samples.clear();
    decoder.decode(bytes, samples);
    if (!more) decoder.finish(samples);
    if (!samples.empty()) {
      held.append(samples);
      finder.add(samples);
      coarse.add(samples);
      if (prosody) prosody->add(samples);
    }
    const SampleIndex produced = held.produced();
    if (!more) {
      finder.finish(produced);
      coarse.finish(produced);
      if (prosody) prosody->finish(produced);
    }
    playing = playing || produced >= look_ahead || !more;
    if (!playing) continue;
    events.clear();
    finder.take(events);
    if (!release(finder.settled())) return outcome;
    if (!options_.paced_by_playback || !more || consumer.unplayed_samples() >= low_water) continue;
    // The sink is running low. What the finder has settled goes out even where a phoneme (a
    // long pause) is still open.
    if (held.released() < finder.settled()) {
      builder.split_open_phoneme(finder.settled());
      if (!release(finder.settled())) return outcome;
    }
    // Still low, and the finder has not settled the next samples: the look-ahead ran out.
    if (consumer.unplayed_samples() < low_water && finder.settled() < produced) {
      const SampleIndex from = std::max(finder.settled(), forced_to);
      const SampleIndex to = std::min(produced, from + forced_step);
      events = coarse.events_between(from, to);
      finder.skip_to(to);
      forced += to - from;
      forced_to = to;
      if (!release(to)) return outcome;
      events.clear();
      builder.split_open_phoneme(to);
      if (!release(to)) return outcome;
    }
  }
  events.clear();
  finder.take(events);
  const SampleIndex end = held.produced();
  if (!release(end) || !deliver(builder.finish(end))) return outcome;

  outcome.end = SynthesisOutcome::End::completed;
  outcome.samples = end;
  outcome.unmapped = builder.unmapped();
  outcome.notes.push_back("lips from " + std::string(lip_source_name(found.source)));
  if (forced > 0)
    outcome.notes.push_back(std::to_string(std::llround(samples_to_ms(forced, rate))) +
                            " ms of its audio came too late for the look-ahead: their lips follow the loudness alone");
  if (found.aligner && found.aligner->mismatched())
    outcome.notes.push_back("the transcript does not match the audio: the lips may not follow what is heard");
  return outcome;
}

}  // namespace avspeech
