#include "server/net/outgoing_queue.hpp"

namespace avspeech {

bool OutgoingQueue::push(SharedFrame frame, Traffic traffic) {
  const std::size_t size = frame->size();
  frame_bytes_ += size;
  if (traffic == Traffic::reply) reply_bytes_ += size;
  if (traffic == Traffic::uncounted) allowance_ += size;
  frames_.push_back({std::move(frame), traffic});
  return within_bound();
}

bool OutgoingQueue::push_clock_reply(ClockReply reply) {
  clock_replies_.push_back(reply);
  return within_bound();
}

std::deque<OutgoingQueue::ClockReply> OutgoingQueue::take_clock_replies() { return std::exchange(clock_replies_, {}); }

std::vector<SharedFrame> OutgoingQueue::take_frames(std::size_t max_bytes) {
  std::vector<SharedFrame> taken;
  std::size_t bytes = 0;
  while (!frames_.empty() && (taken.empty() || bytes < max_bytes)) {
    Queued& q = frames_.front();
    bytes += q.frame->size();
    frame_bytes_ -= q.frame->size();
    if (q.traffic == Traffic::reply) reply_bytes_ -= q.frame->size();
    taken.push_back(std::move(q.frame));
    frames_.pop_front();
  }
  if (frame_bytes_ <= limits_.max_queued_bytes) allowance_ = 0;
  return taken;
}

void OutgoingQueue::clear() {
  clock_replies_.clear();
  frames_.clear();
  frame_bytes_ = reply_bytes_ = allowance_ = 0;
}

}  // namespace avspeech
