// Remote displays as docs/kiosk.md sets them up: a server listening on this machine's own
// network address (not loopback) with a token it asks of displays too; a display with the
// token follows the speech, one with a wrong token is refused; and a display finds the
// server again by itself after the server restarts.
// ctest-labels: display;network
#include <catch2/catch.hpp>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <functional>
#include <optional>
#include <sstream>
#include <thread>

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netinet/in.h>
#include <sys/wait.h>
#include <unistd.h>

#include "tests/support/server_process.hpp"
#include "tests/support/test_support.hpp"

using namespace std::chrono_literals;

using avspeech::test::wait_until;

namespace {

// The first IPv4 address of an interface that is up and is not loopback.
std::optional<std::string> own_network_address() {
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return std::nullopt;
  std::optional<std::string> found;
  for (const ifaddrs* i = list; i && !found; i = i->ifa_next) {
    if (!i->ifa_addr || i->ifa_addr->sa_family != AF_INET) continue;
    if (!(i->ifa_flags & IFF_UP) || (i->ifa_flags & IFF_LOOPBACK)) continue;
    char text[INET_ADDRSTRLEN] = {};
    inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in*>(i->ifa_addr)->sin_addr, text, sizeof text);
    found = text;
  }
  freeifaddrs(list);
  return found;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::size_t count(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (auto at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) ++n;
  return n;
}

// A headless avspeech-display with its own frame log and stderr, stopped when it goes away.
class DisplayProcess {
 public:
  DisplayProcess(const std::string& server, const std::string& token, const std::string& name)
      : frame_log_("/tmp/avspeech-remote-" + name + "-" + std::to_string(getpid()) + ".jsonl"),
        log_("/tmp/avspeech-remote-" + name + "-" + std::to_string(getpid()) + ".log") {
    pid_ = fork();
    if (pid_ == 0) {
      std::freopen(log_.c_str(), "w", stderr);
      const std::string display = AVSPEECH_DISPLAY;
      execl(display.c_str(), display.c_str(), "--server", server.c_str(), "--token", token.c_str(), "--name",
            name.c_str(), "--headless", "--width", "160", "--height", "120", "--fps", "30", "--duration", "60",
            "--frame-log", frame_log_.c_str(), "--log-level", "info", static_cast<char*>(nullptr));
      _exit(127);
    }
  }
  ~DisplayProcess() {
    kill(pid_, SIGTERM);
    waitpid(pid_, nullptr, 0);
    std::remove(frame_log_.c_str());
    std::remove(log_.c_str());
  }
  DisplayProcess(const DisplayProcess&) = delete;
  DisplayProcess& operator=(const DisplayProcess&) = delete;

  std::string log() const { return read_file(log_); }
  std::string frames() const { return read_file(frame_log_); }

 private:
  pid_t pid_ = -1;
  std::string frame_log_, log_;
};

// Frames of the log, from byte `from` on, that show speech with an open mouth.
int speaking_frames(const std::string& frames, std::size_t from) {
  std::istringstream in(frames.substr(std::min(from, frames.size())));
  int n = 0;
  for (std::string line; std::getline(in, line);)
    if (line.find("\"state\":\"playing\"") != std::string::npos && line.find("\"viseme\":\"sil\"") == std::string::npos)
      ++n;
  return n;
}

int say(const std::string& address, const std::string& text) {
  return avspeech::test::run_command(std::string(AVSPEECH_CLI) + " say '" + text + "' --server " + address +
                                     " --token sesame --wait >/dev/null")
      .status;
}

}  // namespace

TEST_CASE("a display on another machine: the token, refusal of a wrong one, reconnection after a restart") {
  const auto ip = own_network_address();
  if (!ip) avspeech::test::skip_test("this machine has no network address other than loopback");
  const std::vector<std::string> strict = {"--token", "sesame", "--displays-without-token", "false"};
  auto with_listen = [&](const std::string& listen) {
    auto arguments = strict;
    arguments.insert(arguments.end(), {"--listen", listen});
    return arguments;
  };
  auto server = std::make_unique<avspeech::test::ServerProcess>(with_listen(*ip + ":0"));
  const std::string address = *ip + ":" + std::to_string(server->port());
  INFO("server on " << address);

  DisplayProcess good(address, "sesame", "good");
  DisplayProcess wrong(address, "not-sesame", "wrong");
  REQUIRE(wait_until([&] { return count(good.log(), "connected to") == 1; }, 10s));
  CHECK(wait_until([&] { return wrong.log().find("wrong access token") != std::string::npos; }, 10s));

  REQUIRE(say(address, "A remote display follows this sentence.") == 0);
  CHECK(wait_until([&] { return speaking_frames(good.frames(), 0) > 10; }, 5s));
  CHECK(speaking_frames(wrong.frames(), 0) == 0);
  CHECK(wrong.log().find("connected to") == std::string::npos);

  // The server goes away and comes back on the same address; the display is not restarted.
  server->terminate();
  REQUIRE(wait_until([&] { return good.log().find("connection lost") != std::string::npos; }, 5s));
  const std::size_t before_restart = good.frames().size();
  server = std::make_unique<avspeech::test::ServerProcess>(with_listen(address));
  REQUIRE(wait_until([&] { return count(good.log(), "connected to") == 2; }, 15s));
  REQUIRE(say(address, "And this one after the restart.") == 0);
  CHECK(wait_until([&] { return speaking_frames(good.frames(), before_restart) > 10; }, 5s));
  std::printf("remote display on %s: %d speaking frames before the restart, %d after\n", address.c_str(),
              speaking_frames(good.frames().substr(0, before_restart), 0), speaking_frames(good.frames(), before_restart));
}
