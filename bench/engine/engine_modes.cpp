// `--mode engine-rtf`, `--mode engine-rtf-no-prosody`, `--mode latency` and `--mode
// latency-no-prosody`: our SpeechEngine,
// each in a process of its own.
#include <chrono>
#include <condition_variable>
#include <iostream>
#include <memory>
#include <mutex>
#include <thread>
#include <type_traits>

#include "bench/engine/bench_config.hpp"
#include "bench/engine/cpu_pinning.hpp"
#include "bench/engine/modes.hpp"
#include "bench/engine/texts.hpp"
#include "bench/support/clocks.hpp"
#include "common/data_files.hpp"
#include "common/viseme_mapping.hpp"
#include "common/speech_engine/audio/virtual_sink.hpp"
#include "common/speech_engine/playback/sink_writer.hpp"
#include "common/speech_engine/playback/timeline_store.hpp"
#include "common/speech_engine/synthesis/speech_engine.hpp"

namespace avspeech::bench {
namespace {

using namespace std::chrono_literals;

SpeechRequest request_for(const std::string& text) {
  SpeechRequest r;
  r.text = text;  // voice empty = en-us, 175 wpm, pitch 50, volume 100: as the raw side
  return r;
}

std::unique_ptr<SpeechEngine> make_engine(const VisemeMapping& mapping, const Config& config, bool prosody = true) {
  SpeechEngine::Options options;
  options.buffer_ms = config.buffer_ms;
  if (!prosody) options.prosody.reset();
  return std::make_unique<SpeechEngine>(mapping, options);
}

// Counts samples; takes the CPU and wall clocks on the engine thread when synthesis ends.
class CountingConsumer final : public UtteranceConsumer {
 public:
  void on_timeline(UtteranceId, const TimelineChunk&) override {}
  bool on_audio(UtteranceId, std::span<const std::int16_t> audio, const std::atomic<bool>&) override {
    samples_ += static_cast<std::int64_t>(audio.size());
    return true;
  }
  void on_finished(UtteranceId, const SynthesisOutcome& outcome) override {
    const std::int64_t cpu = process_cpu_ns(), wall = wall_ns();
    {
      std::lock_guard lock(mutex_);
      end_cpu_ = cpu;
      end_wall_ = wall;
      outcome_ = outcome;
      done_ = true;
    }
    done_cv_.notify_all();
  }
  void wait() {
    std::unique_lock lock(mutex_);
    done_cv_.wait(lock, [&] { return done_; });
  }
  std::int64_t samples() const { return samples_; }
  std::int64_t end_cpu() const { return end_cpu_; }
  std::int64_t end_wall() const { return end_wall_; }
  const SynthesisOutcome& outcome() const { return outcome_; }

 private:
  std::int64_t samples_ = 0;  // engine thread only until done_
  std::mutex mutex_;
  std::condition_variable done_cv_;
  bool done_ = false;
  std::int64_t end_cpu_ = 0, end_wall_ = 0;
  SynthesisOutcome outcome_;
};

std::unique_ptr<SinkWriter> make_sink_writer(AudioSink& sink, const std::shared_ptr<TimelineStore>& store) {
  return std::make_unique<SinkWriter>(sink, store);
}

// The real playback path (SinkWriter into a sink, timeline into a TimelineStore), with
// the moments that matter stamped on the engine thread.
class LatencyConsumer final : public UtteranceConsumer {
 public:
  explicit LatencyConsumer(AudioSink& sink)
      : store_(std::make_shared<TimelineStore>()), writer_(make_sink_writer(sink, store_)) {}

