#include "client/display/server_link.hpp"

#include "common/host_port.hpp"
#include "common/time.hpp"

namespace avspeech {

namespace asio = boost::asio;
using asio::ip::tcp;

ServerLink::ServerLink(Options options, SpeechState& state, Logger& log)
    : options_(std::move(options)), state_(state), log_(log), resolver_(io_), clock_timer_(io_), retry_timer_(io_),
      retry_(options_.first_retry), calibration_timer_(io_) {
  asio::post(io_, [this] { connect(); });
  thread_ = std::thread([this] { io_.run(); });
}

ServerLink::~ServerLink() {
  io_.stop();
  thread_.join();
}

void ServerLink::connect() {
  ++generation_;
  welcomed_ = false;
  calibration_request_ = calibration_utterance_ = 0;
  outgoing_.clear();
  decoder_ = FrameDecoder(64 << 20);
  state_.on_connecting();
  HostPort address;
  try {
    address = parse_host_port(options_.server);
  } catch (const std::exception& e) {
    fail(e.what());
    return;
  }
  socket_ = std::make_unique<tcp::socket>(io_);
  const auto generation = generation_;
  resolver_.async_resolve(address.host, std::to_string(address.port),
                          [this, generation](boost::system::error_code ec, tcp::resolver::results_type results) {
                            if (generation != generation_) return;
                            if (ec) return fail("cannot resolve " + options_.server + ": " + ec.message());
                            asio::async_connect(*socket_, results, [this, generation](boost::system::error_code e, const tcp::endpoint&) {
                              if (generation != generation_) return;
                              if (e) return fail("cannot connect to " + options_.server + ": " + e.message());
                              on_connected();
                            });
                          });
}

void ServerLink::on_connected() {
  boost::system::error_code ignored;
  socket_->set_option(tcp::no_delay(true), ignored);
  v1::Envelope hello;
  hello.mutable_hello()->set_protocol_version(1);
  hello.mutable_hello()->set_role(v1::ROLE_DISPLAY);
  hello.mutable_hello()->set_client_name(options_.name);
  hello.mutable_hello()->set_token(options_.token);
  write(encode_frame(hello, WireFormat::binary));
  send_clock_request();
  read();
}

void ServerLink::send_clock_request() {
  v1::Envelope request;
  request.mutable_clock_request()->set_client_send_ns(to_ns(server_now()));  // t1, as late as possible
  write(encode_frame(request, WireFormat::binary));
  clock_timer_.expires_after(state_.next_clock_interval());
  const auto generation = generation_;
  clock_timer_.async_wait([this, generation](boost::system::error_code ec) {
    if (!ec && generation == generation_) send_clock_request();
  });
}

void ServerLink::request_calibration() {
  if (options_.calibration_clicks == 0 || options_.token.empty() || calibration_refused_) return;
  v1::Envelope e;
  auto* request = e.mutable_request();
  calibration_request_ = next_request_id_++;
  request->set_id(calibration_request_);
  request->mutable_calibrate()->set_clicks(options_.calibration_clicks);
  request->mutable_calibrate()->set_interval_ms(static_cast<std::uint32_t>(options_.calibration_interval.count()));
  write(encode_frame(e, WireFormat::binary));
}

void ServerLink::on_calibration_answer(const v1::Envelope& message) {
  calibration_request_ = 0;
  if (message.has_error()) {
    calibration_refused_ = true;
    log_.warn("the server will not play calibration clicks for this display (" + message.error().message() +
              "): waiting for `avspeech calibrate`");
    return;
  }
  calibration_utterance_ = message.result().calibrate().utterance();
  log_.info("calibration clicks queued as utterance " + std::to_string(calibration_utterance_));
  // Clicks dropped from the queue (stop) before they were heard never get an anchor: ask
  // again once they are long overdue.
  const auto expected = options_.calibration_interval * (options_.calibration_clicks + 1);
  calibration_timer_.expires_after(expected * 2 + std::chrono::seconds(10));
  const auto generation = generation_;
  const auto utterance = calibration_utterance_;
  calibration_timer_.async_wait([this, generation, utterance](boost::system::error_code ec) {
    if (ec || generation != generation_ || utterance != calibration_utterance_) return;
    calibration_utterance_ = 0;
    request_calibration();
  });
}

void ServerLink::on_calibration_anchor(const v1::AudioAnchor& anchor) {
  if (calibration_utterance_ == 0 || anchor.utterance() != calibration_utterance_) return;
  if (anchor.reason() != v1::ANCHOR_ENDED && anchor.reason() != v1::ANCHOR_STOPPED) return;
  calibration_utterance_ = 0;
  calibration_timer_.cancel();
  request_calibration();  // queued now, it plays right after these clicks
}

void ServerLink::read() {
  const auto generation = generation_;
  socket_->async_read_some(asio::buffer(buffer_), [this, generation](boost::system::error_code ec, std::size_t n) {
    const std::int64_t t4 = to_ns(server_now());  // before anything else is done
    if (generation != generation_) return;
    if (ec) return fail("connection lost: " + ec.message());
    decoder_.feed(std::string_view(buffer_.data(), n));
    v1::Envelope message;
    for (;;) {
      const auto r = decoder_.next(message);
      if (r.kind == FrameDecoder::Result::Kind::need_more) break;
      if (r.kind != FrameDecoder::Result::Kind::message) return fail("bad data from the server: " + r.error);
      if (message.has_clock_reply()) {
        const auto& c = message.clock_reply();
        state_.add_clock_sample({c.client_send_ns(), c.server_receive_ns(), c.server_send_ns(), t4});
      } else if (message.has_welcome()) {
        welcomed_ = true;
        retry_ = options_.first_retry;
        state_.on_connected(message.welcome());
        log_.info("connected to " + options_.server + " (\"" + message.welcome().server_name() + "\")");
        request_calibration();
      } else if ((message.has_result() || message.has_error()) && calibration_request_ != 0 &&
                 (message.has_result() ? message.result().request_id() : message.error().request_id()) ==
                     calibration_request_) {
        on_calibration_answer(message);
      } else if (message.has_error()) {
        log_.warn("server: " + message.error().message());
        if (!welcomed_) return fail("refused: " + message.error().message());
      } else {
        if (message.has_anchor()) on_calibration_anchor(message.anchor());
        state_.on_message(message);
      }
    }
    read();
  });
}

void ServerLink::write(std::string frame) {
  outgoing_.push_back(std::move(frame));
  if (outgoing_.size() > 1) return;  // a write is in progress
  const auto generation = generation_;
  const auto next = [this, generation](auto&& self) -> void {
    asio::async_write(*socket_, asio::buffer(outgoing_.front()),
                      [this, generation, self](boost::system::error_code ec, std::size_t) {
                        if (generation != generation_) return;
                        if (ec) return fail("write failed: " + ec.message());
                        outgoing_.pop_front();
                        if (!outgoing_.empty()) self(self);
                      });
  };
  next(next);
}

void ServerLink::fail(const std::string& why) {
  ++generation_;  // every handler of this connection now ignores itself
  boost::system::error_code ignored;
  if (socket_) socket_->close(ignored);
  clock_timer_.cancel();
  calibration_timer_.cancel();
  state_.on_disconnected();
  // Exponential backoff with ±20 % jitter, so that many displays do not reconnect in step.
  std::uniform_real_distribution<double> spread(0.8, 1.2);
  const auto wait = std::chrono::milliseconds(static_cast<long>(static_cast<double>(retry_.count()) * spread(jitter_)));
  log_.warn(why + "; retrying in " + std::to_string(wait.count()) + " ms");
  retry_ = std::min(retry_ * 2, options_.max_retry);
  retry_timer_.expires_after(wait);
  retry_timer_.async_wait([this](boost::system::error_code ec) {
    if (!ec) connect();
  });
}

}  // namespace avspeech
