#include "server/fleet/fleet_bridge.hpp"

#include <algorithm>

#include <google/protobuf/util/time_util.h>

#include "common/proto_json.hpp"
#include "common/protocol_constants.hpp"

namespace avspeech::fleet {

namespace asio = boost::asio;
using google::protobuf::util::TimeUtil;

namespace {

// QoS per topic (docs/fleet.md): commands, status and events at least once (a lost command
// or FINISHED would leave a script waiting; a repeat is recognised by its id), word events
// at most once (many, and stale a moment later).
constexpr int kCommandQos = 1;
constexpr int kStatusQos = 1;
constexpr int kEventQos = 1;
constexpr int kWordQos = 0;

google::protobuf::Timestamp to_timestamp(std::chrono::system_clock::time_point t) {
  return TimeUtil::NanosecondsToTimestamp(
      std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count());
}

constexpr char kRetainedRefusal[] =
    "retained commands are not run; publish commands without the retain flag";

// Text from the broker (topics, ids, messages) goes into the log escaped and cut short.
std::string log_text(std::string_view text) { return printable(text, 200); }

bool ends_utterance(v1::UtteranceEvent::Kind kind) {
  return kind == v1::UtteranceEvent::FINISHED || kind == v1::UtteranceEvent::CANCELLED ||
         kind == v1::UtteranceEvent::FAILED;
}

}  // namespace

ClockReading read_clocks() { return {server_now(), std::chrono::system_clock::now()}; }

FleetBridge::FleetBridge(asio::io_context& io, ClientHandler& service, const mqtt::MosquittoLibrary& library,
                         FleetOptions options, std::string token, std::string version, Logger& log,
                         std::uint64_t link_id, ClockSource clocks)
    : io_(io), service_(service), options_(std::move(options)), token_(std::move(token)), version_(std::move(version)),
      broker_url_(mqtt::parse_broker_url(options_.broker_url).url()), log_(log), link_id_(link_id),
      clocks_(std::move(clocks)), topics_(options_.topic_prefix),
      seen_(options_.remembered_commands, options_.remembered_command_bytes) {
  command_topics_.push_back(topics_.kiosk_command(options_.kiosk));
  for (const auto& group : options_.groups) command_topics_.push_back(topics_.group_command(group));
  command_topics_.push_back(topics_.fleet_command());
  if (options_.home_assistant_discovery) {
    home_assistant_.emplace(options_.home_assistant_prefix, topics_, options_.kiosk, version_);
  } else {
    try {
      for (auto& config : home_assistant::Discovery(options_.home_assistant_prefix, topics_, options_.kiosk, version_).configs())
        stale_config_topics_.push_back(std::move(config.topic));
    } catch (const std::invalid_argument&) {  // no configs can exist under a prefix that cannot be one
    }
  }

  mqtt::ConnectionOptions c;
  c.broker = mqtt::parse_broker_url(options_.broker_url);
  c.client_id = options_.client_id;
  c.username = options_.username;
  c.password = options_.password;
  c.ca_file = options_.ca_file;
  c.ca_dir = options_.ca_dir;
  c.cert_file = options_.cert_file;
  c.key_file = options_.key_file;
  c.keepalive = options_.keepalive;
  c.will = mqtt::ConnectionOptions::Will{topics_.status(options_.kiosk), offline_status(), kStatusQos, true};
  connection_ = std::make_unique<mqtt::Connection>(library, std::move(c), static_cast<mqtt::Connection::Handler&>(*this));
}

FleetBridge::~FleetBridge() {
  *alive_ = false;
  connection_.reset();  // joins libmosquitto's thread: no callback runs after this
}

void FleetBridge::start() {
  v1::Envelope hello;
  hello.mutable_hello()->set_protocol_version(protocol::kVersion);
  hello.mutable_hello()->set_role(v1::ROLE_CONTROL);
  hello.mutable_hello()->set_client_name("fleet (" + broker_url_ + ")");
  hello.mutable_hello()->set_token(token_);
  service_.on_message(*this, hello);
  if (closed_) return;  // refused; logged in on_error
  v1::Request subscribe;
  subscribe.mutable_subscribe()->set_words(true);  // words are published only for commands that ask
  submit(std::move(subscribe), {});
  log_.info("fleet: kiosk \"" + options_.kiosk + "\" connecting to " + broker_url_ + " (topics under \"" +
            topics_.prefix() + "/\")");
  connection_->start();
}

void FleetBridge::stop(std::chrono::milliseconds grace) {
  if (!closed_) {
    closed_ = true;
    service_.on_disconnect(*this);
  }
  int id = 0;
  if (connection_->connected() &&
      connection_->publish(topics_.status(options_.kiosk), offline_status(), kStatusQos, true, &id))
    connection_->wait_published(id, grace);
}

// --- from libmosquitto's thread -----------------------------------------------------

void FleetBridge::on_connected() {
  for (const auto& topic : command_topics_) connection_->subscribe(topic, kCommandQos);
  if (home_assistant_) {
    for (const auto& [topic, action] : home_assistant_->command_topics()) connection_->subscribe(topic, kCommandQos);
    // Home Assistant says "online" here when it (re)starts: the configs go out again then.
    connection_->subscribe(home_assistant_->birth_topic(), kCommandQos);
  }
  for (const auto& topic : stale_config_topics_) connection_->subscribe(topic, kStatusQos);
  asio::post(io_, [this, alive = alive_] {
    if (!*alive) return;
    log_.info("fleet: connected to " + broker_url_ + "; taking commands on " + std::to_string(command_topics_.size()) +
              " topics");
    request_status();
    publish_discovery();
  });
}

void FleetBridge::on_disconnected(const std::string& why, bool refused) {
  asio::post(io_, [this, alive = alive_, why, refused] {
    if (!*alive) return;
    if (refused) log_.error("fleet: " + why + " (check mqtt-username and the password); retrying with backoff");
    else log_.warn("fleet: " + why + "; reconnecting");
  });
}

void FleetBridge::on_message(const mqtt::Message& message) {
  asio::post(io_, [this, alive = alive_, message] {
    if (*alive && !closed_) on_broker_message(message);
  });
}

// --- commands -----------------------------------------------------------------------

bool FleetBridge::is_command_topic(const std::string& topic) const {
  return std::find(command_topics_.begin(), command_topics_.end(), topic) != command_topics_.end();
}

void FleetBridge::on_broker_message(const mqtt::Message& message) {
  if (remove_stale_config(message)) return;
  if (home_assistant_) {
    if (message.topic == home_assistant_->birth_topic()) {
      if (message.payload != home_assistant::kBirthPayload) return;  // "offline": its last will
      log_.info("fleet: Home Assistant is online; publishing the discovery configs again");
      publish_discovery();
      request_status();  // and the state its new subscriptions read (retained, but fresh)
      return;
    }
    if (const auto action = home_assistant_->action_of(message.topic)) return on_home_assistant_command(*action, message);
  }
  on_command(message);
}

void FleetBridge::on_home_assistant_command(home_assistant::Action action, const mqtt::Message& message) {
  const std::string id = home_assistant::command_id(action);
  if (message.retain) return publish_error(id, v1::ERROR_BAD_MESSAGE, kRetainedRefusal);
  auto parsed = home_assistant::request_for(action, message.payload, options_.command_limits);
  if (const auto* refused = std::get_if<Refusal>(&parsed)) return publish_refusal(*refused);
  log_.peer("mqtt", LogLevel::info, "fleet: Home Assistant's " + id + " on " + log_text(message.topic));
  // HA's payloads have no id to drop a redelivery by: a QoS 1 repeat runs again.
  submit(std::get<v1::Request>(std::move(parsed)), {id, false});
}

void FleetBridge::on_command(const mqtt::Message& message) {
  if (!is_command_topic(message.topic)) {
    log_.peer("mqtt", LogLevel::warning,
              "fleet: ignoring a message on " + log_text(message.topic) + ", not one of this kiosk's command topics");
    return;
  }
  if (message.retain) {
    // A retained command would run again at every reconnect, long after it was meant.
    publish_error("", v1::ERROR_BAD_MESSAGE, kRetainedRefusal);
    return;
  }
  auto parsed = parse_command(message.payload, options_.command_limits);
  if (const auto* refused = std::get_if<Refusal>(&parsed)) return publish_refusal(*refused);
  v1::FleetCommand& command = std::get<v1::FleetCommand>(parsed);
  if (!seen_.first_time(command.id())) {
    log_.debug("fleet: command \"" + log_text(command.id()) + "\" was delivered again; not run twice");
    return;
  }
  if (auto refused = prepare_command(command, clocks_())) return publish_refusal(*refused);
  log_.peer("mqtt", LogLevel::info, "fleet: command \"" + log_text(command.id()) + "\" on " + log_text(message.topic));
  submit(command.request(), {command.id(), command.words()});
}

void FleetBridge::submit(v1::Request request, Origin origin) {
  request.set_id(next_request_id_++);
  requests_[request.id()] = std::move(origin);
  v1::Envelope e;
  *e.mutable_request() = std::move(request);
  service_.on_message(*this, e);  // answers arrive through send(), possibly at once
}

void FleetBridge::request_status() {
  if (!welcomed_ || closed_) return;
  if (status_request_ != 0) {
    status_wanted_ = true;
    return;
  }
  status_request_ = next_request_id_;
  v1::Request r;
  r.mutable_get_status();
  submit(std::move(r), {});
}

// --- what the service sends ---------------------------------------------------------

void FleetBridge::send(const v1::Envelope& message) {
  if (closed_) return;
  if (message.has_welcome()) {
    welcomed_ = true;
  } else if (message.has_result()) {
    on_result(message.result());
  } else if (message.has_error()) {
    on_error(message.error());
  } else if (message.has_utterance_event()) {
    on_utterance_event(message.utterance_event());
  }
}

void FleetBridge::close_after_flush() {
  if (closed_) return;
  closed_ = true;
  log_.error("fleet: the speech service closed the fleet's connection; no more fleet commands");
  service_.on_disconnect(*this);
}

void FleetBridge::on_result(const v1::Result& result) {
  const auto it = requests_.find(result.request_id());
  if (it == requests_.end()) return;
  const Origin origin = std::move(it->second);
  requests_.erase(it);
  if (result.request_id() == status_request_) {
    status_request_ = 0;
    publish_status(result.status());
    if (std::exchange(status_wanted_, false)) request_status();
    return;
  }
  if (result.has_speak()) utterances_[result.speak().utterance()] = origin;
  if (result.has_calibrate()) utterances_[result.calibrate().utterance()] = origin;
  if (result.has_stream()) utterances_[result.stream().utterance()] = origin;
  if (origin.command_id.empty()) return;  // the bridge's own subscribe
  v1::FleetEvent event;
  event.set_command_id(origin.command_id);
  *event.mutable_result() = result;
  publish_event(std::move(event));
  request_status();  // the queue or the state changed
}

void FleetBridge::on_error(const v1::Error& error) {
  if (!welcomed_) {
    log_.error("fleet: the speech service refused the fleet: " + error.message());
    return;
  }
  const auto it = requests_.find(error.request_id());
  std::string command_id;
  if (it != requests_.end()) {
    command_id = it->second.command_id;
    if (error.request_id() == status_request_) status_request_ = 0;
    requests_.erase(it);
  }
  publish_error(command_id, error.code(), error.message());
}

void FleetBridge::on_utterance_event(const v1::UtteranceEvent& e) {
  const auto it = utterances_.find(e.utterance());
  const Origin origin = it != utterances_.end() ? it->second : Origin{};
  if (home_assistant_) publish_word(e);  // every utterance's, whoever asked for it
  if (e.kind() == v1::UtteranceEvent::WORD && !origin.words) return;
  v1::FleetEvent event;
  event.set_command_id(origin.command_id);
  *event.mutable_utterance_event() = e;
  publish_event(std::move(event), e.kind() == v1::UtteranceEvent::WORD ? kWordQos : kEventQos);
  if (e.kind() != v1::UtteranceEvent::WORD) request_status();
  if (ends_utterance(e.kind()) && it != utterances_.end()) utterances_.erase(it);
}

// --- publishing -----------------------------------------------------------------------

void FleetBridge::publish_event(v1::FleetEvent event, int qos) {
  event.set_kiosk(options_.kiosk);
  if (!connection_->publish(topics_.events(options_.kiosk), to_json_text(event), qos, false))
    log_.debug("fleet: not connected; an event was not published");
}

void FleetBridge::publish_error(const std::string& command_id, v1::ErrorCode code, const std::string& message) {
  log_.peer("mqtt", LogLevel::warning,
            "fleet: " + (command_id.empty() ? std::string() : "command \"" + log_text(command_id) + "\": ") +
                log_text(message));
  v1::FleetEvent event;
  event.set_command_id(command_id);
  event.mutable_error()->set_code(code);
  event.mutable_error()->set_message(message);
  publish_event(std::move(event));
}

void FleetBridge::publish_refusal(const Refusal& refusal) {
  publish_error(refusal.command_id, refusal.code, refusal.message);
}

void FleetBridge::publish_status(const v1::Status& status) {
  v1::KioskStatus s;
  s.set_kiosk(options_.kiosk);
  s.set_online(true);
  s.set_version(version_);
  for (const auto& g : options_.groups) s.add_groups(g);
  *s.mutable_status() = status;
  *s.mutable_updated() = to_timestamp(clocks_().wall);
  connection_->publish(topics_.status(options_.kiosk), to_json_text(s, true), kStatusQos, true);
}

void FleetBridge::publish_discovery() {
  if (!home_assistant_) return;
  const auto configs = home_assistant_->configs();
  std::size_t published = 0;
  for (const auto& config : configs) published += connection_->publish(config.topic, config.payload, kStatusQos, true);
  log_.info("fleet: published " + std::to_string(published) + " of " + std::to_string(configs.size()) +
            " Home Assistant discovery configs (node \"" + home_assistant_->node() + "\", under \"" +
            options_.home_assistant_prefix + "/\")");
}

bool FleetBridge::remove_stale_config(const mqtt::Message& message) {
  if (std::find(stale_config_topics_.begin(), stale_config_topics_.end(), message.topic) == stale_config_topics_.end())
    return false;
  if (message.retain && !message.payload.empty()) {  // (our own removal comes back empty)
    connection_->publish(message.topic, "", kStatusQos, true);  // an empty retained message deletes the retained one
    log_.info("fleet: removed the Home Assistant discovery config retained at " + message.topic +
              " (mqtt-ha-discovery is off)");
  }
  return true;
}

void FleetBridge::publish_word(const v1::UtteranceEvent& e) {
  const std::string& topic = home_assistant_->word_topic();
  if (e.kind() == v1::UtteranceEvent::WORD) {
    word_utterance_ = e.utterance();
    connection_->publish(topic, e.word(), kWordQos, false);
  } else if (ends_utterance(e.kind()) && e.utterance() == word_utterance_) {
    // At least once: a lost clear would leave the utterance's last word standing.
    word_utterance_ = 0;
    connection_->publish(topic, "", kEventQos, false);
  }
}

std::string FleetBridge::offline_status() const {
  v1::KioskStatus s;
  s.set_kiosk(options_.kiosk);
  s.set_online(false);
  s.set_version(version_);
  // Its groups too: whoever reads the last will can tell which group lost a kiosk.
  for (const auto& g : options_.groups) s.add_groups(g);
  return to_json_text(s, true);
}

}  // namespace avspeech::fleet
