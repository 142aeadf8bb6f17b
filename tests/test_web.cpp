// avspeechd's web listener over real TCP: the pages, with cross-origin isolation and no way
// out of the web directory; the protocol over WebSocket (hello, clock, speech for a display,
// text and binary messages); and bad input there as over TCP: a foreign origin, garbage
// before the hello, an oversize message, a wrong token, idle sockets pushed out by the same
// limits as TCP ones, and a display that stops reading dropped without harm to another; a
// clock request's t2 stamped when its bytes arrived, as over TCP, however late the server
// reads them; and the client core's own WebSocket transport (WebSocketConnection) against it.
// The attacker's side (issue 20): a rebinding name refused (Host), idle keep-alive sockets
// that cannot lock pages or WebSockets out, the descriptor budget counting the web, wrong
// tokens that never keep a right one out, a trusted proxy's client address, a message
// never finished, a clock flood before the hello, and symlinks out of the web root.
// ctest-labels: server;web
#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include "client/net/server_connection.hpp"
#include "client/net/websocket_connection.hpp"
#include "common/framing.hpp"
#include "tests/support/bounds.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/test_support.hpp"

using namespace avspeech;
using namespace std::chrono_literals;
namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using test::ServerProcess;

namespace {

using Headers = std::vector<std::pair<std::string, std::string>>;

// A server that should answer at once, given all the time a sanitizer build on a busy
// machine needs: past it, a test fails and says why, rather than hang.
constexpr std::chrono::seconds kAnswerLimit{30};

// Runs the asynchronous operation begun by `start(done)` (its last handler calls done()) on
// `stream`'s io_context to its end, or for at most `limit`: the stream then ends it with
// beast::error::timeout.
template <class Stream, class Start>
void run_within(Stream& stream, asio::io_context& io, std::chrono::seconds limit, Start start) {
  beast::get_lowest_layer(stream).expires_after(limit);
  bool finished = false;
  start([&finished] { finished = true; });
  io.restart();
  while (!finished && io.run_one()) {
  }
  beast::get_lowest_layer(stream).expires_never();
}

// Connects `stream` to the port, sends `request` and reads the response, within kAnswerLimit.
template <class Request>
beast::error_code fetch(asio::io_context& io, beast::tcp_stream& stream, int port, const Request& request,
                        http::response<http::string_body>& response) {
  beast::flat_buffer buffer;
  beast::error_code ec;
  run_within(stream, io, kAnswerLimit, [&](auto done) {
    stream.async_connect(
        asio::ip::tcp::endpoint(asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)),
        [&, done](beast::error_code connected) {
          if ((ec = connected)) return done();
          http::async_write(stream, request, [&, done](beast::error_code written, std::size_t) {
            if ((ec = written)) return done();
            http::async_read(stream, buffer, response, [&, done](beast::error_code read, std::size_t) {
              ec = read;
              done();
            });
          });
        });
  });
  return ec;
}

// One request on a connection of its own. `host`: the Host header (default: the address asked).
http::response<http::string_body> get(int port, const std::string& target, http::verb verb = http::verb::get,
                                      std::size_t header_padding = 0, const std::string& host = {},
                                      const Headers& headers = {}) {
  asio::io_context io;
  beast::tcp_stream stream(io);
  http::request<http::string_body> request{verb, target, 11};
  request.set(http::field::host, host.empty() ? "127.0.0.1:" + std::to_string(port) : host);
  if (header_padding) request.set("X-Padding", std::string(header_padding, 'x'));
  for (const auto& [name, value] : headers) request.set(name, value);
  http::response<http::string_body> response;
  if (const auto ec = fetch(io, stream, port, request, response)) throw beast::system_error(ec);
  return response;
}

