#include "server/live/live_input.hpp"

#include <algorithm>
#include <cmath>

#include "common/protocol_constants.hpp"

namespace avspeech::live {

namespace asio = boost::asio;

namespace {

bool ends_utterance(v1::UtteranceEvent::Kind kind) {
  return kind == v1::UtteranceEvent::FINISHED || kind == v1::UtteranceEvent::CANCELLED ||
         kind == v1::UtteranceEvent::FAILED;
}

int ms_of(double seconds) { return static_cast<int>(std::lround(seconds * 1000)); }

}  // namespace

LiveInput::LiveInput(asio::io_context& io, ClientHandler& service, PortAudioCapture& capture, LiveInputOptions options,
                     Logger& log, std::uint64_t link_id)
    : service_(service), capture_(capture), options_(std::move(options)), log_(log), link_id_(link_id),
      timer_(io), segmenter_(options_.settings, capture.sample_rate(), capture.channels()) {
  // One drain's worth at a time; a drain that finds more (the thread was held up) loops.
  captured_.resize(static_cast<std::size_t>(capture.sample_rate() / 10) * static_cast<std::size_t>(capture.channels()));
}

LiveInput::~LiveInput() { timer_.cancel(); }

void LiveInput::start() {
  v1::Envelope hello;
  hello.mutable_hello()->set_protocol_version(protocol::kVersion);
  hello.mutable_hello()->set_role(v1::ROLE_CONTROL);
  hello.mutable_hello()->set_client_name("live input");
  hello.mutable_hello()->set_token(options_.token);
  service_.on_message(*this, hello);
  if (closed_) return;  // refused; logged in on_error
  v1::Request subscribe;
  subscribe.mutable_subscribe();  // STARTED says how late the live audio is heard; FAILED why it is not
  submit(std::move(subscribe), {Sent::subscribe});

  const LiveInputSettings& s = options_.settings;
  const auto held = std::max(s.pre_roll, options_.look_ahead);
  const double total_s = static_cast<double>(held.count()) / 1000 + capture_.reported_latency_s() +
                         options_.sink_latency_s + static_cast<double>(options_.extra_output_latency.count()) / 1000;
  log_.info("live: capturing from " + capture_.description() + "; what it hears is heard from the sink at least " +
            std::to_string(ms_of(total_s)) + " ms later: the look-ahead " +
            std::to_string(options_.look_ahead.count()) + " ms" +
            (s.pre_roll > options_.look_ahead ? " (the pre-roll, " + std::to_string(s.pre_roll.count()) +
                                                    " ms, is longer: it counts instead)"
                                              : "") +
            " + the capture's input latency " + std::to_string(ms_of(capture_.reported_latency_s())) +
            " ms + the sink's output latency " + std::to_string(ms_of(options_.sink_latency_s)) + " ms" +
            (options_.extra_output_latency.count() > 0
                 ? " + the extra output latency " + std::to_string(options_.extra_output_latency.count()) + " ms"
                 : "") +
            "; voice above " + std::to_string(static_cast<int>(std::lround(s.onset_db))) + " dBFS for " +
            std::to_string(s.onset.count()) + " ms opens an utterance, " + std::to_string(s.hangover.count()) +
            " ms below " + std::to_string(static_cast<int>(std::lround(s.release_db))) + " dBFS closes it");

  // What the ring holds was recorded before anyone listened.
  capture_.discard_buffered();
  first_recording_frame_ = capture_.next_frame();
  lost_seen_ = capture_.frames_lost();
  overflows_seen_ = capture_.device_overflows();
  next_drain_ = std::chrono::steady_clock::now();
  schedule_drain();
}

void LiveInput::stop() {
  if (closed_) return;
  timer_.cancel();
  steps_.clear();
  segmenter_.finish(steps_);
  for (auto& step : steps_) carry(step);
  const Counters c = counters();
  log_.info("live: stopped after " + std::to_string(c.utterances) + " utterances; " +
            std::to_string(frames_ms(c.dropped_frames)) + " ms of captured audio refused, " +
            std::to_string(frames_ms(c.lost_frames)) + " ms lost to a full capture buffer, " +
            std::to_string(c.device_overflows) + " device overflows");
  closed_ = true;
  service_.on_disconnect(*this);
}

LiveInput::Counters LiveInput::counters() const {
  Counters c = counters_;
  c.lost_frames = capture_.frames_lost();
  c.device_overflows = capture_.device_overflows();
  return c;
}

// --- reading the capture ------------------------------------------------------------------

void LiveInput::schedule_drain() {
  // On a fixed grid, so that a late wake-up does not push every later one back.
  const auto now = std::chrono::steady_clock::now();
  next_drain_ += options_.settings.drain_period;
  if (next_drain_ < now) next_drain_ = now + options_.settings.drain_period;
  timer_.expires_at(next_drain_);
  timer_.async_wait([this](boost::system::error_code ec) {
    if (ec || closed_) return;
    drain();
    schedule_drain();
  });
}

void LiveInput::drain() {
  steps_.clear();
  for (;;) {
    const std::size_t n = capture_.read(captured_);
    if (n == 0) break;
    segmenter_.add(std::span<const std::int16_t>(captured_.data(), n), steps_);
    if (n < captured_.size()) break;
  }
  // Frames lost while the ring was full came after what it held.
  if (const std::uint64_t lost = capture_.frames_lost(); lost != lost_seen_) {
    segmenter_.lost(lost - lost_seen_);
    log_.peer("live", LogLevel::warning,
              "live: " + std::to_string(frames_ms(lost - lost_seen_)) +
                  " ms of captured audio lost: the capture buffer was full (the network thread was held up)");
    lost_seen_ = lost;
  }
  if (const std::uint64_t overflows = capture_.device_overflows(); overflows != overflows_seen_) {
    log_.peer("live", LogLevel::warning,
              "live: the input device overflowed " + std::to_string(overflows - overflows_seen_) +
                  " times (PortAudio's callback came too late for it): some captured audio is missing");
    overflows_seen_ = overflows;
  }
  for (auto& step : steps_) carry(step);
}

void LiveInput::carry(SegmentStep& step) {
  const std::uint64_t frames = step.samples.size() / static_cast<std::size_t>(capture_.channels());
  switch (step.kind) {
    case SegmentStep::Kind::open: {
      current_ = Current{};
      v1::Request r;
      auto& open = *r.mutable_open_audio();
      open.mutable_format()->set_sample_rate(capture_.sample_rate());
      open.mutable_format()->set_channels(static_cast<std::uint32_t>(capture_.channels()));
      open.mutable_format()->set_encoding(v1::AudioFormat::S16LE);
      open.set_voice(options_.voice);
      if (options_.settings.look_ahead.count() > 0)
        open.set_look_ahead_ms(static_cast<std::uint32_t>(options_.settings.look_ahead.count()));
      open.set_pcm(pcm_bytes(step.samples));
      // The pre-roll's first sample reached this reader as many frames before the newest one
      // as lie between them (the newest arrived within a drain period of now).
      const std::uint64_t behind = segmenter_.frames_seen() - step.first_frame;
      const ServerTime reached = server_now() - Nanoseconds(static_cast<std::int64_t>(behind) * 1'000'000'000 /
                                                            capture_.sample_rate());
      const std::uint64_t id = next_request_id_;
      current_->open_request = id;
      open_first_sample_[id] = {reached, capture_.captured_at(first_recording_frame_ + step.first_frame)};
      submit(std::move(r), {Sent::open, frames});
      return;
    }
    case SegmentStep::Kind::append: {
      if (!current_ || current_->abandoned) return refused("", frames);
      if (frames == 0) return;
      v1::Request r;
      r.mutable_append_audio()->set_stream(current_->stream);
      r.mutable_append_audio()->set_pcm(pcm_bytes(step.samples));
      submit(std::move(r), {Sent::append, frames, current_->stream});
      return;
    }
    case SegmentStep::Kind::close: {
      const std::optional<Current> ending = std::exchange(current_, std::nullopt);
      if (!ending || ending->abandoned) return refused("", frames);
      v1::Request r;
      r.mutable_close_audio()->set_stream(ending->stream);
      r.mutable_close_audio()->set_pcm(pcm_bytes(step.samples));
      submit(std::move(r), {Sent::close, frames, ending->stream, frames > 0});
      return;
    }
  }
}

std::string LiveInput::pcm_bytes(const std::vector<std::int16_t>& samples) const {
  std::string bytes(samples.size() * 2, '\0');
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const auto u = static_cast<std::uint16_t>(samples[i]);
    bytes[2 * i] = static_cast<char>(u & 0xff);
    bytes[2 * i + 1] = static_cast<char>(u >> 8);
  }
  return bytes;
}

