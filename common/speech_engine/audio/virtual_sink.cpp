#include "common/speech_engine/audio/virtual_sink.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

#include "common/json_line.hpp"

namespace avspeech {

VirtualSink::VirtualSink(Options options)
    : AudioSink(options.sample_rate, 1 << 16),
      options_(options),
      true_rate_(options.sample_rate * (1.0 + options.drift_ppm * 1e-6)),
      start_(server_now()) {
  thread_ = std::thread([this] { run(); });
}

VirtualSink::~VirtualSink() {
  stopping_ = true;
  thread_.join();
}

std::string VirtualSink::description() const {
  std::ostringstream s;
  s << "virtual sink (" << options_.sample_rate << " Hz, latency "
    << std::chrono::duration<double, std::milli>(options_.latency).count() << " ms, drift " << options_.drift_ppm
    << " ppm)";
  return s.str();
}

ServerTime VirtualSink::dac_time_of(std::int64_t device_frame) const {
  return start_ + options_.latency + Nanoseconds{std::llround(static_cast<double>(device_frame) * 1e9 / true_rate_)};
}

std::int64_t VirtualSink::frames_played_by(ServerTime t) const {
  const double seconds = static_cast<double>((t - start_ - options_.latency).count()) * 1e-9;
  return static_cast<std::int64_t>(std::floor(seconds * true_rate_));
}

void VirtualSink::run() {
  std::vector<std::int16_t> buffer(static_cast<std::size_t>(options_.sample_rate / 10));
  std::array<RenderedRun, 32> runs{};
  const double frame_ns = 1e9 / true_rate_;
  std::int64_t consumed = 0;
  ServerTime wake = start_;
  while (!stopping_.load()) {
    wake += options_.period;
    std::this_thread::sleep_until(wake);
    const double elapsed = static_cast<double>((server_now() - start_).count()) * 1e-9;
    std::int64_t due = static_cast<std::int64_t>(std::floor(elapsed * true_rate_)) - consumed;
    while (due > 0) {
      const auto n = static_cast<std::size_t>(std::min<std::int64_t>(due, static_cast<std::int64_t>(buffer.size())));
      const std::size_t used = renderer().render(std::span(buffer.data(), n), to_ns(dac_time_of(consumed)), frame_ns,
                                                 options_.keep_record ? std::span(runs) : std::span<RenderedRun>());
      if (options_.keep_record) {
        std::lock_guard lock(record_mutex_);
        record_.insert(record_.end(), runs.begin(), runs.begin() + static_cast<std::ptrdiff_t>(used));
      }
      consumed += static_cast<std::int64_t>(n);
      due -= static_cast<std::int64_t>(n);
    }
  }
}

std::optional<VirtualSink::Heard> VirtualSink::heard_at(ServerTime t) const {
  const std::int64_t frame = frames_played_by(t);
  if (frame < 0) return Heard{};
  std::lock_guard lock(record_mutex_);
  auto it = std::upper_bound(record_.begin(), record_.end(), frame,
                             [](std::int64_t f, const RenderedRun& r) { return f < r.device_frame; });
  if (it == record_.begin()) return std::nullopt;
  --it;
  if (frame >= it->device_frame + it->frames) return std::nullopt;  // not consumed yet
  if (it->utterance == 0) return Heard{};
  return Heard{it->utterance, it->position + (frame - it->device_frame)};
}

void VirtualSink::write_record(std::ostream& out) const {
  JsonLine header;
  header.add("start_ns", to_ns(start_))
      .add("latency_ns", static_cast<std::int64_t>(options_.latency.count()))
      .add("frames_per_second", true_rate_)
      .add("sample_rate", static_cast<std::int64_t>(options_.sample_rate));
  out << header.str() << "\n";
  std::lock_guard lock(record_mutex_);
  for (const auto& run : record_) {
    JsonLine line;
    line.add("device_frame", run.device_frame)
        .add("frames", run.frames)
        .add("utterance", static_cast<std::int64_t>(run.utterance))
        .add("position", run.position);
    out << line.str() << "\n";
  }
}

}  // namespace avspeech
