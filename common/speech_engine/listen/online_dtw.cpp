#include "common/speech_engine/listen/online_dtw.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace avspeech {
// (Named: the listen library is built in unity batches, where anonymous namespaces meet.)
namespace online_dtw {

constexpr float kUnreached = std::numeric_limits<float>::infinity();

}  // namespace online_dtw


OnlineDtw::OnlineDtw(std::vector<float> reference, std::vector<bool> reference_pause, std::size_t dimension,
                     Options options, std::vector<float> alternate)
    : reference_(std::move(reference)), alternate_(std::move(alternate)), reference_pause_(std::move(reference_pause)),
      dimension_(dimension), options_(options) {
  if (!alternate_.empty() && alternate_.size() != reference_.size())
    throw std::invalid_argument("OnlineDtw: the alternate reference must have the reference's rows");
  if (dimension_ == 0 || reference_.size() % dimension_ != 0 || reference_.empty())
    throw std::invalid_argument("OnlineDtw: the reference must be whole frames, at least one");
  if (options_.hold < 0 || options_.reach < 1 || options_.max_rows_per_column < 1)
    throw std::invalid_argument("OnlineDtw: hold must be at least 0, reach and max_rows_per_column at least 1");
  rows_ = static_cast<int>(reference_.size() / dimension_);
  if (reference_pause_.size() != static_cast<std::size_t>(rows_))
    throw std::invalid_argument("OnlineDtw: one pause flag per reference row");
}

float OnlineDtw::distance(int row, std::span<const float> features) const {
  const std::vector<float>& reference = compare_ == Compare::alternate && !alternate_.empty() ? alternate_ : reference_;
  const float* r = reference.data() + static_cast<std::size_t>(row) * dimension_;
  float sum = 0;
  for (std::size_t k = 0; k < dimension_; ++k) {
    const float diff = r[k] - features[k];
    sum += diff * diff;
  }
  return std::sqrt(sum);
}

void OnlineDtw::add(std::span<const float> features, bool silent) {
  if (finished_) throw std::logic_error("OnlineDtw: a column after finish()");
  if (features.size() != dimension_) throw std::invalid_argument("OnlineDtw: a column of the wrong dimension");
  const Column* previous = columns_.empty() ? nullptr : &columns_.back();
  Column column;
  const int most = options_.max_rows_per_column;
  int last_row = 0;
  if (previous) {
    // Around the cheapest row, and never losing the fixed path's: where the cheapest row has
    // strayed, the right one is most likely near what was fixed (a band that followed the
    // cheapest row alone lost it, and with it the speech, for good).
    const int fixed = last_ ? last_->row : 0;
    column.first_row = std::max(previous->first_row, std::min(fixed, previous->best) - options_.reach);
    last_row = std::min(rows_ - 1, std::max(fixed, previous->best) + options_.reach);
  } else {
    last_row = std::min(rows_ - 1, options_.reach);  // the reference's leading pause may be passed over
  }
  const auto size = static_cast<std::size_t>(last_row - column.first_row + 1);
  column.cost.assign(size, online_dtw::kUnreached);
  column.distance.assign(size, 0.0f);
  column.from.assign(size, -1);
  column.silent = silent;
  float nearest = online_dtw::kUnreached;
  float entry_below = online_dtw::kUnreached;  // the entry into the row below, for passing over it
  int from_below = -1;
  float cheapest = online_dtw::kUnreached;
  for (int r = column.first_row; r <= last_row; ++r) {
    float entry = online_dtw::kUnreached;
    int from = -1;
    if (!previous) {
      if (r == 0) entry = 0, from = 0;  // both start at their first frame
    } else {
      for (int k = 0; k <= most; ++k) {
        const int p = r - k;
        if (p < previous->first_row) break;
        const auto index = static_cast<std::size_t>(p - previous->first_row);
        if (index >= previous->cost.size() || previous->cost[index] == online_dtw::kUnreached) continue;
        const float stay = silent && reference_pause_[static_cast<std::size_t>(r)] ? 0.0f : options_.hold_cost;
        const float extra = k == 0 ? stay : static_cast<float>(k - 1) * options_.skip_cost;
        if (previous->cost[index] + extra < entry) {
          entry = previous->cost[index] + extra;
          from = p;
        }
      }
    }
    // Over a pause row, free, within this column.
    if (r > column.first_row && reference_pause_[static_cast<std::size_t>(r - 1)] && entry_below < entry) {
      entry = entry_below;
      from = from_below;
    }
    entry_below = entry;
    from_below = from;
    if (from < 0) continue;
    const auto i = static_cast<std::size_t>(r - column.first_row);
    const float d = distance(r, features);
    ++cells_;
    nearest = std::min(nearest, d);
    column.distance[i] = d;
    column.cost[i] = entry + d;
    column.from[i] = from;
    if (column.cost[i] < cheapest) {
      cheapest = column.cost[i];
      column.best = r;
    }
  }
  if (cheapest == online_dtw::kUnreached) throw std::logic_error("OnlineDtw: a column no path reaches");
  column.nearest = nearest;
  // Costs relative to the cheapest: only their differences matter, and sums growing with the
  // utterance would lose a float's precision.
  for (float& c : column.cost)
    if (c != online_dtw::kUnreached) c -= cheapest;
  columns_.push_back(std::move(column));
  ++columns_added_;
  if (static_cast<int>(columns_.size()) > options_.hold) fix_oldest(columns_.back().best, false);
}

