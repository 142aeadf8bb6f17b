#pragma once
// The access token: compared in constant time, and what guessing it costs bounded per
// address. A right token is always admitted at once: whatever an address has sent before,
// it never keeps out the clients behind it (every loopback client, every browser behind a
// reverse proxy). A wrong one, past a few free attempts, has its connection held before
// it is refused, twice as long after each further failure up to a ceiling, and no more
// than a few such connections per address at once (the rest are refused at once). That
// does not slow a guesser down (a refusal that is late still says "wrong", and a right
// token would not wait): the defence against guessing is the token's length
// (docs/kiosk.md). It bounds what guessing costs the server: CPU, log lines (rate-limited
// per peer besides) and held connections.
#include <chrono>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>

namespace avspeech {

// Equal in time that depends on the lengths only, not on where the texts differ.
bool tokens_equal(std::string_view given, std::string_view expected);

class TokenGuard {
 public:
  using Clock = std::chrono::steady_clock;
  struct Options {
    int free_attempts = 5;                       // failures refused at once, before holding starts
    std::chrono::milliseconds first_hold{200};   // after the first failure past them; doubles
    std::chrono::milliseconds max_hold{3000};    // well inside the hello deadline
    int max_held_per_address = 4;                // held at once; further wrong tokens are refused at once
    std::size_t max_addresses = 4096;            // remembered at once (the oldest are forgotten)
  };

  TokenGuard() : TokenGuard(Options{}) {}
  explicit TokenGuard(Options options) : options_(options) {}

  // Records a wrong token from `address`; returns how long its connection should be held
  // before it is refused (zero while attempts are free).
  std::chrono::milliseconds failed(const std::string& address, Clock::time_point now);
  // Counts one more connection held for `address`; false (nothing counted) when it has its
  // share already: then refuse at once.
  bool hold(const std::string& address);
  // A connection held for `address` was refused, or went away.
  void released(const std::string& address);

 private:
  struct Record {
    int failures = 0;
    int held = 0;
    Clock::time_point last_failure{};
  };
  Options options_;
  std::map<std::string, Record> failures_;
};

}  // namespace avspeech
