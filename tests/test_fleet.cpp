// Fleet control through a real Mosquitto broker: kiosks (real avspeechd processes on the
// virtual sink) come online, obey their own, their group's and the fleet's command topics,
// ignore others, report events, run a redelivered command once, drop late and bad ones, go
// offline through their last will, refuse bad credentials with a clear log line, come back
// after the broker restarts without replaying stale commands, and start together at a
// scheduled time.
// ctest-labels: fleet
// ctest-link: avspeech_mqtt
#include <catch2/catch.hpp>

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include <google/protobuf/util/time_util.h>

#include "avspeech/v1/fleet.pb.h"
#include "client/net/server_connection.hpp"
#include "common/mqtt/fleet_topics.hpp"
#include "common/mqtt/message_queue.hpp"
#include "common/proto_json.hpp"
#include "tests/support/bounds.hpp"
#include "tests/support/mosquitto_broker.hpp"
#include "tests/support/process_stats.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/test_support.hpp"

using namespace avspeech;
using test::kiosk_arguments;
using test::MosquittoBroker;
using test::PasswordFile;
using test::ServerProcess;
using Clock = std::chrono::steady_clock;

namespace {

// A script's view of the fleet: a connection to the broker that publishes commands and
// watches every status and event.
class Observer {
 public:
  explicit Observer(const MosquittoBroker& broker, std::string username = "", std::string password = "")
      : connection_(library_, options(broker, std::move(username), std::move(password)), queue_) {
    connection_.start();
    REQUIRE(connection_.wait_connected(std::chrono::seconds(5)));
    REQUIRE(connection_.subscribe(topics.all_statuses(), 1));
    REQUIRE(connection_.subscribe(topics.all_events(), 1));
  }

  void command(const std::string& topic, const std::string& json, bool retain = false) {
    int id = 0;
    REQUIRE(connection_.publish(topic, json, 1, retain, &id));
    REQUIRE(connection_.wait_published(id, std::chrono::seconds(5)));
  }

  // Waits for a status of `kiosk` for which `predicate` holds.
  v1::KioskStatus status_where(const std::string& kiosk, const std::function<bool(const v1::KioskStatus&)>& predicate,
                               std::chrono::milliseconds limit = std::chrono::seconds(10)) {
    const auto deadline = Clock::now() + limit;
    for (;;) {
      if (auto it = statuses.find(kiosk); it != statuses.end() && predicate(it->second)) return it->second;
      if (!pump(deadline)) FAIL("no such status from " << kiosk);
    }
  }

  // Waits for an event for which `predicate` holds; every event seen stays in `events`.
  v1::FleetEvent event_where(const std::function<bool(const v1::FleetEvent&)>& predicate,
                             std::chrono::milliseconds limit = std::chrono::seconds(10)) {
    const auto deadline = Clock::now() + limit;
    std::size_t checked = 0;
    for (;;) {
      for (; checked < events.size(); ++checked)
        if (predicate(events[checked])) return events[checked];
      if (!pump(deadline)) FAIL("no such event");
    }
  }

  // Collects whatever arrives during `span`.
  void drain(std::chrono::milliseconds span) {
    const auto deadline = Clock::now() + span;
    while (pump(deadline)) {
    }
  }

  std::vector<v1::FleetEvent> events_of(const std::string& command_id) const {
    std::vector<v1::FleetEvent> out;
    for (const auto& e : events)
      if (e.command_id() == command_id) out.push_back(e);
    return out;
  }

  mqtt::FleetTopics topics;
  std::map<std::string, v1::KioskStatus> statuses;
  std::vector<v1::FleetEvent> events;

 private:
  static mqtt::ConnectionOptions options(const MosquittoBroker& broker, std::string username, std::string password) {
    mqtt::ConnectionOptions o;
    o.broker = mqtt::parse_broker_url(broker.url());
    o.username = std::move(username);
    o.password = std::move(password);
    o.reconnect_min = std::chrono::seconds(1);
    o.reconnect_max = std::chrono::seconds(1);
    return o;
  }

