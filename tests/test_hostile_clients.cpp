// avspeechd against hostile clients, over real TCP on loopback: clients that stop reading,
// floods before and after the hello, idle and half-open sockets, running out of descriptors,
// forged log lines and token guessing (a wrong token never keeps a right one out). Each case
// is the regression test of a defect found by probing the server as an attacker would
// (issues 10 and 20): none may crash, starve or flood it.
// ctest-labels: server
#include <catch2/catch.hpp>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include "client/net/server_connection.hpp"
#include "common/protocol_constants.hpp"
#include "common/time.hpp"
#include "tests/support/bounds.hpp"
#include "tests/support/client_options.hpp"
#include "tests/support/process_stats.hpp"
#include "tests/support/sample_texts.hpp"
#include "tests/support/server_process.hpp"

using namespace avspeech;
using namespace std::chrono_literals;
using test::ServerProcess;

namespace {

// A client socket that does exactly what the test says and nothing else: no hello, no
// reading unless asked. Non-blocking, so that a server that stops reading cannot hang the test.
class RawSocket {
 public:
  explicit RawSocket(int port, int receive_buffer = 0) : fd_(socket(AF_INET, SOCK_STREAM, 0)) {
    if (receive_buffer > 0) setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer, sizeof receive_buffer);
    const int one = 1;
    setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    if (connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) throw std::runtime_error("connect failed");
    fcntl(fd_, F_SETFL, fcntl(fd_, F_GETFL) | O_NONBLOCK);
  }
  ~RawSocket() { ::close(fd_); }
  RawSocket(const RawSocket&) = delete;
  RawSocket& operator=(const RawSocket&) = delete;

  // Sends as much of `bytes` as the server takes within `limit`; returns how much it took.
  std::size_t send(std::string_view bytes, std::chrono::milliseconds limit = 2000ms) {
    const auto deadline = std::chrono::steady_clock::now() + limit;
    std::size_t sent = 0;
    while (sent < bytes.size()) {
      const ssize_t n = ::send(fd_, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
      if (n > 0) {
        sent += static_cast<std::size_t>(n);
        continue;
      }
      if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) break;
      if (std::chrono::steady_clock::now() >= deadline) break;
      pollfd p{fd_, POLLOUT, 0};
      poll(&p, 1, 10);
    }
    return sent;
  }
  // Reads (and keeps) everything until the server closes or `limit` passes; true if it closed.
  bool closed_within(std::chrono::milliseconds limit) {
    const auto deadline = std::chrono::steady_clock::now() + limit;
    char buffer[65536];
    for (;;) {
      const ssize_t n = recv(fd_, buffer, sizeof buffer, 0);
      if (n == 0) return true;
      if (n > 0) {
        received_.append(buffer, static_cast<std::size_t>(n));
        continue;
      }
      if (errno != EAGAIN && errno != EWOULDBLOCK) return true;  // reset
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return false;
      pollfd p{fd_, POLLIN, 0};
      poll(&p, 1, static_cast<int>(std::min<long>(left.count(), 50)));
    }
  }
  const std::string& received() const { return received_; }

 private:
  int fd_;
  std::string received_;
};

std::string frame(const v1::Envelope& e, WireFormat format = WireFormat::binary) { return encode_frame(e, format); }

v1::Envelope hello(v1::Role role, const std::string& name = "hostile", const std::string& token = {}) {
  v1::Envelope e;
  e.mutable_hello()->set_protocol_version(protocol::kVersion);
  e.mutable_hello()->set_role(role);
  e.mutable_hello()->set_client_name(name);
  e.mutable_hello()->set_token(token);
  return e;
}

v1::Envelope request(std::uint64_t id, const std::function<void(v1::Request&)>& fill) {
  v1::Envelope e;
  e.mutable_request()->set_id(id);
  fill(*e.mutable_request());
  return e;
}

v1::Envelope clock_request() {
  v1::Envelope e;
  e.mutable_clock_request()->set_client_send_ns(to_ns(server_now()));
  return e;
}

ServerConnection::Options as(v1::Role role, std::string token = {}, WireFormat format = WireFormat::binary) {
  return test::client_options(role, "honest", format, std::move(token));
}

std::size_t count(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (auto at = text.find(needle); at != std::string::npos; at = text.find(needle, at + needle.size())) ++n;
  return n;
}

