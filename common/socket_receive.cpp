#include "common/socket_receive.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>

#include <sys/socket.h>

#include "common/time.hpp"

namespace avspeech {
namespace {

std::int64_t clock_ns(clockid_t clock) {
  timespec t{};
  clock_gettime(clock, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

}  // namespace

bool enable_receive_timestamps(int fd) {
  const int on = 1;
  return setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) == 0;
}

Received receive_stamped(int fd, std::span<char> buffer) {
  iovec data{buffer.data(), buffer.size()};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
  msghdr header{};
  header.msg_iov = &data;
  header.msg_iovlen = 1;
  header.msg_control = control;
  header.msg_controllen = sizeof control;
  Received r;
  r.bytes = recvmsg(fd, &header, MSG_DONTWAIT);
  r.read_ns = to_ns(server_now());
  if (r.bytes < 0) {
    r.error = errno;
    return r;
  }
  for (cmsghdr* c = CMSG_FIRSTHDR(&header); c; c = CMSG_NXTHDR(&header, c)) {
    if (c->cmsg_level != SOL_SOCKET || c->cmsg_type != SCM_TIMESTAMPNS) continue;
    timespec stamp{};
    std::memcpy(&stamp, CMSG_DATA(c), sizeof stamp);
    // The stamp is wall-clock time: map it onto the steady clock through a pair of readings
    // taken now, so that a wall-clock step before now cannot skew it.
    const std::int64_t realtime_minus_steady = clock_ns(CLOCK_REALTIME) - clock_ns(CLOCK_MONOTONIC);
    r.kernel_ns = std::min(r.read_ns, static_cast<std::int64_t>(stamp.tv_sec) * 1'000'000'000 + stamp.tv_nsec -
                                          realtime_minus_steady);
  }
  return r;
}

}  // namespace avspeech