  bool pump(Clock::time_point deadline) {
    const auto m = queue_.next(deadline);
    if (!m) return false;
    if (m->topic.ends_with("/status")) {
      v1::KioskStatus s;
      if (!m->payload.empty() && !parse_json_message(m->payload, s)) statuses[s.kiosk()] = s;
    } else if (m->topic.ends_with("/events")) {
      v1::FleetEvent e;
      REQUIRE_FALSE(parse_json_message(m->payload, e).has_value());
      events.push_back(e);
    }
    return true;
  }

  mqtt::MosquittoLibrary library_;
  mqtt::MessageQueue queue_;
  mqtt::Connection connection_;
};

std::string speak_command(const std::string& id, const std::string& text, const std::string& extra = "") {
  return R"({"id":")" + id + R"(","request":{"speak":{"text":")" + text + R"("}})" + extra + "}";
}

bool online(const v1::KioskStatus& s) { return s.online(); }

bool is_kind(const v1::FleetEvent& e, v1::UtteranceEvent::Kind kind) {
  return e.has_utterance_event() && e.utterance_event().kind() == kind;
}

// A broker, the kiosk "hall" on it (online) and an observer, with the kiosk's own command
// topic: what most tests start from.
struct HallKiosk {
  MosquittoBroker broker;
  ServerProcess kiosk{kiosk_arguments(broker, "hall")};
  Observer fleet{broker};
  std::string topic = fleet.topics.kiosk_command("hall");
  HallKiosk() { fleet.status_where("hall", online); }
};

}  // namespace

TEST_CASE("a kiosk comes online, obeys its own, its group's and the fleet's topics, ignores others, reports events") {
  MosquittoBroker broker;
  ServerProcess kiosk(kiosk_arguments(broker, "hall", {"lobby"}));
  Observer fleet(broker);
  const v1::KioskStatus status = fleet.status_where("hall", online);
  CHECK(status.version() == "0.1.0");
  CHECK(status.groups(0) == "lobby");
  CHECK(status.status().audio_output().find("virtual") != std::string::npos);

  const auto& t = fleet.topics;
  fleet.command(t.kiosk_command("hall"), speak_command("own", "One."));
  fleet.command(t.group_command("lobby"), speak_command("group", "Two."));
  fleet.command(t.fleet_command(), speak_command("all", "Three."));
  fleet.command(t.kiosk_command("other"), speak_command("not-mine", "No."));
  fleet.command(t.group_command("cellar"), speak_command("not-my-group", "No."));
  for (const char* id : {"own", "group", "all"}) {
    INFO(id);
    const auto accepted = fleet.event_where([&](const v1::FleetEvent& x) { return x.command_id() == id && x.has_result(); });
    CHECK(accepted.kiosk() == "hall");
    const UtteranceId utterance = accepted.result().speak().utterance();
    CHECK(utterance > 0);
    fleet.event_where([&](const v1::FleetEvent& x) {
      return x.command_id() == id && is_kind(x, v1::UtteranceEvent::STARTED) && x.utterance_event().utterance() == utterance;
    });
    fleet.event_where([&](const v1::FleetEvent& x) { return x.command_id() == id && is_kind(x, v1::UtteranceEvent::FINISHED); });
  }
  fleet.drain(std::chrono::milliseconds(300));
  CHECK(fleet.events_of("not-mine").empty());
  CHECK(fleet.events_of("not-my-group").empty());
  // The status follows what the kiosk does: it ends idle.
  fleet.status_where("hall", [](const v1::KioskStatus& x) { return x.status().state() == v1::PLAYBACK_STOPPED; });
}

