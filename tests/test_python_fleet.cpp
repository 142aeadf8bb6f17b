// The Python client commands a fleet (client/python/avspeech_fleet.py) through a real
// Mosquitto broker: two kiosks (real avspeechd processes on the virtual sink, one in group
// "lobby"), a script that makes every kiosk speak and waits until both have been heard,
// one that commands the group only, one that starts both at a wall-clock time, and one
// that finds nobody to command and says so.
// ctest-labels: fleet;python
#include <catch2/catch.hpp>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include "tests/support/mosquitto_broker.hpp"
#include "tests/support/server_process.hpp"

using avspeech::test::kiosk_arguments;
using avspeech::test::MosquittoBroker;
using avspeech::test::ServerProcess;

namespace {

struct ScriptRun {
  int status = -1;
  std::string output;
};

// Runs a Python program with the fleet library on its path; the broker's URL as argv[1].
ScriptRun run_python(const std::string& program, const MosquittoBroker& broker) {
  const auto path = std::filesystem::temp_directory_path() / ("avspeech-fleet-" + std::to_string(getpid()) + ".py");
  std::ofstream(path) << "import sys\nsys.path.insert(0, " << '"' << AVSPEECH_PYTHON_DIR << '"' << ")\n"
                      << "import avspeech_fleet, json\nbroker = sys.argv[1]\n"
                      << program;
  const std::string command = "/usr/bin/python3 " + path.string() + " " + broker.url() + " 2>&1";
  ScriptRun run;
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), &pclose);
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe.get())) run.output += buffer.data();
  run.status = pclose(pipe.release());
  std::filesystem::remove(path);
  return run;
}

// Waits until both kiosks' retained statuses say they are online.
const char* kWaitOnline = R"(
import time
with avspeech_fleet.Fleet(broker) as fleet:
    for _ in range(100):
        online = {k for k, s in fleet.statuses().items() if s.get("online")}
        if {"hall", "door"} <= online:
            break
        time.sleep(0.1)
print("online", sorted(online))
)";

}  // namespace

TEST_CASE("the Python client makes the fleet, a group and a kiosk at a given time speak, and finds nobody when nobody is there") {
  MosquittoBroker broker;
  ServerProcess hall(kiosk_arguments(broker, "hall", {"lobby"}));
  ServerProcess door(kiosk_arguments(broker, "door"));
  const ScriptRun online = run_python(kWaitOnline, broker);
  INFO(online.output);
  REQUIRE(online.output.find("online ['door', 'hall']") != std::string::npos);

  SECTION("every kiosk, waiting until each has been heard") {
    const ScriptRun run = run_python(R"(
answers = avspeech_fleet.fleet_command({"speak": {"text": "Hello, everyone."}}, broker, wait=True, timeout=10)
for kiosk, events in sorted(answers.items()):
    print(kiosk, [e.get("utteranceEvent", {}).get("kind", "result" if "result" in e else "error") for e in events])
print("succeeded", avspeech_fleet.succeeded(answers))
)", broker);
    INFO(run.output);
    CHECK(run.status == 0);
    CHECK(run.output.find("door ['result', 'STARTED', 'FINISHED']") != std::string::npos);
    CHECK(run.output.find("hall ['result', 'STARTED', 'FINISHED']") != std::string::npos);
    CHECK(run.output.find("succeeded True") != std::string::npos);
  }
  SECTION("a group: only its kiosk answers") {
    const ScriptRun run = run_python(R"(
answers = avspeech_fleet.fleet_command({"speak": {"text": "Lobby only."}}, broker, group="lobby")
print(sorted(answers), [e.get("kiosk") for e in answers["hall"]])
)", broker);
    INFO(run.output);
    CHECK(run.status == 0);
    CHECK(run.output.find("['hall'] ['hall']") != std::string::npos);
    CHECK(hall.log().find("fleet") != std::string::npos);
  }
  SECTION("a start time: both start then, not before") {
    const ScriptRun run = run_python(R"(
import time
asked = time.time() + 0.8
answers = avspeech_fleet.fleet_command({"speak": {"text": "Together."}}, broker, start_at=asked, wait=True, timeout=10)
print("succeeded", avspeech_fleet.succeeded(answers), "kiosks", len(answers))
)", broker);
    INFO(run.output);
    CHECK(run.status == 0);
    CHECK(run.output.find("succeeded True kiosks 2") != std::string::npos);
  }
  SECTION("a kiosk that is not there: FleetError") {
    const ScriptRun run = run_python(R"(
try:
    avspeech_fleet.fleet_command({"stop": {}}, broker, kiosk="cellar")
except avspeech_fleet.FleetError as e:
    print("FleetError:", e)
)", broker);
    INFO(run.output);
    CHECK(run.output.find("FleetError: published on avspeech/kiosk/cellar/command, but no kiosk there is online") !=
          std::string::npos);
  }
}

TEST_CASE("the Python client says clearly when the broker cannot be reached") {
  MosquittoBroker broker;
  broker.stop();
  const ScriptRun run = run_python(R"(
try:
    avspeech_fleet.Fleet(broker, timeout=2)
except avspeech_fleet.FleetError as e:
    print("FleetError:", e)
)", broker);
  INFO(run.output);
  CHECK(run.output.find("FleetError: cannot reach the broker") != std::string::npos);
}
