#pragma once
// How a timeline finds the item at a position: a bisection over items sorted by their
// start, so that a lookup on a long utterance costs about log2(n) comparisons. A header
// template so that a test can count those comparisons through its own position type.
#include <algorithm>
#include <iterator>
#include <vector>

#include "common/time.hpp"

namespace avspeech {

// The item of `items` (sorted by `start`, as UtteranceTimeline keeps them) that starts last at
// or before `p`, or nullptr when all start after it. `Position` is SampleIndex, or any type
// with `Position < SampleIndex`.
template <typename Item, typename Position>
const Item* last_starting_by(const std::vector<Item>& items, SampleIndex Item::*start, const Position& p) {
  const auto it = std::upper_bound(items.begin(), items.end(), p,
                                   [start](const Position& pos, const Item& item) { return pos < item.*start; });
  return it == items.begin() ? nullptr : &*std::prev(it);
}

}  // namespace avspeech
