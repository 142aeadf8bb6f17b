#pragma once
// A real Mosquitto broker for a test: on a free loopback port, anonymous, with one user, or
// with a password file and an ACL file of the test's own; killed when the guard goes away.
// restart() brings it back on the same port.
#include <functional>
#include <optional>
#include <ostream>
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
  // Mosquitto's own files: a password file (made with mosquitto_passwd) and an ACL file,
  // copied into the broker's directory. Anonymous clients are refused.
  struct Access {
    std::string password_file, acl_file;
  };
  // Skips the test (exit 4) when mosquitto is not installed.
  explicit MosquittoBroker(const User* user = nullptr, bool tls = false);
  explicit MosquittoBroker(const Access& access);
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
  MosquittoBroker(bool tls, const std::function<void(std::ostream& conf)>& access);
  std::string dir_;
  int port_ = 0;
  pid_t pid_ = -1;
  std::optional<Tls> tls_;
};

// A password file made as docs/fleet.md says, with mosquitto_passwd, in a directory of its
// own (removed with it), for MosquittoBroker::Access. Throws std::runtime_error when
// mosquitto_passwd fails.
class PasswordFile {
 public:
  explicit PasswordFile(const std::vector<MosquittoBroker::User>& users);
  ~PasswordFile();
  PasswordFile(const PasswordFile&) = delete;
  PasswordFile& operator=(const PasswordFile&) = delete;
  std::string path() const { return dir_ + "/passwd"; }
  // A file holding one password, as mqtt-password-file and avspeech fleet --password-file read it.
  std::string secret(const std::string& name, const std::string& password) const;

 private:
  std::string dir_;
};

// avspeechd's options for a kiosk of `broker`'s fleet named `kiosk`, in `groups`.
std::vector<std::string> kiosk_arguments(const MosquittoBroker& broker, const std::string& kiosk,
                                         std::vector<std::string> groups = {}, std::vector<std::string> extra = {});

}  // namespace avspeech::test
