#pragma once
// One light display: a protocol client without a window. It connects, says hello as a
// display, keeps the display's own SpeechState (clock estimate from a burst and then
// periodic exchanges, anchors, timelines) exactly as avspeech-display's ServerLink feeds it,
// and records when the first TimelineChunk of each utterance reached it. Many of them share
// one io_context and one read buffer; none of them reconnects (a lost display is a finding).
#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "client/display/speech_state.hpp"
#include "common/framing.hpp"
#include "common/time.hpp"

namespace avspeech::many_displays {

// An utterance's timeline as one display received it.
struct TimelineArrival {
  UtteranceId utterance = 0;
  // When the bytes of its first chunk reached this display's socket: the kernel's receive
  // stamp (SO_TIMESTAMPNS, mapped to the steady clock), and when this process read them,
  // which adds the time the shared thread spent on the displays served before this one.
  std::int64_t first_chunk_kernel_ns = 0;
  std::int64_t first_chunk_read_ns = 0;
  SampleIndex next_begin = 0;  // where the next chunk must begin
  bool complete = false;       // the final chunk came, with no gap before it
  bool gap = false;            // a chunk did not begin where the previous one ended
};

struct ClockReading {
  std::int64_t error_ns = 0;  // estimated server time − the local instant (the truth is 0)
  std::int64_t bound_ns = 0;  // the estimator's own bound on that error
};

class LightDisplay {
 public:
  LightDisplay(boost::asio::io_context& io, boost::asio::ip::tcp::endpoint server, std::string name,
               std::span<char> read_buffer);
  LightDisplay(const LightDisplay&) = delete;
  LightDisplay& operator=(const LightDisplay&) = delete;

  void start();
  void close();

  bool welcomed() const { return welcomed_; }
  bool failed() const { return !failure_.empty(); }
  const std::string& failure() const { return failure_; }
  std::size_t clock_samples() const { return clock_samples_; }
  const TimelineArrival* arrival(UtteranceId utterance) const;
  // The clock estimate at local steady time `local_ns`; nullopt before the first exchange.
  std::optional<ClockReading> clock_at(std::int64_t local_ns) const;

 private:
  void on_connected();
  void wait_readable();
  void on_readable();
  void handle(const v1::Envelope& message, std::int64_t read_ns, std::int64_t kernel_ns);
  void on_timeline(const v1::TimelineChunk& chunk, std::int64_t read_ns, std::int64_t kernel_ns);
  void send_clock_request();
  void write(std::string frame);
  void fail(const std::string& why);

  boost::asio::ip::tcp::socket socket_;
  boost::asio::ip::tcp::endpoint server_;
  std::string name_;
  std::span<char> read_buffer_;
  boost::asio::steady_timer clock_timer_;
  FrameDecoder decoder_{64 << 20};
  SpeechState state_;
  std::deque<std::string> outgoing_;  // the front is being written
  std::vector<TimelineArrival> arrivals_;
  bool welcomed_ = false;
  bool closed_ = false;
  std::size_t clock_samples_ = 0;
  std::string failure_;
};

}  // namespace avspeech::many_displays
