// avspeech-display in a real window, under Xvfb (a real X server without a screen): it
// opens its window, connects, and draws frames until --duration ends.
// ctest-labels: display
// Under LeakSanitizer, the X server's GL driver (Mesa, which SDL loads and unloads) leaves
// allocations that LSan can only attribute to an "<unknown module>"; leaks in our own code
// are covered by the headless display tests, which run with leak detection on.
// ctest-env: ASAN_OPTIONS=detect_leaks=0:halt_on_error=1
#include <catch2/catch.hpp>

#include <fstream>

#include "tests/support/server_process.hpp"
#include "tests/support/test_support.hpp"

using namespace avspeech;

TEST_CASE("the display draws in a real window under Xvfb") {
  if (test::run_command("command -v xvfb-run >/dev/null").status != 0)
    test::skip_test("xvfb-run is not installed (deploy/install-deps.sh installs xvfb)");
  test::ServerProcess server;
  const std::string log = "/tmp/avspeech-window-" + std::to_string(getpid()) + ".jsonl";
  const auto r = test::run_command("xvfb-run -a -s '-screen 0 800x600x24' " + std::string(AVSPEECH_DISPLAY) +
                                   " --server " + server.address() +
                                   " --width 400 --height 300 --duration 3 --status --captions --frame-log " + log +
                                   " 2>&1");
  INFO(r.out);
  CHECK(r.status == 0);
  std::ifstream in(log);
  int frames = 0;
  for (std::string line; std::getline(in, line);) ++frames;
  std::remove(log.c_str());
  std::printf("window under Xvfb: %d frames in 3 s\n", frames);
  CHECK(frames > 10);
  CHECK(r.out.find("connected to") != std::string::npos);
}
