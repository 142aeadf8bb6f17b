#pragma once
// A real Mosquitto broker for a test: on a free loopback port, anonymous or with one user,
// killed when the guard goes away. restart() brings it back on the same port.
#include <optional>
#include <string>
#include <vector>

#include <sys/types.h>

namespace avspeech::test {

class MosquittoBroker {
 public:
  struct User {
    std::string name, password;
  };
  // TLS: a test CA, a server certificate for 127.0.0.1 and a client certificate, made with
  // openssl; the broker then listens for mqtts:// only and wants the client certificate.
  struct Tls {
    std::string ca_file, client_cert_file, client_key_file;
  };
  // Skips the test (exit 4) when mosquitto is not installed.
  explicit MosquittoBroker(const User* user = nullptr, bool tls = false);
  ~MosquittoBroker();
  MosquittoBroker(const MosquittoBroker&) = delete;
  MosquittoBroker& operator=(const MosquittoBroker&) = delete;

  int port() const { return port_; }
  std::string url() const { return (tls_ ? "mqtts://127.0.0.1:" : "mqtt://127.0.0.1:") + std::to_string(port_); }
  const std::optional<Tls>& tls() const { return tls_; }
  void stop();   // SIGKILL: the broker vanishes, as a crashed one would
  void start();  // on the same port
  void restart() { stop(); start(); }

 private:
  std::string dir_;
  int port_ = 0;
  pid_t pid_ = -1;
  std::optional<Tls> tls_;
};

// avspeechd's options for a kiosk of `broker`'s fleet named `kiosk`, in `groups`.
std::vector<std::string> kiosk_arguments(const MosquittoBroker& broker, const std::string& kiosk,
                                         std::vector<std::string> groups = {}, std::vector<std::string> extra = {});

}  // namespace avspeech::test