TEST_CASE("a redelivered command runs once; late, bad, retained and empty commands get an error event and nothing else") {
  HallKiosk hall;
  Observer& fleet = hall.fleet;  // (not a structured binding: clang 14 cannot capture one)
  const std::string& topic = hall.topic;

  SECTION("the same id twice: one utterance") {
    fleet.command(topic, speak_command("twice", "Only once."));
    fleet.command(topic, speak_command("twice", "Only once."));
    fleet.event_where([](const v1::FleetEvent& x) { return x.command_id() == "twice" && is_kind(x, v1::UtteranceEvent::FINISHED); });
    fleet.drain(std::chrono::milliseconds(500));
    int results = 0;
    for (const auto& e : fleet.events_of("twice")) results += e.has_result();
    CHECK(results == 1);
  }
  SECTION("notAfter in the past: dropped with an error") {
    fleet.command(topic, speak_command("late", "Too late.", R"(,"notAfter":"2020-01-01T00:00:00Z")"));
    const auto e = fleet.event_where([](const v1::FleetEvent& x) { return x.command_id() == "late"; });
    REQUIRE(e.has_error());
    CHECK(e.error().message().find("notAfter") != std::string::npos);
    fleet.drain(std::chrono::milliseconds(500));
    CHECK(fleet.events_of("late").size() == 1);
  }
  SECTION("bad JSON: an error event, the kiosk carries on") {
    fleet.command(topic, R"({"id":"bad","request":{"speek":{}}})");
    fleet.command(topic, "not json at all");
    const auto e = fleet.event_where([](const v1::FleetEvent& x) { return x.has_error(); });
    CHECK(e.error().code() == v1::ERROR_BAD_MESSAGE);
    fleet.event_where([&](const v1::FleetEvent& x) { return x.has_error() && &x != &fleet.events.front(); });
    fleet.command(topic, speak_command("after", "Still here."));
    fleet.event_where([](const v1::FleetEvent& x) { return x.command_id() == "after" && x.has_result(); });
  }
  SECTION("a command without a request") {
    fleet.command(topic, R"({"id":"empty"})");
    const auto e = fleet.event_where([](const v1::FleetEvent& x) { return x.command_id() == "empty"; });
    CHECK(e.has_error());
  }
  SECTION("the service's own refusals come back with the command's id") {
    fleet.command(topic, R"({"id":"novoice","request":{"speak":{"text":"x","voice":"no-such-voice"}}})");
    const auto e = fleet.event_where([](const v1::FleetEvent& x) { return x.command_id() == "novoice"; });
    REQUIRE(e.has_error());
    CHECK(e.error().code() == v1::ERROR_INVALID_ARGUMENT);
  }
}

TEST_CASE("a retained command is not run when a kiosk subscribes: it would run again at every reconnect") {
  MosquittoBroker broker;
  Observer fleet(broker);
  fleet.command(fleet.topics.kiosk_command("hall"), speak_command("kept", "Stale."), true);
  ServerProcess kiosk(kiosk_arguments(broker, "hall"));
  const auto e = fleet.event_where([](const v1::FleetEvent& x) { return x.has_error(); });
  CHECK(e.error().message().find("retained") != std::string::npos);
  fleet.drain(std::chrono::milliseconds(300));
  CHECK(fleet.events_of("kept").empty());
}

TEST_CASE("a kiosk that vanishes goes offline through its last will; one that stops says so itself") {
  MosquittoBroker broker;
  Observer fleet(broker);
  SECTION("killed") {
    ServerProcess kiosk(kiosk_arguments(broker, "hall", {"lobby", "east"}));
    fleet.status_where("hall", online);
    const pid_t pid = kiosk.pid();
    kill(pid, SIGKILL);
    // The broker notices at 1.5 times the 5 s keepalive at the latest (sooner: the socket closes).
    const auto s = fleet.status_where("hall", [](const v1::KioskStatus& x) { return !x.online(); }, std::chrono::seconds(15));
    CHECK(s.kiosk() == "hall");
    // The last will says which groups lost a kiosk.
    REQUIRE(s.groups_size() == 2);
    CHECK(s.groups(0) == "lobby");
    CHECK(s.groups(1) == "east");
    // The shell's view of it says so in as many words.
    const auto shown = test::run_command(std::string(AVSPEECH_CLI) + " fleet --broker " + broker.url() +
                                         " --timeout-ms 5000 status 2>&1");
    INFO(shown.out);
    CHECK(shown.status == 0);
    CHECK(shown.out.find("\"kiosk\":\"hall\"") != std::string::npos);
    CHECK(shown.out.find("\"online\":false") != std::string::npos);
    CHECK(shown.out.find("\"groups\":[\"lobby\",\"east\"]") != std::string::npos);
  }
  SECTION("stopped") {
    ServerProcess kiosk(kiosk_arguments(broker, "hall"));
    fleet.status_where("hall", online);
    CHECK(kiosk.terminate() == 0);
    fleet.status_where("hall", [](const v1::KioskStatus& x) { return !x.online(); }, std::chrono::seconds(5));
  }
}

