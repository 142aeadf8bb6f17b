#include "client/display/coverage_raster.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#include "client/display/geometry_math.hpp"

namespace avspeech::display {
namespace {

// Ellipses are polygons whose chords stray at most this far (pixels) from the true outline.
constexpr double kMaxChordError = 0.08;

// `c`, opaque, as the four bytes of one pixel.
std::uint32_t opaque_pixel(Rgba c) {
  const std::uint8_t bytes[4] = {c.r, c.g, c.b, 255};
  std::uint32_t v;
  std::memcpy(&v, bytes, 4);
  return v;
}

// A pixel's channels moved towards `colour` (an opaque_pixel) by `weight` / 256; the pixel
// stays opaque. Two channels per multiplication, each in 16 bits of its own: a channel's
// c * weight + p * (256 - weight) is at most 255 * 256, so it never reaches the next one,
// and each byte comes out as (c * weight + p * (256 - weight)) >> 8, as one at a time.
// (`inline`, as mark_changed: without it GCC -O2 called it per pixel, a tenth of a frame.)
inline void blend(std::uint8_t* p, std::uint32_t colour, int weight) {
  constexpr std::uint32_t kEven = 0x00FF00FF;  // bytes 0 and 2 (red, blue); shifted: 1 and 3
  const auto w = static_cast<std::uint32_t>(weight), keep = 256 - w;
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  const std::uint32_t even = (((colour & kEven) * w + (v & kEven) * keep) >> 8) & kEven;
  const std::uint32_t odd = (((colour >> 8) & kEven) * w + ((v >> 8) & kEven) * keep) & ~kEven;
  v = even | odd | opaque_pixel({0, 0, 0, 255});
  std::memcpy(p, &v, 4);
}

// `count` pixels from `p` set to `pixel`: eight at a time as one 32-byte copy (wide stores;
// a loop of 4-byte stores is not vectorized at -O2), the last eight over some of the ones
// before when `count` is not a multiple of eight (the same pixel: no loop of single ones).
void put_run(std::uint8_t* p, int count, std::uint32_t pixel) {
  if (count < 8) {
    for (int i = 0; i < count; ++i, p += 4) std::memcpy(p, &pixel, 4);
    return;
  }
  std::uint32_t eight[8];
  std::fill_n(eight, 8, pixel);
  std::uint8_t* const end = p + static_cast<std::size_t>(count) * 4;
  for (; end - p > 32; p += 32) std::memcpy(p, eight, 32);
  std::memcpy(end - 32, eight, 32);
}

// Which cells of a row an edge changed: one bit per cell, cell k in bit k % 64 of word k / 64.
constexpr int kCellsPerWord = 64;
constexpr std::uint64_t kAllCells = ~std::uint64_t{0};

int words_per_row(int stride) { return (stride + kCellsPerWord - 1) / kCellsPerWord; }

// Marks cells first..last of a row (0 <= first <= last) as changed.
// (Unsigned: a signed division and remainder by 64 are a few instructions more each, per row of an edge.)
inline void mark_changed(std::uint64_t* row_words, int first_cell, int last_cell) {
  constexpr unsigned kCells = kCellsPerWord;
  const auto first = static_cast<unsigned>(first_cell), last = static_cast<unsigned>(last_cell);
  const unsigned first_word = first / kCells, last_word = last / kCells;
  const std::uint64_t from_first = kAllCells << (first % kCells);
  const std::uint64_t up_to_last = kAllCells >> (kCells - 1 - last % kCells);
  if (first_word == last_word) {
    row_words[first_word] |= from_first & up_to_last;
    return;
  }
  row_words[first_word] |= from_first;
  for (unsigned word = first_word + 1; word < last_word; ++word) row_words[word] = kAllCells;
  row_words[last_word] |= up_to_last;
}

// Marks cells `cell` and `cell` + 1 (most rows of an edge: mark_changed's work without its choices).
inline void mark_pair_changed(std::uint64_t* row_words, int cell) {
  const auto first = static_cast<unsigned>(cell), word = first / kCellsPerWord, bit = first % kCellsPerWord;
  row_words[word] |= std::uint64_t{3} << bit;  // (the second bit is lost when the first is a word's last)
  if (bit == kCellsPerWord - 1) row_words[word + 1] |= 1;
}

double signed_area(std::span<const FPoint> pts) {
  double a = 0;
  for (std::size_t i = 0, n = pts.size(); i < n; ++i) {
    const FPoint& p = pts[i];
    const FPoint& q = pts[(i + 1) % n];
    a += p.x * q.y - q.x * p.y;
  }
  return a / 2;
}

}  // namespace

PixelBox& PixelBox::operator|=(const PixelBox& o) {
  if (o.empty()) return *this;
  if (empty()) return *this = o;
  x0 = std::min(x0, o.x0), y0 = std::min(y0, o.y0);
  x1 = std::max(x1, o.x1), y1 = std::max(y1, o.y1);
  return *this;
}

CoverageRaster::CoverageRaster() { path_.reserve(1024); }

void CoverageRaster::set_target(const Canvas& canvas, const Placement& place) {
  canvas_ = canvas;
  place_ = place;
}

std::string CoverageRaster::antialiasing_method() const {
  return antialias_ ? "analytic: exact pixel coverage at the output resolution (no supersampling)"
                    : "none (pixel centres)";
}

void CoverageRaster::fill(Rgba colour) {
  const std::uint32_t pixel = opaque_pixel(colour);
  for (int y = 0; y < canvas_.height; ++y)
    put_run(canvas_.pixels + static_cast<std::size_t>(y) * canvas_.pitch, canvas_.width, pixel);
  painted_ |= {0, 0, canvas_.width, canvas_.height};
}

inline FPoint CoverageRaster::to_pixels(FPoint q) const {
  const FPoint p = projection_(q);
  return {place_.cx + p.x * place_.scale, place_.cy + p.y * place_.scale};
}

// ---------------------------------------------------------------------------------------
// the rasterizer: each contour edge adds, to the cells of every scanline it crosses, how much
// the coverage of the row changes from the cell before; a running sum along the row then
// gives each pixel's covered area (non-zero winding, clamped to 1).

// Every point of every shape goes through here: one loop into which to_pixels and the head's
// projection are inlined.
void CoverageRaster::add_points(std::span<const FPoint> pts, bool reversed) {
  const std::size_t n = pts.size();
  for (std::size_t i = 0; i < n; ++i) path_.push_back(to_pixels(pts[reversed ? n - 1 - i : i]));
}

namespace {

// The cells of a path's box, as fill_path gives them to accumulate_edge: coverage deltas, rows
// of `stride` cells (the box's width and two: the deltas right of it), and the changed ones.
struct Cells {
  float* coverage;
  std::uint64_t* changed;  // rows of `words` words
  int stride, words, rows;
  double max_x;  // the box's width
};

// Adds the edge from a to b (in the box's pixels) to the cells' coverage deltas. (Not a member:
// fill_path is the one caller, into which it is then inlined, with what is the same for all a
// path's edges worked out there once.)
void accumulate_edge(const Cells& cells, double ax, double ay, double bx, double by) {
  const int stride = cells.stride, rows = cells.rows;
  const double max_x = cells.max_x;
  if (ay == by) return;
  double dir = 1;
  if (ay > by) {
    std::swap(ax, bx);
    std::swap(ay, by);
    dir = -1;
  }
  const double dxdy = (bx - ax) / (by - ay);
  // Truncation is floor for what is not negative: no call to floor() or ceil() per edge
  // (without SSE4.1 they are not one instruction).
  const int first = ay <= 0 ? 0 : static_cast<int>(std::min(ay, static_cast<double>(rows)));
  if (by <= 0) return;
  const int by_floor = static_cast<int>(std::min(by, static_cast<double>(rows)));
  const int last = std::min(rows, by_floor + (by_floor < by ? 1 : 0));
  if (first >= last) return;
  const int words = cells.words;
  float* row = cells.coverage + static_cast<std::size_t>(first) * stride;
  std::uint64_t* row_changed = cells.changed + static_cast<std::size_t>(first) * words;
  // The edge's part in each row runs from `top` to `bottom` (the first row's top is ay, or 0,
  // the last one's bottom by; the others' are the row's own: each row has some of the edge).
  // A row's top is the row before's bottom, and so is the edge's x there: worked out once.
  double top = std::max<double>(first, ay);
  double x_top = std::clamp(ax + (top - ay) * dxdy, 0.0, max_x);
  for (int y = first; y < last; ++y, row += stride, row_changed += words) {
    const double bottom = std::min<double>(y + 1, by);
    // Left of x = 0 and right of the box all cells are alike: clamping keeps the coverage.
    const double x_bottom = std::clamp(ax + (bottom - ay) * dxdy, 0.0, max_x);
    const double lo = std::min(x_top, x_bottom), hi = std::max(x_top, x_bottom);
    const double d = (bottom - top) * dir;
    top = bottom;
    x_top = x_bottom;
    // Area right of the edge from -inf to X, per unit of d: the edge crosses the scanline's
    // height linearly from lo to hi.
    const double span = hi - lo;
    const int k0 = static_cast<int>(lo), k1 = std::min(static_cast<int>(hi) + 1, stride - 1);
    if (k1 == k0 + 1 && static_cast<int>(hi) == k0) {
      // Within one cell (most edges of a smooth outline, in most rows): it covers the part of
      // the cell right of the edge's mean x, and the cells after it whole.
      const double cell = k0 + 1 - (lo + hi) / 2;
      row[k0] += static_cast<float>(d * cell);
      row[k1] += static_cast<float>(d - d * cell);
      mark_pair_changed(row_changed, k0);
      continue;
    }
    double before = 0;
    const auto add_cell = [&](int k, double cell) {
      row[k] += static_cast<float>(d * cell - before);
      before = d * cell;
    };
    if (span > 1e-9) {
      // The area right of the edge up to X is 0 up to lo, (X - lo)^2 / (2 span) from lo to hi,
      // and span / 2 + (X - hi) past hi. Each cell's share is its right side's area less its
      // left side's (the cell before's right side), from k0's left side, at or left of lo (0),
      // through the right sides left of hi (the quadratic, while X < hi), to the one or two
      // from hi on (the line). (Two loops, not the choice per cell; and no division when the
      // quadratic is not needed, the edge crossing only into the next cell.)
      double right_of_k = 0;
      int k = k0;
      double X = k0 + 1;  // cell k's right side (integers: counting by 1 is exact)
      if (X < hi) {
        const double per_span = 1 / (2 * span);
        for (; X < hi; ++k, X += 1) {
          const double right_of_next = (X - lo) * (X - lo) * per_span;
          add_cell(k, right_of_next - right_of_k);
          right_of_k = right_of_next;
        }
      }
      for (; k <= k1; ++k, X += 1) {
        const double right_of_next = span / 2 + (X - hi);
        add_cell(k, right_of_next - right_of_k);
        right_of_k = right_of_next;
      }
    } else {  // vertical within the row
      for (int k = k0; k <= k1; ++k) add_cell(k, std::clamp(k + 1 - lo, 0.0, 1.0));
    }
    if (k0 <= k1) mark_changed(row_changed, k0, k1);
  }
}

}  // namespace

void CoverageRaster::fill_path(Rgba colour) {
  const Canvas& cv = canvas_;
  if (path_.empty() || colour.a == 0) {
    path_.clear();
    ends_.clear();
    return;
  }
  double min_x = path_[0].x, max_x = min_x, min_y = path_[0].y, max_y = min_y;
  for (const auto& p : path_) {
    min_x = std::min(min_x, p.x), max_x = std::max(max_x, p.x);
    min_y = std::min(min_y, p.y), max_y = std::max(max_y, p.y);
  }
  const PixelBox box{std::max(0, static_cast<int>(std::floor(min_x))), std::max(0, static_cast<int>(std::floor(min_y))),
                     std::min(cv.width, static_cast<int>(std::ceil(max_x)) + 1),
                     std::min(cv.height, static_cast<int>(std::ceil(max_y)) + 1)};
  if (!box.empty()) {
    const int w = box.x1 - box.x0, h = box.y1 - box.y0, stride = w + 2;
    const std::size_t cells = static_cast<std::size_t>(stride) * h;
    if (coverage_.size() < cells) coverage_.resize(cells, 0.0f);  // zero past what was zeroed after use
    const int row_words = words_per_row(stride);
    const std::size_t words = static_cast<std::size_t>(row_words) * h;
    if (changed_.size() < words) changed_.resize(words, 0);
    const Cells box_cells{coverage_.data(), changed_.data(), stride, row_words, h, static_cast<double>(w)};
    std::size_t begin = 0;
    for (const std::size_t end : ends_) {
      for (std::size_t i = begin; i < end; ++i) {
        const FPoint& p = path_[i];
        const FPoint& q = path_[i + 1 < end ? i + 1 : begin];
        accumulate_edge(box_cells, p.x - box.x0, p.y - box.y0, q.x - box.x0, q.y - box.y0);
      }
      begin = end;
    }
    paint_coverage(box, stride, colour);
    painted_ |= box;
  }
  path_.clear();
  ends_.clear();
}

// Each row's coverage is the running sum of its cells' deltas from the left; only the cells
// marked in changed_ can be other than zero, so the sum is constant from one run of marked
// cells to the next, and those pixels are painted as one run of one weight. The sums are the
// ones a cell-by-cell walk gives (adding a zero changes no float), so are the pixels.
void CoverageRaster::paint_coverage(const PixelBox& box, int stride, Rgba colour) {
  const Canvas& cv = canvas_;
  const int w = box.x1 - box.x0;
  const int opacity = colour.a + (colour.a >> 7);  // 0..256
  const bool antialias = antialias_;  // (a local: the pixels' stores could alias the member)
  const auto weight_of = [&](float sum) {
    const float covered = std::min(1.0f, std::fabs(sum));
    return antialias ? static_cast<int>(covered * static_cast<float>(opacity) + 0.5f) : (covered >= 0.5f ? opacity : 0);
  };
  const std::uint32_t pixel = opaque_pixel(colour);
  // (the run's coverage, not its weight: most runs between marked cells are empty, and then
  // no weight is worked out)
  const auto paint_run = [&](std::uint8_t* row_pixels, int from, int to, float sum) {
    if (from >= to) return;
    const int weight = weight_of(sum);
    if (weight <= 0) return;
    std::uint8_t* px = row_pixels + static_cast<std::size_t>(from) * 4;
    if (weight >= 256) put_run(px, to - from, pixel);
    else
      for (int x = from; x < to; ++x, px += 4) blend(px, pixel, weight);
  };
  const int h = box.y1 - box.y0, words = words_per_row(stride);
  for (int y = 0; y < h; ++y) {
    float* row = coverage_.data() + static_cast<std::size_t>(y) * stride;
    std::uint64_t* row_changed = changed_.data() + static_cast<std::size_t>(y) * words;
    std::uint8_t* row_pixels = cv.pixels + static_cast<std::size_t>(box.y0 + y) * cv.pitch + static_cast<std::size_t>(box.x0) * 4;
    float sum = 0;
    int x = 0;  // the pixels before x are painted
    for (int word = 0; word < words; ++word) {
      std::uint64_t marked = row_changed[word];
      if (marked == 0) continue;
      row_changed[word] = 0;
      for (; marked != 0; marked &= marked + (marked & -marked)) {  // (clears the lowest run of ones)
        const int run_start = std::countr_zero(marked);
        const int first = word * kCellsPerWord + run_start;
        const int last = first + std::countr_one(marked >> run_start) - 1;
        paint_run(row_pixels, x, std::min(first, w), sum);
        for (int k = first; k <= last; ++k) {
          if (k < w) {
            sum += row[k];
            const int weight = weight_of(sum);
            std::uint8_t* px = row_pixels + static_cast<std::size_t>(k) * 4;
            if (weight >= 256) std::memcpy(px, &pixel, 4);
            else if (weight > 0) blend(px, pixel, weight);
          }
          row[k] = 0.0f;
        }
        x = std::min(last + 1, w);
      }
    }
    paint_run(row_pixels, x, w, sum);
  }
}

// ---------------------------------------------------------------------------------------
// primitives

void CoverageRaster::fill_ellipse(FPoint c, double rx, double ry, Rgba colour) {
  const double r_px = std::max(rx, ry) * place_.scale;
  // chord error r (1 - cos(pi / n)) ~ r pi^2 / (2 n^2)
  const int n = std::clamp(static_cast<int>(std::ceil(kPi * std::sqrt(r_px / (2 * kMaxChordError)))), 12, 256);
  outline_.clear();
  // The unit circle's points by turning one step at a time, with an exact cosine and sine
  // every 16 points so that the rounding cannot drift.
  const double step_cos = std::cos(2 * kPi / n), step_sin = std::sin(2 * kPi / n);
  double cos_t = 1, sin_t = 0;
  for (int i = 0; i < n; ++i) {
    if (i % 16 == 0 && i != 0) cos_t = std::cos(2 * kPi * i / n), sin_t = std::sin(2 * kPi * i / n);
    outline_.push_back({c.x + rx * cos_t, c.y + ry * sin_t});
    const double next_cos = cos_t * step_cos - sin_t * step_sin;
    sin_t = sin_t * step_cos + cos_t * step_sin;
    cos_t = next_cos;
  }
  add_contour(outline_);
  fill_path(colour);
}

void CoverageRaster::fill_radial(FPoint c, double rx, double ry, Rgba inner, Rgba outer) {
  const Canvas& cv = canvas_;
  const Placement& p = place_;
  // A soft shape is small: the head's turn moves its centre and stretches it as it does there.
  const FPoint centre = to_pixels(c), stretch = projection_.scale_at(c);
  const double cx = centre.x, cy = centre.y;
  const double rxp = rx * stretch.x * p.scale, ryp = ry * stretch.y * p.scale;
  const int x0 = std::max(0, static_cast<int>(std::floor(cx - rxp)));
  const int x1 = std::min(cv.width, static_cast<int>(std::ceil(cx + rxp)) + 1);
  const int y0 = std::max(0, static_cast<int>(std::floor(cy - ryp)));
  const int y1 = std::min(cv.height, static_cast<int>(std::ceil(cy + ryp)) + 1);
  painted_ |= {x0, y0, x1, y1};
  // A shape that only fades (every soft shape of the face) has one colour: lerp(v, v, t) is v
  // exactly, so the colour need not be worked out per pixel.
  const bool one_colour = inner.r == outer.r && inner.g == outer.g && inner.b == outer.b;
  // Per pixel, only multiplications and one square root: the weight (256ths) is linear in the
  // distance t from the centre (0) to the outline (1).
  const double per_x = 1 / rxp, per_y = 1 / ryp;
  const double weight_at_centre = inner.a * (256.0 / 255.0) + 0.5;
  const double weight_per_t = (outer.a - inner.a) * (256.0 / 255.0);
  for (int y = y0; y < y1; ++y) {
    const double dy = (y + 0.5 - cy) * per_y;
    const double dy2 = dy * dy;
    if (dy2 >= 1) continue;
    // Only the pixels about the row's chord of the ellipse can be inside it (a pixel either
    // side to spare: the ends are tested below).
    const double half = std::sqrt(1 - dy2) * rxp;
    int from = std::max(x0, static_cast<int>(std::floor(cx - half)) - 1);
    int to = std::min(x1, static_cast<int>(std::ceil(cx + half)) + 1);
    // A pixel is inside when r2 < 1; r2 only falls towards the centre and rises after it
    // (each rounded operation keeps the order of its operands), so the pixels inside are one
    // run: the ones outside are dropped from its ends, and no pixel is tested in the loop.
    const auto r2_at = [&](int x) {
      const double dx = (x + 0.5 - cx) * per_x;
      return dx * dx + dy2;
    };
    while (from < to && r2_at(from) >= 1) ++from;
    while (from < to && r2_at(to - 1) >= 1) --to;
    if (from >= to) continue;
    std::uint8_t* px = cv.pixels + static_cast<std::size_t>(y) * cv.pitch + static_cast<std::size_t>(from) * 4;
    // (two loops, so that the one-colour one works out no colour at all: with the choice
    // inside, the compiler computed both)
    const auto each_pixel = [&](auto&& paint) {
      // x + 0.5 counted in doubles: adding 1 to a half-integer is exact, no conversion per pixel
      double x_centre = from + 0.5;
      for (int x = from; x < to; ++x, px += 4, x_centre += 1) {
        const double dx = (x_centre - cx) * per_x;
        const double r2 = dx * dx + dy2;
        const double t = std::sqrt(r2);
        const int weight = static_cast<int>(weight_at_centre + weight_per_t * t);
        if (weight > 0) paint(px, t, std::min(weight, 256));
      }
    };
    if (one_colour)
      each_pixel([colour = opaque_pixel(inner)](std::uint8_t* pixel, double, int weight) { blend(pixel, colour, weight); });
    else
      each_pixel([&](std::uint8_t* pixel, double t, int weight) {
        blend(pixel,
              opaque_pixel({static_cast<std::uint8_t>(lerp(inner.r, outer.r, t) + 0.5),
                            static_cast<std::uint8_t>(lerp(inner.g, outer.g, t) + 0.5),
                            static_cast<std::uint8_t>(lerp(inner.b, outer.b, t) + 0.5), 255}),
              weight);
      });
  }
}

void CoverageRaster::fill_convex(std::span<const FPoint> pts, Rgba colour) {
  if (pts.size() < 3) return;
  add_contour(pts);
  fill_path(colour);
}

void CoverageRaster::fill_strip(std::span<const FPoint> a, std::span<const FPoint> b, Rgba colour) {
  const std::size_t n = std::min(a.size(), b.size());
  if (n < 2) return;
  add_points(a.first(n));
  add_points(b.first(n), true);
  end_contour();
  fill_path(colour);
}

void CoverageRaster::fill_ring(std::span<const FPoint> inner, std::span<const FPoint> outer, Rgba colour) {
  if (outer.size() < 3) return;
  add_contour(outer);
  if (inner.size() >= 3) {
    // opposite windings leave the inside of `inner` uncovered
    const bool same_turn = (signed_area(inner) > 0) == (signed_area(outer) > 0);
    add_contour(inner, same_turn);
  }
  fill_path(colour);
}

void CoverageRaster::stroke(std::span<const FPoint> pts, std::span<const double> half_widths, Rgba colour) {
  const int n = static_cast<int>(std::min(pts.size(), half_widths.size()));
  if (n < 2) return;
  // the left side in outline_[0, n), the right side in outline_[n, 2n)
  outline_.resize(2 * static_cast<std::size_t>(n));
  const std::span<FPoint> left(outline_.data(), static_cast<std::size_t>(n)), right(outline_.data() + n, static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const FPoint& p0 = pts[std::max(i - 1, 0)];
    const FPoint& p1 = pts[std::min(i + 1, n - 1)];
    double tx = p1.x - p0.x, ty = p1.y - p0.y;
    const double len = std::hypot(tx, ty);
    if (len > 0) tx /= len, ty /= len;
    const double w = half_widths[i];
    left[i] = {pts[i].x - ty * w, pts[i].y + tx * w};
    right[i] = {pts[i].x + ty * w, pts[i].y - tx * w};
  }
  add_points(left);  // forwards
  add_points(right, true);
  end_contour();
  fill_path(colour);
}

}  // namespace avspeech::display
