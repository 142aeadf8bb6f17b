// A display whose monotonic clock differs from the server's by 1000 s (a Linux time
// namespace) estimates the server's clock to within 0.5 ms. Skipped, saying why, where
// time namespaces are not available.
// ctest-labels: server
#include <catch2/catch.hpp>

#include <regex>

#include "tests/support/server_process.hpp"
#include "tests/support/test_support.hpp"

using namespace avspeech;

namespace {
std::int64_t field(const std::string& json, const std::string& key) {
  std::smatch m;
  REQUIRE(std::regex_search(json, m, std::regex("\"" + key + "\":(-?[0-9]+)")));
  return std::stoll(m[1]);
}
}  // namespace

TEST_CASE("a client in a time namespace 1000 s ahead estimates the server's clock within 0.5 ms") {
  const auto probe = test::run_command("unshare -T --monotonic 1000 --fork /bin/cat /proc/self/timens_offsets 2>&1");
  if (probe.status != 0 || probe.out.find("1000") == std::string::npos)
    test::skip_test("time namespaces are unavailable here (unshare -T said: " + probe.out + ")");

  test::ServerProcess server;
  const auto r = test::run_command("unshare -T --monotonic 1000 --fork " + std::string(AVSPEECH_CLI) +
                                   " clock --samples 16 --server " + server.address());
  REQUIRE(r.status == 0);
  INFO(r.out);
  const std::int64_t offset = field(r.out, "offset_ns");
  const std::int64_t bound = field(r.out, "error_bound_ns");
  // The namespace's monotonic clock is exactly 1000 s ahead: server - client = -1000 s.
  const std::int64_t error = offset + 1'000'000'000'000;
  std::printf("namespace +1000 s: offset error %+.3f us, reported bound %.3f us\n", error / 1e3, bound / 1e3);
  CHECK(std::llabs(error) <= 500'000);
  CHECK(std::llabs(error) <= bound);
}
