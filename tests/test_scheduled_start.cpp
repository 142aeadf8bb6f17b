// A scheduled start (Speak.start_at_server_ns; the fleet's startAt): the renderer plays an
// utterance's first sample on the first device frame at or after the time asked for, with
// silence until then; over TCP the STARTED anchor and event name that time; a start time
// already past, or over an hour ahead, is refused.
// ctest-labels: audio;server
#include <catch2/catch.hpp>

#include <cmath>

#include "client/net/server_connection.hpp"
#include "common/speech_engine/audio/audio_renderer.hpp"
#include "tests/support/bounds.hpp"
#include "tests/support/server_process.hpp"

using namespace avspeech;

TEST_CASE("the renderer holds a scheduled utterance until the frame its start time falls on") {
  constexpr int kRate = 22050;
  constexpr double kFrameNs = 1e9 / kRate;
  AudioRenderer renderer(kRate, 1 << 16);
  const std::int64_t dac0 = 1'000'000'000;               // DAC time of the first frame rendered
  const std::int64_t start = dac0 + 10'000'000 + 12'345;  // 10.012345 ms later
  std::vector<std::int16_t> samples(2000, 1000);
  REQUIRE(renderer.begin_utterance(5, start));
  REQUIRE(renderer.write(samples) == samples.size());
  REQUIRE(renderer.end_utterance(5));

  std::vector<std::int16_t> out(256);
  std::int64_t first_sound_frame = -1;
  std::int64_t frame = 0;
  for (int buffer = 0; buffer < 20 && first_sound_frame < 0; ++buffer) {
    renderer.render(out, dac0 + std::llround(static_cast<double>(frame) * kFrameNs), kFrameNs);
    for (std::size_t i = 0; i < out.size() && first_sound_frame < 0; ++i)
      if (out[i] != 0) first_sound_frame = frame + static_cast<std::int64_t>(i);
    frame += static_cast<std::int64_t>(out.size());
  }
  REQUIRE(first_sound_frame >= 0);
  const double sound_ns = static_cast<double>(dac0) + static_cast<double>(first_sound_frame) * kFrameNs;
  // The first frame at or after the start: never early, late by less than one frame.
  CHECK(sound_ns >= static_cast<double>(start) - 1);
  CHECK(sound_ns < static_cast<double>(start) + kFrameNs);

  bool started = false;
  while (const PlaybackEvent* e = renderer.events().peek()) {
    if (e->kind == PlaybackEvent::Kind::started) {
      started = true;
      CHECK(e->device_frame == first_sound_frame);
      CHECK(e->utterance == 5);
    }
    renderer.events().pop();
  }
  CHECK(started);
}

TEST_CASE("Speak.startAtServerNs: the utterance is heard from the time asked for") {
  test::ServerProcess server({"--virtual-latency-ms", "40"});
  ServerConnection control(server.address(), {});
  v1::Request subscribe;
  subscribe.mutable_subscribe();
  control.await_answer(control.send(subscribe), std::chrono::seconds(5));

  const std::int64_t at = to_ns(server_now()) + 700'000'000;
  v1::Request speak;
  speak.mutable_speak()->set_text("On time.");
  speak.mutable_speak()->set_start_at_server_ns(at);
  const auto answer = control.await_answer(control.send(speak), std::chrono::seconds(5));
  REQUIRE(answer.has_result());
  std::optional<std::int64_t> started;
  while (!started) {
    const auto m = control.receive(std::chrono::seconds(5));
    REQUIRE(m);
    if (m->has_utterance_event() && m->utterance_event().kind() == v1::UtteranceEvent::STARTED)
      started = m->utterance_event().server_time_ns();
  }
  INFO("started " << (*started - at) / 1000 << " us after the time asked for");
  CHECK(*started >= at - 1);
  // within a few device frames, whatever the sink's period
  CHECK(test::below("scheduled start: started after the time asked for", static_cast<double>(*started - at) / 1e3, 100, "us"));

  SECTION("a time already past, or more than an hour ahead, is refused with the request's id") {
    for (const std::int64_t when : {to_ns(server_now()) - 1'000'000, to_ns(server_now()) + 2 * 3'600'000'000'000}) {
      v1::Request r;
      r.mutable_speak()->set_text("Never.");
      r.mutable_speak()->set_start_at_server_ns(when);
      const auto id = control.send(r);
      const auto refused = control.await_answer(id, std::chrono::seconds(5));
      REQUIRE(refused.has_error());
      CHECK(refused.error().code() == v1::ERROR_INVALID_ARGUMENT);
      CHECK(refused.error().request_id() == id);
    }
  }
}
