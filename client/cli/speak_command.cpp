// avspeech speak: plays a text in this process and prints, as JSON lines, every anchor of
// the audio clock and each phoneme and viseme at the moment it becomes audible.
#include <csignal>
#include <ctime>
#include <iostream>

#include "client/cli/commands.hpp"
#include "client/cli/local_speech.hpp"
#include "common/json_line.hpp"
#include "common/speech_engine/audio/audio_output.hpp"
#include "common/speech_engine/playback/timeline_store.hpp"

namespace po = boost::program_options;

namespace avspeech::cli {
namespace {

// SIGINT and SIGTERM are blocked in every thread and collected here, so a Ctrl-C stops
// the speech cleanly instead of killing the process mid-write.
class SignalWaiter {
 public:
  SignalWaiter() {
    sigemptyset(&set_);
    sigaddset(&set_, SIGINT);
    sigaddset(&set_, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set_, nullptr);
  }
  // Sleeps up to `ms`; true when a stop signal arrived.
  bool wait(int ms) {
    const timespec timeout{0, ms * 1'000'000L};
    return sigtimedwait(&set_, nullptr, &timeout) > 0;
  }

 private:
  sigset_t set_;
};

void print_line(const JsonLine& line) { std::cout << line.str() << std::endl; }

void print_anchor(const AudioAnchor& a) {
  print_line(JsonLine()
            .add("event", "anchor")
            .add("reason", reason_name(a.reason))
            .add("state", state_name(a.state))
            .add("utterance", a.utterance)
            .add("position", a.position)
            .add("server_time_ns", to_ns(a.server_time))
            .add("rate_mhz", a.rate_millihertz));
}

// The server time at which sample `position` of the anchor's utterance is heard.
std::int64_t scheduled_ns(const AudioAnchor& a, SampleIndex position) {
  const double seconds = static_cast<double>(position - a.position) * 1000.0 / static_cast<double>(a.rate_millihertz);
  return to_ns(a.server_time) + static_cast<std::int64_t>(seconds * 1e9);
}

// Prints what became audible since the last call.
class AudibleReporter {
 public:
  AudibleReporter(const TimelineStore& store, UtteranceId id) : store_(store), id_(id) {}

  void report(const AudioClock& clock, ServerTime now) {
    const AudioClock::Reading reading = clock.at(now);
    const auto anchor = clock.latest();
    if (reading.utterance != id_ || !anchor) return;
    store_.with_timeline(id_, [&](const UtteranceTimeline& t) {
      const int rate = t.sample_rate();
      const auto heard = static_cast<SampleIndex>(reading.position);
      const auto line = [&](const char* event, SampleIndex start, SampleIndex duration) {
        return JsonLine()
            .add("event", event)
            .add("utterance", id_)
            .add("start_ms", samples_to_ms(start, rate))
            .add("duration_ms", samples_to_ms(duration, rate))
            .add("scheduled_server_ns", scheduled_ns(*anchor, start))
            .add("clock_ms", samples_to_ms(heard, rate))
            .add("server_time_ns", to_ns(now));
      };
      for (; next_phoneme_ < t.phonemes().size() && t.phonemes()[next_phoneme_].start <= heard; ++next_phoneme_) {
        const auto& p = t.phonemes()[next_phoneme_];
        print_line(line("phoneme", p.start, p.duration).add("ipa", p.ipa).add("closure_ms", samples_to_ms(p.closure, rate)));
      }
      for (; next_viseme_ < t.visemes().size() && t.visemes()[next_viseme_].start <= heard; ++next_viseme_) {
        const auto& v = t.visemes()[next_viseme_];
        print_line(line("viseme", v.start, v.duration).add("viseme", viseme_name(v.viseme)));
      }
    });
  }

 private:
  const TimelineStore& store_;
  UtteranceId id_;
  std::size_t next_phoneme_ = 0;
  std::size_t next_viseme_ = 0;
};

}  // namespace

int speak_command(const std::vector<std::string>& args) {
  SpeechOptions speech;
  AudioOutputOptions audio;
  std::string text;
  po::options_description options("speak options");
  add_speech_options(options, speech);
  options.add_options()
      ("text", po::value(&text)->required(), "the text (or SSML with --ssml)")
      ("output", po::value(&audio.output)->default_value("auto"), "auto, portaudio or virtual")
      ("device", po::value(&audio.device), "PortAudio output device name")
      ("device-latency-ms", po::value(&audio.device_latency_ms)->default_value(0), "suggested device latency")
      ("virtual-latency-ms", po::value(&audio.virtual_latency_ms)->default_value(50), "virtual sink latency")
      ("virtual-drift-ppm", po::value(&audio.virtual_drift_ppm)->default_value(0), "virtual sink clock drift");
  po::positional_options_description positional;
  positional.add("text", 1);
  int status = 0;
  if (!parse_command_line(args, "usage: avspeech speak TEXT [options]", options, positional, status)) return status;

  SignalWaiter signals;  // before any thread starts, so all of them inherit the mask
  std::unique_ptr<AudioSink> sink;  // outlives the engine, whose thread writes into it
  LocalSpeech local(speech);
  sink = open_audio_output(audio, local.engine->sample_rate(), local.log);
  auto store = std::make_shared<TimelineStore>();
  UtteranceId id = 0;
  try {
    id = local.engine->submit(make_request(speech, text), std::make_shared<SinkWriter>(*sink, store));
  } catch (const std::invalid_argument& e) {
    print_line(JsonLine().add("event", "error").add("message", e.what()));
    return 1;
  }

  AudibleReporter reporter(*store, id);
  bool audio_done = false;
  ServerTime last_progress = server_now();
  while (!audio_done) {
    if (signals.wait(2)) {
      local.engine->cancel(id);
      sink->flush();
      local.log.info("interrupted: stopping");
    }
    for (const AudioAnchor& a : sink->clock().poll()) {
      print_anchor(a);
      if (a.utterance == id && (a.reason == AudioAnchor::Reason::ended || a.reason == AudioAnchor::Reason::stopped))
        audio_done = true;
      if (a.reason != AudioAnchor::Reason::periodic) last_progress = server_now();
    }
    reporter.report(sink->clock(), server_now());
    if (const auto outcome = store->outcome(id)) {
      if (outcome->end == SynthesisOutcome::End::failed) {
        print_line(JsonLine().add("event", "error").add("message", outcome->error));
        return 1;
      }
      // Nothing was ever queued (the text made no sound): nothing will play.
      if (outcome->samples == 0 || (outcome->end == SynthesisOutcome::End::cancelled && sink->queued() == 0 &&
                                    server_now() - last_progress > std::chrono::seconds(1)))
        audio_done = true;
    }
  }
  const SynthesisOutcome outcome = store->wait_finished(id);
  JsonLine done;
  done.add("event", outcome.end == SynthesisOutcome::End::completed ? "finished" : "cancelled")
      .add("utterance", id)
      .add("duration_ms", samples_to_ms(outcome.samples, local.engine->sample_rate()));
  if (!outcome.unmapped.empty()) {
    std::string list;
    for (const auto& p : outcome.unmapped) list += (list.empty() ? "" : ",") + json_quote(p);
    done.add_raw("unmapped_phonemes", "[" + list + "]");
  }
  print_line(done);
  return outcome.end == SynthesisOutcome::End::completed ? 0 : 1;
}

}  // namespace avspeech::cli