// The server still serves: a new control client is welcomed and answers a status request.
void check_serving(const ServerProcess& server, const std::string& token = {}) {
  auto o = as(v1::ROLE_CONTROL, token);
  o.timeout = 15s;  // a sanitizer build on a loaded machine is slow
  ServerConnection c(server.address(), o);
  v1::Request status;
  status.mutable_get_status();
  CHECK(c.await_answer(c.send(status), 15s).has_result());
}

// The server's open descriptors once it has served a client, so that what it opens as it
// starts up is in the count (counted at once, a clean-clone CI run found 2 more later on,
// and a sanitizer build at -Og 3).
std::size_t descriptors_once_serving(const ServerProcess& server, const std::string& token = {}) {
  check_serving(server, token);
  std::this_thread::sleep_for(200ms);
  return test::open_descriptors(server.pid());
}

// For the tests that weigh the server's memory: in a sanitizer build, AddressSanitizer keeps
// freed memory in quarantine (256 MiB by default), which would count as growth.
const test::Launch kMeasurableMemory{0, {"ASAN_OPTIONS=quarantine_size_mb=1:halt_on_error=1:detect_leaks=1"}};

}  // namespace

TEST_CASE("subscribed control clients that stop reading are dropped, and the server lives on") {
  // Their queues overflow while the server sends them utterance events: the drop must not
  // pull them out of the client list the event loop is walking. (A plain build may survive
  // that by luck; the sanitizer build reports the use after free.)
  ServerProcess server({"--max-queue-kb", "4"});
  const std::size_t baseline = descriptors_once_serving(server);
  std::vector<std::unique_ptr<RawSocket>> sleepers;
  for (int i = 0; i < 12; ++i) {
    sleepers.push_back(std::make_unique<RawSocket>(server.port(), 2048));
    sleepers.back()->send(frame(hello(v1::ROLE_CONTROL, "sleeper")) +
                          frame(request(1, [](v1::Request& r) { r.mutable_subscribe()->set_words(true); })));
  }
  // Bursts of events: queue short utterances, then stop them all (a CANCELLED each). On a
  // loaded machine the controller's own small queue may overflow too: it then comes back.
  auto control = std::make_unique<ServerConnection>(server.address(), as(v1::ROLE_CONTROL));
  const auto deadline = std::chrono::steady_clock::now() + 60s;  // seconds, unless the machine is loaded
  while (std::chrono::steady_clock::now() < deadline && test::open_descriptors(server.pid()) > baseline + 1) {
    try {
      for (int i = 0; i < 30; ++i) {
        v1::Request speak;
        speak.mutable_speak()->set_text("one");
        control->send(speak);
      }
      v1::Request stop;
      stop.mutable_stop();
      control->await_answer(control->send(stop), 5s, {});
      while (control->receive(1ms)) {
      }
    } catch (const std::runtime_error&) {
      control = std::make_unique<ServerConnection>(server.address(), as(v1::ROLE_CONTROL));
    }
  }
  CHECK(test::open_descriptors(server.pid()) <= baseline + 1);  // every sleeper dropped
  check_serving(server);
  const int status = server.terminate();
  INFO(server.log());
  CHECK(status == 0);  // not a crash
}

TEST_CASE("clock requests cannot grow the server's memory, before or after the hello") {
  ServerProcess server({"--max-queue-kb", "256"}, kMeasurableMemory);
  const std::int64_t before = test::resident_kib(server.pid());
  std::string burst;
  for (int i = 0; i < 100000; ++i) burst += frame(clock_request());
  SECTION("before the hello: refused") {
    RawSocket flood(server.port(), 4096);
    for (int i = 0; i < 20; ++i) flood.send(burst, 100ms);
    CHECK(flood.closed_within(3s));
    CHECK_THAT(flood.received(), Catch::Contains("hello"));
  }
  SECTION("after the hello, by a client that never reads") {
    RawSocket flood(server.port(), 4096);
    flood.send(frame(hello(v1::ROLE_DISPLAY)));
    for (int i = 0; i < 20; ++i) flood.send(burst, 100ms);
  }
  const std::int64_t grown = test::resident_kib(server.pid()) - before;
  std::printf("clock flood: the server grew by %lld KiB\n", static_cast<long long>(grown));
  // Unbounded, the flood took 1.5 GB; bounded, the growth is the allocator's and the
  // sanitizer's noise (2-5 MiB): the bound lies far from both.
  CHECK(test::below("clock flood: the server's growth", static_cast<double>(grown), 64 * 1024, "KiB"));
  check_serving(server);
}

