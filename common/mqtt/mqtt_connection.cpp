#include "common/mqtt/mqtt_connection.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include <mosquitto.h>

namespace avspeech::mqtt {
namespace {

// For MOSQ_ERR_ERRNO the reason is in errno, read at once on the thread that failed.
std::string error_text(int code, int error_number = 0) {
  if (code == MOSQ_ERR_ERRNO) return error_number ? std::strerror(error_number) : "connection error";
  return mosquitto_strerror(code);
}

void check(int code, const std::string& what) {
  if (code != MOSQ_ERR_SUCCESS) throw std::runtime_error("MQTT: " + what + ": " + error_text(code));
}

}  // namespace

MosquittoLibrary::MosquittoLibrary() {
  if (mosquitto_lib_init() != MOSQ_ERR_SUCCESS) throw std::runtime_error("libmosquitto failed to initialise");
}

MosquittoLibrary::~MosquittoLibrary() { mosquitto_lib_cleanup(); }

std::string MosquittoLibrary::version() const {
  int major = 0, minor = 0, revision = 0;
  mosquitto_lib_version(&major, &minor, &revision);
  return std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(revision);
}

Connection::Connection(const MosquittoLibrary&, ConnectionOptions options, Handler& handler)
    : options_(std::move(options)), handler_(handler) {
  // A clean session: the broker keeps nothing for us while we are away, so a kiosk that
  // comes back is not handed the commands it missed (they are stale by then).
  client_ = mosquitto_new(options_.client_id.empty() ? nullptr : options_.client_id.c_str(), true, this);
  if (!client_) throw std::runtime_error("MQTT: cannot create a client (bad client id?)");
  try {
    check(mosquitto_int_option(client_, MOSQ_OPT_PROTOCOL_VERSION, MQTT_PROTOCOL_V311), "protocol version");
    if (!options_.username.empty())
      check(mosquitto_username_pw_set(client_, options_.username.c_str(),
                                      options_.password.empty() ? nullptr : options_.password.c_str()),
            "credentials");
    if (options_.broker.tls) {
      const auto optional = [](const std::string& s) { return s.empty() ? nullptr : s.c_str(); };
      const bool no_ca = options_.ca_file.empty() && options_.ca_dir.empty();
      check(mosquitto_tls_set(client_, optional(options_.ca_file), no_ca ? "/etc/ssl/certs" : optional(options_.ca_dir),
                              optional(options_.cert_file), optional(options_.key_file), nullptr),
            "TLS files");
    }
    if (options_.will)
      check(mosquitto_will_set(client_, options_.will->topic.c_str(), static_cast<int>(options_.will->payload.size()),
                               options_.will->payload.data(), options_.will->qos, options_.will->retain),
            "last will");
    check(mosquitto_reconnect_delay_set(client_, static_cast<unsigned>(options_.reconnect_min.count()),
                                        static_cast<unsigned>(options_.reconnect_max.count()), true),
          "reconnect delay");
  } catch (...) {
    mosquitto_destroy(client_);
    throw;
  }
  mosquitto_connect_callback_set(client_, &Connection::on_connect_callback);
  mosquitto_disconnect_callback_set(client_, &Connection::on_disconnect_callback);
  mosquitto_message_callback_set(client_, &Connection::on_message_callback);
  mosquitto_publish_callback_set(client_, &Connection::on_publish_callback);
  mosquitto_log_callback_set(client_, &Connection::on_log_callback);
}

Connection::~Connection() {
  if (thread_.joinable()) {
    stopping_ = true;
    mosquitto_disconnect(client_);  // a clean disconnect: the broker does not send the will
    changed_.notify_all();
    thread_.join();
  }
  mosquitto_destroy(client_);
}

void Connection::start() {
  mosquitto_threaded_set(client_, true);  // publish() and subscribe() come from other threads
  thread_ = std::thread([this] { run(); });
}

void Connection::run() {
  auto delay = options_.reconnect_min;
  for (bool first = true; !stopping_; first = false) {
    connected_this_attempt_ = false;
    // Asynchronous connects: the TCP connection completes inside mosquitto_loop(), which
    // returns every second, so that stopping never waits for a slow connect.
    errno = 0;
    const int host = first ? mosquitto_connect_async(client_, options_.broker.host.c_str(), options_.broker.port,
                                                     static_cast<int>(options_.keepalive.count()))
                           : mosquitto_reconnect_async(client_);
    int code = host;
    if (code == MOSQ_ERR_SUCCESS) {
      while (!stopping_ && (code = mosquitto_loop(client_, 1000, 1)) == MOSQ_ERR_SUCCESS) {
      }
    }
    const int error_number = errno;
    if (stopping_) break;
    if (connected_this_attempt_) delay = options_.reconnect_min;
    // A broker that refused us (CONNACK) was reported as such by on_connect_callback; the
    // loop's MOSQ_ERR_CONN_REFUSED after it is the same news, not an unreachable broker.
    if (code != MOSQ_ERR_CONN_REFUSED)
      report_failure("cannot reach " + options_.broker.url() + ": " + error_text(code, error_number), false);
    std::unique_lock lock(mutex_);
    changed_.wait_for(lock, delay, [&] { return stopping_.load(); });
    delay = std::min(delay * 2, options_.reconnect_max);
  }
}

void Connection::report_failure(const std::string& why, bool refused) {
  {
    std::lock_guard lock(mutex_);
    last_failure_ = why;
    if (reported_failure_ == why) return;
    reported_failure_ = why;
  }
  handler_.on_disconnected(why, refused);
}

bool Connection::subscribe(const std::string& pattern, int qos) {
  return mosquitto_subscribe(client_, nullptr, pattern.c_str(), qos) == MOSQ_ERR_SUCCESS;
}

bool Connection::publish(const std::string& topic, std::string_view payload, int qos, bool retain, int* message_id) {
  return mosquitto_publish(client_, message_id, topic.c_str(), static_cast<int>(payload.size()), payload.data(), qos,
                           retain) == MOSQ_ERR_SUCCESS;
}

bool Connection::wait_connected(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] { return connected_; });
}

