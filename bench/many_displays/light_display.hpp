#pragma once
// One light display: the client core without a window. Its connection (AsyncConnection on TCP
// as avspeech-display's, or WebSocketConnection to the web listener as a browser's page
// would) connects, says hello as a display and keeps the clock exchange going exactly as
// avspeech-display's does (the same ProtocolClient: kernel receive stamps, a warm-up, the
// estimator's cadence); its
// DisplayModel keeps what a display knows (clock estimate, anchors, timelines, by the same
// rules); and it records when the first TimelineChunk of each utterance reached it. Many of
// them share one io_context and (on TCP) one read buffer; none of them reconnects (a lost
// display is a finding).
#include <cstdint>
#include <optional>
#include <span>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "client/core/display_model.hpp"
#include "client/net/async_link.hpp"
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

// How a light display reaches the server.
enum class Transport { tcp, websocket };
std::string_view transport_name(Transport transport);  // "tcp", "websocket"

class LightDisplay : AsyncLink::Listener {
 public:
  // `server`: the TCP listener, or for Transport::websocket the web listener (--web-listen).
  // `read_buffer` is shared by the TCP displays of one thread (a WebSocket has its own).
  LightDisplay(boost::asio::io_context& io, boost::asio::ip::tcp::endpoint server, std::string name,
               std::span<char> read_buffer, Transport transport = Transport::tcp);
  LightDisplay(const LightDisplay&) = delete;
  LightDisplay& operator=(const LightDisplay&) = delete;

  void start() { connection_->start(); }
  void close() { connection_->close(); }

  Transport transport() const { return transport_; }
  std::uint16_t local_port() const { return connection_->local_port(); }
  bool welcomed() const { return welcomed_; }
  bool failed() const { return !failure_.empty(); }
  const std::string& failure() const { return failure_; }
  std::size_t clock_samples() const { return clock_samples_; }
  const TimelineArrival* arrival(UtteranceId utterance) const;
  // The clock estimate at the local instant `local`; nullopt before the first exchange.
  std::optional<ClockReading> clock_at(LocalTime local) const;

 private:
  // AsyncLink::Listener
  void on_welcome(const v1::Welcome& welcome) override;
  void on_clock_sample(const ClockSample& sample) override;
  std::chrono::nanoseconds next_clock_interval() override { return model_.next_clock_interval(); }
  void on_message(const v1::Envelope& message) override;
  void on_disconnected(const std::string& why, std::optional<std::chrono::milliseconds> retry_in) override;

  void on_timeline(const v1::TimelineChunk& chunk);
  void fail(const std::string& why);

  Transport transport_;
  std::unique_ptr<AsyncLink> connection_;
  DisplayModel model_;
  std::vector<TimelineArrival> arrivals_;
  bool welcomed_ = false;
  std::size_t clock_samples_ = 0;
  std::string failure_;
};

}  // namespace avspeech::many_displays