void OnlineDtw::finish() {
  if (finished_) return;
  finished_ = true;
  if (columns_.empty()) return;
  const Column& last = columns_.back();
  int end = last.best;
  const auto final_row = static_cast<std::size_t>(rows_ - 1 - last.first_row);
  if (final_row < last.cost.size() && last.cost[final_row] != online_dtw::kUnreached) end = rows_ - 1;
  fix_oldest(end, true);
}

void OnlineDtw::fix_oldest(int row, bool all) {
  // The traced path's row in each kept column, newest first, and where it came from.
  std::vector<int> rows(columns_.size()), froms(columns_.size());
  for (std::size_t k = columns_.size(); k-- > 0;) {
    const Column& c = columns_[k];
    const auto i = static_cast<std::size_t>(row - c.first_row);
    rows[k] = row;
    froms[k] = c.from[i];
    row = froms[k];
  }
  const std::size_t count = all ? columns_.size() : 1;
  for (std::size_t k = 0; k < count; ++k) {
    const int column = columns_added_ - static_cast<int>(columns_.size()) + static_cast<int>(k);
    fix_column(column, rows[k], froms[k], columns_[k].cell_distance(rows[k]));
    count_column(columns_[k], columns_[k].cell_distance(rows[k]));
  }
  for (std::size_t k = 0; k < count; ++k) columns_.pop_front();
}

void OnlineDtw::take_fixed(std::vector<Cell>& out) {
  out.insert(out.end(), fixed_.begin(), fixed_.end());
  fixed_.clear();
}

void OnlineDtw::count_column(const Column& column, float d) {
  if (column.silent) return;
  speech_distance_sum_ += d;
  nearest_sum_ += column.nearest;
  ++speech_columns_;
}

void OnlineDtw::fix_column(int column, int row, int from, float d) {
  if (!last_) {
    // The first column: the reference's leading pause it passed over, then its cell.
    for (int r = 0; r < row; ++r) fixed_.push_back({r, column, 0.0f, true});
    fixed_.push_back({row, column, d, false});
  } else {
    const int fixed = last_->row;
    if (row <= fixed) {
      // The traced path lies behind what is fixed: hold the fixed row.
      if (row < fixed) ++disagreements_;
      fixed_.push_back({fixed, column, 0.0f, true});
      last_ = fixed_.back();
      return;
    }
    if (from < fixed) ++disagreements_;
    // The fixed path moves on at most max_rows_per_column rows of speech a column (pause rows
    // pass freely), as any path does: where the traced path has jumped further ahead (another
    // stretch of the reference, far on, matched the newest frames better), it catches up at
    // that pace instead of passing over every row between at once, and stops as soon as the
    // traced path comes back. (Passing over them at once put whole words 10 ms apart: with
    // eSpeak NG's en-us+f3 as the reference for kal's male voice, tuning p90 94 -> 71 ms.)
    int capped = fixed;
    for (int speech = 0; capped < row; ++capped) {
      const bool pause = reference_pause_[static_cast<std::size_t>(capped + 1)];
      if (!pause && speech == options_.max_rows_per_column) break;
      if (!pause) ++speech;
    }
    if (capped < row) {
      // (A disagreement too: the traced path left the fixed one faster than any path may.)
      if (from >= fixed) ++disagreements_;
      for (int r = fixed + 1; r <= capped; ++r) fixed_.push_back({r, column, 0.0f, true});
      last_ = fixed_.back();
      return;
    }
    // From the fixed row on (the traced path came from `from`; if that is behind the fixed
    // row, the rows between are passed over all the same).
    for (int r = fixed + 1; r < row; ++r) fixed_.push_back({r, column, 0.0f, true});
    fixed_.push_back({row, column, d, false});
  }
  last_ = fixed_.back();
  distance_sum_ += d;
  ++counted_;
}

}  // namespace avspeech
