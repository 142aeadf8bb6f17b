#include "server/net/session.hpp"

#include <sys/socket.h>

#include <algorithm>

namespace avspeech {

namespace {

// What a pending clock reply will take on the wire (for the queue's accounting).
std::size_t clock_reply_bytes(WireFormat format) { return format == WireFormat::json ? 140 : 40; }

}  // namespace

PeerName peer_name(const boost::asio::ip::tcp::socket& socket) {
  boost::system::error_code ec;
  const auto remote = socket.remote_endpoint(ec);
  if (ec) return {};
  const std::string address = remote.address().to_string();
  return {address, address + ":" + std::to_string(remote.port()), remote.address().is_loopback()};
}

Session::Session(const boost::asio::any_io_executor& executor, std::uint64_t id, ClientHandler& handler, Logger& log,
                 SessionLimits limits, PeerName peer, Framing framing, WireFormat format)
    : executor_(executor), id_(id), handler_(handler), log_(log), limits_(limits), peer_(std::move(peer)),
      framing_(framing), format_(format), deadline_timer_(executor), deadlines_(Clock::now()),
      outgoing_({limits.max_queued_bytes, limits.max_reply_backlog}, clock_reply_bytes(format)) {}

void Session::bound_kernel_send_buffer(int native_socket) const {
  if (limits_.kernel_send_buffer_bytes == 0) return;
  // The kernel doubles what it is given (for its bookkeeping) and keeps it from autotuning.
  const int bytes = static_cast<int>(std::min<std::size_t>(limits_.kernel_send_buffer_bytes / 2, 1 << 30));
  ::setsockopt(native_socket, SOL_SOCKET, SO_SNDBUF, &bytes, sizeof bytes);  // a failure keeps the kernel's
}

std::size_t Session::message_limit() const {
  return admitted_ ? limits_.max_message_bytes : std::min(limits_.max_hello_bytes, limits_.max_message_bytes);
}

void Session::opened() {
  open_ = true;
  read();
  write();  // anything queued meanwhile
}

bool Session::may_read() {
  if (!open_ || closed_ || closing_ || paused_) return false;
  if (outgoing_.requests_should_wait()) {
    paused_ = true;  // resumed by write() once the peer has read enough
    return false;
  }
  return true;
}

void Session::set_format(WireFormat format) {
  format_ = format;
  outgoing_.set_clock_reply_bytes(clock_reply_bytes(format));
}

void Session::received(const FrameDecoder::Result& result, const v1::Envelope& message, std::int64_t received_ns) {
  using Kind = FrameDecoder::Result::Kind;
  if (result.kind == Kind::fatal) {
    log_.peer(peer_.address, LogLevel::info, peer_.name + ": " + result.error + "; closing");
    avspeech::send_error(*this, result.code, result.error);
    return close_after_flush();
  }
  if (result.kind == Kind::bad_message) {
    avspeech::send_error(*this, result.code, result.error, result.request_id);
    if (!admitted_) close_after_flush();  // before the hello only a hello will do
    return;
  }
  if (message.has_clock_request() && admitted_) {
    if (!outgoing_.push_clock_reply({message.clock_request().client_send_ns(), received_ns}))
      return drop(LogLevel::warning, "clock requests piling up");
    return write();
  }
  handler_.on_message(*this, message);
}

void Session::admit() {
  if (admitted_) return;
  admitted_ = true;
  deadlines_.admitted();
  message_limit_changed();
  arm_deadline();
}

SharedFrame Session::encode(const v1::Envelope& message) const {
  return std::make_shared<const std::string>(framing_ == Framing::stream ? encode_frame(message, format_)
                                                                         : encode_message(message, format_));
}

void Session::send(const v1::Envelope& message) {
  if (closed_ || closing_) return;
  queue(encode(message), Traffic::reply);
}

void Session::send(const EncodedMessage& message) {
  if (closed_ || closing_) return;
  queue(framing_ == Framing::stream ? message.frame(format_) : message.message(format_), Traffic::broadcast);
}

void Session::send_uncounted(const v1::Envelope& message) {
  if (closed_ || closing_) return;
  queue(encode(message), Traffic::uncounted);
}

void Session::queue(SharedFrame frame, Traffic traffic) {
  if (!outgoing_.push(std::move(frame), traffic)) return drop(LogLevel::warning, outgoing_.overflow_reason());
  write();
}

void Session::write() {
  if (write_in_progress_ || closed_ || !open_) return;
  if (!begin_write()) {
    deadlines_.write_done();
    if (closing_) {
      end();
    } else if (paused_ && outgoing_.requests_may_resume()) {
      paused_ = false;  // everything was read: serve the requests that waited
      resume_reading();
    }
    return arm_deadline();
  }
  write_in_progress_ = true;
  deadlines_.write_begun(Clock::now());
  arm_deadline();
}

void Session::written(const boost::system::error_code& ec) {
  write_in_progress_ = false;
  if (closed_) return;
  if (ec) {
    log_.peer(peer_.address, LogLevel::debug, peer_.name + ": write: " + ec.message());
    return close();
  }
  deadlines_.write_done();
  if (paused_ && outgoing_.requests_may_resume()) {
    paused_ = false;
    resume_reading();
  }
  write();
}

void Session::close_after_flush() {
  if (closed_ || closing_) return;
  closing_ = true;
  deadlines_.closing(Clock::now());
  arm_deadline();
  write();
}

void Session::drop(LogLevel level, const std::string& why) {
  log_.peer(peer_.address, level, peer_.name + ": " + why + "; dropping the client");
  close();
}

void Session::arm_deadline() {
  if (closed_) return;
  deadline_timer_.arm(deadlines_.next(limits_), [this, self = shared_from_this()] {
    if (!closed_) on_deadline();
  });
}

void Session::on_deadline() {
  const auto expired = deadlines_.expired(Clock::now(), limits_);
  if (expired == ConnectionDeadlines::Expired::closing) return close();
  if (const auto d = deadline_drop(expired, limits_)) return drop(d->level, d->why);
  arm_deadline();
}

void Session::close() {
  if (closed_) return;
  closed_ = true;
  deadline_timer_.cancel();
  shut();
  outgoing_.clear();
  // Never from inside a call the handler made: it may be walking its clients.
  boost::asio::post(executor_, [this, self = shared_from_this()] { handler_.on_disconnect(*this); });
}

}  // namespace avspeech