TEST_CASE("bad credentials: the kiosk says so in its log and keeps serving its own clients") {
  const MosquittoBroker::User user{"kiosk", "right"};
  MosquittoBroker broker(&user);
  const std::string secret = "/tmp/avspeech-fleet-secret-" + std::to_string(getpid());
  std::ofstream(secret) << "wrong\n";
  ServerProcess kiosk(kiosk_arguments(broker, "hall", {}, {"--mqtt-username", "kiosk", "--mqtt-password-file", secret}));
  CHECK(test::wait_until([&] { return kiosk.log().find("refused") != std::string::npos; }, std::chrono::seconds(10)));
  const std::string log = kiosk.log();
  CHECK(log.find("not authorised") != std::string::npos);
  CHECK(log.find("wrong") == std::string::npos);  // the password never reaches the log
  ServerConnection control(kiosk.address(), {});
  CHECK(control.welcome().server_name() == "avspeechd");
  std::remove(secret.c_str());

  SECTION("the right password works") {
    std::ofstream(secret) << "right\n";
    ServerProcess good(kiosk_arguments(broker, "good", {}, {"--mqtt-username", "kiosk", "--mqtt-password-file", secret}));
    Observer fleet(broker, "kiosk", "right");
    fleet.status_where("good", online);
    std::remove(secret.c_str());
  }
}

TEST_CASE("TLS: a kiosk with the broker's CA and its client certificate joins over mqtts; without the certificate it cannot") {
  MosquittoBroker broker(nullptr, true);
  const auto& tls = *broker.tls();
  ServerProcess kiosk(kiosk_arguments(broker, "secure", {}, {"--mqtt-ca-file", tls.ca_file, "--mqtt-cert-file",
                                                            tls.client_cert_file, "--mqtt-key-file", tls.client_key_file}));
  ServerProcess refused(kiosk_arguments(broker, "plain", {}, {"--mqtt-ca-file", tls.ca_file}));
  CHECK(test::wait_until([&] { return kiosk.log().find("fleet: connected") != std::string::npos; }, std::chrono::seconds(10)));
  CHECK(test::wait_until([&] { return refused.log().find("fleet: ") != std::string::npos &&
                                      refused.log().find("reconnecting") != std::string::npos; },
                         std::chrono::seconds(10)));
  CHECK(refused.log().find("fleet: connected") == std::string::npos);
}

TEST_CASE("the password is refused on the command line") {
  const auto r = test::run_command(std::string(AVSPEECH_DAEMON) + " --mqtt-broker mqtt://127.0.0.1:1 --mqtt-password x 2>&1");
  CHECK(r.status == 2);
  CHECK(r.out.find("never on the command line") != std::string::npos);
}

