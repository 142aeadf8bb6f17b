#include "client/display/server_link.hpp"

namespace avspeech {

namespace asio = boost::asio;

namespace {

AsyncConnection::Options connection_options(const ServerLink::Options& o) {
  AsyncConnection::Options c;
  c.server = o.server;
  c.protocol.role = v1::ROLE_DISPLAY;
  c.protocol.name = o.name;
  c.protocol.token = o.token;
  c.protocol.keep_clock = true;
  c.retry = AsyncConnection::Retry{o.first_retry, o.max_retry};
  return c;
}

}  // namespace

ServerLink::ServerLink(Options options, SpeechState& state, Logger& log)
    : options_(std::move(options)),
      state_(state),
      log_(log),
      connection_(io_, connection_options(options_), *this),
      calibration_timer_(io_) {
  asio::post(io_, [this] { connection_.start(); });
  thread_ = std::thread([this] { io_.run(); });
}

ServerLink::~ServerLink() {
  io_.stop();
  thread_.join();
}

void ServerLink::on_connecting() {
  calibration_request_ = calibration_utterance_ = 0;
  calibration_timer_.cancel();
  state_.on_connecting();
}

void ServerLink::on_welcome(const v1::Welcome& welcome) {
  ++welcomes_;
  state_.on_connected();
  log_.info("connected to " + options_.server + " (\"" + welcome.server_name() + "\")");
  request_calibration();
}

void ServerLink::on_refused(const v1::Error& error) { log_.warn("server: " + error.message()); }

void ServerLink::on_disconnected(const std::string& why, std::optional<std::chrono::milliseconds> retry_in) {
  calibration_timer_.cancel();
  state_.on_disconnected();
  log_.warn(why + (retry_in ? "; retrying in " + std::to_string(retry_in->count()) + " ms" : std::string()));
}

void ServerLink::on_message(const v1::Envelope& message) {
  const bool answer = message.has_result() || message.has_error();
  const std::uint64_t answers = message.has_result() ? message.result().request_id() : message.error().request_id();
  if (answer && calibration_request_ != 0 && answers == calibration_request_) return on_calibration_answer(message);
  if (message.has_error()) return log_.warn("server: " + message.error().message());
  if (message.has_anchor()) on_calibration_anchor(message.anchor());
  state_.on_message(message);
}

void ServerLink::request_calibration() {
  if (options_.calibration_clicks == 0 || options_.token.empty() || calibration_refused_) return;
  v1::Request request;
  request.mutable_calibrate()->set_clicks(options_.calibration_clicks);
  request.mutable_calibrate()->set_interval_ms(static_cast<std::uint32_t>(options_.calibration_interval.count()));
  calibration_request_ = connection_.request(std::move(request));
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
  const auto welcome = welcomes_;
  const auto utterance = calibration_utterance_;
  calibration_timer_.async_wait([this, welcome, utterance](boost::system::error_code ec) {
    if (ec || welcome != welcomes_ || utterance != calibration_utterance_) return;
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

}  // namespace avspeech
