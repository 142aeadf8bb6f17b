// Times from outside at the ends of their type, over the real transport: a Speak, Calibrate
// or OpenStream whose start_at_server_ns is INT64_MIN, INT64_MAX or anywhere between, in
// binary or JSON lines, is refused with ERROR_INVALID_ARGUMENT and a reason (passed, or more
// than an hour ahead), and the server goes on serving; SetExpression's own time and the
// numbers of a request (rate, pitch, volume, clicks, interval) at their extremes too, and
// the daemon's real-valued time options.
// ctest-labels: server
#include <catch2/catch.hpp>

#include <csignal>
#include <limits>

#include "client/net/server_connection.hpp"
#include "common/time.hpp"
#include "tests/support/client_options.hpp"
#include "tests/support/server_process.hpp"

using namespace avspeech;

namespace {

constexpr std::int64_t kMin = std::numeric_limits<std::int64_t>::min();
constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();

// Each request in `requests` gets its answer; returns them in order.
std::vector<v1::Envelope> answers(ServerConnection& control, const std::vector<v1::Request>& requests) {
  std::vector<v1::Envelope> out;
  for (const auto& r : requests) out.push_back(control.await_answer(control.send(r), std::chrono::seconds(10)));
  return out;
}

v1::Request speak_at(std::int64_t at) {
  v1::Request r;
  r.mutable_speak()->set_text("Never.");
  r.mutable_speak()->set_start_at_server_ns(at);
  return r;
}

v1::Request calibrate_at(std::int64_t at) {
  v1::Request r;
  r.mutable_calibrate()->set_start_at_server_ns(at);
  return r;
}

v1::Request open_stream_at(std::int64_t at) {
  v1::Request r;
  r.mutable_open_stream()->set_start_at_server_ns(at);
  return r;
}

bool alive(pid_t pid) { return kill(pid, 0) == 0; }

void check_still_serving(const test::ServerProcess& server, WireFormat format) {
  REQUIRE(alive(server.pid()));
  ServerConnection control(server.address(), test::client_options(v1::ROLE_CONTROL, "time overflow", format));
  v1::Request speak;
  speak.mutable_speak()->set_text("Still here.");
  const auto answer = control.await_answer(control.send(speak), std::chrono::seconds(10));
  CHECK(answer.has_result());
}

}  // namespace

TEST_CASE("start times at the ends of int64 are refused with the reason; the server goes on") {
  test::ServerProcess server;
  const WireFormat format = GENERATE(WireFormat::binary, WireFormat::json);
  INFO((format == WireFormat::binary ? "binary" : "JSON lines"));
  ServerConnection control(server.address(), test::client_options(v1::ROLE_CONTROL, "time overflow", format));
  const std::int64_t now = to_ns(server_now());  // the server's steady clock is this machine's
  struct Case {
    std::int64_t at;
    const char* reason;
  };
  const std::vector<Case> cases = {{kMin, "passed"},     {kMin + 1, "passed"}, {-1, "passed"},
                                   {0, "passed"},        {1, "passed"},        {now - 1'000'000'000, "passed"},
                                   {kMax, "hour ahead"}, {kMax - 1, "hour ahead"},
                                   {now + 7'200'000'000'000, "hour ahead"}};
  for (const auto& make : {speak_at, calibrate_at, open_stream_at}) {
    std::vector<v1::Request> requests;
    for (const auto& c : cases) requests.push_back(make(c.at));
    const auto got = answers(control, requests);
    for (std::size_t i = 0; i < cases.size(); ++i) {
      INFO("start_at_server_ns " << cases[i].at << ": " << got[i].ShortDebugString());
      REQUIRE(got[i].has_error());
      CHECK(got[i].error().code() == v1::ERROR_INVALID_ARGUMENT);
      CHECK(got[i].error().message().find(cases[i].reason) != std::string::npos);
    }
  }
  check_still_serving(server, format);
}

TEST_CASE("a JSON line's start time beyond int64 is a bad message, not a wrapped time") {
  test::ServerProcess server;
  ServerConnection control(server.address(), test::client_options(v1::ROLE_CONTROL, "time overflow", WireFormat::json));
  control.send_raw(R"({"request":{"id":"7","speak":{"text":"x","startAtServerNs":"9223372036854775808"}}})"
                   "\n");
  const auto answer = control.receive(std::chrono::seconds(10));
  REQUIRE(answer);
  REQUIRE(answer->has_error());
  CHECK(answer->error().code() == v1::ERROR_BAD_MESSAGE);
  check_still_serving(server, WireFormat::json);
}

TEST_CASE("a request's other numbers at their extremes: refused or capped, never wrapped") {
  test::ServerProcess server;
  ServerConnection control(server.address(), test::client_options(v1::ROLE_CONTROL, "time overflow"));
  std::vector<v1::Request> requests;
  for (const std::int32_t v : {std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::max()}) {
    v1::Request rate, pitch, volume;
    rate.mutable_speak()->set_text("Rate.");
    rate.mutable_speak()->set_rate(v);
    rate.mutable_speak()->set_interrupt(true);
    pitch.mutable_speak()->set_text("Pitch.");
    pitch.mutable_speak()->set_pitch(v);
    volume.mutable_speak()->set_text("Volume.");
    volume.mutable_speak()->set_volume(v);
    requests.insert(requests.end(), {rate, pitch, volume});
  }
  v1::Request clicks, interval, expression;
  clicks.mutable_calibrate()->set_clicks(std::numeric_limits<std::uint32_t>::max());
  interval.mutable_calibrate()->set_interval_ms(std::numeric_limits<std::uint32_t>::max());
  expression.mutable_set_expression()->set_emotion(v1::EMOTION_HAPPY);
  expression.mutable_set_expression()->set_server_time_ns(kMin);  // the server stamps its own time
  requests.insert(requests.end(), {clicks, interval, expression});
  const auto got = answers(control, requests);
  for (std::size_t i = 0; i < got.size(); ++i) {
    INFO(requests[i].ShortDebugString() << " -> " << got[i].ShortDebugString());
    if (got[i].has_error()) CHECK(got[i].error().code() == v1::ERROR_INVALID_ARGUMENT);
  }
  CHECK(got[0].has_error());   // a rate must be positive
  CHECK(got[3].has_result());  // a fast rate is capped at 449 wpm (docs/protocol.md), not refused
  CHECK(got.back().has_result());
  v1::Request status;
  status.mutable_get_status();
  const auto s = control.await_answer(control.send(status), std::chrono::seconds(10));
  REQUIRE(s.has_result());
  CHECK(s.result().status().expression().server_time_ns() > 0);
  check_still_serving(server, WireFormat::binary);
}

TEST_CASE("the daemon's real-valued time options are refused beyond their range, not overflowed") {
  for (const char* option : {"--virtual-latency-ms 1e300", "--virtual-latency-ms -5", "--virtual-drift-ppm nan",
                             "--virtual-drift-ppm -2e6", "--device-latency-ms 1e19"}) {
    INFO(option);
    const auto r = test::run_daemon_briefly(option);
    CHECK(r.status == 2);
    CHECK(r.out.find("must be") != std::string::npos);
  }
}
