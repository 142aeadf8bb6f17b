#include "client/net/websocket_connection.hpp"

#include "common/protocol_constants.hpp"
#include "common/time.hpp"

namespace avspeech {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;

namespace {

AsyncLink::Options with_message_framing(AsyncLink::Options options) {
  options.protocol.framing = ProtocolClient::Framing::messages;
  return options;
}

}  // namespace

WebSocketConnection::WebSocketConnection(asio::io_context& io, Options options, Listener& listener)
    : AsyncLink(io, with_message_framing(std::move(options)), listener) {}

WebSocketConnection::~WebSocketConnection() { close(); }

void WebSocketConnection::shut() {
  if (!ws_) return;
  boost::system::error_code ignored;
  ws_->next_layer().socket().close(ignored);  // at once: no closing handshake
}

void WebSocketConnection::open(const HostPort& address, std::uint64_t generation) {
  ws_.emplace(io());
  read_buffer_.clear();
  connect_tcp(ws_->next_layer().socket(), address, generation, [this, address, generation] {
    ws_->next_layer().prepare();
    ws_->set_option(websocket::stream_base::timeout::suggested(beast::role_type::client));
    ws_->set_option(websocket::stream_base::decorator(
        [](websocket::request_type& request) { request.set(beast::http::field::user_agent, "avspeech"); }));
    ws_->read_message_max(protocol::kMaxServerMessageBytes);
    ws_->binary(options().protocol.format == WireFormat::binary);
    ws_->async_handshake(address.text(), "/ws", [this, generation](beast::error_code ec) {
      if (!current(generation)) return;
      if (ec) return fail("WebSocket handshake with " + options().server + ": " + ec.message());
      if (opened(generation)) read(generation);
    });
  });
}

void WebSocketConnection::read(std::uint64_t generation) {
  ws_->async_read(read_buffer_, [this, generation](beast::error_code ec, std::size_t) {
    if (!current(generation)) return;
    if (ec == websocket::error::closed) return fail("connection lost: the server closed the WebSocket");
    if (ec) return fail("connection lost: " + ec.message());
    // The message's arrival: the kernel's stamp of the read that completed it; read_ns is
    // when Beast handed it over here.
    Received r = ws_->next_layer().last_read();
    r.read_ns = to_ns(local_now());
    set_last_receive(r);
    const auto data = read_buffer_.cdata();
    const bool ok = protocol().received_message(std::string_view(static_cast<const char*>(data.data()), data.size()),
                                                ws_->got_text() ? WireFormat::json : WireFormat::binary,
                                                r.arrival_ns());
    read_buffer_.consume(read_buffer_.size());
    if (!ok) return fail(protocol().failure());
    if (handled(generation)) read(generation);
  });
}

bool WebSocketConnection::begin_write(std::uint64_t generation) {
  writing_ = protocol().take_messages(to_ns(local_now()));
  if (writing_.empty()) return false;
  next_ = 0;
  write_next(generation);
  return true;
}

void WebSocketConnection::write_next(std::uint64_t generation) {
  ws_->async_write(asio::buffer(writing_[next_]), [this, generation](beast::error_code ec, std::size_t) {
    if (!current(generation)) return;
    if (ec || ++next_ == writing_.size()) return written(generation, ec);
    write_next(generation);
  });
}

}  // namespace avspeech
