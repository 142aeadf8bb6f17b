#include "server/net/session.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "common/socket_receive.hpp"
#include "common/time.hpp"

namespace avspeech {

namespace asio = boost::asio;
using asio::ip::tcp;

namespace {

// What a pending clock reply will take on the wire (for the queue's accounting).
std::size_t clock_reply_bytes(WireFormat format) { return format == WireFormat::json ? 140 : 40; }

}  // namespace

Session::Session(tcp::socket socket, std::uint64_t id, ClientHandler& handler, Logger& log, SessionLimits limits,
                 SendBatch* batch)
    : socket_(std::move(socket)), id_(id), handler_(handler), log_(log), limits_(limits),
      batch_(batch && batch->enabled() ? batch : nullptr),
      decoder_(std::min(limits.max_hello_bytes, limits.max_message_bytes)), deadline_timer_(socket_.get_executor()),
      deadlines_(Clock::now()),
      outgoing_({limits.max_queued_bytes, limits.max_reply_backlog}, clock_reply_bytes(WireFormat::binary)) {
  boost::system::error_code ec;
  const auto remote = socket_.remote_endpoint(ec);
  if (!ec) {
    address_ = remote.address().to_string();
    peer_ = address_ + ":" + std::to_string(remote.port());
    loopback_ = remote.address().is_loopback();
  }
  socket_.set_option(tcp::no_delay(true), ec);
  socket_.non_blocking(true, ec);
  enable_receive_timestamps(socket_.native_handle());
}

void Session::start() {
  arm_deadline();
  read();
}

void Session::read() {
  if (closed_ || closing_ || reading_ || paused_) return;
  reading_ = true;
  socket_.async_wait(tcp::socket::wait_read, [this, self = shared_from_this()](boost::system::error_code ec) {
    reading_ = false;
    if (closed_) return;
    if (ec) {
      if (ec != asio::error::operation_aborted) log_.peer(address_, LogLevel::debug, peer_ + ": wait: " + ec.message());
      close();
      return;
    }
    on_readable();
  });
}

void Session::on_readable() {
  const Received r = receive_stamped(socket_.native_handle(), read_buffer_);
  if (r.bytes < 0 && (r.error == EAGAIN || r.error == EWOULDBLOCK || r.error == EINTR)) return read();
  if (r.bytes <= 0) {
    if (r.bytes < 0) log_.peer(address_, LogLevel::debug, peer_ + ": read: " + std::strerror(r.error));
    close();
    return;
  }
  // t2 of any clock request in these bytes: when they reached the socket, not when this
  // thread woke up to read them.
  decoder_.feed(std::string_view(read_buffer_.data(), static_cast<std::size_t>(r.bytes)));
  process(r.arrival_ns());
  arm_deadline();
  read();
}

void Session::process(std::int64_t received_ns) {
  v1::Envelope message;
  bool progressed = false;
  outgoing_.set_clock_reply_bytes(clock_reply_bytes(format()));
  while (!closed_ && !closing_) {
    if (outgoing_.requests_should_wait()) {
      paused_ = true;  // resumed by write() once the peer has read enough
      break;
    }
    const FrameDecoder::Result r = decoder_.next(message);
    using Kind = FrameDecoder::Result::Kind;
    if (r.kind == Kind::need_more) break;
    progressed = true;
    if (r.kind == Kind::bad_message) {
      avspeech::send_error(*this, r.code, r.error, r.request_id);
      if (!admitted_) close_after_flush();  // before the hello only a hello will do
      continue;
    }
    if (r.kind == Kind::fatal) {
      log_.peer(address_, LogLevel::info, peer_ + ": " + r.error + "; closing");
      avspeech::send_error(*this, r.code, r.error);
      close_after_flush();
      return;
    }
    if (message.has_clock_request() && admitted_) {
      if (!outgoing_.push_clock_reply({message.clock_request().client_send_ns(), received_ns}))
        return drop(LogLevel::warning, "clock requests piling up");
      write();
      continue;
    }
    handler_.on_message(*this, message);
  }
  if (progressed || decoder_.buffered() == 0) deadlines_.frame_done();
  if (decoder_.buffered() > 0 && !paused_) deadlines_.frame_begun(Clock::now());
}

void Session::admit() {
  if (admitted_) return;
  admitted_ = true;
  deadlines_.admitted();
  decoder_.set_max_message_bytes(limits_.max_message_bytes);
}

void Session::send(const v1::Envelope& message) {
  if (closed_ || closing_) return;
  queue(std::make_shared<const std::string>(encode_frame(message, format())), Traffic::reply);
}

void Session::send(const EncodedMessage& message) {
  if (closed_ || closing_) return;
  queue(message.frame(format()), Traffic::broadcast);
}

void Session::send_uncounted(const v1::Envelope& message) {
  if (closed_ || closing_) return;
  queue(std::make_shared<const std::string>(encode_frame(message, format())), Traffic::uncounted);
}

void Session::queue(SharedFrame frame, Traffic traffic) {
  if (!outgoing_.push(std::move(frame), traffic))
    return drop(LogLevel::warning, outgoing_.overflow_reason());
  write();
}

void Session::drop(LogLevel level, const std::string& why) {
  log_.peer(address_, level, peer_ + ": " + why + "; dropping the client");
  close();
}

void Session::close_after_flush() {
  if (closed_ || closing_) return;
  closing_ = true;
  deadlines_.closing(Clock::now());
  arm_deadline();
  if (!write_in_progress_) write();
}

void Session::write() {
  if (write_in_progress_ || closed_) return;
  clock_out_.clear();
  in_flight_.clear();
  buffers_.clear();
  // Bulk data in slices small enough that a clock reply never waits long behind it, sent
  // from the queued frames themselves (shared with other clients, not copied).
  constexpr std::size_t kSlice = 64 * 1024;
  in_flight_ = outgoing_.take_frames(kSlice);
  // Clock replies go first, stamped last: as close to the write as possible.
  const WireFormat wire = format();
  for (const auto& pending : outgoing_.take_clock_replies()) {
    v1::Envelope e;
    auto* reply = e.mutable_clock_reply();
    reply->set_client_send_ns(pending.t1);
    reply->set_server_receive_ns(pending.t2);
    reply->set_server_send_ns(to_ns(server_now()));
    append_frame(e, wire, clock_out_);
  }
  if (!clock_out_.empty()) buffers_.emplace_back(asio::buffer(clock_out_));
  for (const auto& f : in_flight_) buffers_.emplace_back(asio::buffer(*f));
  if (buffers_.empty()) {
    deadlines_.write_done();
    if (closing_) close();
    else if (paused_) {  // everything was read: serve the requests that waited
      paused_ = false;
      process(to_ns(server_now()));
      read();
    }
    return;
  }
  write_in_progress_ = true;
  deadlines_.write_begun(Clock::now());
  arm_deadline();
  // Clock replies are stamped for this very moment: they never wait for the batch's turn.
  if (batch_ && clock_out_.empty()) {
    in_batch_ = true;
    batch_->add(socket_.native_handle(), buffers_, [this, self = shared_from_this()](long result) { on_batched(result); });
    return;
  }
  write_rest();
}

void Session::write_rest() {
  asio::async_write(socket_, buffers_,
                    [this, self = shared_from_this()](boost::system::error_code ec, std::size_t) { on_written(ec); });
}

void Session::on_batched(long result) {
  in_batch_ = false;
  if (closed_) {
    write_in_progress_ = false;
    boost::system::error_code ignored;
    socket_.close(ignored);  // kept open for the batch: the number must not be reused under it
    return;
  }
  if (result < 0 && result != -EAGAIN && result != -EWOULDBLOCK && result != -EINTR && result != -ECANCELED)
    return on_written(boost::system::error_code(static_cast<int>(-result), boost::system::system_category()));
  // What the socket did not take goes the usual way.
  std::size_t sent = result > 0 ? static_cast<std::size_t>(result) : 0;
  std::size_t whole = 0;
  while (whole < buffers_.size() && sent >= buffers_[whole].size()) sent -= buffers_[whole++].size();
  buffers_.erase(buffers_.begin(), buffers_.begin() + static_cast<std::ptrdiff_t>(whole));
  if (buffers_.empty()) return on_written({});
  buffers_.front() += sent;
  write_rest();
}

void Session::on_written(const boost::system::error_code& ec) {
  write_in_progress_ = false;
  if (closed_) return;
  if (ec) {
    log_.peer(address_, LogLevel::debug, peer_ + ": write: " + ec.message());
    close();
    return;
  }
  deadlines_.write_done();
  if (paused_ && outgoing_.requests_may_resume()) {
    paused_ = false;
    process(to_ns(server_now()));
    read();
  }
  write();
  arm_deadline();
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
  boost::system::error_code ignored;
  deadline_timer_.cancel();
  socket_.shutdown(tcp::socket::shutdown_both, ignored);
  if (!in_batch_) socket_.close(ignored);  // else once the batch has sent (on_batched)
  outgoing_.clear();
  // Never from inside a call the handler made: it may be walking its clients.
  asio::post(socket_.get_executor(), [this, self = shared_from_this()] { handler_.on_disconnect(*this); });
}

}  // namespace avspeech
