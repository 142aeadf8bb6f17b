// avspeechd's web listener over real TCP: the pages, with cross-origin isolation and no way
// out of the web directory; the protocol over WebSocket (hello, clock, speech for a display,
// text and binary messages); and bad input there as over TCP: a foreign origin, garbage
// before the hello, an oversize message, a wrong token, idle sockets pushed out by the same
// limits as TCP ones, and a display that stops reading dropped without harm to another; a
// clock request's t2 stamped when its bytes arrived, as over TCP, however late the server
// reads them; and the client core's own WebSocket transport (WebSocketConnection) against it.
// ctest-labels: server;web
#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <signal.h>
#include <sys/wait.h>

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include "client/net/server_connection.hpp"
#include "client/net/websocket_connection.hpp"
#include "common/framing.hpp"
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

http::response<http::string_body> get(int port, const std::string& target, http::verb verb = http::verb::get,
                                      std::size_t header_padding = 0) {
  asio::io_context io;
  beast::tcp_stream stream(io);
  stream.connect(asio::ip::tcp::endpoint(asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
  http::request<http::string_body> request{verb, target, 11};
  request.set(http::field::host, "127.0.0.1:" + std::to_string(port));
  if (header_padding) request.set("X-Padding", std::string(header_padding, 'x'));
  http::write(stream, request);
  beast::flat_buffer buffer;
  http::response<http::string_body> response;
  http::read(stream, buffer, response);
  return response;
}

// A WebSocket client of the protocol, blocking, for tests.
class WebSocketClient {
 public:
  // `receive_buffer`: a small kernel buffer, so that a client that stops reading is felt at once.
  explicit WebSocketClient(int port, const std::string& origin = "", int receive_buffer = 0) : ws_(io_) {
    auto& socket = beast::get_lowest_layer(ws_).socket();
    socket.open(asio::ip::tcp::v4());
    if (receive_buffer > 0) socket.set_option(asio::socket_base::receive_buffer_size(receive_buffer));
    socket.connect(asio::ip::tcp::endpoint(asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
    ws_.set_option(websocket::stream_base::decorator([origin](websocket::request_type& r) {
      if (!origin.empty()) r.set(http::field::origin, origin);
    }));
    ws_.handshake("127.0.0.1:" + std::to_string(port), "/ws");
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

  // The next message, or nullopt when the server closed the connection.
  std::optional<v1::Envelope> receive() {
    beast::flat_buffer buffer;
    beast::error_code ec;
    ws_.read(buffer, ec);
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
  std::optional<v1::Envelope> receive_where(const std::function<bool(const v1::Envelope&)>& wanted) {
    for (;;) {
      auto m = receive();
      if (!m || wanted(*m)) return m;
    }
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
  ServerConnection tcp(server.address(), {});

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
  // reads overflows it.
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
    while (const auto m = reader.receive()) {
      if (m->has_timeline()) ++timelines;
      if (m->has_anchor() && m->anchor().reason() == v1::ANCHOR_STARTED) {
        const std::lock_guard lock(mutex);
        started.push_back(m->anchor().utterance());
      }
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
