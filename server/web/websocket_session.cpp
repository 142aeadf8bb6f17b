#include "server/web/websocket_session.hpp"

#include <algorithm>

#include "common/time.hpp"

namespace avspeech::web {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;

namespace {

// What a pending clock reply takes on the wire (for the queue's accounting).
std::size_t clock_reply_bytes(WireFormat format) { return format == WireFormat::json ? 140 : 40; }

// What one read may take of a message's data (the message's own limit bounds the whole).
constexpr std::size_t kReadChunk = 64 * 1024;

}  // namespace

WebSocketSession::WebSocketSession(beast::tcp_stream stream, std::uint64_t id, ClientHandler& handler, Logger& log,
                                   SessionLimits limits, std::chrono::seconds idle_timeout,
                                   std::optional<std::string> forwarded_for)
    : ws_(stream.release_socket()), id_(id), handler_(handler), log_(log), limits_(limits),
      deadline_timer_(ws_.get_executor()), deadlines_(Clock::now()),
      outgoing_({limits.max_queued_bytes, limits.max_reply_backlog}, clock_reply_bytes(WireFormat::json)) {
  boost::system::error_code ec;
  auto& socket = beast::get_lowest_layer(ws_).socket();
  const auto remote = socket.remote_endpoint(ec);
  if (!ec) {
    address_ = remote.address().to_string();
    peer_ = "ws " + address_ + ":" + std::to_string(remote.port());
    loopback_ = remote.address().is_loopback();
  }
  if (forwarded_for) {  // through a proxy the operator trusts: the client is the one it names
    peer_ = "ws " + *forwarded_for + " (via " + address_ + ":" + std::to_string(remote.port()) + ")";
    address_ = *forwarded_for;
    loopback_ = false;
  }
  ws_.next_layer().prepare();  // no Nagle, receive stamps; the websocket stream keeps the timeouts
  websocket::stream_base::timeout timeouts = websocket::stream_base::timeout::suggested(beast::role_type::server);
  timeouts.handshake_timeout = std::chrono::seconds(10);
  timeouts.idle_timeout = idle_timeout;  // silent this long: pinged; silent as long again: dropped
  timeouts.keep_alive_pings = true;
  ws_.set_option(timeouts);
  ws_.set_option(websocket::stream_base::decorator(
      [](websocket::response_type& response) { response.set(beast::http::field::server, "avspeechd"); }));
  ws_.read_message_max(std::min(limits_.max_hello_bytes, limits_.max_message_bytes));
}

void WebSocketSession::start(UpgradeRequest request) {
  arm_deadline();
  ws_.async_accept(request, [this, self = shared_from_this()](beast::error_code ec) {
    if (closed_) return;
    if (ec) {
      log_.peer(address_, LogLevel::debug, peer_ + ": upgrade: " + ec.message());
      return close();
    }
    accepted_ = true;
    read();
    write();  // anything queued meanwhile
  });
}

void WebSocketSession::read() {
  if (closed_ || closing_ || reading_ || paused_ || !accepted_) return;
  reading_ = true;
  // A message is read as its data comes (never more than the size limit allows, which Beast
  // checks), so that one begun and not finished is seen, and dropped by the frame deadline
  // as on TCP. Control frames (ping, pong) are no message data: they begin nothing.
  ws_.async_read_some(buffer_, kReadChunk, [this, self = shared_from_this()](beast::error_code ec, std::size_t) {
    // t2: when the kernel received the bytes that completed the message, however long this
    // thread took to get here (other sessions, a burst of writes).
    const std::int64_t received_ns = ws_.next_layer().last_read().arrival_ns();
    reading_ = false;
    if (closed_) return;
    if (ec) {
      if (ec == websocket::error::message_too_big)
        log_.peer(address_, LogLevel::info, peer_ + ": a message over the limit; closing");
      else if (ec != websocket::error::closed && ec != asio::error::operation_aborted)
        log_.peer(address_, LogLevel::debug, peer_ + ": read: " + ec.message());
      return close();
    }
    if (!ws_.is_message_done()) {
      if (!deadlines_.frame_pending()) {
        deadlines_.frame_begun(Clock::now());
        arm_deadline();
      }
      return read();
    }
    deadlines_.frame_done();
    on_message(received_ns);
    read();
  });
}

void WebSocketSession::on_message(std::int64_t received_ns) {
  format_ = ws_.got_text() ? WireFormat::json : WireFormat::binary;
  outgoing_.set_clock_reply_bytes(clock_reply_bytes(format_));
  const auto data = buffer_.cdata();
  const std::string_view bytes(static_cast<const char*>(data.data()), data.size());
  v1::Envelope message;
  const FrameDecoder::Result r = FrameDecoder::parse(bytes, format_, message);
  buffer_.consume(buffer_.size());
  if (r.kind != FrameDecoder::Result::Kind::message) {
    avspeech::send_error(*this, r.code, r.error, r.request_id);
    if (!admitted_) close_after_flush();  // before the hello only a hello will do
    return;
  }
  if (message.has_clock_request() && admitted_) {
    if (!outgoing_.push_clock_reply({message.clock_request().client_send_ns(), received_ns}))
      return drop(LogLevel::warning, "clock requests piling up");
    write();
  } else {
    handler_.on_message(*this, message);
  }
  if (outgoing_.requests_should_wait()) paused_ = true;  // resumed by write() once the peer has read enough
}

void WebSocketSession::admit() {
  if (admitted_) return;
  admitted_ = true;
  deadlines_.admitted();
  ws_.read_message_max(limits_.max_message_bytes);
  arm_deadline();
}

void WebSocketSession::send(const v1::Envelope& message) {
  if (closed_ || closing_) return;
  queue(std::make_shared<const std::string>(encode_message(message, format_)), Traffic::reply);
}

void WebSocketSession::send(const EncodedMessage& message) {
  if (closed_ || closing_) return;
  queue(message.message(format_), Traffic::broadcast);
}

void WebSocketSession::send_uncounted(const v1::Envelope& message) {
  if (closed_ || closing_) return;
  queue(std::make_shared<const std::string>(encode_message(message, format_)), Traffic::uncounted);
}

void WebSocketSession::queue(SharedFrame message, Traffic traffic) {
  if (!outgoing_.push(std::move(message), traffic))
    return drop(LogLevel::warning, outgoing_.overflow_reason());
  write();
}

void WebSocketSession::write() {
  if (write_in_progress_ || closed_ || !accepted_) return;
  // Clock replies jump the line, stamped the moment before they are written.
  std::vector<SharedFrame> replies;
  for (const auto& pending : outgoing_.take_clock_replies()) {
    v1::Envelope e;
    auto* reply = e.mutable_clock_reply();
    reply->set_client_send_ns(pending.t1);
    reply->set_server_receive_ns(pending.t2);
    reply->set_server_send_ns(to_ns(server_now()));
    replies.push_back(std::make_shared<const std::string>(encode_message(e, format_)));
  }
  writing_.insert(writing_.begin(), replies.begin(), replies.end());
  if (writing_.empty())
    for (auto& frame : outgoing_.take_frames(64 * 1024)) writing_.push_back(std::move(frame));
  if (writing_.empty()) {
    deadlines_.write_done();
    if (closing_) {
      end_after_flush();
    } else if (paused_ && outgoing_.requests_may_resume()) {
      paused_ = false;  // everything was read: serve the requests that waited
      read();
    }
    arm_deadline();
    return;
  }
  write_in_progress_ = true;
  deadlines_.write_begun(Clock::now());
  arm_deadline();
  ws_.text(format_ == WireFormat::json);
  const SharedFrame next = writing_.front();
  ws_.async_write(asio::buffer(*next), [this, self = shared_from_this(), next](beast::error_code ec, std::size_t) {
    write_in_progress_ = false;
    if (closed_) return;
    if (ec) {
      log_.peer(address_, LogLevel::debug, peer_ + ": write: " + ec.message());
      return close();
    }
    writing_.pop_front();
    deadlines_.write_done();
    if (paused_ && outgoing_.requests_may_resume()) {
      paused_ = false;
      read();
    }
    write();
  });
}

void WebSocketSession::close_after_flush() {
  if (closed_ || closing_) return;
  closing_ = true;
  deadlines_.closing(Clock::now());
  arm_deadline();
  if (!write_in_progress_) write();
}

void WebSocketSession::end_after_flush() {
  if (admitted_) {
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
  write_in_progress_ = true;
  asio::async_write(ws_.next_layer(), asio::buffer(kCloseFrame),
                    [this, self = shared_from_this()](beast::error_code, std::size_t) {
                      write_in_progress_ = false;
                      close();
                    });
}

void WebSocketSession::drop(LogLevel level, const std::string& why) {
  log_.peer(address_, level, peer_ + ": " + why + "; dropping the client");
  close();
}

void WebSocketSession::arm_deadline() {
  if (closed_) return;
  deadline_timer_.arm(deadlines_.next(limits_), [this, self = shared_from_this()] {
    if (!closed_) on_deadline();
  });
}

void WebSocketSession::on_deadline() {
  const auto expired = deadlines_.expired(Clock::now(), limits_);
  if (expired == ConnectionDeadlines::Expired::closing) return close();
  if (const auto d = deadline_drop(expired, limits_)) return drop(d->level, d->why);
  arm_deadline();
}

void WebSocketSession::close() {
  if (closed_) return;
  closed_ = true;
  deadline_timer_.cancel();
  beast::error_code ignored;
  auto& socket = beast::get_lowest_layer(ws_).socket();
  socket.shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
  socket.close(ignored);
  outgoing_.clear();
  writing_.clear();
  // Never from inside a call the handler made: it may be walking its clients.
  asio::post(ws_.get_executor(), [this, self = shared_from_this()] { handler_.on_disconnect(*this); });
}

}  // namespace avspeech::web
