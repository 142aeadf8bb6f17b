#pragma once
// A figure a test bounds because the machine makes it vary (memory grown, a wait, an error
// against the DAC's truth) is printed in one line of a fixed form before it is checked, so
// that its spread over many runs can be read beside its bound: a bound must sit far outside
// the spread, or the test fails at random. tests/scripts/bound-spread.sh runs the tests
// several times and tabulates these lines.
#include <string_view>

namespace avspeech::test {

// Prints "bound: NAME: VALUE UNIT (limit < LIMIT)" and returns value < limit.
bool below(std::string_view name, double value, double limit, std::string_view unit);
// Prints "bound: NAME: VALUE UNIT (limit > LIMIT)" and returns value > limit.
bool above(std::string_view name, double value, double limit, std::string_view unit);

}  // namespace avspeech::test