TEST_CASE("idle sockets do not count as clients: they cannot lock out a display or a token holder") {
  ServerProcess server({"--token", "sesame", "--max-connections", "12"});
  std::vector<std::unique_ptr<RawSocket>> idle;
  for (int i = 0; i < 40; ++i) idle.push_back(std::make_unique<RawSocket>(server.port()));
  std::this_thread::sleep_for(200ms);
  CHECK_NOTHROW(ServerConnection(server.address(), as(v1::ROLE_DISPLAY)));
  CHECK_NOTHROW(ServerConnection(server.address(), as(v1::ROLE_CONTROL, "sesame")));
}

TEST_CASE("idle and half-open sockets are closed by deadlines, and a token holder always gets in") {
  ServerProcess server({"--token", "sesame", "--max-connections", "4", "--max-unauthenticated", "8",
                        "--hello-timeout-ms", "1000", "--frame-timeout-ms", "1000"});
  const std::size_t baseline = descriptors_once_serving(server, "sesame");
  std::vector<std::unique_ptr<RawSocket>> idle;
  for (int i = 0; i < 50; ++i) idle.push_back(std::make_unique<RawSocket>(server.port()));
  std::this_thread::sleep_for(200ms);
  CHECK(test::open_descriptors(server.pid()) <= baseline + 8);  // the oldest idle ones were closed
  ServerConnection display(server.address(), as(v1::ROLE_DISPLAY));
  ServerConnection control(server.address(), as(v1::ROLE_CONTROL, "sesame"));

  // Token-less displays fill the connection limit; a token holder still gets in.
  std::vector<std::unique_ptr<ServerConnection>> displays;
  for (int i = 0; i < 3; ++i) displays.push_back(std::make_unique<ServerConnection>(server.address(), as(v1::ROLE_DISPLAY)));
  CHECK_THROWS_WITH(ServerConnection(server.address(), as(v1::ROLE_DISPLAY)), Catch::Contains("connections"));
  CHECK_NOTHROW(ServerConnection(server.address(), as(v1::ROLE_CONTROL, "sesame")));

  // A frame begun and never finished, before and after the hello: closed by the deadline.
  RawSocket slow_hello(server.port());
  slow_hello.send(std::string("\x30\x0a\x02", 3));
  RawSocket slow_frame(server.port());
  slow_frame.send(frame(hello(v1::ROLE_CONTROL, "slow", "sesame")) + std::string("\xff\xff\x3f\x0a", 4));
  CHECK(slow_hello.closed_within(3s));
  CHECK(slow_frame.closed_within(3s));
  // A frame too large for a hello is refused at once, before anything is buffered.
  RawSocket big_hello(server.port());
  big_hello.send(std::string("\x80\x80\x10", 3));  // 262144 bytes announced
  CHECK(big_hello.closed_within(1s));
  // And every idle socket is closed once its hello is overdue.
  for (auto& s : idle) CHECK(s->closed_within(3s));
  std::this_thread::sleep_for(200ms);
  CHECK(test::open_descriptors(server.pid()) <= baseline + 6);
}

TEST_CASE("token-less displays that ask and never read pin little memory") {
  ServerProcess server({"--token", "sesame"}, kMeasurableMemory);
  const std::int64_t before = test::resident_kib(server.pid());
  std::vector<std::unique_ptr<RawSocket>> greedy;
  std::string asks = frame(hello(v1::ROLE_DISPLAY, "greedy"));
  for (int i = 0; i < 400; ++i) asks += frame(request(i + 1, [](v1::Request& r) { r.mutable_list_voices(); }));
  for (int i = 0; i < 60; ++i) {
    greedy.push_back(std::make_unique<RawSocket>(server.port(), 4096));
    greedy.back()->send(asks, 200ms);
  }
  std::this_thread::sleep_for(1s);
  const std::int64_t grown = test::resident_kib(server.pid()) - before;
  std::printf("60 greedy displays: the server grew by %lld KiB\n", static_cast<long long>(grown));
  // Without the answers' pause each queue would fill to --max-queue-kb (8 MiB): 480 MiB for
  // 60; paused, the growth is some 7 MiB, noise included. The bound lies far from both.
  CHECK(test::below("60 greedy displays: the server's growth", static_cast<double>(grown), 64 * 1024, "KiB"));
  check_serving(server, "sesame");
}

