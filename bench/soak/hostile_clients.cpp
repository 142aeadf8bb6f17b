#include "bench/soak/hostile_clients.hpp"

#include <array>
#include <vector>

#include "client/core/protocol_client.hpp"
#include "common/framing.hpp"

namespace avspeech::soak {

namespace asio = boost::asio;
using asio::ip::tcp;
using namespace std::chrono_literals;

namespace {

// One misbehaving connection; it keeps itself alive through its handlers.
struct Connection : std::enable_shared_from_this<Connection> {
  Connection(asio::io_context& io, std::string out) : socket(io), timer(io), bytes(std::move(out)) {}
  tcp::socket socket;
  asio::steady_timer timer;
  std::string bytes;
  std::array<char, 16384> sink{};

  void run(tcp::endpoint server, std::chrono::milliseconds hold, bool drain) {
    socket.async_connect(server, [self = shared_from_this(), hold, drain](boost::system::error_code ec) {
      if (ec) return;
      asio::async_write(self->socket, asio::buffer(self->bytes), [self](boost::system::error_code, std::size_t) {});
      if (drain) self->read();
      self->timer.expires_after(hold);
      self->timer.async_wait([self](boost::system::error_code) {
        boost::system::error_code ignored;
        self->socket.close(ignored);
      });
    });
  }
  void read() {
    socket.async_read_some(asio::buffer(sink), [self = shared_from_this()](boost::system::error_code ec, std::size_t) {
      if (!ec) self->read();
    });
  }
};

}  // namespace

HostileClients::HostileClients(asio::io_context& io, tcp::endpoint server, double rate_scale)
    : io_(io), server_(server), rate_scale_(rate_scale) {}

void HostileClients::start() {
  const auto scaled = [&](std::chrono::milliseconds period) {
    return std::chrono::milliseconds(static_cast<std::int64_t>(static_cast<double>(period.count()) / rate_scale_));
  };
  every(scaled(5000ms), &HostileClients::spawn_non_reader);
  every(scaled(500ms), &HostileClients::spawn_garbage);
  every(scaled(1000ms), &HostileClients::spawn_idle);
  every(scaled(5000ms), &HostileClients::spawn_half_frame);
  every(scaled(250ms), &HostileClients::spawn_wrong_token);
}

void HostileClients::stop() { stopped_ = true; }

void HostileClients::every(std::chrono::milliseconds period, void (HostileClients::*spawn)()) {
  auto timer = std::make_shared<asio::steady_timer>(io_, period);
  timer->async_wait([this, timer, period, spawn](boost::system::error_code ec) {
    if (ec || stopped_) return;
    (this->*spawn)();
    every(period, spawn);
  });
}

void HostileClients::connection(std::string bytes, std::chrono::milliseconds hold, bool drain) {
  std::make_shared<Connection>(io_, std::move(bytes))->run(server_, hold, drain);
}

void HostileClients::spawn_non_reader() {
  // A display without the token that asks for the voices again and again and reads nothing
  // (nor the timelines and anchors it is sent): the server stops reading it, then drops it
  // when its queue or its write deadline runs out.
  std::string out = encode_frame(hello_message(v1::ROLE_DISPLAY, "soak non-reader"), WireFormat::binary);
  for (int i = 0; i < 300; ++i) {
    v1::Envelope voices;
    voices.mutable_request()->set_id(static_cast<std::uint64_t>(i) + 1);
    voices.mutable_request()->mutable_list_voices();
    out += encode_frame(voices, WireFormat::binary);
  }
  ++counts_.non_readers;
  connection(std::move(out), 60s, false);
}

void HostileClients::spawn_garbage() {
  std::string noise(4096, '\0');
  for (auto& c : noise) {
    random_ = random_ * 6364136223846793005ull + 1442695040888963407ull;
    c = static_cast<char>(random_ >> 56);
  }
  ++counts_.garbage;
  connection(std::move(noise), 1s, true);
}

void HostileClients::spawn_idle() {
  ++counts_.idle;
  connection({}, 20s, false);  // the hello deadline (10 s) closes it first
}

void HostileClients::spawn_half_frame() {
  // A display that begins a 1 MB frame and sends no more of it: the frame deadline closes it.
  std::string out = encode_frame(hello_message(v1::ROLE_DISPLAY, "soak half frame"), WireFormat::binary);
  out += std::string("\x80\x80\x40\x0a\x05", 5);
  ++counts_.half_frames;
  connection(std::move(out), 45s, true);
}

void HostileClients::spawn_wrong_token() {
  ++counts_.wrong_tokens;
  connection(encode_frame(hello_message(v1::ROLE_CONTROL, "soak guesser", "guess-" + std::to_string(counts_.wrong_tokens)),
                          WireFormat::binary),
             2s, true);
}

}  // namespace avspeech::soak
