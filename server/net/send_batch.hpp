#pragma once
// Writes that start within one turn of the network thread go out together: every session
// that has something to send and no write in progress hands its buffers to the batch, and
// once the turn is over (a posted flush) the batch sends them all with one io_uring
// submission, one system call for all the sessions instead of one per session. On this
// virtual machine a send() on loopback costs 15-30 us, most of it entering and leaving the
// kernel, so a timeline chunk for 1,000 displays took 15-48 ms to fan out one send at a
// time (bench/fanout measures the ways of sending; docs/benchmarks.md). The sends are
// non-blocking (MSG_DONTWAIT): whatever a socket does not take at once is handed back to
// its session, which writes the rest the usual way (asio::async_write). Without io_uring
// (an old kernel, a seccomp profile that forbids it) the batch is disabled and sessions
// write as before.
#include <sys/uio.h>

#include <cstddef>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

namespace avspeech {

class SendBatch {
 public:
  // `result`: the bytes the socket took (all, some or none), or a negative errno.
  using Done = std::function<void(long result)>;

  // `capacity`: the most sends in one submission (more are submitted in several).
  SendBatch(boost::asio::io_context& io, std::size_t capacity = 4096);
  ~SendBatch();
  SendBatch(const SendBatch&) = delete;
  SendBatch& operator=(const SendBatch&) = delete;

  // False: io_uring is not available here; add() must not be called.
  bool enabled() const { return ring_ != nullptr; }
  // Why it is disabled, for the log ("" when enabled).
  const std::string& disabled_because() const { return disabled_because_; }

  // Sends `buffers` on `fd` with the next flush; they must stay valid until `done` runs,
  // which happens on the network thread, after the flush.
  void add(int fd, std::span<const boost::asio::const_buffer> buffers, Done done);

  // Figures for the benchmark and the log: sessions sent to by batches, and batches.
  std::size_t sends() const { return sends_; }
  std::size_t flushes() const { return flushes_; }

 private:
  struct Pending {
    int fd;
    std::vector<iovec> pieces;
    Done done;
  };
  struct Ring;
  void flush();

  boost::asio::io_context& io_;
  std::size_t capacity_;
  std::unique_ptr<Ring> ring_;
  std::string disabled_because_;
  std::vector<Pending> pending_;
  bool flush_posted_ = false;
  std::size_t sends_ = 0, flushes_ = 0;
};

}  // namespace avspeech
