#include "server/service/speech_queue.hpp"

#include <sched.h>

#include <mutex>
#include <vector>

#include "common/protocol_constants.hpp"
#include "common/saturating_time.hpp"
#include "common/timeline_proto.hpp"
#include "common/speech_engine/playback/sink_writer.hpp"

namespace avspeech {

namespace asio = boost::asio;

// Carries the engine thread's news to the network thread. Shared with every SinkWriter so
// it outlives the queue if the engine is still finishing an utterance. Timeline chunks wait in
// a mailbox as well as being posted: the engine hands a chunk over before its audio, but the
// network thread may poll the clock (an anchor of that audio) before the posted chunk's turn
// comes, so the anchor feed empties the mailbox first (SpeechQueue::publish_pending).
class SpeechQueue::EngineBridge final : public TimelineListener,
                                        public std::enable_shared_from_this<EngineBridge> {
 public:
  EngineBridge(asio::io_context& io, SpeechQueue* queue) : io_(io), queue_(queue) {}
  void detach() { queue_ = nullptr; }  // network thread only

  void on_timeline(UtteranceId id, const TimelineChunk& chunk) override {
    {
      const std::lock_guard lock(mutex_);
      arrived_.emplace_back(id, chunk);
    }
    post([this](SpeechQueue& q) { deliver(q); });
    // The engine thread goes on synthesizing at full speed. The network thread it has just
    // woken is often queued on this very CPU (the scheduler places a wakee near its waker),
    // and the kernel's scheduler (EEVDF, Linux 6.6 on) lets the running thread finish its
    // slice first: on 2 CPUs an utterance's first chunk waited 1-3 ms for the network thread
    // (p50 1.8 ms, 2026-12-22). Yielding hands over the CPU at once. Only for the first
    // chunk: the later ones are seconds ahead of their sound, and a yield costs 1-3 us.
    if (id != last_yielded_for_) {
      last_yielded_for_ = id;
      sched_yield();
    }
  }
  void on_utterance_finished(UtteranceId id, const SynthesisOutcome& outcome) override {
    post([id, outcome](SpeechQueue& q) { q.on_synthesized(id, outcome); });
  }
  // Network thread: the chunks arrived so far, in their order, to the queue.
  void deliver(SpeechQueue& q) {
    std::vector<std::pair<UtteranceId, TimelineChunk>> taken;
    {
      const std::lock_guard lock(mutex_);
      taken.swap(arrived_);
    }
    for (const auto& [id, chunk] : taken) q.on_timeline(id, chunk);
  }

 private:
  template <typename F>
  void post(F f) {
    asio::post(io_, [this, keep = shared_from_this(), f = std::move(f)] {
      if (queue_) f(*queue_);
    });
  }

  asio::io_context& io_;
  SpeechQueue* queue_;
  UtteranceId last_yielded_for_ = 0;  // engine thread only
  std::mutex mutex_;
  std::vector<std::pair<UtteranceId, TimelineChunk>> arrived_;  // guarded by mutex_
};

SpeechQueue::SpeechQueue(asio::io_context& io, SpeechEngine& engine, AudioSink& sink, Utterances& utterances,
                         Clients& clients, Logger& log, std::size_t max_queued_utterances)
    : io_(io), engine_(engine), sink_(sink), utterances_(utterances), clients_(clients), log_(log),
      max_queued_(max_queued_utterances), bridge_(std::make_shared<EngineBridge>(io, this)) {}

SpeechQueue::~SpeechQueue() { bridge_->detach(); }

std::optional<ServerTime> SpeechQueue::start_dac(Reply& reply, std::int64_t heard_at_ns) {
  // Any int64 may arrive: the differences saturate (INT64_MIN is very long ago, not an overflow).
  const ServerTime heard_at = from_ns(heard_at_ns);
  const ServerTime now = server_now();
  if (heard_at <= now) {
    const auto late = std::chrono::duration_cast<std::chrono::milliseconds>(saturating_sub(now, heard_at));
    reply.error(v1::ERROR_INVALID_ARGUMENT, "the start time has passed (" + std::to_string(late.count()) + " ms ago)");
    return std::nullopt;
  }
  if (saturating_sub(heard_at, now) > protocol::kMaxScheduleAhead) {
    reply.error(v1::ERROR_INVALID_ARGUMENT, "the start time is more than an hour ahead");
    return std::nullopt;
  }
  // The sink schedules by DAC time; what is heard comes the extra output latency later.
  return heard_at - sink_.clock().extra_output_latency();
}

std::optional<v1::SpeakAccepted> SpeechQueue::enqueue(Reply& reply, Work work, bool interrupt,
                                                      std::optional<std::int64_t> heard_at_ns) {
  std::optional<ServerTime> start;
  if (heard_at_ns && !(start = start_dac(reply, *heard_at_ns))) return std::nullopt;
  const std::size_t live = utterances_.live();
  if (!interrupt && live >= max_queued_) {
    reply.error(v1::ERROR_QUEUE_FULL, "the speech queue holds " + std::to_string(live) + " utterances, its limit");
    return std::nullopt;
  }
  auto consumer = std::make_shared<SinkWriter>(sink_, bridge_, start);
  UtteranceId id = 0;
  try {
    // A refused interrupting request must not have stopped anything: check, then stop, then queue.
    if (auto* speech = std::get_if<SpeechRequest>(&work)) engine_.check(*speech);
    if (auto* stream = std::get_if<StreamWork>(&work)) engine_.check_settings(stream->settings);
    if (auto* task = std::get_if<TaskWork>(&work))
      task->has_text ? engine_.check(task->settings) : engine_.check_settings(task->settings);
    if (interrupt) stop_all();
    if (auto* speech = std::get_if<SpeechRequest>(&work)) {
      id = engine_.enqueue(std::move(*speech), std::move(consumer));
    } else if (auto* stream = std::get_if<StreamWork>(&work)) {
      id = engine_.enqueue_stream(std::move(stream->settings), std::move(stream->text), std::move(consumer));
    } else if (auto* task = std::get_if<TaskWork>(&work)) {
      id = engine_.enqueue_task(std::move(task->task), std::move(consumer));
    } else {
      id = engine_.enqueue_generated(std::get<std::shared_ptr<UtteranceSource>>(std::move(work)), std::move(consumer));
    }
  } catch (const std::invalid_argument& e) {
    reply.error(v1::ERROR_INVALID_ARGUMENT, e.what());
    return std::nullopt;
  } catch (const std::exception& e) {
    reply.error(v1::ERROR_SHUTTING_DOWN, e.what());
    return std::nullopt;
  }
  const auto position = static_cast<std::uint32_t>(utterances_.live());
  utterances_.add(id, {reply.request_id(), reply.link().link_id()}, engine_.sample_rate());
  v1::SpeakAccepted accepted;
  accepted.set_utterance(id);
  accepted.set_queue_position(position);
  return accepted;
}

void SpeechQueue::stop_all() {
  engine_.cancel_all();
  sink_.flush();
  sink_.set_paused(false);
  // From now on none of them is playing or queued, though the clock reports the stop only
  // once the flush reaches the device.
  utterances_.cancel_all();
}

bool SpeechQueue::stop(UtteranceId id) {
  if (!utterances_.cancel(id)) return false;
  engine_.cancel(id);
  if (!sink_.discard(id)) {
    // Sixteen discards not yet taken by the audio callback: it has stopped calling back, so
    // nothing plays anyway; stopping everything is what is left to keep the promise.
    log_.warn("utterance " + std::to_string(id) + ": the sink takes no more discards; stopping everything");
    stop_all();
  }
  return true;
}

void SpeechQueue::shut_down() {
  engine_.cancel_all();
  sink_.flush();
}

void SpeechQueue::on_timeline(UtteranceId id, const TimelineChunk& chunk) {
  Utterance* u = utterances_.find(id);
  if (!u) return;
  try {
    u->timeline.append(chunk);
  } catch (const std::exception& e) {
    log_.error("utterance " + std::to_string(id) + ": " + e.what());
    return;
  }
  // Chunks that arrive while one waits to go out travel with it: a burst of synthesis
  // reaches each display as one message, so a fan-out to many displays costs one encoding
  // and one send per display for the burst, not one per chunk.
  if (auto waiting = unpublished_.find(id); waiting != unpublished_.end()) return extend(waiting->second, chunk);
  unpublished_.emplace(id, chunk);
  asio::post(io_, [this, id] { publish_timeline(id); });
}

void SpeechQueue::publish_pending() {
  bridge_->deliver(*this);
  while (!unpublished_.empty()) publish_timeline(unpublished_.begin()->first);
}

void SpeechQueue::publish_timeline(UtteranceId id) {
  auto waiting = unpublished_.find(id);
  if (waiting == unpublished_.end()) return;
  v1::Envelope m;
  *m.mutable_timeline() = to_proto(waiting->second, id, engine_.sample_rate());
  unpublished_.erase(waiting);
  clients_.broadcast_to_displays(m);
}

void SpeechQueue::on_synthesized(UtteranceId id, const SynthesisOutcome& outcome) {
  Utterance* u = utterances_.find(id);
  if (!u) return;
  u->synthesized = true;
  for (const auto& p : outcome.unmapped) log_.warn("phoneme \"" + p + "\" has no viseme mapping");
  for (const auto& note : outcome.notes) {
    log_.info("utterance " + std::to_string(id) + ": " + note);
    u->notes += (u->notes.empty() ? "" : "; ") + note;
  }
  using End = SynthesisOutcome::End;
  if (outcome.end == End::failed) {
    utterances_.end(id, v1::UtteranceEvent::FAILED, server_now(), outcome.error);
  } else if (!u->started && (outcome.end == End::cancelled || outcome.samples == 0)) {
    // Nothing of it will be heard: there will be no anchor to end it.
    utterances_.end(id, outcome.end == End::cancelled ? v1::UtteranceEvent::CANCELLED : v1::UtteranceEvent::FINISHED,
                    server_now());
  }
}

}  // namespace avspeech
