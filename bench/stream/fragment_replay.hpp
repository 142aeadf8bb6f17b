#pragma once
// Replays a feeder's schedule (token_feeder.py writes it: one fragment a line, "at_s<TAB>hex
// of its UTF-8 bytes") into a TextStream on a thread of its own, at the times it names
// counted from start(): the same fragments, splits and stalls as the network feeder sends.
// A fragment refused because the stream's buffer is full is offered again 200 ms later.
#include <atomic>
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "common/speech_engine/stream/text_stream.hpp"

namespace avspeech::bench {

struct ScheduledFragment {
  double at_s = 0;
  std::string bytes;
};

// Throws std::runtime_error for an unreadable file or line.
std::vector<ScheduledFragment> read_schedule(const std::string& path);

class FragmentReplay {
 public:
  FragmentReplay(std::shared_ptr<TextStream> stream, std::vector<ScheduledFragment> fragments);
  ~FragmentReplay();  // joins
  FragmentReplay(const FragmentReplay&) = delete;
  FragmentReplay& operator=(const FragmentReplay&) = delete;

  void start();
  void join();
  int refusals() const { return refusals_.load(); }
  // Why the replay gave up (a refusal other than a full buffer); empty when it did not.
  const std::string& failure() const { return failure_; }
  // When the first fragment was appended (after join(); none: it never was).
  std::optional<std::chrono::steady_clock::time_point> first_fragment_at() const { return first_fragment_at_; }

 private:
  void run();

  std::shared_ptr<TextStream> stream_;
  std::vector<ScheduledFragment> fragments_;
  std::atomic<int> refusals_{0};
  std::string failure_;
  std::optional<std::chrono::steady_clock::time_point> first_fragment_at_;
  std::thread thread_;
};

}  // namespace avspeech::bench
