// What a display does with numbers a broken or hostile server sends: clock replies, anchors
// and timeline chunks holding the extremes of int64. Each is dropped or saturated, never
// overflowed (the sanitizer build's UBSan would report any overflow or out-of-range cast
// here), and the face is still composed.
// ctest-labels: unit
// ctest-link: avspeech_display_core;avspeech_face_render
#include <catch2/catch.hpp>

#include <limits>

#include "client/core/display_model.hpp"
#include "client/core/frame_composer.hpp"
#include "common/animation/motion_model.hpp"
#include "common/clock_estimator.hpp"
#include "common/data_files.hpp"

using namespace avspeech;

namespace {

constexpr std::int64_t kMin = std::numeric_limits<std::int64_t>::min();
constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();
constexpr std::int64_t kSecond = 1'000'000'000;

}  // namespace

TEST_CASE("clock replies with server times at the ends of int64 are dropped") {
  ClockEstimator clock;
  for (const std::int64_t t2 : {kMin, kMax, kMin / 2, kMax / 2})
    for (const std::int64_t t3 : {kMin, kMax, t2, t2 == kMax ? kMax : t2 + 1000}) {
      INFO("t2 " << t2 << ", t3 " << t3);
      const ClockSample s{kSecond, t2, t3, kSecond + 2'000'000};
      (void)s.delay();  // saturated, whatever the values
      (void)s.offset();
      clock.add(s);
      CHECK_FALSE(clock.ready());
    }
  // A true sample is still taken, and mapping any server time back to local time saturates.
  clock.add({kSecond, 5 * kSecond, 5 * kSecond + 1000, kSecond + 2'000'000});
  REQUIRE(clock.ready());
  CHECK(clock.to_local(kMin) < 0);
  CHECK(clock.to_local(kMax) > 0);
  CHECK(clock.to_server(kMax) == kMax);
  CHECK(clock.error_bound(kMin) > 0);
}

TEST_CASE("a timeline item whose end overflows int64 is refused, not wrapped into the chunk") {
  DisplayModel model;
  TimelineChunk chunk;
  chunk.end = 10;
  chunk.phonemes = {{"a", 1, kMax}};  // 1 + INT64_MAX wraps to a negative end
  CHECK(model.add_timeline(1, 22050, chunk) == ChunkOutcome::invalid);
  chunk.phonemes = {{"a", kMax, kMax}};
  chunk.end = kMax;
  CHECK(model.add_timeline(2, 22050, chunk) == ChunkOutcome::invalid);
  chunk.phonemes = {{"a", kMax - 1, 1}};  // ends exactly at the end: fine
  CHECK(model.add_timeline(3, 22050, chunk) == ChunkOutcome::started);
}

TEST_CASE("anchors at the ends of int64: the face is composed from a saturated position") {
  const auto face = animation::FaceModel::load(find_data_file("faces/default.json"));
  auto motion = animation::make_motion_model("coarticulation", face);
  const FrameComposer composer(*motion);
  DisplayModel model;
  model.add_clock_sample({kSecond, 5 * kSecond, 5 * kSecond + 1000, kSecond + 2'000'000});
  TimelineChunk chunk;
  chunk.end = 1000;
  chunk.final = true;
  chunk.phonemes = {{"a", 0, 1000}};
  chunk.visemes = {{Viseme::aa, 0, 1000, 0}};
  REQUIRE(model.add_timeline(1, 22050, chunk) == ChunkOutcome::started);
  for (const std::int64_t at : {kMin, kMax, std::int64_t{0}})
    for (const std::int64_t position : {kMin, kMax})
      for (const std::int64_t rate : {kMin, kMax}) {
        INFO("anchor at " << at << ", position " << position << ", rate " << rate);
        AudioAnchor a;
        a.server_time = from_ns(at);
        a.utterance = 1;
        a.position = position;
        a.rate_millihertz = rate;
        a.state = PlaybackState::playing;
        model.add_anchor(a);
        for (const std::int64_t local : {kMin, std::int64_t{0}, kMax}) {
          const SpeechView view = model.view(local_from_ns(local));
          const Frame f = composer.compose(view, 0);
          CHECK(f.utterance <= 1);
        }
        a.state = PlaybackState::paused;
        model.add_anchor(a);
        (void)composer.compose(model.view(local_from_ns(kMax)), 0);
      }
}