TEST_CASE("after a broker restart the kiosk comes back without running commands it missed") {
  MosquittoBroker broker;
  ServerProcess kiosk(kiosk_arguments(broker, "hall"));
  {
    Observer fleet(broker);
    fleet.status_where("hall", online);
  }
  broker.restart();
  // Published while the kiosk is not yet back: with a clean session nobody keeps it for it.
  {
    mqtt::MosquittoLibrary library;
    mqtt::MessageQueue ignored;
    mqtt::ConnectionOptions o;
    o.broker = mqtt::parse_broker_url(broker.url());
    mqtt::Connection early(library, o, ignored);
    early.start();
    REQUIRE(early.wait_connected(std::chrono::seconds(5)));
    int id = 0;
    REQUIRE(early.publish(mqtt::FleetTopics().kiosk_command("hall"), speak_command("missed", "Stale."), 1, false, &id));
    REQUIRE(early.wait_published(id, std::chrono::seconds(5)));
  }
  Observer fleet(broker);
  fleet.status_where("hall", online, std::chrono::seconds(40));  // reconnect backoff: 1 s, 2 s, 4 s ...
  fleet.command(fleet.topics.kiosk_command("hall"), speak_command("fresh", "Back again."));
  fleet.event_where([](const v1::FleetEvent& x) { return x.command_id() == "fresh" && x.has_result(); });
  fleet.drain(std::chrono::milliseconds(300));
  CHECK(fleet.events_of("missed").empty());
  CHECK(kiosk.log().find("missed") == std::string::npos);
}

TEST_CASE("startAt: kiosks start at the wall-clock time asked for, together") {
  MosquittoBroker broker;
  ServerProcess a(kiosk_arguments(broker, "a", {"lobby"}));
  ServerProcess b(kiosk_arguments(broker, "b", {"lobby"}));
  Observer fleet(broker);
  fleet.status_where("a", online);
  fleet.status_where("b", online);
  const auto wall_start = std::chrono::system_clock::now() + std::chrono::milliseconds(800);
  const ServerTime expected = server_now() + std::chrono::milliseconds(800);  // the same instant, steady clock
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(wall_start.time_since_epoch()).count();
  const std::string stamp = google::protobuf::util::TimeUtil::ToString(google::protobuf::util::TimeUtil::NanosecondsToTimestamp(ns));
  fleet.command(fleet.topics.group_command("lobby"), speak_command("together", "Together.", R"(,"startAt":")" + stamp + "\""));
  std::map<std::string, std::int64_t> started;
  for (int i = 0; i < 2; ++i) {
    const auto e = fleet.event_where([&](const v1::FleetEvent& x) {
      return x.command_id() == "together" && is_kind(x, v1::UtteranceEvent::STARTED) && !started.count(x.kiosk());
    });
    started[e.kiosk()] = e.utterance_event().server_time_ns();
  }
  // Both machines' steady clock is this one's: their STARTED times compare directly.
  INFO("a " << (started["a"] - to_ns(expected)) / 1000 << " us, b " << (started["b"] - to_ns(expected)) / 1000 << " us");
  CHECK(test::below("fleet: |start a - start b|, one startAt", std::llabs(started["a"] - started["b"]) / 1e6, 1.0, "ms"));
  CHECK(test::below("fleet: |start a - startAt|", std::llabs(started["a"] - to_ns(expected)) / 1e6, 2.0, "ms"));

  SECTION("a start time already past is refused") {
    fleet.command(fleet.topics.kiosk_command("a"),
                  speak_command("past", "Late.", R"(,"startAt":"2020-01-01T00:00:00Z")"));
    const auto e = fleet.event_where([](const v1::FleetEvent& x) { return x.command_id() == "past"; });
    REQUIRE(e.has_error());
    CHECK(e.error().message().find("passed") != std::string::npos);
  }
}