std::int64_t LiveInput::frames_ms(std::uint64_t frames) const {
  return static_cast<std::int64_t>(frames * 1000 / static_cast<std::uint64_t>(capture_.sample_rate()));
}

// --- talking to the service ---------------------------------------------------------------

std::uint64_t LiveInput::submit(v1::Request request, Pending pending) {
  const std::uint64_t id = next_request_id_++;
  if (closed_ || !welcomed_) {
    if (pending.frames > 0) refused("", pending.frames);
    return id;
  }
  request.set_id(id);
  pending_[id] = pending;
  v1::Envelope e;
  *e.mutable_request() = std::move(request);
  service_.on_message(*this, e);  // answers arrive through send(), possibly at once
  return id;
}

void LiveInput::send(const v1::Envelope& message) {
  if (closed_) return;
  if (message.has_welcome()) {
    welcomed_ = true;
  } else if (message.has_result()) {
    on_result(message.result());
  } else if (message.has_error()) {
    on_error(message.error());
  } else if (message.has_utterance_event()) {
    on_utterance_event(message.utterance_event());
  }
}

void LiveInput::close_after_flush() {
  if (closed_) return;
  closed_ = true;
  timer_.cancel();
  log_.error("live: the speech service closed the live input's connection; nothing captured is played any more");
  service_.on_disconnect(*this);
}

