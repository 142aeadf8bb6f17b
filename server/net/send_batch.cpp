#include "server/net/send_batch.hpp"

#include <sys/socket.h>

#include <cerrno>
#include <cstring>

#include <liburing.h>

namespace avspeech {

struct SendBatch::Ring {
  io_uring ring{};
  ~Ring() { io_uring_queue_exit(&ring); }
};

SendBatch::SendBatch(boost::asio::io_context& io, std::size_t capacity) : io_(io), capacity_(capacity) {
  auto ring = std::make_unique<Ring>();
  const int status = io_uring_queue_init(static_cast<unsigned>(capacity_), &ring->ring, 0);
  if (status < 0) {
    disabled_because_ = std::string("io_uring is not available: ") + std::strerror(-status);
    return;
  }
  ring_ = std::move(ring);
}

SendBatch::~SendBatch() = default;

void SendBatch::add(int fd, std::span<const boost::asio::const_buffer> buffers, Done done) {
  Pending p{fd, {}, std::move(done)};
  p.pieces.reserve(buffers.size());
  for (const auto& b : buffers) p.pieces.push_back({const_cast<void*>(b.data()), b.size()});
  pending_.push_back(std::move(p));
  if (flush_posted_) return;
  flush_posted_ = true;
  boost::asio::post(io_, [this] { flush(); });
}

void SendBatch::flush() {
  flush_posted_ = false;
  std::vector<Pending> batch;
  batch.swap(pending_);
  std::vector<msghdr> headers(batch.size());
  std::vector<long> results(batch.size(), -ECANCELED);
  io_uring& ring = ring_->ring;
  for (std::size_t first = 0; first < batch.size(); first += capacity_) {
    const std::size_t last = std::min(batch.size(), first + capacity_);
    for (std::size_t i = first; i < last; ++i) {
      headers[i] = {};
      headers[i].msg_iov = batch[i].pieces.data();
      headers[i].msg_iovlen = batch[i].pieces.size();
      io_uring_sqe* sqe = io_uring_get_sqe(&ring);
      io_uring_prep_sendmsg(sqe, batch[i].fd, &headers[i], MSG_DONTWAIT | MSG_NOSIGNAL);
      io_uring_sqe_set_data64(sqe, i);
    }
    // Non-blocking sends complete within the submission, so this does not wait for peers.
    const int submitted = io_uring_submit_and_wait(&ring, static_cast<unsigned>(last - first));
    if (submitted < 0) {
      for (std::size_t i = first; i < last; ++i) results[i] = submitted;
      continue;
    }
    for (std::size_t done = 0; done < static_cast<std::size_t>(submitted); ++done) {
      io_uring_cqe* cqe = nullptr;
      if (io_uring_wait_cqe(&ring, &cqe) != 0) break;
      results[io_uring_cqe_get_data64(cqe)] = cqe->res;
      io_uring_cqe_seen(&ring, cqe);
    }
  }
  sends_ += batch.size();
  ++flushes_;
  // The sessions carry on (some may write again, into the next batch).
  for (std::size_t i = 0; i < batch.size(); ++i) batch[i].done(results[i]);
}

}  // namespace avspeech