TEST_CASE("a stream through the fleet topic: opened, fed and closed by three commands, one utterance") {
  MosquittoBroker broker;
  ServerProcess kiosk(kiosk_arguments(broker, "hall", {}));
  Observer fleet(broker);
  fleet.status_where("hall", online);
  const std::string topic = fleet.topics.fleet_command();
  fleet.command(topic, R"({"id":"open","request":{"openStream":{"text":"Welcome, everyone. "}}})");
  const auto opened = fleet.event_where([](const v1::FleetEvent& x) { return x.command_id() == "open" && x.has_result(); });
  const UtteranceId utterance = opened.result().stream().utterance();
  REQUIRE(utterance > 0);
  // No stream named: each kiosk's newest open stream of the fleet.
  fleet.command(topic, R"({"id":"more","request":{"appendStream":{"text":"The tour "}}})");
  fleet.command(topic, R"({"id":"end","request":{"closeStream":{"text":"starts now."}}})");
  CHECK(fleet.event_where([](const v1::FleetEvent& x) { return x.command_id() == "end" && x.has_result(); })
            .result()
            .appended()
            .closed());
  fleet.event_where([&](const v1::FleetEvent& x) {
    return x.command_id() == "open" && is_kind(x, v1::UtteranceEvent::FINISHED) && x.utterance_event().utterance() == utterance;
  });
  CHECK(std::count_if(fleet.events.begin(), fleet.events.end(),
                      [](const v1::FleetEvent& x) { return is_kind(x, v1::UtteranceEvent::STARTED); }) == 1);
}

TEST_CASE("times at the ends of a Timestamp's range: no overflow, each refused or run as its time says") {
  HallKiosk hall;
  ServerProcess& kiosk = hall.kiosk;
  Observer& fleet = hall.fleet;
  const std::string& topic = hall.topic;
  // Publishes a command whose `field` is `when` and returns the first event naming it.
  int sent = 0;
  const auto answer_with = [&](const std::string& field, const std::string& when, const std::string& request) {
    INFO(field << " " << when);
    const std::string id = field + "-" + when + "-" + std::to_string(++sent);
    fleet.command(topic, R"({"id":")" + id + R"(","request":)" + request + R"(,")" + field + R"(":")" + when + "\"}");
    return fleet.event_where([&](const v1::FleetEvent& x) { return x.command_id() == id; });
  };
  const std::string speak = R"({"speak":{"text":"On time."}})";
  // 2262-04-12 is the first day a signed 64-bit nanosecond count since 1970 cannot hold.
  SECTION("notAfter far ahead: the command runs") {
    for (const char* when : {"2262-04-12T00:00:00Z", "2262-04-11T23:47:16.854775808Z", "9999-12-31T23:59:59.999999999Z"})
      CHECK(answer_with("notAfter", when, speak).has_result());
  }
  SECTION("notAfter long past: dropped") {
    for (const char* when : {"1600-01-01T00:00:00Z", "1677-09-21T00:12:43.145224191Z", "0001-01-01T00:00:00Z"}) {
      const auto e = answer_with("notAfter", when, speak);
      REQUIRE(e.has_error());
      CHECK(e.error().message().find("notAfter") != std::string::npos);
    }
  }
  SECTION("startAt far ahead is more than an hour ahead, long past has passed") {
    const std::pair<const char*, const char*> cases[] = {{"9999-12-31T23:59:59Z", "more than an hour ahead"},
                                                         {"2262-04-12T00:00:00Z", "more than an hour ahead"},
                                                         {"2500-01-01T00:00:00Z", "more than an hour ahead"},
                                                         {"0001-01-01T00:00:00Z", "passed"},
                                                         {"1600-01-01T00:00:00Z", "passed"}};
    for (const auto& [when, reason] : cases) {
      for (const char* request : {R"({"speak":{"text":"Later."}})", R"({"calibrate":{}})"}) {
        const auto e = answer_with("startAt", when, request);
        INFO(when << " " << request);
        REQUIRE(e.has_error());
        CHECK(e.error().code() == v1::ERROR_INVALID_ARGUMENT);
        CHECK(e.error().message().find(reason) != std::string::npos);
      }
    }
  }
  // Whatever came before, the kiosk is still there and obeys.
  fleet.command(topic, speak_command("after", "Still here."));
  fleet.event_where([](const v1::FleetEvent& x) { return x.command_id() == "after" && is_kind(x, v1::UtteranceEvent::FINISHED); });
  CHECK(kiosk.log().find("runtime error") == std::string::npos);  // UBSan's report, in a sanitizer build
}