void LiveInput::on_result(const v1::Result& result) {
  const auto it = pending_.find(result.request_id());
  if (it == pending_.end()) return;
  const Pending pending = it->second;
  pending_.erase(it);
  if (pending.what == Sent::subscribe) return;
  if (pending.what == Sent::open && result.has_audio()) {
    const std::uint64_t utterance = result.audio().utterance();
    ++counters_.utterances;
    if (current_ && current_->open_request == result.request_id()) current_->stream = utterance;
    if (const auto first = open_first_sample_.find(result.request_id()); first != open_first_sample_.end()) {
      utterance_first_sample_[utterance] = first->second;
      open_first_sample_.erase(first);
    }
    log_.debug("live: voice heard; utterance " + std::to_string(utterance) + " opened with " +
               std::to_string(frames_ms(pending.frames)) + " ms of pre-roll");
  }
  accepted();
}

void LiveInput::on_error(const v1::Error& error) {
  if (!welcomed_) {
    log_.error("live: the speech service refused the live input: " + error.message());
    return;
  }
  const auto it = pending_.find(error.request_id());
  if (it == pending_.end()) return;
  const Pending pending = it->second;
  pending_.erase(it);
  open_first_sample_.erase(error.request_id());
  switch (pending.what) {
    case Sent::subscribe:
      log_.warn("live: cannot subscribe to utterance events (" + error.message() + ")");
      return;
    case Sent::open:
      if (current_ && current_->open_request == error.request_id()) current_->abandoned = true;
      return refused(error.message(), pending.frames);
    case Sent::append:
      // A full stream buffer refuses this piece only; anything else (the utterance was stopped,
      // the stream is gone) ends what can be sent of this utterance.
      if (error.code() != v1::ERROR_QUEUE_FULL && current_ && current_->stream == pending.stream)
        current_->abandoned = true;
      return refused(error.message(), pending.frames);
    case Sent::close:
      refused(error.message(), pending.frames);
      // Its last piece did not fit: the stream must still be closed, or it would stay open until
      // the service's idle timeout.
      if (error.code() == v1::ERROR_QUEUE_FULL && pending.had_audio) {
        v1::Request r;
        r.mutable_close_audio()->set_stream(pending.stream);
        submit(std::move(r), {Sent::close, 0, pending.stream});
      }
      return;
  }
}

void LiveInput::refused(const std::string& why, std::uint64_t frames) {
  counters_.dropped_frames += frames;
  dropped_since_logged_ += frames;
  if (refusing_ || frames == 0) return;
  refusing_ = true;
  log_.warn("live: the speech service refused live audio" + (why.empty() ? std::string() : " (" + why + ")") +
            "; what is captured is dropped until it takes it again");
}

void LiveInput::accepted() {
  if (!refusing_) return;
  refusing_ = false;
  log_.info("live: the speech service takes the live audio again; " + std::to_string(frames_ms(dropped_since_logged_)) +
            " ms of it were dropped meanwhile");
  dropped_since_logged_ = 0;
}

void LiveInput::on_utterance_event(const v1::UtteranceEvent& e) {
  const auto it = utterance_first_sample_.find(e.utterance());
  if (it == utterance_first_sample_.end()) return;  // not live audio
  const std::string name = "live: utterance " + std::to_string(e.utterance());
  if (e.kind() == v1::UtteranceEvent::STARTED) {
    const FirstSample& first = it->second;
    const auto ms_between = [](ServerTime from, ServerTime to) {
      return std::to_string(static_cast<long long>(std::llround(static_cast<double>((to - from).count()) / 1e6)));
    };
    // The server's own share is exact; the capture's comes from PortAudio's input times, which
    // a sound server's plugin may misstate (a PulseAudio monitor's has been seen 700 ms off).
    const std::string line = name + " is heard " + ms_between(first.reached, from_ns(e.server_time_ns())) +
                             " ms after its first sample reached avspeechd" +
                             (first.captured ? " (PortAudio dates its capture " +
                                                   ms_between(*first.captured, first.reached) + " ms before that)"
                                             : std::string());
    if (!std::exchange(delay_reported_, true)) log_.info(line);
    else log_.debug(line);
  } else if (e.kind() == v1::UtteranceEvent::FAILED) {
    log_.peer("live", LogLevel::warning, name + " failed: " + e.message());
  }
  if (ends_utterance(e.kind())) utterance_first_sample_.erase(it);
}

}  // namespace avspeech::live
