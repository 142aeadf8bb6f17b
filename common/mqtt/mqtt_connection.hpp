#pragma once
// One connection to an MQTT broker, through libmosquitto, on a thread of its own:
// connecting (name lookup, TCP, TLS) and reconnecting with backoff happen there, never on
// the owner's thread. What arrives is handed to the owner's Handler on that thread, and
// the owner passes it on (avspeechd posts it to its network thread). publish() and
// subscribe() may be called from any thread: in threaded mode libmosquitto only queues the
// packet, under its own short lock.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <thread>

#include "common/mqtt/broker_address.hpp"

struct mosquitto;
struct mosquitto_message;

namespace avspeech::mqtt {

// libmosquitto's process-wide set-up (mosquitto_lib_init / mosquitto_lib_cleanup): main()
// makes one and hands it to every Connection, which cannot outlive it.
class MosquittoLibrary {
 public:
  MosquittoLibrary();
  ~MosquittoLibrary();
  MosquittoLibrary(const MosquittoLibrary&) = delete;
  MosquittoLibrary& operator=(const MosquittoLibrary&) = delete;
  std::string version() const;
};

struct ConnectionOptions {
  BrokerAddress broker;
  std::string client_id;
  std::string username;  // empty: anonymous
  std::string password;
  // TLS (mqtts://): the broker's certificate is checked against ca_file / ca_dir (default:
  // the system's /etc/ssl/certs); cert_file + key_file are a client certificate, if asked for.
  std::string ca_file, ca_dir, cert_file, key_file;
  std::chrono::seconds keepalive{30};
  std::chrono::seconds reconnect_min{1}, reconnect_max{30};
  struct Will {
    std::string topic, payload;
    int qos = 1;
    bool retain = true;
  };
  std::optional<Will> will;  // what the broker publishes for us when we vanish
};

struct Message {
  std::string topic;
  std::string payload;
  int qos = 0;
  bool retain = false;  // sent from the broker's store, not published just now
};

class Connection {
 public:
  // Called on libmosquitto's thread; must not block.
  class Handler {
   public:
    virtual ~Handler() = default;
    virtual void on_connected() = 0;  // each time the broker accepts us: subscribe here
    // The connection went, an attempt failed, or the broker refused it (`refused`: bad
    // credentials, not authorised, bad client id); retried with backoff either way. Each
    // distinct reason is reported once, not at every retry.
    virtual void on_disconnected(const std::string& why, bool refused) = 0;
    virtual void on_message(const Message& message) = 0;
  };

  // Throws std::runtime_error when the options cannot be applied (e.g. unreadable TLS files).
  Connection(const MosquittoLibrary& library, ConnectionOptions options, Handler& handler);
  ~Connection();  // disconnects (the will is not sent) and joins the connection's thread
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  void start();  // starts the thread, which connects; returns at once
  // Both return false when not connected (nothing is queued then).
  bool subscribe(const std::string& pattern, int qos);
  // `message_id` (if given) receives the id to wait for with wait_published().
  bool publish(const std::string& topic, std::string_view payload, int qos, bool retain, int* message_id = nullptr);

  // For tools on their own thread: wait until connected, or until a QoS 1/2 message has
  // been acknowledged by the broker. False on timeout.
  bool wait_connected(std::chrono::milliseconds timeout);
  bool wait_published(int message_id, std::chrono::milliseconds timeout);
  bool connected() const;
  // Why the last attempt failed, if it did ("" while connected).
  std::string last_failure() const;

 private:
  void run();  // the connection's thread
  void report_failure(const std::string& why, bool refused);

  static void on_connect_callback(mosquitto*, void* self, int code);
  static void on_disconnect_callback(mosquitto*, void* self, int code);
  static void on_message_callback(mosquitto*, void* self, const ::mosquitto_message* message);
  static void on_publish_callback(mosquitto*, void* self, int message_id);
  static void on_log_callback(mosquitto*, void* self, int level, const char* text);

  ConnectionOptions options_;
  Handler& handler_;
  mosquitto* client_ = nullptr;
  std::thread thread_;
  std::atomic<bool> stopping_{false};

  mutable std::mutex mutex_;  // guards the fields below, read by tools' threads
  std::condition_variable changed_;
  bool connected_ = false;
  std::string last_failure_;
  std::string reported_failure_;  // the last one handed to the handler: each is said once
  bool connected_this_attempt_ = false;
  std::set<int> acknowledged_;
};

}  // namespace avspeech::mqtt