// A WebSocket client of the protocol, blocking, for tests.
class WebSocketClient {
 public:
  // `receive_buffer`: a small kernel buffer, so that a client that stops reading is felt at once.
  // `host`: the Host header (default: the address connected to); `headers`: more of them.
  explicit WebSocketClient(int port, const std::string& origin = "", int receive_buffer = 0,
                           const std::string& host = "", const std::vector<std::pair<std::string, std::string>>& headers = {})
      : ws_(io_) {
    auto& socket = beast::get_lowest_layer(ws_).socket();
    socket.open(asio::ip::tcp::v4());
    if (receive_buffer > 0) socket.set_option(asio::socket_base::receive_buffer_size(receive_buffer));
    socket.connect(asio::ip::tcp::endpoint(asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
    ws_.set_option(websocket::stream_base::decorator([origin, headers](websocket::request_type& r) {
      if (!origin.empty()) r.set(http::field::origin, origin);
      for (const auto& [name, value] : headers) r.insert(name, value);
    }));
    beast::error_code ec;
    run_within(ws_, io_, kAnswerLimit, [&](auto done) {
      ws_.async_handshake(host.empty() ? "127.0.0.1:" + std::to_string(port) : host, "/ws",
                          [&, done](beast::error_code e) {
                            ec = e;
                            done();
                          });
    });
    if (ec) throw beast::system_error(ec);
  }

  void send_json(const v1::Envelope& e) {
    ws_.text(true);
    ws_.write(asio::buffer(encode_message(e, WireFormat::json)));
  }
  void send_binary(const v1::Envelope& e) {
    ws_.binary(true);
    ws_.write(asio::buffer(encode_message(e, WireFormat::binary)));
  }
  void send_raw_text(const std::string& text) {
    ws_.text(true);
    ws_.write(asio::buffer(text));
  }

  // The next message, or nullopt when the server closed the connection; an exception when
  // neither comes within `limit` (a test fails, and says why, rather than hang).
  std::optional<v1::Envelope> receive(std::chrono::seconds limit = kAnswerLimit) {
    beast::flat_buffer buffer;
    beast::error_code ec;
    run_within(ws_, io_, limit, [&](auto done) {
      ws_.async_read(buffer, [&, done](beast::error_code e, std::size_t) {
        ec = e;
        done();
      });
    });
    if (ec == beast::error::timeout)
      throw std::runtime_error("the server neither sent a message nor closed within " + std::to_string(limit.count()) +
                               " s");
    if (ec) {
      closed_with_ = ec;
      return std::nullopt;
    }
    v1::Envelope e;
    const auto data = buffer.cdata();
    const auto r = FrameDecoder::parse(std::string_view(static_cast<const char*>(data.data()), data.size()),
                                       ws_.got_text() ? WireFormat::json : WireFormat::binary, e);
    REQUIRE(r.kind == FrameDecoder::Result::Kind::message);
    return e;
  }
  // The next message that is `wanted`, or nullopt when the server closed first; an exception
  // when none comes within kAnswerLimit, however many others do (periodic anchors come on).
  std::optional<v1::Envelope> receive_where(const std::function<bool(const v1::Envelope&)>& wanted) {
    const auto deadline = std::chrono::steady_clock::now() + kAnswerLimit;
    for (;;) {
      const auto left = std::chrono::ceil<std::chrono::seconds>(deadline - std::chrono::steady_clock::now());
      if (left <= std::chrono::seconds::zero())
        throw std::runtime_error("the server sent no message of the kind awaited within " +
                                 std::to_string(kAnswerLimit.count()) + " s");
      auto m = receive(left);
      if (!m || wanted(*m)) return m;
    }
  }
  // The first part of a message that is never finished.
  void send_unfinished(const std::string& text) {
    ws_.text(true);
    ws_.write_some(false, asio::buffer(text));
  }
  // Binary messages, thousands to a write, as fast as the server takes them, for at most
  // `limit`; the bytes it took. The frames are made here (masked with a zero key: the
  // payload as it is), so that each write carries many.
  std::size_t flood(const std::string& message, std::chrono::milliseconds limit) {
    REQUIRE(message.size() < 126);
    std::string frames;
    for (int i = 0; i < 4096; ++i) frames += std::string{'\x82', static_cast<char>(0x80 | message.size()), 0, 0, 0, 0} + message;
    std::size_t sent = 0;
    const auto until = std::chrono::steady_clock::now() + limit;
    beast::error_code ec;
    auto& socket = beast::get_lowest_layer(ws_).socket();
    socket.non_blocking(true);  // a server that stops reading must not hold the test past `limit`
    std::size_t at = 0;  // where in `frames` the next write starts
    while (std::chrono::steady_clock::now() < until) {
      const std::size_t n = socket.write_some(asio::buffer(frames.data() + at, frames.size() - at), ec);
      if (ec == asio::error::would_block) {
        pollfd p{socket.native_handle(), POLLOUT, 0};
        ::poll(&p, 1, 10);
      } else if (ec) {
        break;
      }
      sent += n;
      at = (at + n) % frames.size();
    }
    return sent;
  }
  // Whether the server ends the connection within `limit` (without reading what it sent).
  bool hung_up_within(std::chrono::milliseconds limit) {
    pollfd p{beast::get_lowest_layer(ws_).socket().native_handle(), POLLRDHUP, 0};
    return ::poll(&p, 1, static_cast<int>(limit.count())) > 0 && (p.revents & (POLLRDHUP | POLLHUP | POLLERR));
  }
  beast::error_code closed_with() const { return closed_with_; }
  websocket::close_reason reason() const { return ws_.reason(); }

 private:
  asio::io_context io_;
  websocket::stream<beast::tcp_stream> ws_;
  beast::error_code closed_with_;
};

v1::Envelope hello(v1::Role role, const std::string& token = "") {
  v1::Envelope e;
  e.mutable_hello()->set_protocol_version(1);
  e.mutable_hello()->set_role(role);
  e.mutable_hello()->set_client_name("web test");
  e.mutable_hello()->set_token(token);
  return e;
}

}  // namespace

TEST_CASE("the pages: display and control, cross-origin isolated, nothing outside the web directory") {
  ServerProcess server;
  REQUIRE(server.web_port() > 0);
  const auto page = get(server.web_port(), "/");
  CHECK(page.result() == http::status::ok);
  CHECK(page[http::field::content_type] == "text/html; charset=utf-8");
  CHECK(page["Cross-Origin-Opener-Policy"] == "same-origin");
  CHECK(page["Cross-Origin-Embedder-Policy"] == "require-corp");
  CHECK(page.body().find("<canvas") != std::string::npos);
  const auto control = get(server.web_port(), "/control?token=x");
  CHECK(control.result() == http::status::ok);
  CHECK(control.body().find("control.js") != std::string::npos);
  CHECK(get(server.web_port(), "/protocol.js")[http::field::content_type] == "text/javascript; charset=utf-8");
  for (const char* target : {"/../data/visemes/espeak-ipa.json", "/%2e%2e/x", "/.hidden", "/nope.js", "//etc/passwd"})
    CHECK(get(server.web_port(), target).result() == http::status::not_found);
  CHECK(get(server.web_port(), "/", http::verb::post).result() == http::status::method_not_allowed);
  CHECK(get(server.web_port(), "/", http::verb::get, 20000).result() == http::status::payload_too_large);
}

TEST_CASE("the protocol over WebSocket: hello, clock, and a display's timeline and anchors, in text or binary") {
  ServerProcess server;
  WebSocketClient display(server.web_port(), "http://127.0.0.1:" + std::to_string(server.web_port()));
  display.send_json(hello(v1::ROLE_DISPLAY));
  v1::Envelope clock;
  clock.mutable_clock_request()->set_client_send_ns(12345);
  display.send_json(clock);
  const auto welcome = display.receive_where([](const v1::Envelope& e) { return e.has_welcome(); });
  REQUIRE(welcome);
  CHECK(welcome->welcome().sample_rate() == 22050);
  const auto reply = display.receive_where([](const v1::Envelope& e) { return e.has_clock_reply(); });
  REQUIRE(reply);
  CHECK(reply->clock_reply().client_send_ns() == 12345);
  CHECK(reply->clock_reply().server_send_ns() >= reply->clock_reply().server_receive_ns());

  WebSocketClient control(server.web_port());  // no Origin: not a browser, the token rules alone apply
  control.send_binary(hello(v1::ROLE_CONTROL));
  REQUIRE(control.receive_where([](const v1::Envelope& e) { return e.has_welcome(); }));
  v1::Envelope speak;
  speak.mutable_request()->set_id(7);
  speak.mutable_request()->mutable_speak()->set_text("Over the web.");
  control.send_binary(speak);
  const auto accepted = control.receive_where([](const v1::Envelope& e) { return e.has_result(); });
  REQUIRE(accepted);
  CHECK(accepted->result().request_id() == 7);
  const std::uint64_t utterance = accepted->result().speak().utterance();
  const auto chunk = display.receive_where([](const v1::Envelope& e) { return e.has_timeline(); });
  REQUIRE(chunk);
  CHECK(chunk->timeline().utterance() == utterance);
  const auto started = display.receive_where([&](const v1::Envelope& e) {
    return e.has_anchor() && e.anchor().utterance() == utterance && e.anchor().reason() == v1::ANCHOR_STARTED;
  });
  CHECK(started);
}

namespace {

// What an AsyncLink tells its listener.
struct LinkRecorder : AsyncLink::Listener {
  int samples = 0;
  std::vector<v1::Envelope> messages;
  std::string lost;
  void on_clock_sample(const ClockSample& s) override {
    CHECK(s.t4 >= s.t1);
    ++samples;
  }
  void on_message(const v1::Envelope& m) override { messages.push_back(m); }
  void on_disconnected(const std::string& why, std::optional<std::chrono::milliseconds>) override { lost = why; }
  std::chrono::nanoseconds next_clock_interval() override { return 20ms; }
};

}  // namespace

TEST_CASE("the client core over WebSocket: a display welcomed, its clock kept on kernel stamps, a timeline") {
  ServerProcess server;
  for (const WireFormat format : {WireFormat::binary, WireFormat::json}) {
    INFO((format == WireFormat::binary ? "binary" : "JSON"));
    asio::io_context io;
    LinkRecorder listener;
    AsyncLink::Options options;
    options.server = "127.0.0.1:" + std::to_string(server.web_port());
    options.protocol.role = v1::ROLE_DISPLAY;
    options.protocol.format = format;
    options.protocol.keep_clock = true;
    WebSocketConnection link(io, options, listener);
    link.start();
    const auto run_until = [&](const std::function<bool()>& done) {
      const auto deadline = std::chrono::steady_clock::now() + 10s;
      while (!done() && listener.lost.empty() && std::chrono::steady_clock::now() < deadline) io.run_for(10ms);
      return done();
    };
    REQUIRE(run_until([&] { return link.welcomed() && listener.samples >= 3; }));
    CHECK(link.last_receive().kernel_ns.has_value());  // the message's arrival, stamped by the kernel

    WebSocketClient control(server.web_port());
    control.send_binary(hello(v1::ROLE_CONTROL));
    REQUIRE(control.receive_where([](const v1::Envelope& e) { return e.has_welcome(); }));
    v1::Envelope speak;
    speak.mutable_request()->set_id(1);
    speak.mutable_request()->mutable_speak()->set_text("Through the client core.");
    control.send_binary(speak);
    const auto accepted = control.receive_where([](const v1::Envelope& e) { return e.has_result(); });
    REQUIRE(accepted);
    const std::uint64_t utterance = accepted->result().speak().utterance();
    CHECK(run_until([&] {
      return std::any_of(listener.messages.begin(), listener.messages.end(), [&](const v1::Envelope& e) {
        return e.has_timeline() && e.timeline().utterance() == utterance;
      });
    }));
    CHECK(listener.lost.empty());
    link.close();
    io.run();  // what the closed link had pending ends
  }
}

TEST_CASE("a clock request's t2 is when its bytes arrived, over WebSocket as over TCP, however late the server reads") {
  // The server is stopped (SIGSTOP: none of its threads runs, the busiest a network thread
  // can be) while a WebSocket client and a TCP client send a clock request, and resumed
  // 100 ms later. Stamped by the kernel, t2 lies before the resumption; stamped when the
  // read handler ran, it would lie after it.
  ServerProcess server;
  WebSocketClient web(server.web_port(), "http://127.0.0.1:" + std::to_string(server.web_port()));
  web.send_json(hello(v1::ROLE_DISPLAY));
  REQUIRE(web.receive_where([](const v1::Envelope& e) { return e.has_welcome(); }));
  // Without the warm-up: the real request would wait for the warm-up's reply, which comes
  // only after the resumption.
  ServerConnection::Options without_warm_up;
  without_warm_up.warm_up_clock = false;
  ServerConnection tcp(server.address(), without_warm_up);

  struct ResumeAtExit {  // however the test ends: a stopped server would never see SIGTERM
    pid_t pid;
    ~ResumeAtExit() { kill(pid, SIGCONT); }
  } resume_at_exit{server.pid()};
  REQUIRE(kill(server.pid(), SIGSTOP) == 0);
  int status = 0;
  REQUIRE(waitpid(server.pid(), &status, WUNTRACED) == server.pid());  // every thread stopped
  REQUIRE(WIFSTOPPED(status));
  const std::int64_t sent = to_ns(server_now());
  v1::Envelope request;
  request.mutable_clock_request()->set_client_send_ns(sent);
  web.send_json(request);
  std::atomic<bool> tcp_sending{false};
  std::optional<ClockSample> over_tcp;
  std::thread tcp_exchange([&] {
    tcp_sending = true;
    over_tcp = tcp.exchange_clock(20s);
  });
  test::wait_until([&] { return tcp_sending.load(); }, 5s);
  std::this_thread::sleep_for(100ms);
  const std::int64_t resumed = to_ns(server_now());
  CHECK(kill(server.pid(), SIGCONT) == 0);
  tcp_exchange.join();

  const auto reply = web.receive_where([](const v1::Envelope& e) { return e.has_clock_reply(); });
  REQUIRE(reply);
  const v1::ClockReply& r = reply->clock_reply();
  REQUIRE(r.client_send_ns() == sent);
  REQUIRE(r.server_send_ns() >= resumed);  // it really was stopped when the request came
  CHECK(r.server_receive_ns() >= sent);
  CHECK(r.server_receive_ns() < resumed);
  INFO("WebSocket t2 - sent: " << (r.server_receive_ns() - sent) << " ns; resumed - sent: " << (resumed - sent)
                               << " ns");
  REQUIRE(over_tcp);
  REQUIRE(over_tcp->t1 < resumed);  // the TCP client, on its thread, sent while the server was stopped
  CHECK(over_tcp->t2 >= over_tcp->t1);
  CHECK(over_tcp->t2 < resumed);
}

TEST_CASE("bad input over WebSocket gets what it gets over TCP") {
  ServerProcess server({"--token", "right", "--max-unauthenticated", "3"});
  const int port = server.web_port();
  SECTION("a page of another origin may not open the WebSocket") {
    CHECK_THROWS(WebSocketClient(port, "http://evil.example.org"));
  }
  SECTION("garbage before the hello: an error, then the server closes") {
    WebSocketClient c(port);
    c.send_raw_text("{nonsense");
    const auto error = c.receive();
    REQUIRE(error);
    CHECK(error->error().code() == v1::ERROR_BAD_MESSAGE);
    CHECK_FALSE(c.receive());
  }
  SECTION("a message over the hello's size limit closes the connection (1009)") {
    WebSocketClient c(port);
    c.send_raw_text("{\"hello\":{\"clientName\":\"" + std::string(8000, 'x') + "\"}}");
    CHECK_FALSE(c.receive());
    CHECK(c.reason().code == websocket::close_code::too_big);
  }
  SECTION("a wrong token is refused like over TCP") {
    WebSocketClient c(port);
    c.send_json(hello(v1::ROLE_CONTROL, "wrong"));
    const auto refused = c.receive();
    REQUIRE(refused);
    CHECK(refused->error().code() == v1::ERROR_UNAUTHORIZED);
    CHECK_FALSE(c.receive());
  }
  SECTION("sockets that never say hello are pushed out by newcomers, TCP and WebSocket counted together") {
    std::vector<std::unique_ptr<WebSocketClient>> idle;
    for (int i = 0; i < 3; ++i) idle.push_back(std::make_unique<WebSocketClient>(port));
    ServerConnection tcp(server.address(), {.role = v1::ROLE_CONTROL, .token = "right"});  // a fourth: the oldest goes
    CHECK_FALSE(idle.front()->receive());
    WebSocketClient real(port);
    real.send_json(hello(v1::ROLE_CONTROL, "right"));
    CHECK(real.receive_where([](const v1::Envelope& e) { return e.has_welcome(); }));
  }
}

TEST_CASE("a WebSocket display that stops reading is dropped; another display is not disturbed") {
  // A queue that one turn's broadcasts fit in: a display that reads keeps up, one that never
  // reads overflows it, once the kernel's send buffer (--send-buffer-kb, 256 KiB) is full too.
  // (Left to the kernel, that buffer grew to megabytes on loopback: a sanitizer build on a
  // busy machine then took over 90 s of speech to fill it; bounded, 2 s on a quiet one.)
  ServerProcess server({"--max-queue-kb", "64"});
  const int port = server.web_port();
  WebSocketClient stuck(port, "", 2048);
  stuck.send_json(hello(v1::ROLE_DISPLAY));
  REQUIRE(stuck.receive_where([](const v1::Envelope& e) { return e.has_welcome(); }));
  WebSocketClient reader(port);
  reader.send_json(hello(v1::ROLE_DISPLAY));
  REQUIRE(reader.receive_where([](const v1::Envelope& e) { return e.has_welcome(); }));
  // The reader reads all the time, on a thread of its own, keeping the anchors' starts.
  std::mutex mutex;
  std::vector<std::uint64_t> started;
  std::atomic<std::size_t> timelines{0};
  std::thread reading([&] {
    try {
      while (const auto m = reader.receive()) {
        if (m->has_timeline()) ++timelines;
        if (m->has_anchor() && m->anchor().reason() == v1::ANCHOR_STARTED) {
          const std::lock_guard lock(mutex);
          started.push_back(m->anchor().utterance());
        }
      }
    } catch (const std::exception&) {  // silent for 30 s: the reader's last check below fails
    }
  });
  // However the test ends, the server goes first (closing the reader's connection), then the thread.
  struct JoinAfterServer {
    ServerProcess& server;
    std::thread& thread;
    ~JoinAfterServer() {
      server.terminate();
      thread.join();
    }
  } join_after_server{server, reading};
  const auto started_seen = [&](std::uint64_t utterance) {
    const std::lock_guard lock(mutex);
    return std::find(started.begin(), started.end(), utterance) != started.end();
  };
  ServerConnection control(server.address(), {});
  // Bursts of short utterances, each stopped once its first timeline chunk has gone out to
  // the displays (however slow the server, a sanitizer build several times slower), until
  // the stuck one's queue overflows.
  const auto deadline = std::chrono::steady_clock::now() + 90s;
  while (server.log().find("not reading") == std::string::npos && std::chrono::steady_clock::now() < deadline) {
    const std::size_t before = timelines.load();
    for (int i = 0; i < 20; ++i) {
      v1::Request speak;
      speak.mutable_speak()->set_text("A short one for the displays.");
      control.send(speak);
    }
    test::wait_until([&] { return timelines.load() > before; }, 3s);
    v1::Request stop;
    stop.mutable_stop();
    control.await_answer(control.send(stop), 10s, {});
    while (control.receive(1ms)) {
    }
  }
  CHECK(server.log().find("ws 127.0.0.1") != std::string::npos);
  CHECK(server.log().find("not reading") != std::string::npos);
  // The reader was served throughout and still is.
  v1::Request speak;
  speak.mutable_speak()->set_text("Still here.");
  const auto accepted = control.await_answer(control.send(speak), 10s, {});
  INFO(server.log());
  REQUIRE(accepted.has_result());
  const std::uint64_t utterance = accepted.result().speak().utterance();
  const auto wait_until = std::chrono::steady_clock::now() + 20s;
  while (!started_seen(utterance) && std::chrono::steady_clock::now() < wait_until) std::this_thread::sleep_for(20ms);
  CHECK(started_seen(utterance));
}

namespace {

// The request a browser sends to open the WebSocket, answered by the server's status.
http::status upgrade_status(int port, const std::string& host, const std::string& origin) {
  return get(port, "/ws", http::verb::get, 0, host,
             {{"Connection", "Upgrade"},
              {"Upgrade", "websocket"},
              {"Sec-WebSocket-Version", "13"},
              {"Sec-WebSocket-Key", "dGhlIHNhbXBsZSBub25jZQ=="},
              {"Origin", origin}})
      .result();
}

// An HTTP connection that fetched a page and keeps its keep-alive connection open, idle.
class PageHolder {
 public:
  PageHolder(asio::io_context& io, int port) : stream_(io) {
    http::request<http::empty_body> request{http::verb::get, "/protocol.js", 11};
    request.set(http::field::host, "127.0.0.1:" + std::to_string(port));
    request.keep_alive(true);
    http::response<http::string_body> response;
    served_ = !fetch(io, stream_, port, request, response) && response.result() == http::status::ok;
  }
  bool served() const { return served_; }

