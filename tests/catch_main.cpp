// The tests' main: Catch2's, except for its exit status. Catch2 exits with the number of
// failed assertions, and CTest reads 4 as "skipped" (SKIP_RETURN_CODE, tests/CMakeLists.txt,
// for test::skip_test()): a test with exactly four failed assertions would not count as failed.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include <algorithm>

int main(int argc, char* argv[]) {
  const int failed = Catch::Session().run(argc, argv);
  if (failed == 4) return 5;
  return std::min(failed, 255);
}
