#include "bench/many_displays/packet_tap.hpp"

#include <arpa/inet.h>
#include <linux/filter.h>
#include <linux/if_ether.h>
#include <linux/if_packet.h>
#include <net/if.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/socket_receive.hpp"

namespace avspeech::many_displays {

namespace {

[[noreturn]] void fail(const std::string& what) {
  throw std::runtime_error("packet capture on lo: " + what + ": " + std::strerror(errno));
}

std::uint16_t read16(const unsigned char* p) { return static_cast<std::uint16_t>(p[0] << 8 | p[1]); }

constexpr int kEthernetHeader = 14;  // loopback frames carry an all-zero Ethernet header

}  // namespace

PacketTap::PacketTap(std::uint16_t server_port) : server_port_(server_port) {
  // Protocol 0 until the filter is on: nothing is captured before it.
  fd_ = socket(AF_PACKET, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) fail("socket (needs CAP_NET_RAW)");
  try {
    set_filter(false);
    if (!enable_receive_timestamps(fd_)) fail("SO_TIMESTAMPNS");
    // Room for a window's segments: 1,000 displays times a few messages, each charged as a
    // whole socket buffer.
    const int buffer = 256 << 20;
    if (setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &buffer, sizeof buffer) != 0)
      setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof buffer);
    sockaddr_ll address{};
    address.sll_family = AF_PACKET;
    address.sll_protocol = htons(ETH_P_ALL);
    address.sll_ifindex = static_cast<int>(if_nametoindex("lo"));
    if (address.sll_ifindex == 0) fail("if_nametoindex(lo)");
    if (bind(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) fail("bind");
    dropped();  // counting starts now
  } catch (...) {
    ::close(fd_);
    throw;
  }
}

PacketTap::~PacketTap() { ::close(fd_); }

// Capturing: IPv4 TCP segments (not fragments) from the server's port, as they leave
// (on loopback each segment passes the tap twice, leaving and arriving). Otherwise nothing.
void PacketTap::set_filter(bool capture) {
  constexpr unsigned kAccept = 0x40000, kReject = 0;
  std::vector<sock_filter> program;
  if (capture) {
    program = {
        BPF_STMT(BPF_LD | BPF_W | BPF_ABS, static_cast<unsigned>(SKF_AD_OFF + SKF_AD_PKTTYPE)),
        BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, PACKET_OUTGOING, 0, 10),
        BPF_STMT(BPF_LD | BPF_H | BPF_ABS, 12),  // EtherType
        BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, ETH_P_IP, 0, 8),
        BPF_STMT(BPF_LD | BPF_B | BPF_ABS, kEthernetHeader + 9),  // IP protocol
        BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, IPPROTO_TCP, 0, 6),
        BPF_STMT(BPF_LD | BPF_H | BPF_ABS, kEthernetHeader + 6),  // flags and fragment offset
        BPF_JUMP(BPF_JMP | BPF_JSET | BPF_K, 0x1fff, 4, 0),
        BPF_STMT(BPF_LDX | BPF_B | BPF_MSH, kEthernetHeader),  // X = IP header length
        BPF_STMT(BPF_LD | BPF_H | BPF_IND, kEthernetHeader),   // TCP source port
        BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, server_port_, 0, 1),
        BPF_STMT(BPF_RET | BPF_K, kAccept),
        BPF_STMT(BPF_RET | BPF_K, kReject),
    };
  } else {
    program = {BPF_STMT(BPF_RET | BPF_K, kReject)};
  }
  sock_fprog filter{static_cast<unsigned short>(program.size()), program.data()};
  if (setsockopt(fd_, SOL_SOCKET, SO_ATTACH_FILTER, &filter, sizeof filter) != 0) fail("SO_ATTACH_FILTER");
}

void PacketTap::open() { set_filter(true); }

void PacketTap::close(const Segment& each) {
  set_filter(false);
  std::vector<char> frame(1 << 18);
  for (;;) {
    // A packet socket's stamps come as a TCP socket's do: the same stamped read serves.
    const Received r = receive_stamped(fd_, frame);
    if (r.bytes < 0) {
      if (r.error == EAGAIN || r.error == EWOULDBLOCK) return;
      if (r.error == EINTR) continue;
      errno = r.error;
      fail("recvmsg");
    }
    const auto length = static_cast<std::size_t>(r.bytes);
    if (!r.kernel_ns || length < kEthernetHeader + 20) continue;
    const std::int64_t stamp_ns = *r.kernel_ns;
    const auto* ip = reinterpret_cast<const unsigned char*>(frame.data()) + kEthernetHeader;
    const std::size_t ip_header = (ip[0] & 0x0f) * 4u;
    const std::size_t ip_total = std::min<std::size_t>(read16(ip + 2), length - kEthernetHeader);
    if (ip_total < ip_header + 20) continue;
    const unsigned char* tcp = ip + ip_header;
    const std::size_t tcp_header = (tcp[12] >> 4) * 4u;
    if (ip_total < ip_header + tcp_header) continue;
    const std::size_t payload = ip_total - ip_header - tcp_header;
    if (payload == 0) continue;  // an ACK
    each(stamp_ns, read16(tcp + 2),
         std::string_view(reinterpret_cast<const char*>(tcp + tcp_header), payload));
  }
}

unsigned PacketTap::dropped() {
  tpacket_stats stats{};
  socklen_t size = sizeof stats;
  if (getsockopt(fd_, SOL_PACKET, PACKET_STATISTICS, &stats, &size) != 0) return 0;
  return stats.tp_drops;  // the kernel resets the counters on every read
}

}  // namespace avspeech::many_displays
