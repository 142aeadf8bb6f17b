#pragma once
// How a client transport waits before it connects again: exponential backoff from `first` up
// to `max`, each wait the backoff times a random factor in [1 - jitter, 1 + jitter], so that
// many displays of one restarted server do not all reconnect in the same instant. The one
// policy of every transport (AsyncLink's, JsonLinesConnection's).
#include <algorithm>
#include <chrono>
#include <random>

namespace avspeech {

struct RetryPolicy {
  std::chrono::milliseconds first{250};
  std::chrono::milliseconds max{5000};
  double jitter = 0.2;
};

class RetryBackoff {
 public:
  explicit RetryBackoff(RetryPolicy policy) : policy_(policy), backoff_(policy.first), random_(std::random_device{}()) {}

  // The wait before the next attempt; the one after it is twice as long (up to max).
  std::chrono::milliseconds next() {
    std::uniform_real_distribution<double> spread(1 - policy_.jitter, 1 + policy_.jitter);
    const auto wait = std::chrono::milliseconds(static_cast<long>(static_cast<double>(backoff_.count()) * spread(random_)));
    backoff_ = std::min(backoff_ * 2, policy_.max);
    return wait;
  }
  // A connection that worked (a welcome came): the next loss waits the first backoff again.
  void reset() { backoff_ = policy_.first; }

 private:
  RetryPolicy policy_;
  std::chrono::milliseconds backoff_;
  std::mt19937 random_;
};

}  // namespace avspeech