 private:
  beast::tcp_stream stream_;
  bool served_ = false;
};

// A display or control client over WebSocket, welcomed or not.
bool welcomed_over_websocket(int port, v1::Role role, const std::string& token) {
  try {
    WebSocketClient c(port);
    c.send_json(hello(role, token));
    const auto answer = c.receive_where([](const v1::Envelope& e) { return e.has_welcome() || e.has_error(); });
    return answer && answer->has_welcome();
  } catch (const std::exception&) {
    return false;
  }
}

bool welcomed_over_tcp(const ServerProcess& server, v1::Role role, const std::string& token) {
  try {
    ServerConnection::Options o;
    o.role = role;
    o.token = token;
    o.name = "web test";
    ServerConnection c(server.address(), o);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

TEST_CASE("a rebinding name is refused: pages and the WebSocket answer only the Hosts the server answers to") {
  ServerProcess server({"--web-host", "kiosk.example"});
  const int port = server.web_port();
  const std::string p = ":" + std::to_string(port);
  // What a page of evil.example sends once its name resolves to 127.0.0.1.
  const auto page = get(port, "/", http::verb::get, 0, "evil.example" + p);
  CHECK(page.result() == http::status::misdirected_request);
  CHECK_THAT(page.body(), Catch::Contains("evil.example") && Catch::Contains("--web-host"));
  CHECK(upgrade_status(port, "evil.example" + p, "http://evil.example" + p) == http::status::misdirected_request);
  CHECK_THROWS(WebSocketClient(port, "http://evil.example" + p, 0, "evil.example" + p));
  // Nor with the kiosk's own origin forged, nor on another port of a loopback name, nor a bad Host.
  CHECK(upgrade_status(port, "evil.example" + p, "http://127.0.0.1" + p) == http::status::misdirected_request);
  CHECK(get(port, "/", http::verb::get, 0, "127.0.0.1:1").result() == http::status::misdirected_request);
  for (const char* bad : {"127.0.0.1:99999", "::1", "[::1", "evil.example:80:80", "a b"})
    CHECK(get(port, "/", http::verb::get, 0, bad).result() != http::status::ok);
  // The server's own names: its address, the loopback forms, a name given with --web-host.
  for (const std::string& host : {"127.0.0.1" + p, "localhost" + p, "LocalHost" + p, "[::1]" + p, "kiosk.example" + p,
                                 std::string("kiosk.example")}) {
    INFO(host);
    CHECK(get(port, "/", http::verb::get, 0, host).result() == http::status::ok);
    CHECK(upgrade_status(port, host, "http://" + host) == http::status::switching_protocols);
  }
  // A page of the server's own name still may not open the WebSocket for another origin.
  CHECK(upgrade_status(port, "127.0.0.1" + p, "http://evil.example" + p) == http::status::forbidden);
  WebSocketClient display(port, "http://kiosk.example" + p, 0, "kiosk.example" + p);
  display.send_json(hello(v1::ROLE_DISPLAY));
  CHECK(display.receive_where([](const v1::Envelope& e) { return e.has_welcome(); }));
}

TEST_CASE("idle HTTP sockets cannot lock out the pages or a WebSocket, with or without the token") {
  ServerProcess server({"--token", "sesame-sesame-sesame"});
  const int port = server.web_port();
  asio::io_context io;
  std::vector<std::unique_ptr<PageHolder>> holders;
  int served = 0;
  for (int i = 0; i < 300; ++i) {
    holders.push_back(std::make_unique<PageHolder>(io, port));
    served += holders.back()->served();
  }
  std::printf("300 keep-alive page holders: %d served\n", served);
  CHECK(served == 300);  // each newcomer got in, at the expense of the idlest
  CHECK(get(port, "/").result() == http::status::ok);
  CHECK(welcomed_over_websocket(port, v1::ROLE_CONTROL, "sesame-sesame-sesame"));
  CHECK(welcomed_over_websocket(port, v1::ROLE_DISPLAY, ""));
}

TEST_CASE("the descriptor budget counts the web listener: under 512 descriptors a token holder still gets in") {
  ServerProcess server({"--token", "sesame-sesame-sesame"}, test::Launch{512, {}});
  const int port = server.web_port();
  asio::io_context io;
  std::vector<std::unique_ptr<PageHolder>> holders;
  for (int i = 0; i < 256; ++i) holders.push_back(std::make_unique<PageHolder>(io, port));
  // Token-less displays until the server refuses one: for its connection limit, not for want of descriptors.
  std::vector<std::unique_ptr<ServerConnection>> displays;
  std::string refusal;
  while (refusal.empty() && displays.size() < 1000) {
    try {
      ServerConnection::Options o;
      o.role = v1::ROLE_DISPLAY;
      o.name = "filler";
      displays.push_back(std::make_unique<ServerConnection>(server.address(), o));
    } catch (const std::exception& e) {
      refusal = e.what();
    }
  }
  std::printf("512 descriptors, 256 page holders: %zu token-less displays admitted, then \"%s\"\n", displays.size(),
              refusal.c_str());
  CHECK_THAT(refusal, Catch::Contains("connections, its limit"));
  CHECK(welcomed_over_tcp(server, v1::ROLE_CONTROL, "sesame-sesame-sesame"));
  CHECK(welcomed_over_websocket(port, v1::ROLE_CONTROL, "sesame-sesame-sesame"));
  CHECK(get(port, "/").result() == http::status::ok);
}

TEST_CASE("wrong tokens never keep a right one out, over TCP or WebSocket, from the same address") {
  const std::string token = "right-token-0123456789";
  ServerProcess server({"--token", token});
  const int port = server.web_port();
  // Rightless clients on this address, 50 wrong tokens a second over each transport, that
  // hang up without waiting for their refusal.
  std::atomic<bool> attacking{true};
  std::atomic<int> wrong_sent{0};
  const auto wrong_hello = hello(v1::ROLE_CONTROL, "wrong-token");
  std::thread over_tcp([&] {
    while (attacking) {
      try {
        asio::io_context io;
        asio::ip::tcp::socket s(io);
        s.connect(asio::ip::tcp::endpoint(asio::ip::make_address("127.0.0.1"),
                                          static_cast<unsigned short>(server.port())));
        asio::write(s, asio::buffer(encode_frame(wrong_hello, WireFormat::binary)));
        ++wrong_sent;
      } catch (const std::exception&) {
      }
      std::this_thread::sleep_for(20ms);
    }
  });
  std::thread over_websocket([&] {
    while (attacking) {
      try {
        WebSocketClient c(port);
        c.send_json(wrong_hello);
        ++wrong_sent;
      } catch (const std::exception&) {
      }
      std::this_thread::sleep_for(20ms);
    }
  });
  struct StopAttack {
    std::atomic<bool>& attacking;
    std::thread& a;
    std::thread& b;
    ~StopAttack() {
      attacking = false;
      a.join();
      b.join();
    }
  } stop_attack{attacking, over_tcp, over_websocket};
  test::wait_until([&] { return wrong_sent.load() >= 20; }, 10s);
  int admitted = 0;
  for (int i = 0; i < 30; ++i) {
    admitted += welcomed_over_tcp(server, v1::ROLE_CONTROL, token);
    admitted += welcomed_over_websocket(port, v1::ROLE_CONTROL, token);
  }
  std::printf("with %d wrong tokens sent meanwhile: %d of 60 right tokens admitted\n", wrong_sent.load(), admitted);
  CHECK(admitted == 60);
  // A wrong token is still refused as wrong, however late.
  WebSocketClient guess(port);
  guess.send_json(hello(v1::ROLE_CONTROL, "still-wrong"));
  const auto refused = guess.receive();
  REQUIRE(refused);
  CHECK(refused->error().code() == v1::ERROR_UNAUTHORIZED);
}

TEST_CASE("a WebSocket message begun and never finished is dropped by the frame deadline") {
  ServerProcess server({"--frame-timeout-ms", "1000"});
  WebSocketClient c(server.web_port());
  c.send_json(hello(v1::ROLE_CONTROL));
  REQUIRE(c.receive_where([](const v1::Envelope& e) { return e.has_welcome(); }));
  c.send_unfinished("{\"request\":{\"id\":\"1\",");
  CHECK(c.hung_up_within(10s));  // the idle ping would come only after 30 s, and be answered
  CHECK_THAT(server.log(), Catch::Contains("ws 127.0.0.1"));
}

TEST_CASE("a WebSocket clock flood before the hello is stopped at once, as over TCP") {
  ServerProcess server;
  WebSocketClient c(server.web_port());
  v1::Envelope clock;
  clock.mutable_clock_request()->set_client_send_ns(1);
  const std::size_t taken = c.flood(encode_message(clock, WireFormat::binary), 5s);
  std::printf("WebSocket clock flood before the hello: the server took %zu KiB\n", taken / 1024);
  // what socket buffers hold; reading on, the server took hundreds of MB
  CHECK(test::below("WebSocket clock flood before the hello: taken", static_cast<double>(taken) / 1024, 32 * 1024, "KiB"));
}

TEST_CASE("the web root serves no file that leaves it through a symlink") {
  const std::filesystem::path dir = "/tmp/avspeech-web-root-" + std::to_string(getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "real");
  std::ofstream(dir / "real" / "index.html") << "<canvas></canvas>";
  std::ofstream(dir / "real" / "inside.js") << "// inside";
  std::filesystem::create_symlink("/etc/passwd", dir / "real" / "passwd.txt");
  std::filesystem::create_symlink("inside.js", dir / "real" / "link.js");
  std::filesystem::create_directory_symlink("/etc", dir / "real" / "etc");
  std::filesystem::create_directory_symlink(dir / "real", dir / "root");  // the root itself a symlink
  {
    ServerProcess server({"--web-root", (dir / "root").string()});
    const int port = server.web_port();
    CHECK(get(port, "/").result() == http::status::ok);
    CHECK(get(port, "/inside.js").body() == "// inside");
    CHECK(get(port, "/link.js").body() == "// inside");  // a symlink that stays inside
    const auto passwd = get(port, "/passwd.txt");
    CHECK(passwd.result() == http::status::not_found);
    CHECK(passwd.body().find("root:") == std::string::npos);
    for (const char* target : {"/etc", "/etc/passwd", "/etc%2fpasswd"})
      CHECK(get(port, target).result() == http::status::not_found);
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("behind a trusted proxy the client is the one it names; from anyone else the header is ignored") {
  ServerProcess server({"--token", "short", "--web-trusted-proxy", "127.0.0.1"});
  CHECK_THAT(server.log(), Catch::Contains("the access token has 5 characters"));
  const auto wrong_via = [&](const std::vector<std::pair<std::string, std::string>>& headers) {
    WebSocketClient c(server.web_port(), "", 0, "", headers);
    c.send_json(hello(v1::ROLE_CONTROL, "wrong"));
    const auto refused = c.receive();
    REQUIRE(refused);
    CHECK(refused->error().code() == v1::ERROR_UNAUTHORIZED);
  };
  wrong_via({{"X-Forwarded-For", "198.51.100.9, 203.0.113.7"}});  // the last entry: what the proxy saw
  wrong_via({{"Forwarded", "for=192.0.2.1, for=\"[2001:db8::17]:4711\";proto=https"}});
  wrong_via({{"X-Forwarded-For", "not-an-address"}});
  const std::string log = server.log();
  CHECK_THAT(log, Catch::Contains("ws 203.0.113.7 (via 127.0.0.1:"));
  CHECK_THAT(log, Catch::Contains("ws 2001:db8::17 (via 127.0.0.1:"));
  CHECK(log.find("198.51.100.9") == std::string::npos);
  CHECK(log.find("not-an-address") == std::string::npos);

  ServerProcess untrusting({"--token", "a-long-enough-token-0123"});
  CHECK(untrusting.log().find("characters") == std::string::npos);
  WebSocketClient c(untrusting.web_port(), "", 0, "", {{"X-Forwarded-For", "203.0.113.7"}});
  c.send_json(hello(v1::ROLE_CONTROL, "wrong"));
  REQUIRE(c.receive());
  CHECK(untrusting.log().find("203.0.113.7") == std::string::npos);
  CHECK(test::run_daemon_briefly("--web-trusted-proxy nonsense").status == 2);
}

TEST_CASE("a second server on a taken web port says what to do, and runs with web-listen none") {
  ServerProcess first;
  const std::string taken = " --web-listen 127.0.0.1:" + std::to_string(first.web_port());
  const auto second = test::run_daemon_briefly(taken);
  INFO(second.out);
  CHECK(second.status != 0);
  CHECK(second.out.find("cannot listen for the web on 127.0.0.1:" + std::to_string(first.web_port())) != std::string::npos);
  CHECK(second.out.find("web-listen = none") != std::string::npos);
  // Without a web listener the same machine takes a second server.
  ServerProcess without_web({"--web-listen", "none"});
  CHECK(without_web.web_port() == 0);
}