bool Connection::wait_published(int message_id, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] { return acknowledged_.erase(message_id) > 0; });
}

bool Connection::connected() const {
  std::lock_guard lock(mutex_);
  return connected_;
}

std::string Connection::last_failure() const {
  std::lock_guard lock(mutex_);
  return last_failure_;
}

void Connection::on_connect_callback(mosquitto*, void* self, int code) {
  auto& c = *static_cast<Connection*>(self);
  if (code != 0) return c.report_failure(std::string("the broker refused the connection: ") + mosquitto_connack_string(code), true);
  {
    std::lock_guard lock(c.mutex_);
    c.connected_ = true;
    c.connected_this_attempt_ = true;
    c.last_failure_.clear();
    c.reported_failure_.clear();  // a later failure is news again
  }
  c.changed_.notify_all();
  c.handler_.on_connected();
}

void Connection::on_disconnect_callback(mosquitto*, void* self, int code) {
  auto& c = *static_cast<Connection*>(self);
  bool was_connected = false;
  {
    std::lock_guard lock(c.mutex_);
    was_connected = c.connected_;
    c.connected_ = false;
    if (was_connected && code != 0) c.last_failure_ = "connection lost: " + error_text(code);
  }
  c.changed_.notify_all();
  // A disconnect we asked for is no news; a lost connection is reported once.
  if (was_connected && code != 0) c.report_failure(c.last_failure(), false);
}

void Connection::on_message_callback(mosquitto*, void* self, const mosquitto_message* m) {
  auto& c = *static_cast<Connection*>(self);
  Message message{m->topic ? m->topic : "",
                  std::string(static_cast<const char*>(m->payload), static_cast<std::size_t>(std::max(m->payloadlen, 0))),
                  m->qos, m->retain};
  c.handler_.on_message(message);
}

void Connection::on_log_callback(mosquitto*, void* self, int level, const char* text) {
  // Why a TLS handshake failed is only in libmosquitto's log (OpenSSL's reason).
  if (!(level & MOSQ_LOG_ERR) || !text) return;
  auto& c = *static_cast<Connection*>(self);
  if (!c.connected()) c.report_failure(text, false);
}

void Connection::on_publish_callback(mosquitto*, void* self, int message_id) {
  auto& c = *static_cast<Connection*>(self);
  {
    std::lock_guard lock(c.mutex_);
    c.acknowledged_.insert(message_id);
    // Only tools wait for acknowledgements; a server would collect ids forever.
    while (c.acknowledged_.size() > 4096) c.acknowledged_.erase(c.acknowledged_.begin());
  }
  c.changed_.notify_all();
}

}  // namespace avspeech::mqtt