  void on_started(UtteranceId id, int sample_rate, const VoiceInfo& voice) override {
    started_ns_ = to_ns(server_now());
    writer_->on_started(id, sample_rate, voice);
  }
  void on_timeline(UtteranceId id, const TimelineChunk& chunk) override { writer_->on_timeline(id, chunk); }
  bool on_audio(UtteranceId id, std::span<const std::int16_t> audio, const std::atomic<bool>& cancelled) override {
    if (handed_ns_.load() < 0) {
      handed_ns_ = to_ns(server_now());  // the first sample is being handed to the sink now
      notify();
    }
    return writer_->on_audio(id, audio, cancelled);
  }
  void on_finished(UtteranceId id, const SynthesisOutcome& outcome) override {
    writer_->on_finished(id, outcome);
    {
      std::lock_guard lock(mutex_);
      outcome_ = outcome;
    }
    finished_ns_ = to_ns(server_now());
    notify();
  }

  // Waits until the first audio was handed over or synthesis ended; false on timeout.
  bool wait_first_audio(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return handed_ns_.load() >= 0 || finished_ns_.load() >= 0; });
  }
  bool wait_finished(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return finished_ns_.load() >= 0; });
  }

  std::int64_t started_ns() const { return started_ns_.load(); }
  std::int64_t handed_ns() const { return handed_ns_.load(); }
  std::int64_t finished_ns() const { return finished_ns_.load(); }
  std::string outcome_text() {
    std::lock_guard lock(mutex_);
    static constexpr const char* names[] = {"completed", "cancelled", "failed"};
    return std::string(names[static_cast<int>(outcome_.end)]) + (outcome_.error.empty() ? "" : ": " + outcome_.error) +
           ", " + std::to_string(outcome_.samples) + " samples";
  }

 private:
  void notify() {
    { std::lock_guard lock(mutex_); }
    cv_.notify_all();
  }

  std::shared_ptr<TimelineStore> store_;  // before writer_, which refers to it
  std::unique_ptr<SinkWriter> writer_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::atomic<std::int64_t> started_ns_{-1}, handed_ns_{-1}, finished_ns_{-1};
  SynthesisOutcome outcome_;
};

}  // namespace

int run_engine_rtf(const Config& config, bool prosody) {
  if (config.cpu >= 0 && !pin_to_cpu(config.cpu)) std::cerr << "avspeech_bench: cannot pin to CPU " << config.cpu << "\n";
  const VisemeMapping mapping = VisemeMapping::load(find_data_file("visemes/espeak-ipa.json"));
  auto engine = make_engine(mapping, config, prosody);
  std::cout << "rate " << engine->sample_rate() << "\n";
  for (int call = 0; call <= config.rtf_calls; ++call) {
    const std::string& text = call == 0 ? sentence_text() : paragraph_text();
    auto consumer = std::make_shared<CountingConsumer>();
    const std::int64_t cpu0 = process_cpu_ns(), wall0 = wall_ns();
    engine->submit(request_for(text), consumer);
    consumer->wait();
    if (consumer->outcome().end != SynthesisOutcome::End::completed) {
      std::cerr << "avspeech_bench: engine synthesis did not complete: " << consumer->outcome().error << "\n";
      return 1;
    }
    std::cout << "call " << call << " " << consumer->samples() << " " << consumer->end_cpu() - cpu0 << " "
              << consumer->end_wall() - wall0 << " 0 0\n";
  }
  return 0;
}

