// The audio clock fed a device's buffer ticks directly (no device, simulated time): when the
// device's DAC times move later by a fraction of a millisecond, the re-fitted line puts a
// periodic anchor's sample behind where the previous anchor had it; the clock's reading must
// still never go back, and must end on the device's new line. A jump of whole milliseconds
// (a stall) must still show at once.
// ctest-labels: audio
#include <catch2/catch.hpp>

#include <cmath>
#include <optional>
#include <vector>

#include "common/speech_engine/audio/audio_clock.hpp"
#include "common/speech_engine/audio/audio_renderer.hpp"

using namespace avspeech;

namespace {

constexpr int kRate = 22050;
constexpr std::int64_t kStartNs = 1'000'000'000;
constexpr std::int64_t kFramesPerTick = 512;
// Events usually reach the clock before they are heard (the output latency); a starved
// poller or callback reads them only after.
constexpr std::int64_t kAheadNs = 50'000'000;

struct Run {
  // Samples: how far the position went back where one anchor took over from the one before
  // (the reading just before its time against the reading at it), and from one reading of
  // the poller's to its next.
  double worst_step_back = 0;
  double worst_reading_step_back = 0;
  double final_error = 0;  // samples, against the device's line at the end
  int readings = 0;
  int anchors = 0;
  bool stopped_at_end = false;  // the last reading: stopped, at the end's sample
};

// One utterance playing from kStartNs for 10 s; from 3 s on the device's DAC times are
// `shift_ns` later than before. Each tick reaches the clock `ahead_ns` before it is heard
// (negative: after).
// With `end_ns`, the utterance ends at the device frame heard then.
Run play(std::int64_t shift_ns, std::int64_t ahead_ns = kAheadNs, std::int64_t end_at_ns = 0) {
  AudioRenderer renderer(kRate, 4096);
  AudioClock clock(renderer, kRate);
  const auto dac_of = [&](std::int64_t frame) {
    const std::int64_t t = kStartNs + frame * 1'000'000'000 / kRate;
    return t - kStartNs >= 3'000'000'000 ? t + shift_ns : t;
  };
  const auto event = [&](AudioAnchor::Reason kind, std::int64_t frame) {
    PlaybackEvent e;
    e.kind = kind;
    e.state = kind == AudioAnchor::Reason::ended ? PlaybackState::stopped : PlaybackState::playing;
    e.dac_ns = dac_of(frame);
    e.device_frame = frame;
    e.utterance = 1;
    e.position = frame;
    return e;
  };
  REQUIRE(renderer.events().push(event(AudioAnchor::Reason::started, 0)));
  std::int64_t next_tick = 0;
  Run run;
  double last_position = 0;
  const std::optional<std::int64_t> end_frame =
      end_at_ns ? std::optional<std::int64_t>((end_at_ns - kStartNs) * kRate / 1'000'000'000) : std::nullopt;
  bool ended = false;
  const std::int64_t end_ns = kStartNs + 10'000'000'000;
  for (std::int64_t now = kStartNs; now < end_ns; now += 5'000'000) {
    while (dac_of(next_tick) <= now + ahead_ns) {
      if (end_frame && next_tick >= *end_frame) {
        if (!ended) REQUIRE(renderer.events().push(event(AudioAnchor::Reason::ended, *end_frame)));
        ended = true;
      } else {
        REQUIRE(renderer.events().push(event(AudioAnchor::Reason::periodic, next_tick)));
      }
      next_tick += kFramesPerTick;
    }
    for (const AudioAnchor& a : clock.poll(from_ns(now))) {
      ++run.anchors;
      const AudioReading before = clock.at(a.server_time - std::chrono::nanoseconds(1));
      if (before.utterance == 1)
        run.worst_step_back = std::max(run.worst_step_back, before.position - clock.at(a.server_time).position);
    }
    const AudioReading reading = clock.at(from_ns(now));
    if (reading.utterance != 1) continue;
    if (end_frame)
      run.stopped_at_end = reading.state == PlaybackState::stopped && reading.position == static_cast<double>(*end_frame);
    if (run.readings > 0)
      run.worst_reading_step_back = std::max(run.worst_reading_step_back, last_position - reading.position);
    last_position = reading.position;
    if (reading.state != PlaybackState::playing) continue;
    ++run.readings;
    const double truth = static_cast<double>(now - shift_ns - kStartNs) * kRate / 1e9;
    run.final_error = reading.position - truth;
  }
  return run;
}

}  // namespace

TEST_CASE("a re-fit that moves the line later slews the clock instead of stepping it back") {
  for (const std::int64_t shift_ns : {200'000, 400'000, 1'000'000}) {
    const Run run = play(shift_ns);
    INFO("shift " << shift_ns / 1000 << " us: worst step back " << run.worst_step_back << " samples, final error "
                  << run.final_error << " samples, " << run.anchors << " anchors, " << run.readings << " readings");
    CHECK(run.anchors >= 10);
    CHECK(run.readings > 1900);
    CHECK(run.worst_step_back <= 1e-6);
    CHECK(run.worst_reading_step_back <= 1e-6);
    // On the device's new line by the end: within a sample (45 us).
    CHECK(std::abs(run.final_error) <= 1.0);
  }
}

// The clock's reader has already read past the tick's own time: the slewed anchor must start
// where those readings left off, not at the tick's time. (A clean-clone sanitizer run saw a
// reading 0.93 samples behind the one before in test_portaudio_pulse.)
TEST_CASE("an anchor from a tick read late starts at or after every reading already given") {
  for (const std::int64_t ahead_ns : {-20'000'000, -80'000'000, -200'000'000})
    for (const std::int64_t shift_ns : {200'000, 1'000'000}) {
      const Run run = play(shift_ns, ahead_ns);
      INFO("tick read " << -ahead_ns / 1'000'000 << " ms late, shift " << shift_ns / 1000 << " us: worst step back "
                        << run.worst_reading_step_back << " samples, final error " << run.final_error << " samples, "
                        << run.anchors << " anchors");
      CHECK(run.anchors >= 10);
      CHECK(run.worst_reading_step_back <= 1e-6);
      CHECK(std::abs(run.final_error) <= 1.0);
    }
}

TEST_CASE("a jump beyond the device's jitter still shows at once") {
  const Run run = play(20'000'000);  // 20 ms: a stall, not jitter
  INFO("worst step back " << run.worst_step_back << " samples");
  CHECK(run.worst_step_back > 0.015 * kRate);
  CHECK(std::abs(run.final_error) <= 1.0);
}

// The end is dated by the line fitted at that moment, which may have moved since the last
// periodic anchor, and that anchor may still be slewing: the readings must not run past the
// end's sample and then fall back to it.
TEST_CASE("the end of an utterance is never behind the readings before it") {
  for (const std::int64_t shift_ns : {0, 200'000, 1'000'000})
    for (const std::int64_t end_after_shift_ns : {100'000'000, 250'000'000, 450'000'000, 700'000'000, 2'000'000'000}) {
      const Run run = play(shift_ns, kAheadNs, kStartNs + 3'000'000'000 + end_after_shift_ns);
      INFO("shift " << shift_ns / 1000 << " us, end " << end_after_shift_ns / 1'000'000 << " ms after it: worst step "
                    << "back " << run.worst_reading_step_back << " samples, " << run.anchors << " anchors");
      CHECK(run.worst_reading_step_back <= 1e-6);
      // And it stays ended: no playing anchor after it, none before it in the history.
      CHECK(run.stopped_at_end);
    }
}
