// The audio clock fed a device's buffer ticks directly (no device, simulated time): when the
// device's DAC times move later by a fraction of a millisecond, the re-fitted line puts a
// periodic anchor's sample behind where the previous anchor had it; the clock's reading must
// still never go back, and must end on the device's new line. A jump of whole milliseconds
// (a stall) must still show at once.
// ctest-labels: audio
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "common/speech_engine/audio/audio_clock.hpp"
#include "common/speech_engine/audio/audio_renderer.hpp"

using namespace avspeech;

namespace {

constexpr int kRate = 22050;
constexpr std::int64_t kStartNs = 1'000'000'000;
constexpr std::int64_t kFramesPerTick = 512;
constexpr std::int64_t kLatencyNs = 50'000'000;  // events reach the clock this long before they are heard

struct Run {
  // Samples: how far the position went back where one anchor took over from the one before
  // (the reading just before its time against the reading at it).
  double worst_step_back = 0;
  double final_error = 0;  // samples, against the device's line at the end
  int readings = 0;
  int anchors = 0;
};

// One utterance playing from kStartNs for 10 s; from 3 s on the device's DAC times are
// `shift_ns` later than before.
Run play(std::int64_t shift_ns) {
  AudioRenderer renderer(kRate, 4096);
  AudioClock clock(renderer, kRate);
  const auto dac_of = [&](std::int64_t frame) {
    const std::int64_t t = kStartNs + frame * 1'000'000'000 / kRate;
    return t - kStartNs >= 3'000'000'000 ? t + shift_ns : t;
  };
  const auto event = [&](AudioAnchor::Reason kind, std::int64_t frame) {
    PlaybackEvent e;
    e.kind = kind;
    e.state = PlaybackState::playing;
    e.dac_ns = dac_of(frame);
    e.device_frame = frame;
    e.utterance = 1;
    e.position = frame;
    return e;
  };
  REQUIRE(renderer.events().push(event(AudioAnchor::Reason::started, 0)));
  std::int64_t next_tick = 0;
  Run run;
  const std::int64_t end_ns = kStartNs + 10'000'000'000;
  for (std::int64_t now = kStartNs; now < end_ns; now += 5'000'000) {
    while (dac_of(next_tick) <= now + kLatencyNs) {
      REQUIRE(renderer.events().push(event(AudioAnchor::Reason::periodic, next_tick)));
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
    // On the device's new line by the end: within a sample (45 us).
    CHECK(std::abs(run.final_error) <= 1.0);
  }
}

TEST_CASE("a jump beyond the device's jitter still shows at once") {
  const Run run = play(20'000'000);  // 20 ms: a stall, not jitter
  INFO("worst step back " << run.worst_step_back << " samples");
  CHECK(run.worst_step_back > 0.015 * kRate);
  CHECK(std::abs(run.final_error) <= 1.0);
}