int run_latency(const Config& config, bool prosody) {
  const VisemeMapping mapping = VisemeMapping::load(find_data_file("visemes/espeak-ipa.json"));
  auto engine = make_engine(mapping, config, prosody);
  VirtualSink::Options sink_options;
  sink_options.sample_rate = engine->sample_rate();
  sink_options.latency = std::chrono::milliseconds(config.sink_latency_ms);
  sink_options.period = std::chrono::milliseconds(config.sink_period_ms);
  VirtualSink sink(sink_options);
  std::cout << "sink " << sink.description() << "\n";

  // Lets the audio clock fit its rate line (it needs 200 ms of device ticks) before the first request.
  const auto settle_until = server_now() + 400ms;
  while (server_now() < settle_until) {
    sink.clock().poll();
    std::this_thread::sleep_for(5ms);
  }

  const std::string long_text_value = long_text(static_cast<std::size_t>(config.long_words));
  struct Case {
    const char* name;
    const std::string& text;
  };
  const Case cases[] = {{"sentence", sentence_text()}, {"long", long_text_value}};
  int failures = 0;
  // Each request waits a pseudo-random part of the sink's period first: otherwise every
  // request would start at the same phase of the device's wake-ups (right after the wake
  // that reported the previous one stopped) and the DAC figures would show that phase.
  std::uint32_t phase_state = 12345;
  const auto random_phase = [&] {
    phase_state = phase_state * 1664525u + 1013904223u;
    const auto period_us = static_cast<std::uint32_t>(config.sink_period_ms) * 1000u;
    return std::chrono::microseconds((phase_state >> 8) % period_us);
  };
  for (const Case& c : cases) {
    const int total = config.warmup_requests + config.requests;
    for (int k = 0; k < total; ++k) {
      auto consumer = std::make_shared<LatencyConsumer>(sink);
      SpeechRequest request = request_for(c.text);
      std::this_thread::sleep_for(random_phase());
      const std::int64_t t0 = to_ns(server_now());
      const UtteranceId id = engine->submit(std::move(request), consumer);
      const std::int64_t submitted = to_ns(server_now());

      bool have_audio = consumer->wait_first_audio(10s) && consumer->handed_ns() >= 0;
      // The 'started' anchor: its server time is when the first sample is at the virtual DAC.
      std::int64_t dac = -1;
      bool ended = false;
      const auto scan = [&] {
        for (const AudioAnchor& a : sink.clock().poll()) {
          if (a.utterance != id) continue;
          if (a.reason == AudioAnchor::Reason::started) dac = to_ns(a.server_time);
          if (a.reason == AudioAnchor::Reason::stopped || a.reason == AudioAnchor::Reason::ended) ended = true;
        }
      };
      const auto deadline = server_now() + 5s;
      while (have_audio && dac < 0 && server_now() < deadline) {
        scan();
        if (dac < 0) std::this_thread::sleep_for(1ms);
      }

      // Stop it: the long text would otherwise play for half an hour.
      const std::int64_t cancel_at = to_ns(server_now());
      engine->cancel(id);
      const bool finished = consumer->wait_finished(10s);
      sink.flush();
      const auto idle_deadline = server_now() + 2s;
      while (have_audio && !ended && server_now() < idle_deadline) {
        scan();
        if (!ended) std::this_thread::sleep_for(1ms);
      }
      while (sink.queued() > 0 && server_now() < idle_deadline) std::this_thread::sleep_for(1ms);
      if (!have_audio || dac < 0 || !finished) {
        ++failures;
        const std::string outcome = finished ? "yes (" + consumer->outcome_text() + ")" : "no";
        std::cerr << "avspeech_bench: " << c.name << " request " << k << " (utterance " << id
                  << "): first audio " << (have_audio ? "yes" : "no") << ", started anchor "
                  << (dac >= 0 ? "yes" : "no") << ", finished " << outcome << ", queued " << sink.queued() << "\n";
      }

      const auto rel = [&](std::int64_t t) { return t < 0 ? -1 : t - t0; };
      const std::int64_t finished_at = consumer->finished_ns();
      const std::int64_t cancel_to_finish = finished_at > cancel_at ? finished_at - cancel_at : -1;
      std::cout << "lat " << c.name << " " << (k < config.warmup_requests ? 1 : 0) << " " << k << " "
                << submitted - t0 << " " << rel(consumer->started_ns()) << " " << rel(consumer->handed_ns()) << " "
                << rel(dac) << " " << cancel_to_finish << "\n";
    }
  }
  std::cout << "failures " << failures << "\n";
  return 0;
}

}  // namespace avspeech::bench