TEST_CASE("command ids are bounded: a huge id is refused, and huge ids do not pile up in the kiosk's memory") {
  HallKiosk hall;
  ServerProcess& kiosk = hall.kiosk;
  Observer& fleet = hall.fleet;
  const std::string& topic = hall.topic;
  // Sends `count` getStatus commands with distinct 1 MiB ids, then a marker; returns once
  // the marker is answered (commands are handled in order).
  int batch = 0;
  const auto send_huge_ids = [&](int count) {
    ++batch;
    for (int i = 0; i < count; ++i) {
      std::string id(1 << 20, 'x');
      const std::string distinct = std::to_string(batch * 1000 + i) + "-";
      id.replace(0, distinct.size(), distinct);
      fleet.command(topic, R"({"id":")" + id + R"(","request":{"getStatus":{}}})");
    }
    const std::string marker = "marker-" + std::to_string(batch);
    fleet.command(topic, R"({"id":")" + marker + R"(","request":{"getStatus":{}}})");
    fleet.event_where([&](const v1::FleetEvent& x) { return x.command_id() == marker; }, std::chrono::seconds(60));
  };
  // The allocator's and the buffers' first growth; under AddressSanitizer, also its
  // quarantine of freed memory (256 MiB; each command frees a few MiB of copies), which
  // must be full before growth means anything.
  send_huge_ids(80);
  const std::int64_t base = test::resident_kib(kiosk.pid());
  send_huge_ids(40);
  const std::int64_t after_40 = test::resident_kib(kiosk.pid()) - base;
  send_huge_ids(40);
  const std::int64_t after_80 = test::resident_kib(kiosk.pid()) - base;
  INFO("kiosk RSS growth: " << after_40 << " KiB after 40 ids of 1 MiB, " << after_80 << " KiB after 80");
  // Kept, each id would cost at least 1 MiB (it cost 2 before the bound): 40 more ids, 40
  // MiB or more. Refused, they leave nothing behind: the second 40 grow it by far less.
  CHECK(test::below("fleet: kiosk growth over 40 more 1 MiB ids", static_cast<double>(after_80 - after_40), 10 * 1024, "KiB"));
  const auto huge = std::find_if(fleet.events.begin(), fleet.events.end(),
                                 [](const v1::FleetEvent& x) { return x.has_error(); });
  REQUIRE(huge != fleet.events.end());
  CHECK(huge->error().code() == v1::ERROR_INVALID_ARGUMENT);
  CHECK(huge->error().message().find("command id of 1048576 bytes") != std::string::npos);
  CHECK(huge->command_id().empty());  // not echoed back, 1 MiB at a time
  CHECK(kiosk.log().find("command id of 1048576 bytes") != std::string::npos);
  // Ids up to the limit still work, and a repeat of one is still recognised.
  const std::string longest(256, 'l');
  fleet.command(topic, R"({"id":")" + longest + R"(","request":{"getStatus":{}}})");
  fleet.command(topic, R"({"id":")" + longest + R"(","request":{"getStatus":{}}})");
  fleet.event_where([&](const v1::FleetEvent& x) { return x.command_id() == longest && x.has_result(); });
  fleet.drain(std::chrono::milliseconds(500));
  CHECK(fleet.events_of(longest).size() == 1);
}

namespace {

bool connects(const MosquittoBroker& broker, const std::string& user, const std::string& password) {
  mqtt::MosquittoLibrary library;
  mqtt::MessageQueue ignored;
  mqtt::ConnectionOptions o;
  o.broker = mqtt::parse_broker_url(broker.url());
  o.username = user;
  o.password = password;
  mqtt::Connection c(library, o, ignored);
  c.start();
  return c.wait_connected(std::chrono::seconds(3));
}

}  // namespace

