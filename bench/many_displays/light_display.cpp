#include "bench/many_displays/light_display.hpp"

#include <algorithm>

#include "client/core/model_messages.hpp"
#include "client/net/async_connection.hpp"
#include "client/net/websocket_connection.hpp"

namespace avspeech::many_displays {

namespace asio = boost::asio;
using asio::ip::tcp;

namespace {

std::unique_ptr<AsyncLink> make_connection(asio::io_context& io, const tcp::endpoint& server, std::string name,
                                           std::span<char> buffer, Transport transport, AsyncLink::Listener& listener) {
  AsyncConnection::Options o;
  o.server = server.address().to_string() + ":" + std::to_string(server.port());
  o.protocol.role = v1::ROLE_DISPLAY;
  o.protocol.name = std::move(name);
  o.protocol.keep_clock = true;
  if (transport == Transport::websocket) return std::make_unique<WebSocketConnection>(io, std::move(o), listener);
  o.read_buffer = buffer;
  return std::make_unique<AsyncConnection>(io, std::move(o), listener);
}

}  // namespace

std::string_view transport_name(Transport transport) { return transport == Transport::tcp ? "tcp" : "websocket"; }

LightDisplay::LightDisplay(asio::io_context& io, tcp::endpoint server, std::string name, std::span<char> read_buffer,
                           Transport transport)
    : transport_(transport),
      connection_(make_connection(io, server, std::move(name), read_buffer, transport, *this)) {}

const TimelineArrival* LightDisplay::arrival(UtteranceId utterance) const {
  const auto it = std::find_if(arrivals_.begin(), arrivals_.end(),
                               [&](const TimelineArrival& a) { return a.utterance == utterance; });
  return it == arrivals_.end() ? nullptr : &*it;
}

std::optional<ClockReading> LightDisplay::clock_at(LocalTime local) const {
  const SpeechView v = model_.view(local);
  if (!v.clock_ready) return std::nullopt;
  return ClockReading{v.offset_ns, v.error_bound_ns};
}

void LightDisplay::on_welcome(const v1::Welcome&) {
  welcomed_ = true;
  model_.on_connected();
}

void LightDisplay::on_clock_sample(const ClockSample& sample) {
  model_.add_clock_sample(sample);
  ++clock_samples_;
}

void LightDisplay::on_message(const v1::Envelope& message) {
  if (message.has_error()) return fail("the server sent an error: " + message.error().message());
  if (message.has_timeline()) on_timeline(message.timeline());
  apply(model_, message);
}

void LightDisplay::on_disconnected(const std::string& why, std::optional<std::chrono::milliseconds>) {
  if (failure_.empty()) failure_ = why;
  model_.on_disconnected();
}

// When the bytes of an utterance's first chunk reached this display: the kernel's stamp, and
// when this one thread read them.
void LightDisplay::on_timeline(const v1::TimelineChunk& chunk) {
  auto it = std::find_if(arrivals_.begin(), arrivals_.end(),
                         [&](const TimelineArrival& a) { return a.utterance == chunk.utterance(); });
  if (it == arrivals_.end()) {
    const Received& read = connection_->last_receive();
    arrivals_.push_back({chunk.utterance(), read.arrival_ns(), read.read_ns});
    it = std::prev(arrivals_.end());
  }
  if (chunk.begin() != it->next_begin) it->gap = true;
  it->next_begin = chunk.end();
  if (chunk.final() && !it->gap) it->complete = true;
}

void LightDisplay::fail(const std::string& why) {
  if (failure_.empty()) failure_ = why;
  connection_->close();
}

}  // namespace avspeech::many_displays