TEST_CASE("out of descriptors, the server backs off instead of spinning, and recovers") {
  ServerProcess server({}, test::Launch{64, {}});
  std::vector<std::unique_ptr<RawSocket>> hogs;
  for (int i = 0; i < 120; ++i) hogs.push_back(std::make_unique<RawSocket>(server.port()));
  const double cpu_before = test::cpu_seconds(server.pid());
  const std::size_t log_before = server.log().size();
  std::this_thread::sleep_for(2s);
  const double cpu = test::cpu_seconds(server.pid()) - cpu_before;
  const std::size_t logged = server.log().size() - log_before;
  std::printf("descriptors exhausted: %.2f s of CPU and %zu bytes of log in 2 s\n", cpu, logged);
  CHECK(test::below("descriptors exhausted: CPU in 2 s", cpu, 0.3, "s"));
  CHECK(test::below("descriptors exhausted: log in 2 s", static_cast<double>(logged), 16 * 1024, "bytes"));
  hogs.clear();
  std::this_thread::sleep_for(300ms);
  check_serving(server);
}

TEST_CASE("peer-supplied text cannot forge log lines, and floods of bad input do not flood the log") {
  ServerProcess server({"--token", "sesame"});
  {
    ServerConnection c(server.address(), [] {
      auto o = as(v1::ROLE_DISPLAY);
      o.name = "mallory\n2030-01-01T00:00:00.000Z avspeechd error: forged";
      return o;
    }());
  }
  std::this_thread::sleep_for(100ms);
  CHECK(server.log().find("\n2030-01-01") == std::string::npos);

  // Hellos whose client_name is not UTF-8, thousands on one connection.
  std::string bad = frame(hello(v1::ROLE_DISPLAY, "XXXX"));
  bad.replace(bad.find("XXXX"), 4, "\xff\xfe\xfd\xfc");
  std::string flood;
  for (int i = 0; i < 3000; ++i) flood += bad;
  const std::size_t before = server.log().size();
  RawSocket s(server.port());
  s.send(flood);
  s.closed_within(1s);
  const std::size_t grown = server.log().size() - before;
  std::printf("3000 invalid hellos wrote %zu bytes of log\n", grown);
  CHECK(test::below("3000 invalid hellos: log written", static_cast<double>(grown), 16 * 1024, "bytes"));
}

TEST_CASE("wrong tokens are held before their refusal, never the right one, and the token may come from a file") {
  const std::string path = "/tmp/avspeechd-token-" + std::to_string(getpid());
  std::ofstream(path) << "open-sesame-4242\n";
  ServerProcess server({"--token-file", path});
  std::ifstream cmdline("/proc/" + std::to_string(server.pid()) + "/cmdline");
  const std::string arguments((std::istreambuf_iterator<char>(cmdline)), std::istreambuf_iterator<char>());
  CHECK(arguments.find("open-sesame-4242") == std::string::npos);
  check_serving(server, "open-sesame-4242");

  // Guesses one after another: every one refused as wrong (past the first few, late), and
  // the right token admitted at once between them.
  const std::size_t log_before = server.log().size();
  int refused_as_wrong = 0;
  for (int i = 0; i < 8; ++i) {
    try {
      ServerConnection guess(server.address(), as(v1::ROLE_CONTROL, "guess-" + std::to_string(i)));
    } catch (const std::runtime_error& e) {
      refused_as_wrong += std::string(e.what()).find("wrong access token") != std::string::npos;
    }
  }
  CHECK(refused_as_wrong == 8);
  CHECK_NOTHROW(ServerConnection(server.address(), as(v1::ROLE_CONTROL, "open-sesame-4242")));
  // Guesses all at once: a few are held, the rest refused at once; none is admitted, and
  // the right token still is.
  std::vector<std::unique_ptr<RawSocket>> parallel;
  for (int i = 0; i < 40; ++i) {
    parallel.push_back(std::make_unique<RawSocket>(server.port()));
    parallel.back()->send(frame(hello(v1::ROLE_CONTROL, "guesser", "guess-" + std::to_string(i))));
  }
  CHECK_NOTHROW(ServerConnection(server.address(), as(v1::ROLE_CONTROL, "open-sesame-4242")));
  int refused = 0;
  for (auto& s : parallel) {
    CHECK(s->closed_within(10s));
    refused += s->received().find("wrong access token") != std::string::npos;
  }
  std::printf("40 parallel guesses: %d refused as wrong\n", refused);
  CHECK(refused == 40);
  const std::size_t lines = count(server.log().substr(log_before), "\n");
  std::printf("48 wrong tokens wrote %zu log lines\n", lines);
  CHECK(test::below("48 wrong tokens: log lines", static_cast<double>(lines), 40, "lines"));  // rate-limited per peer
  std::remove(path.c_str());

  const auto both = test::run_daemon_briefly("--token a --token-file " + path);
  CHECK(both.status == 2);
  CHECK_THAT(both.out, Catch::Contains("token-file"));
}

