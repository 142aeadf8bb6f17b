#pragma once
// avspeechd's member of a fleet: a control client of the speech service that lives inside
// the server, takes its requests from MQTT command topics (this kiosk's, its groups', the
// fleet's) and publishes the answers, the utterance events and a retained status. It speaks
// to the service through the same ClientLink interface as a TCP client, so a fleet command
// is checked, queued and answered exactly like a script's (docs/fleet.md). With
// mqtt-ha-discovery it is also a device of Home Assistant's MQTT discovery: it publishes
// the configs (home_assistant_discovery.hpp) and turns Home Assistant's plain payloads into
// the same requests.
//
// Threads: libmosquitto's own thread hands messages over by asio::post; everything else
// runs on the network thread, as the service does.
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "avspeech/v1/fleet.pb.h"
#include "common/log.hpp"
#include "common/mqtt/fleet_topics.hpp"
#include "common/mqtt/mqtt_connection.hpp"
#include "common/time.hpp"
#include "server/fleet/command_decoder.hpp"
#include "server/fleet/fleet_options.hpp"
#include "server/fleet/home_assistant_discovery.hpp"
#include "server/fleet/seen_commands.hpp"
#include "server/net/client_link.hpp"

namespace avspeech::fleet {

using ClockSource = std::function<ClockReading()>;
ClockReading read_clocks();

class FleetBridge final : public ClientLink, private mqtt::Connection::Handler {
 public:
  FleetBridge(boost::asio::io_context& io, ClientHandler& service, const mqtt::MosquittoLibrary& library,
              FleetOptions options, std::string token, std::string version, Logger& log,
              std::uint64_t link_id, ClockSource clocks = read_clocks);
  ~FleetBridge() override;

  // Says hello to the service and connects to the broker (in the background).
  void start();
  // Publishes the offline status, waits up to `grace` for the broker to have it, and
  // leaves the service. Call on the network thread before it stops.
  void stop(std::chrono::milliseconds grace = std::chrono::milliseconds(1000));

  // ClientLink: what the service sends to this client.
  std::uint64_t link_id() const override { return link_id_; }
  std::string peer() const override { return "mqtt " + broker_url_; }
  std::string address() const override { return "mqtt"; }  // one peer for the per-address limits
  bool is_loopback() const override { return false; }
  void send(const v1::Envelope& message) override;
  void send(const EncodedMessage&) override {}  // display broadcasts; this is not a display
  void send_uncounted(const v1::Envelope& message) override { send(message); }
  void admit() override {}  // no session limits to lift: the broker's are the ones that apply
  void close_after_flush() override;

 private:
  struct Origin {  // the command a request or an utterance came from
    std::string command_id;
    bool words = false;
  };

  // mqtt::Connection::Handler, on libmosquitto's thread: posted on.
  void on_connected() override;
  void on_disconnected(const std::string& why, bool refused) override;
  void on_message(const mqtt::Message& message) override;

  void on_broker_message(const mqtt::Message& message);
  void on_command(const mqtt::Message& message);
  void on_home_assistant_command(home_assistant::Action action, const mqtt::Message& message);
  bool is_command_topic(const std::string& topic) const;
  void submit(v1::Request request, Origin origin);
  void request_status();

  void on_result(const v1::Result& result);
  void on_error(const v1::Error& error);
  void on_utterance_event(const v1::UtteranceEvent& event);

  void publish_event(v1::FleetEvent event, int qos = 1);
  void publish_error(const std::string& command_id, v1::ErrorCode code, const std::string& message);
  void publish_refusal(const Refusal& refusal);
  void publish_status(const v1::Status& status);
  std::string offline_status() const;
  void publish_discovery();
  // Without mqtt-ha-discovery: a config a run with it left retained, removed.
  bool remove_stale_config(const mqtt::Message& message);
  void publish_word(const v1::UtteranceEvent& event);

  boost::asio::io_context& io_;
  ClientHandler& service_;
  FleetOptions options_;
  std::string token_, version_, broker_url_;
  Logger& log_;
  std::uint64_t link_id_;
  ClockSource clocks_;
  mqtt::FleetTopics topics_;
  std::vector<std::string> command_topics_;
  std::optional<home_assistant::Discovery> home_assistant_;  // with mqtt-ha-discovery
  // Without it: the topics this kiosk's configs would have. Listened to, so that configs an
  // earlier run left retained come back and are removed (Home Assistant would otherwise show
  // the kiosk's entities for ever).
  std::vector<std::string> stale_config_topics_;
  std::unique_ptr<mqtt::Connection> connection_;
  // Set by the destructor before the connection goes: handlers posted by libmosquitto's
  // thread that run later do nothing.
  std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);

  SeenCommands seen_;
  bool welcomed_ = false;
  bool closed_ = false;
  std::uint64_t next_request_id_ = 1;
  std::map<std::uint64_t, Origin> requests_;      // awaiting their Result or Error
  std::map<UtteranceId, Origin> utterances_;      // queued or playing
  std::uint64_t status_request_ = 0;              // the GetStatus in flight, if any
  bool status_wanted_ = false;                    // another one is due once it is answered
  UtteranceId word_utterance_ = 0;                // whose word Home Assistant shows: cleared at its end
};

}  // namespace avspeech::fleet
