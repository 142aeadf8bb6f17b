// The tests' main: Catch2's, except for its exit status, and with a hang watchdog.
// - Catch2 exits with the number of failed assertions, and CTest reads 4 as "skipped"
//   (SKIP_RETURN_CODE, tests/CMakeLists.txt, for test::skip_test()): a test with exactly four
//   failed assertions would not count as failed.
// - A program that hangs would be killed by CTest with no word of where it hung: the
//   watchdog (tests/support/hang_watchdog.hpp) says it first, AVSPEECH_TEST_WATCHDOG_S after
//   the start (default: 30 s before the CTest timeout; 0 turns it off, e.g. under a debugger).
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "tests/support/hang_watchdog.hpp"

namespace {

std::chrono::seconds watchdog_delay() {
  if (const char* seconds = std::getenv("AVSPEECH_TEST_WATCHDOG_S")) return std::chrono::seconds(std::atoi(seconds));
  return std::chrono::seconds(AVSPEECH_TEST_TIMEOUT_S - 30);
}

// Tells the watchdog which test case and section run.
class WatchdogListener : public Catch::TestEventListenerBase {
 public:
  explicit WatchdogListener(const Catch::ReporterConfig& config) : TestEventListenerBase(config) {
    if (const auto delay = watchdog_delay(); delay.count() > 0)
      watchdog_ = std::make_unique<avspeech::test::HangWatchdog>(delay);
  }
  // The test case is the outermost section.
  void sectionStarting(const Catch::SectionInfo& section) override {
    TestEventListenerBase::sectionStarting(section);
    sections_.push_back(section.name);
    tell();
  }
  void sectionEnded(const Catch::SectionStats& stats) override {
    if (!sections_.empty()) sections_.pop_back();
    tell();
    TestEventListenerBase::sectionEnded(stats);
  }

 private:
  void tell() {
    if (!watchdog_) return;
    std::string where;
    for (const auto& name : sections_) where += (where.empty() ? "\"" : " / \"") + name + "\"";
    watchdog_->running(where.empty() ? "(between test cases)" : where);
  }

  std::vector<std::string> sections_;
  std::unique_ptr<avspeech::test::HangWatchdog> watchdog_;
};

}  // namespace

CATCH_REGISTER_LISTENER(WatchdogListener)

int main(int argc, char* argv[]) {
  const int failed = Catch::Session().run(argc, argv);
  if (failed == 4) return 5;
  return std::min(failed, 255);
}