TEST_CASE("invalid UTF-8 in a Speak is an invalid argument of that request, in binary and in JSON") {
  ServerProcess server;
  ServerConnection c(server.address(), as(v1::ROLE_CONTROL));
  v1::Envelope e = request(5, [](v1::Request& r) { r.mutable_speak()->set_text("XXXX"); });
  std::string bytes = frame(e);
  bytes.replace(bytes.find("XXXX"), 4, "\xff\xfe\xfd\xfc");
  c.send_raw(bytes);
  const auto answer = c.await_answer(5, 3s);
  CHECK(answer.error().code() == v1::ERROR_INVALID_ARGUMENT);
  CHECK(answer.error().request_id() == 5);
  CHECK_THAT(answer.error().message(), Catch::Contains("UTF-8"));

  ServerConnection j(server.address(), as(v1::ROLE_CONTROL, {}, WireFormat::json));
  j.send_raw("{\"request\":{\"id\":\"6\",\"speak\":{\"text\":\"caf\xe9\"}}}\n");
  const auto json_answer = j.await_answer(6, 3s);
  CHECK(json_answer.error().code() == v1::ERROR_INVALID_ARGUMENT);
  CHECK(json_answer.error().request_id() == 6);
  check_serving(server);  // and nothing else happened
}

TEST_CASE("a display whose catch-up exceeds its queue limit still joins") {
  ServerProcess server({"--max-queue-kb", "2"});
  ServerConnection control(server.address(), as(v1::ROLE_CONTROL));
  v1::Request speak;
  speak.mutable_speak()->set_text(test::kParagraph);
  speak.mutable_speak()->set_rate(400);
  REQUIRE(control.await_answer(control.send(speak), 5s).has_result());
  std::this_thread::sleep_for(4s);  // the timeline so far outgrows the limit
  ServerConnection late(server.address(), as(v1::ROLE_DISPLAY));
  std::size_t first_timeline_bytes = 0, anchors = 0;
  const auto deadline = std::chrono::steady_clock::now() + 2s;
  while (std::chrono::steady_clock::now() < deadline) {
    const auto m = late.receive(500ms);  // throws if the server dropped it
    if (!m) continue;
    if (m->has_timeline() && first_timeline_bytes == 0) first_timeline_bytes = m->ByteSizeLong();
    if (m->has_anchor()) ++anchors;
  }
  std::printf("catch-up: its timeline chunk %zu bytes, %zu anchors\n", first_timeline_bytes, anchors);
  CHECK(first_timeline_bytes > 2048);
  CHECK(anchors > 0);
}

TEST_CASE("size options are range-checked at start") {
  for (const char* bad : {"--max-message-kb 4194304", "--max-message-kb 0", "--max-queue-kb 0",
                          "--max-queue-kb 99999999999", "--max-text-kb 2049", "--max-connections 0",
                          "--send-buffer-kb 65537"}) {
    INFO(bad);
    const auto r = test::run_daemon_briefly(bad);
    CHECK(r.status == 2);
    CHECK_THAT(r.out, Catch::Contains(std::string(bad).substr(2, std::string(bad).find(' ') - 2)));
  }
}

TEST_CASE("an empty ALSA configuration is reported, not an abort") {
  const std::string empty = "/tmp/avspeechd-empty-alsa-" + std::to_string(getpid()) + ".conf";
  std::ofstream{empty};
  const std::string daemon = "ALSA_CONFIG_PATH=" + empty + " timeout 20 " + test::daemon_path() +
                             " --listen 127.0.0.1:0 --log-level info";
  const auto portaudio = test::run_command(daemon + " --output portaudio 2>&1");
  INFO(portaudio.out);
  CHECK(portaudio.status == 1);
  CHECK_THAT(portaudio.out, Catch::Contains("ALSA"));
  {  // auto falls back to the virtual sink and says why
    ServerProcess server({"--output", "auto"}, test::Launch{0, {"ALSA_CONFIG_PATH=" + empty}});
    check_serving(server);
    CHECK_THAT(server.log(), Catch::Contains("ALSA") && Catch::Contains("virtual sink"));
  }
  std::remove(empty.c_str());
}
