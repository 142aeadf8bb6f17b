#include "tests/support/bounds.hpp"

#include <cstdio>

namespace avspeech::test {
namespace {

bool report(std::string_view name, double value, const char* relation, double limit, std::string_view unit,
            bool holds) {
  std::printf("bound: %.*s: %.6g %.*s (limit %s %.6g)\n", static_cast<int>(name.size()), name.data(), value,
              static_cast<int>(unit.size()), unit.data(), relation, limit);
  std::fflush(stdout);
  return holds;
}

}  // namespace

bool below(std::string_view name, double value, double limit, std::string_view unit) {
  return report(name, value, "<", limit, unit, value < limit);
}

bool above(std::string_view name, double value, double limit, std::string_view unit) {
  return report(name, value, ">", limit, unit, value > limit);
}

}  // namespace avspeech::test