TEST_CASE("a password-protected broker with the shipped ACL: kiosks and the console work, nobody else commands or spoofs") {
  if (test::run_command("command -v mosquitto_passwd >/dev/null 2>&1").status != 0)
    test::skip_test("mosquitto_passwd is not installed (deploy/install-deps.sh installs mosquitto)");
  const PasswordFile passwords({{"hall", "hall-secret"}, {"cellar", "cellar-secret"}, {"console", "console-secret"}});
  const std::string acl = std::string(AVSPEECH_SOURCE_DIR) + "/deploy/mosquitto/avspeech-fleet.acl";
  MosquittoBroker broker(MosquittoBroker::Access{passwords.path(), acl});
  ServerProcess hall(kiosk_arguments(broker, "hall", {"lobby"},
                                     {"--mqtt-username", "hall", "--mqtt-password-file", passwords.secret("hall", "hall-secret")}));
  Observer console(broker, "console", "console-secret");
  console.status_where("hall", online);
  const auto& t = console.topics;

  // The console commands the kiosk, on each of the three command topics.
  console.command(t.kiosk_command("hall"), speak_command("own", "One."));
  console.command(t.group_command("lobby"), speak_command("group", "Two."));
  console.command(t.fleet_command(), speak_command("all", "Three."));
  for (const char* id : {"own", "group", "all"}) {
    INFO(id);
    console.event_where([&](const v1::FleetEvent& x) { return x.command_id() == id && is_kind(x, v1::UtteranceEvent::FINISHED); });
  }

  SECTION("avspeech fleet, with its user and password file") {
    const std::string cli = std::string(AVSPEECH_CLI) + " fleet --broker " + broker.url() +
                            " --username console --timeout-ms 10000 --kiosk hall ";
    const auto ok = test::run_command(cli + "--password-file " + passwords.secret("console", "console-secret") +
                                      " say 'From the shell.' 2>&1");
    INFO(ok.out);
    CHECK(ok.status == 0);
    CHECK(ok.out.find("\"result\"") != std::string::npos);
    const auto wrong = test::run_command(cli + "--password-file " + passwords.secret("wrong", "guess") + " say 'No.' 2>&1");
    INFO(wrong.out);
    CHECK(wrong.status != 0);
    CHECK(wrong.out.find("not authorised") != std::string::npos);
  }
  SECTION("without the right credentials nobody gets in") {
    CHECK_FALSE(connects(broker, "", ""));                 // anonymous
    CHECK_FALSE(connects(broker, "console", "guess"));     // a wrong password
    CHECK_FALSE(connects(broker, "stranger", "whatever"));  // no such user
  }
  SECTION("another kiosk can neither command this one nor speak for it") {
    Observer cellar(broker, "cellar", "cellar-secret");  // a real user, but a kiosk's rights only
    cellar.command(t.kiosk_command("hall"), speak_command("from-cellar", "Intruder."));
    cellar.command(t.fleet_command(), speak_command("cellar-to-all", "Intruder."));
    v1::KioskStatus fake;
    fake.set_kiosk("hall");
    fake.set_online(false);
    fake.set_version("spoofed");
    cellar.command(t.status("hall"), to_json_text(fake, true), true);
    v1::FleetEvent forged;
    forged.set_kiosk("hall");
    forged.set_command_id("forged");
    forged.mutable_error()->set_message("spoofed");
    cellar.command(t.events("hall"), to_json_text(forged));
    // The broker acknowledges and drops them (MQTT 3.1.1 has no refusal to say).
    console.command(t.kiosk_command("hall"), speak_command("after", "Still mine."));
    console.event_where([](const v1::FleetEvent& x) { return x.command_id() == "after" && x.has_result(); });
    console.drain(std::chrono::milliseconds(500));
    CHECK(console.events_of("from-cellar").empty());
    CHECK(console.events_of("cellar-to-all").empty());
    CHECK(console.events_of("forged").empty());
    CHECK(console.statuses["hall"].version() == "0.1.0");
    CHECK(console.statuses["hall"].online());
    CHECK(hall.log().find("from-cellar") == std::string::npos);
  }
}
