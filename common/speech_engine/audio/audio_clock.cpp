#include "common/speech_engine/audio/audio_clock.hpp"

#include <algorithm>
#include <cmath>

namespace avspeech {
namespace {
constexpr std::int64_t kWindowNs = 4'000'000'000;    // ticks used for the rate estimate
constexpr std::int64_t kMinFitSpanNs = 200'000'000;  // until then: nominal rate, raw DAC times
// A tick whose DAC time lies this far off the fitted line means the device's timing jumped
// (a stall, an xrun, a resumed suspend): the fit starts anew. Device DAC times scatter by
// well under 1 ms about the line (docs/benchmarks.md), so 5 ms never fires on jitter alone.
constexpr std::int64_t kOffLineJumpNs = 5'000'000;
constexpr std::int64_t kPeriodicNs = 900'000'000;  // under a second between anchors, ticks included
}  // namespace

AudioClock::AudioClock(AudioRenderer& renderer, int nominal_rate)
    : renderer_(renderer), nominal_rate_(nominal_rate), rate_hz_(nominal_rate) {}

void AudioClock::add_tick(const PlaybackEvent& e) {
  const bool jumped = fitted_ ? std::llabs(time_of_frame(e.device_frame, e.dac_ns) - e.dac_ns) > kOffLineJumpNs
                              : !ticks_.empty() && std::llabs(e.dac_ns - ticks_.back().dac_ns -
                                                              std::llround(static_cast<double>(e.device_frame -
                                                                                               ticks_.back().device_frame) *
                                                                           1e9 / nominal_rate_)) > kOffLineJumpNs;
  if (jumped) {
    // The device's timing jumped (a stall, an xrun): start a new fit at the nominal rate,
    // and tell the clients at once rather than at the next periodic anchor.
    ticks_.clear();
    fitted_ = false;
    rate_hz_ = nominal_rate_;
    anchor_now_ = true;
  }
  ticks_.push_back({e.dac_ns, e.device_frame});
  while (ticks_.size() > 2 && ticks_.back().dac_ns - ticks_.front().dac_ns > kWindowNs) ticks_.pop_front();
  if (ticks_.back().dac_ns - ticks_.front().dac_ns < kMinFitSpanNs) return;

  // Least squares of time against frame, relative to the window's first tick.
  const Tick origin = ticks_.front();
  double sf = 0, st = 0, sff = 0, sft = 0;
  for (const Tick& t : ticks_) {
    const double f = static_cast<double>(t.device_frame - origin.device_frame);
    const double y = static_cast<double>(t.dac_ns - origin.dac_ns);
    sf += f; st += y; sff += f * f; sft += f * y;
  }
  const double n = static_cast<double>(ticks_.size());
  const double denominator = n * sff - sf * sf;
  if (denominator <= 0) return;
  const double slope = (n * sft - sf * st) / denominator;
  const double intercept = (st - slope * sf) / n;
  if (!(slope > 0)) return;
  ns_per_frame_ = slope;
  base_frame_ = origin.device_frame;
  base_ns_ = origin.dac_ns + std::llround(intercept);
  fitted_ = true;
  rate_hz_ = 1e9 / slope;
}

std::int64_t AudioClock::time_of_frame(std::int64_t device_frame, std::int64_t raw_dac_ns) const {
  if (!fitted_) return raw_dac_ns;
  return base_ns_ + std::llround(static_cast<double>(device_frame - base_frame_) * ns_per_frame_);
}

std::int64_t AudioClock::heard_at(std::int64_t device_frame, std::int64_t raw_dac_ns) const {
  return time_of_frame(device_frame, raw_dac_ns) + extra_latency_.count();
}

void AudioClock::issue(const PlaybackEvent& e, AudioAnchor::Reason reason, ServerTime now,
                       std::vector<AudioAnchor>& out) {
  AudioAnchor a;
  last_event_heard_ns_ = heard_at(e.device_frame, e.dac_ns);
  a.server_time = from_ns(last_event_heard_ns_);
  a.utterance = e.utterance;
  a.position = e.position;
  a.rate_millihertz = std::llround(rate_hz_ * 1000.0);
  a.state = e.state;
  a.reason = reason;
  if (reason == AudioAnchor::Reason::periodic && !anchor_now_) continue_previous_line(a);
  if (a.state != PlaybackState::playing) stop_where_previous_line_arrives(a, now);
  history_.add(a);
  out.push_back(a);
}

// A periodic anchor from the re-fitted line can place its sample a little behind where the
// previous anchor's line has it by then: the fit moves by a fraction of a millisecond as
// ticks enter and leave its window (6.8 samples, 0.3 ms, seen under the sanitizers). Taken as
// it is, every reader's position would step back. Such an anchor starts instead where the
// previous line is at its time and runs slower by just enough to be back on the fitted line
// by the next periodic anchor: 0.3 ms over 0.9 s is 330 ppm slower, which no face can show.
// A larger difference is the device's timing jumping (kOffLineJumpNs): that is shown as it is.
void AudioClock::continue_previous_line(AudioAnchor& a) const {
  const AudioAnchor* previous = history_.latest();
  if (!previous || previous->state != PlaybackState::playing || a.state != PlaybackState::playing ||
      previous->utterance != a.utterance || previous->server_time > a.server_time)
    return;
  const double on_previous_line = std::ceil(previous->position_at(a.server_time));
  const double behind = on_previous_line - static_cast<double>(a.position);
  if (behind <= 0 || behind * 1e9 / rate_hz_ > static_cast<double>(kOffLineJumpNs)) return;
  a.position = static_cast<SampleIndex>(on_previous_line);
  a.rate_millihertz = std::llround((rate_hz_ - behind * 1e9 / static_cast<double>(kPeriodicNs)) * 1000.0);
}

// An anchor that stops the position (an end, a stop, a pause, an underrun) is dated by the
// line fitted now, while the playing anchor before it may run ahead of that line: by up to a
// sample (its ceiling) almost always, by up to kOffLineJumpNs while it slews off a re-fit.
// Taken as it is, readings would pass the stop's sample and fall back to it. It is dated
// instead where the previous line reaches its sample: that much earlier, but never before
// the previous anchor nor before `now`, the readings already given (a stop read only after
// it is heard can still step back; the output latency makes that rare).
void AudioClock::stop_where_previous_line_arrives(AudioAnchor& a, ServerTime now) const {
  const AudioAnchor* previous = history_.latest();
  if (!previous || previous->state != PlaybackState::playing || previous->utterance != a.utterance ||
      previous->server_time > a.server_time || previous->rate_millihertz <= 0)
    return;
  const double overshoot = previous->position_at(a.server_time) - static_cast<double>(a.position);
  if (overshoot <= 0 || overshoot * 1e9 / rate_hz_ > static_cast<double>(kOffLineJumpNs)) return;
  if (a.position < previous->position) return;  // stopped behind where the line starts: nothing to move to
  const double to_arrive_ns =
      static_cast<double>(a.position - previous->position) * 1e12 / static_cast<double>(previous->rate_millihertz);
  const ServerTime arrives = previous->server_time + Nanoseconds(static_cast<std::int64_t>(std::floor(to_arrive_ns)));
  a.server_time = std::min(a.server_time, std::max({arrives, now, previous->server_time}));
}

std::vector<AudioAnchor> AudioClock::poll(ServerTime now) {
  std::vector<AudioAnchor> out;
  while (auto e = renderer_.events().pop()) {
    if (e->kind == AudioAnchor::Reason::periodic) {
      add_tick(*e);
      last_tick_ = *e;
    } else {
      issue(*e, e->kind, now, out);
    }
  }
  const AudioAnchor* newest = history_.latest();
  const bool due = !newest || to_ns(now) - to_ns(newest->server_time) >= kPeriodicNs;
  // A tick no later than the newest event would describe a state already superseded. (Its
  // frame's own time, not the anchor's: a stop may be dated a little earlier than its frame.)
  const bool fresh = last_tick_ && (!newest || heard_at(last_tick_->device_frame, last_tick_->dac_ns) >
                                                   std::max(to_ns(newest->server_time), last_event_heard_ns_));
  if ((due || anchor_now_) && fresh) {
    issue(*last_tick_, AudioAnchor::Reason::periodic, now, out);
    anchor_now_ = false;
  }
  return out;
}

std::optional<AudioAnchor> AudioClock::latest() const {
  if (const AudioAnchor* a = history_.latest()) return *a;
  return std::nullopt;
}

}  // namespace avspeech
