#pragma once
// A non-blocking read that also returns when the kernel received the bytes (SO_TIMESTAMPNS),
// on the steady clock. For the clock exchange that stamp is the receive time to use: taken
// as the data reaches the socket, it leaves out the reader's wake-up latency, which differs
// between an idle server and a busy client by tens of microseconds and so biases the offset.
#include <cstdint>
#include <optional>
#include <span>

namespace avspeech {

// Asks the kernel to stamp what arrives on socket `fd`; returns false if it refused.
bool enable_receive_timestamps(int fd);

struct Received {
  long bytes = 0;        // as recvmsg returns it: > 0 read, 0 end of stream, < 0 error (see `error`)
  int error = 0;         // errno when bytes < 0 (EAGAIN: nothing to read now)
  std::int64_t read_ns = 0;                 // steady clock, just after the read returned
  std::optional<std::int64_t> kernel_ns;   // steady clock, when the last of the bytes arrived
  // The best receive time known: the kernel's stamp if there is one, never later than the read.
  std::int64_t arrival_ns() const { return kernel_ns ? *kernel_ns : read_ns; }
};

Received receive_stamped(int fd, std::span<char> buffer);

}  // namespace avspeech
