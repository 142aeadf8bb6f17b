#include "tests/support/mosquitto_broker.hpp"

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <thread>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include "tests/support/server_process.hpp"
#include "tests/support/test_support.hpp"

namespace avspeech::test {
namespace {

bool accepts_connections(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  const bool ok = connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0;
  close(fd);
  return ok;
}

// A CA, and a server and a client certificate it signs, in `dir`.
MosquittoBroker::Tls make_certificates(const std::string& dir) {
  const std::string script =
      "cd '" + dir + "' && "
      "openssl req -x509 -newkey rsa:2048 -nodes -days 2 -subj /CN=avspeech-test-ca -keyout ca.key -out ca.pem && "
      "openssl req -newkey rsa:2048 -nodes -subj /CN=127.0.0.1 -keyout server.key -out server.csr && "
      "printf 'subjectAltName=IP:127.0.0.1' > server.ext && "
      "openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial -days 2 -extfile server.ext "
      "-out server.pem && "
      "openssl req -newkey rsa:2048 -nodes -subj /CN=kiosk -keyout client.key -out client.csr && "
      "openssl x509 -req -in client.csr -CA ca.pem -CAkey ca.key -CAcreateserial -days 2 -out client.pem && "
      "chmod 644 *.key";
  if (run_command("(" + script + ") >/dev/null 2>&1").status != 0) throw std::runtime_error("openssl failed");
  return {dir + "/ca.pem", dir + "/client.pem", dir + "/client.key"};
}

// Started as root, mosquitto drops to its own user, which must read its files.
void make_readable_by_all(const std::string& path) {
  using std::filesystem::perms;
  std::filesystem::permissions(path, perms::owner_read | perms::owner_write | perms::group_read | perms::others_read);
}

}  // namespace

MosquittoBroker::MosquittoBroker(bool tls, const std::function<void(std::ostream& conf)>& access) {
  if (run_command("command -v mosquitto >/dev/null 2>&1 || test -x /usr/sbin/mosquitto").status != 0)
    skip_test("mosquitto is not installed (deploy/install-deps.sh installs it)");
  char pattern[] = "/tmp/avspeech-broker-XXXXXX";
  if (!mkdtemp(pattern)) throw std::runtime_error("mkdtemp failed");
  dir_ = pattern;
  std::filesystem::permissions(dir_, std::filesystem::perms::owner_all | std::filesystem::perms::group_read |
                                         std::filesystem::perms::group_exec | std::filesystem::perms::others_read |
                                         std::filesystem::perms::others_exec);
  port_ = free_port();
  std::ofstream conf(dir_ + "/mosquitto.conf");
  conf << "listener " << port_ << " 127.0.0.1\npersistence false\nlog_dest stderr\n";
  if (tls) {
    tls_ = make_certificates(dir_);
    conf << "cafile " << dir_ << "/ca.pem\ncertfile " << dir_ << "/server.pem\nkeyfile " << dir_
         << "/server.key\nrequire_certificate true\n";
  }
  access(conf);
  conf.close();
  start();
}

MosquittoBroker::MosquittoBroker(const User* user, bool tls)
    : MosquittoBroker(tls, [&](std::ostream& conf) {
        if (!user) {
          conf << "allow_anonymous true\n";
          return;
        }
        const std::string passwords = dir_ + "/passwords";
        std::ofstream(passwords).close();
        if (run_command("mosquitto_passwd -b " + passwords + " '" + user->name + "' '" + user->password + "' 2>&1")
                .status != 0)
          throw std::runtime_error("mosquitto_passwd failed");
        make_readable_by_all(passwords);
        conf << "allow_anonymous false\npassword_file " << passwords << "\n";
      }) {}

MosquittoBroker::MosquittoBroker(const Access& access)
    : MosquittoBroker(false, [&](std::ostream& conf) {
        const std::string passwords = dir_ + "/passwords", acl = dir_ + "/acl";
        std::filesystem::copy_file(access.password_file, passwords);
        std::filesystem::copy_file(access.acl_file, acl);
        make_readable_by_all(passwords);
        make_readable_by_all(acl);
        conf << "allow_anonymous false\npassword_file " << passwords << "\nacl_file " << acl << "\n";
      }) {}

MosquittoBroker::~MosquittoBroker() {
  stop();
  std::error_code ignored;
  std::filesystem::remove_all(dir_, ignored);
}

void MosquittoBroker::start() {
  pid_ = fork();
  if (pid_ == 0) {
    std::freopen((dir_ + "/log").c_str(), "a", stderr);
    const char* binary = std::filesystem::exists("/usr/sbin/mosquitto") ? "/usr/sbin/mosquitto" : "mosquitto";
    execlp(binary, binary, "-c", (dir_ + "/mosquitto.conf").c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  if (!wait_until([&] { return accepts_connections(port_); }, std::chrono::seconds(10)))
    throw std::runtime_error("mosquitto did not start on port " + std::to_string(port_));
}

void MosquittoBroker::stop() {
  if (pid_ <= 0) return;
  kill(pid_, SIGKILL);
  waitpid(pid_, nullptr, 0);
  pid_ = -1;
}

PasswordFile::PasswordFile(const std::vector<MosquittoBroker::User>& users) {
  char pattern[] = "/tmp/avspeech-passwd-XXXXXX";
  if (!mkdtemp(pattern)) throw std::runtime_error("mkdtemp failed");
  dir_ = pattern;
  bool first = true;
  for (const auto& u : users) {  // -c: a new file, for the first user
    if (run_command("mosquitto_passwd " + std::string(first ? "-c " : "") + "-b " + path() + " '" + u.name + "' '" +
                    u.password + "' 2>&1")
            .status != 0)
      throw std::runtime_error("mosquitto_passwd failed for " + u.name);
    first = false;
  }
}

PasswordFile::~PasswordFile() {
  std::error_code ignored;
  std::filesystem::remove_all(dir_, ignored);
}

std::string PasswordFile::secret(const std::string& name, const std::string& password) const {
  const std::string file = dir_ + "/" + name + ".secret";
  std::ofstream(file) << password << "\n";
  return file;
}

std::vector<std::string> kiosk_arguments(const MosquittoBroker& broker, const std::string& kiosk,
                                         std::vector<std::string> groups, std::vector<std::string> extra) {
  std::vector<std::string> args = {"--mqtt-broker", broker.url(), "--mqtt-kiosk", kiosk, "--mqtt-keepalive-s", "5"};
  for (const auto& g : groups) args.insert(args.end(), {"--mqtt-group", g});
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

}  // namespace avspeech::test
