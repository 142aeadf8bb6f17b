#pragma once
// When the server's bytes really reached each display: a packet capture on loopback
// (AF_PACKET on "lo"), each TCP segment from the server's port stamped by the kernel as it
// was transmitted, which on loopback is when it entered the display's socket.
//
// Why not the displays' own receive stamps: TCP keeps one stamp per queued segment, and when
// a second segment arrives before the first was read the kernel merges them into one and
// keeps the later stamp (tcp_try_coalesce). The benchmark's displays all run in one thread
// on the server's two CPUs, so many of them read the first timeline chunk only after the
// second one has arrived, and their stamp is the second chunk's: an upper bound, measured
// 5-20 ms late on 2026-12-22. A packet socket gets a copy of every segment with a stamp of
// its own.
//
// The capture is open only in windows (open(), then close() hands over what it caught), so
// that the copies of the clock replies and anchors between utterances do not pile up in
// its buffer. It needs CAP_NET_RAW; without it, construction throws and the benchmark goes
// on without it.
#include <cstdint>
#include <functional>
#include <string_view>

namespace avspeech::many_displays {

class PacketTap {
 public:
  // Segments whose TCP source port is `server_port` (the server's sending side), as they
  // leave on loopback.
  explicit PacketTap(std::uint16_t server_port);
  ~PacketTap();
  PacketTap(const PacketTap&) = delete;
  PacketTap& operator=(const PacketTap&) = delete;

  // A captured segment: its stamp (steady clock, ns), the display's port, its TCP payload.
  using Segment = std::function<void(std::int64_t stamp_ns, std::uint16_t to_port, std::string_view payload)>;

  void open();
  // Stops capturing and hands every segment caught since open() to `each`, in order.
  void close(const Segment& each);
  // Segments the kernel dropped because the capture's buffer was full (since the last call).
  unsigned dropped();

 private:
  void set_filter(bool capture);
  int fd_ = -1;
  std::uint16_t server_port_;
};

}  // namespace avspeech::many_displays
