#pragma once
// The access token: compared in constant time, and guessing throttled per address. After a
// few failed attempts an address must wait, twice as long after each further failure, before
// its token is checked again; a success forgives it.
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
    int free_attempts = 5;                      // failures before an address must wait
    std::chrono::milliseconds first_wait{1000};  // after the first failure past them; doubles
    std::chrono::milliseconds max_wait{60000};
    std::size_t max_addresses = 4096;           // remembered at once (the oldest are forgotten)
  };

  TokenGuard() : TokenGuard(Options{}) {}
  explicit TokenGuard(Options options) : options_(options) {}

  // How long `address` must still wait before its token is checked (zero: now).
  std::chrono::milliseconds wait(const std::string& address, Clock::time_point now) const;
  // Records a failure; returns the wait it starts (zero while attempts are free).
  std::chrono::milliseconds failed(const std::string& address, Clock::time_point now);
  void succeeded(const std::string& address) { failures_.erase(address); }

 private:
  struct Record {
    int failures = 0;
    Clock::time_point blocked_until{};
    Clock::time_point last_failure{};
  };
  Options options_;
  std::map<std::string, Record> failures_;
};

}  // namespace avspeech
