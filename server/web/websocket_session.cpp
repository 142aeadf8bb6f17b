#include "server/web/websocket_session.hpp"

namespace avspeech::web {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;

namespace {

// What one read may take of a message's data (the message's own limit bounds the whole).
constexpr std::size_t kReadChunk = 64 * 1024;

PeerName web_peer_name(const asio::ip::tcp::socket& socket, const std::optional<std::string>& forwarded_for) {
  PeerName direct = peer_name(socket);
  // Through a proxy the operator trusts: the client is the one it names.
  if (forwarded_for) return {*forwarded_for, "ws " + *forwarded_for + " (via " + direct.name + ")", false};
  if (!direct.name.empty()) direct.name = "ws " + direct.name;
  return direct;
}

}  // namespace

WebSocketSession::WebSocketSession(beast::tcp_stream stream, std::uint64_t id, ClientHandler& handler, Logger& log,
                                   SessionLimits limits, std::chrono::seconds idle_timeout,
                                   std::optional<std::string> forwarded_for)
    : Session(stream.get_executor(), id, handler, log, limits, web_peer_name(stream.socket(), forwarded_for),
              Framing::messages, WireFormat::json),
      ws_(stream.release_socket()) {
  ws_.next_layer().prepare();  // no Nagle, receive stamps; the websocket stream keeps the timeouts
  bound_kernel_send_buffer(ws_.next_layer().socket().native_handle());
  websocket::stream_base::timeout timeouts = websocket::stream_base::timeout::suggested(beast::role_type::server);
  timeouts.handshake_timeout = std::chrono::seconds(10);
  timeouts.idle_timeout = idle_timeout;  // silent this long: pinged; silent as long again: dropped
  timeouts.keep_alive_pings = true;
  ws_.set_option(timeouts);
  ws_.set_option(websocket::stream_base::decorator(
      [](websocket::response_type& response) { response.set(beast::http::field::server, "avspeechd"); }));
  ws_.read_message_max(message_limit());
}

void WebSocketSession::start(UpgradeRequest request) {
  arm_deadline();
  ws_.async_accept(request, [this, self = shared_from_this()](beast::error_code ec) {
    if (closed()) return;
    if (ec) {
      log().peer(address(), LogLevel::debug, peer() + ": upgrade: " + ec.message());
      return close();
    }
    opened();
  });
}

void WebSocketSession::read() {
  if (reading_ || !may_read()) return;
  reading_ = true;
  // A message is read as its data comes (never more than the size limit allows, which Beast
  // checks), so that one begun and not finished is seen, and dropped by the frame deadline
  // as on TCP. Control frames (ping, pong) are no message data: they begin nothing.
  ws_.async_read_some(buffer_, kReadChunk, [this, self = shared_from_this()](beast::error_code ec, std::size_t) {
    // t2: when the kernel received the bytes that completed the message, however long this
    // thread took to get here (other sessions, a burst of writes).
    const std::int64_t received_ns = ws_.next_layer().last_read().arrival_ns();
    reading_ = false;
    if (closed()) return;
    if (ec) {
      if (ec == websocket::error::message_too_big)
        log().peer(address(), LogLevel::info, peer() + ": a message over the limit; closing");
      else if (ec != websocket::error::closed && ec != asio::error::operation_aborted)
        log().peer(address(), LogLevel::debug, peer() + ": read: " + ec.message());
      return close();
    }
    if (!ws_.is_message_done()) {
      if (!deadlines().frame_pending()) {
        deadlines().frame_begun(Clock::now());
        arm_deadline();
      }
      return read();
    }
    deadlines().frame_done();
    on_message(received_ns);
    read();
  });
}

void WebSocketSession::on_message(std::int64_t received_ns) {
  set_format(ws_.got_text() ? WireFormat::json : WireFormat::binary);
  const auto data = buffer_.cdata();
  const std::string_view bytes(static_cast<const char*>(data.data()), data.size());
  v1::Envelope message;
  const FrameDecoder::Result r = FrameDecoder::parse(bytes, format(), message);
  buffer_.consume(buffer_.size());
  received(r, message, received_ns);
}

bool WebSocketSession::begin_write() {
  // Clock replies jump the line, stamped the moment before they are written.
  std::vector<SharedFrame> replies;
  take_clock_replies([&](const v1::Envelope& reply) {
    replies.push_back(std::make_shared<const std::string>(encode_message(reply, format())));
  });
  writing_.insert(writing_.begin(), replies.begin(), replies.end());
  if (writing_.empty())
    for (auto& frame : take_frames()) writing_.push_back(std::move(frame));
  if (writing_.empty()) return false;
  ws_.text(format() == WireFormat::json);
  const SharedFrame next = writing_.front();
  ws_.async_write(asio::buffer(*next), [this, self = shared_from_this(), next](beast::error_code ec, std::size_t) {
    if (!ec && !closed()) writing_.pop_front();
    written(ec);
  });
  return true;
}

void WebSocketSession::end() {
  if (admitted()) {
    // A client that was served: the closing handshake, in which Beast reads on until the
    // peer's close frame comes (or the close deadline passes).
    ws_.async_close(websocket::close_code::normal, [this, self = shared_from_this()](beast::error_code) { close(); });
    return;
  }
  // A refused peer is not read any more, as on TCP (it may be flooding): the close frame
  // (policy violation; unmasked, as a server's are) goes under Beast, which has no write in
  // flight now (a read it may have pending ends with the socket), and the connection ends
  // without waiting for the peer's.
  static constexpr char kCloseFrame[] = {'\x88', '\x02', '\x03', '\xf0'};  // 1008
  hold_writes();
  asio::async_write(ws_.next_layer(), asio::buffer(kCloseFrame),
                    [this, self = shared_from_this()](beast::error_code, std::size_t) { close(); });
}

void WebSocketSession::shut() {
  beast::error_code ignored;
  auto& socket = beast::get_lowest_layer(ws_).socket();
  socket.shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
  socket.close(ignored);
  writing_.clear();
}

}  // namespace avspeech::web
