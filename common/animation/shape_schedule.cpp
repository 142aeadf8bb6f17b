#include "common/animation/shape_schedule.hpp"

#include <algorithm>

namespace avspeech::animation {

std::size_t ShapeSchedule::index_at(double t) const {
  const auto it = std::upper_bound(shapes.begin(), shapes.end(), t, [](double v, const Shape& s) { return v < s.start; });
  return it == shapes.begin() ? 0 : static_cast<std::size_t>(it - shapes.begin()) - 1;
}

std::pair<std::size_t, std::size_t> ShapeSchedule::range(double from, double to) const {
  const auto first = std::partition_point(shapes.begin(), shapes.end(), [&](const Shape& s) { return s.end < from; });
  const auto last = std::partition_point(first, shapes.end(), [&](const Shape& s) { return s.start <= to; });
  return {static_cast<std::size_t>(first - shapes.begin()), static_cast<std::size_t>(last - shapes.begin())};
}

ShapeSchedule gather_shapes(const UtteranceTimeline* timeline, double from, double to, std::size_t margin) {
  ShapeSchedule out;
  if (timeline == nullptr || timeline->visemes().empty()) {
    out.shapes.push_back({Viseme::sil, -kForever, kForever, -kForever, kForever});
    return out;
  }
  const auto& segments = timeline->visemes();
  const double rate = timeline->sample_rate();
  const auto from_samples = static_cast<SampleIndex>(from * rate) - 1;
  const auto to_samples = static_cast<SampleIndex>(to * rate) + 1;
  // Segments are sorted and do not overlap, so both their starts and their ends ascend.
  auto first = std::partition_point(segments.begin(), segments.end(),
                                    [&](const VisemeSegment& s) { return s.end() <= from_samples; });
  auto last = std::partition_point(first, segments.end(), [&](const VisemeSegment& s) { return s.start <= to_samples; });
  const auto m = static_cast<std::ptrdiff_t>(margin);
  first = first - std::min(m, first - segments.begin());
  last = last + std::min(m, segments.end() - last);
  if (first == last) {  // nothing near: place the nearest segment so the rest around it is right
    if (first == segments.end()) --first;
    else ++last;
  }

  auto seconds = [&](SampleIndex s) { return static_cast<double>(s) / rate; };
  out.shapes.reserve(static_cast<std::size_t>(2 * (last - first) + 2));
  const auto rest = [&](double a, double b) { out.shapes.push_back({Viseme::sil, a, b, a, b}); };
  if (first == segments.begin()) rest(-kForever, seconds(first->start));
  for (auto it = first; it != last; ++it) {
    const double start = seconds(it->start), end = seconds(it->end());
    if (!out.shapes.empty() && out.shapes.back().end < start) rest(out.shapes.back().end, start);  // a gap: nothing sounds
    out.shapes.push_back({it->viseme, start, end, start, end});
  }
  if (last == segments.end()) rest(out.shapes.back().end, kForever);
  return out;
}

}  // namespace avspeech::animation
