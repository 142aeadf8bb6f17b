#include "client/display/server_link.hpp"

#include "client/engine/protocol_json.hpp"

#include "common/time.hpp"

namespace avspeech {

namespace asio = boost::asio;
using engine::Json;

namespace {

JsonLinesConnection::Options connection_options(const ServerLink::Options& o) {
  return {.server = o.server, .retry = o.retry};
}

}  // namespace

engine::EngineConfig display_engine_config(const ServerLink::Options& options, std::string motion, bool still) {
  engine::EngineConfig config;
  config.motion = std::move(motion);
  config.still = still;
  config.role = "ROLE_DISPLAY";
  config.name = options.name;
  config.token = options.token;
  return config;
}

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
}

bool ServerLink::on_message(std::string_view message, std::int64_t received_ns) {
  const SpeechState::Taken taken = state_.receive(message, received_ns);
  if (!taken.error.empty() && !taken.failed) log_.debug("a message from the server refused: " + taken.error);
  for (const Json& event : taken.events) on_event(event);
  if (taken.failed) log_.warn("server: " + taken.error);
  return !taken.failed;
}

void ServerLink::on_event(const Json& event) {
  try {
    handle_event(event);
  } catch (const std::invalid_argument& e) {  // a field of another type: the display carries on
    log_.debug(std::string("a message from the server not understood: ") + e.what());
  }
}

void ServerLink::handle_event(const Json& event) {
  if (const auto welcome = event.find("welcome"); welcome != event.end()) {
    ++welcomes_;
    connection_.reset_backoff();
    log_.info("connected to " + options_.server + " (\"" + engine::string_field(*welcome, "serverName") + "\")");
    return request_calibration();
  }
  const auto message = event.find("message");
  if (message == event.end()) return;  // a refusal: logged as the connection fails
  const auto result = message->find("result"), error = message->find("error");
  const Json* answer = result != message->end() ? &*result : error != message->end() ? &*error : nullptr;
  if (answer && calibration_request_ != 0 && engine::uint64_field(*answer, "requestId") == calibration_request_)
    return on_calibration_answer(*message);
  if (error != message->end()) return log_.warn("server: " + engine::string_field(*error, "message"));
  if (const auto anchor = message->find("anchor"); anchor != message->end()) on_calibration_anchor(*anchor);
}

void ServerLink::on_disconnected(const std::string& why, std::optional<std::chrono::milliseconds> retry_in) {
  calibration_timer_.cancel();
  state_.disconnected(to_ns(local_now()));
  log_.warn(why + (retry_in ? "; retrying in " + std::to_string(retry_in->count()) + " ms" : std::string()));
}

void ServerLink::request_calibration() {
  if (options_.calibration_clicks == 0 || options_.token.empty() || calibration_refused_) return;
  calibration_request_ = state_.request(
      {{"calibrate", {{"clicks", options_.calibration_clicks}, {"intervalMs", options_.calibration_interval.count()}}}});
  connection_.flush();
}

void ServerLink::on_calibration_answer(const Json& message) {
  calibration_request_ = 0;
  if (const auto error = message.find("error"); error != message.end()) {
    calibration_refused_ = true;
    log_.warn("the server will not play calibration clicks for this display (" + engine::string_field(*error, "message") +
              "): waiting for `avspeech calibrate`");
    return;
  }
  const Json& result = message.at("result");
  const auto calibrate = result.find("calibrate");
  calibration_utterance_ = calibrate != result.end() ? engine::uint64_field(*calibrate, "utterance") : 0;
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

void ServerLink::on_calibration_anchor(const Json& anchor) {
  if (calibration_utterance_ == 0) return;
  const AudioAnchor a = engine::anchor_from_json(anchor);  // (the engine took it: it reads)
  if (a.utterance != calibration_utterance_) return;
  if (a.reason != AudioAnchor::Reason::ended && a.reason != AudioAnchor::Reason::stopped) return;
  calibration_utterance_ = 0;
  calibration_timer_.cancel();
  request_calibration();  // queued now, it plays right after these clicks
}

}  // namespace avspeech
