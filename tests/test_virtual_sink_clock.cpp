// The audio clock against the virtual sink's own record of what it played when: over a
// 10 s stream, with 0 and 200 ppm of device clock drift, across a pause/resume and an
// underrun, the clock's answer stays within 0.5 ms of the truth.
// ctest-labels: audio
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <thread>

#include "common/speech_engine/audio/virtual_sink.hpp"

using namespace avspeech;
using namespace std::chrono_literals;

namespace {

struct Comparison {
  double max_error_ms = 0;
  int compared = 0;         // readings where the truth was an utterance sample
  int wrong_utterance = 0;  // readings naming another utterance than the truth
  std::vector<AudioAnchor> anchors;
  Nanoseconds longest_poll_gap{0};  // between two of the test's polls of the clock
};

// Writes a 10 s utterance (with a 300 ms gap in the writing: an underrun) and pauses the
// sink for 1 s in the middle, while comparing clock and truth every 3 ms.
Comparison run(double drift_ppm) {
  constexpr int kRate = 22050;
  VirtualSink sink({kRate, 50ms, drift_ppm, 5ms, true});
  std::atomic<bool> written{false};
  std::thread writer([&] {
    std::vector<std::int16_t> samples(kRate * 10);
    for (std::size_t i = 0; i < samples.size(); ++i)
      samples[i] = static_cast<std::int16_t>(8000 * std::sin(static_cast<double>(i) * 0.05));
    sink.begin_utterance(7);
    std::size_t done = 0;
    bool gap_made = false;
    while (done < samples.size()) {
      if (!gap_made && done >= static_cast<std::size_t>(kRate * 6)) {
        // Let the ring run dry: an underrun mid-utterance.
        while (sink.queued() > 0) std::this_thread::sleep_for(1ms);
        std::this_thread::sleep_for(300ms);
        gap_made = true;
      }
      const std::size_t chunk = std::min<std::size_t>(2048, samples.size() - done);
      const std::size_t limit = gap_made ? chunk : std::min(chunk, kRate * 6 - done);
      done += sink.write(std::span(samples.data() + done, limit));
      std::this_thread::sleep_for(2ms);
    }
    sink.end_utterance(7);
    written = true;
  });

  Comparison c;
  const ServerTime start = server_now();
  bool paused = false, resumed = false, ended = false;
  ServerTime polled = start;
  while (!ended && server_now() - start < 20s) {
    std::this_thread::sleep_for(3ms);
    const ServerTime now = server_now();
    c.longest_poll_gap = std::max(c.longest_poll_gap, now - polled);
    polled = now;
    for (const auto& a : sink.clock().poll(now)) {
      c.anchors.push_back(a);
      if (a.reason == AudioAnchor::Reason::ended) ended = true;
    }
    if (!paused && now - start > 3s) {
      sink.set_paused(true);
      paused = true;
    }
    if (!resumed && now - start > 4s) {
      sink.set_paused(false);
      resumed = true;
    }
    const auto truth = sink.heard_at(now);
    if (!truth || truth->utterance == 0) continue;
    const auto reading = sink.clock().at(now);
    if (reading.utterance != truth->utterance) {
      ++c.wrong_utterance;
      continue;
    }
    const double error_ms = std::abs(reading.position - static_cast<double>(truth->position)) * 1000.0 / kRate;
    c.max_error_ms = std::max(c.max_error_ms, error_ms);
    ++c.compared;
  }
  writer.join();
  // Anchors run ahead by the latency: wait until the device has played past the last one.
  std::this_thread::sleep_for(100ms);
  // Each discontinuity anchor must sit on the truth's own transition.
  for (const auto& a : c.anchors) {
    if (a.reason == AudioAnchor::Reason::periodic) continue;
    const auto before = sink.heard_at(a.server_time - 500us);
    const auto after = sink.heard_at(a.server_time + 500us);
    REQUIRE(before);
    REQUIRE(after);
    const bool playing_after = a.state == PlaybackState::playing;
    INFO("anchor " << reason_name(a.reason) << " at position " << a.position);
    CHECK((after->utterance != 0) == playing_after);
    CHECK((before->utterance != 0) == !playing_after);
    if (playing_after) CHECK(std::abs(after->position - a.position - 11) <= 2);  // 0.5 ms of samples
  }
  return c;
}

void check(const Comparison& c) {
  INFO("compared " << c.compared << " readings, max error " << c.max_error_ms << " ms");
  CHECK(c.compared > 2000);
  CHECK(c.wrong_utterance == 0);
  CHECK(c.max_error_ms <= 0.5);
  std::vector<AudioAnchor::Reason> discontinuities;
  for (const auto& a : c.anchors)
    if (a.reason != AudioAnchor::Reason::periodic) discontinuities.push_back(a.reason);
  using R = AudioAnchor::Reason;
  CHECK(discontinuities == std::vector<R>{R::started, R::paused, R::resumed, R::underrun, R::recovered, R::ended});
  // At least one anchor a second, whatever the state: issued at the first poll past the
  // second, so within a second and the longest wait between two polls (3 ms asked; over
  // 100 ms seen under the sanitizers on a busy machine), with 50 ms for the device's ticks.
  const double longest_ms = std::chrono::duration<double, std::milli>(c.longest_poll_gap).count();
  INFO("longest gap between two polls: " << longest_ms << " ms");
  for (std::size_t i = 1; i < c.anchors.size(); ++i)
    CHECK(c.anchors[i].server_time - c.anchors[i - 1].server_time <= 1000ms + c.longest_poll_gap + 50ms);
}

}  // namespace

TEST_CASE("the audio clock follows the virtual sink without drift") {
  const Comparison c = run(0);
  std::printf("0 ppm: %d readings, max |clock - truth| = %.4f ms\n", c.compared, c.max_error_ms);
  check(c);
}

TEST_CASE("the audio clock follows a virtual sink whose clock drifts by 200 ppm") {
  const Comparison c = run(200);
  std::printf("200 ppm: %d readings, max |clock - truth| = %.4f ms\n", c.compared, c.max_error_ms);
  check(c);
  const double rate_mhz = static_cast<double>(c.anchors.back().rate_millihertz);
  CHECK(std::abs(rate_mhz / 22'050'000.0 - 1.0 - 200e-6) < 5e-6);  // the clock measured the drift
}
