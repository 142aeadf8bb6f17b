#include "client/display/photo_look.hpp"

#include <cmath>
#include <stdexcept>

namespace avspeech::display {
namespace {

struct Landmark {
  const char* name;
  Contour PhotoLook::*contour = nullptr;
  std::array<Contour, 2> PhotoLook::*pair = nullptr;
  int side = 0;
  std::size_t fewest;
};

constexpr Landmark kLandmarks[] = {
    {"lips_upper_outer", &PhotoLook::lips_upper_outer, nullptr, 0, 5},
    {"lips_upper_inner", &PhotoLook::lips_upper_inner, nullptr, 0, 5},
    {"lips_lower_inner", &PhotoLook::lips_lower_inner, nullptr, 0, 5},
    {"lips_lower_outer", &PhotoLook::lips_lower_outer, nullptr, 0, 5},
    {"eye_left_upper", nullptr, &PhotoLook::eye_upper, 0, 3},
    {"eye_left_lower", nullptr, &PhotoLook::eye_lower, 0, 3},
    {"eye_right_upper", nullptr, &PhotoLook::eye_upper, 1, 3},
    {"eye_right_lower", nullptr, &PhotoLook::eye_lower, 1, 3},
    {"brow_left", nullptr, &PhotoLook::brow, 0, 3},
    {"brow_right", nullptr, &PhotoLook::brow, 1, 3},
    {"nose", &PhotoLook::nose, nullptr, 0, 1},
    {"jaw", &PhotoLook::jaw, nullptr, 0, 5},
    {"hair", &PhotoLook::hair, nullptr, 0, 5},
    {"neck", &PhotoLook::neck, nullptr, 0, 2},
};

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument("photo landmarks: " + what); }

bool same(FPoint a, FPoint b) { return std::abs(a.x - b.x) < 1e-9 && std::abs(a.y - b.y) < 1e-9; }

void check_corners(const std::string& what, const std::initializer_list<const Contour*> contours) {
  const Contour& first = **contours.begin();
  for (const Contour* c : contours)
    if (!same(c->front(), first.front()) || !same(c->back(), first.back()))
      fail(what + ": its contours must start at the same left corner and end at the same right corner");
  if (first.back().x <= first.front().x) fail(what + ": the left corner must lie left of the right one");
  for (const Contour* c : contours)
    for (std::size_t i = 1; i < c->size(); ++i)
      if ((*c)[i].x <= (*c)[i - 1].x) fail(what + ": its contours must run left to right");
}

}  // namespace

PhotoLook photo_look_from(const animation::PhotoParts& parts) {
  PhotoLook look;
  look.image_file = parts.image;
  look.pose = parts.pose;
  look.head_turn_share = parts.head_turn_share;
  for (const auto& [name, xy] : parts.landmarks) {
    const Landmark* found = nullptr;
    for (const Landmark& l : kLandmarks)
      if (name == l.name) found = &l;
    if (!found) fail("unknown landmark \"" + name + "\"");
    Contour points;
    for (std::size_t i = 0; i + 1 < xy.size(); i += 2) {
      if (!std::isfinite(xy[i]) || !std::isfinite(xy[i + 1])) fail(name + ": a coordinate is not a number");
      points.push_back({xy[i], xy[i + 1]});
    }
    if (points.size() < found->fewest)
      fail(name + ": " + std::to_string(points.size()) + " points, fewer than " + std::to_string(found->fewest));
    (found->contour ? look.*found->contour : (look.*found->pair)[found->side]) = std::move(points);
  }
  for (const Landmark& l : kLandmarks) {
    const Contour& c = l.contour ? look.*l.contour : (look.*l.pair)[l.side];
    if (c.empty()) fail(std::string("no \"") + l.name + "\"");
  }
  check_corners("the lips", {&look.lips_upper_outer, &look.lips_upper_inner, &look.lips_lower_inner, &look.lips_lower_outer});
  for (int side = 0; side < 2; ++side)
    check_corners(side == 0 ? "the left eye" : "the right eye", {&look.eye_upper[side], &look.eye_lower[side]});
  // Between its corners each upper contour lies above its lower one (or on it: lips shut).
  const auto above = [](const Contour& upper, const Contour& lower, const std::string& what) {
    for (std::size_t i = 1; i + 1 < upper.size(); ++i) {
      const FPoint p = upper[i];
      for (std::size_t j = 1; j < lower.size(); ++j)
        if (lower[j - 1].x <= p.x && p.x <= lower[j].x) {
          const double t = (p.x - lower[j - 1].x) / (lower[j].x - lower[j - 1].x);
          if (p.y > lower[j - 1].y + (lower[j].y - lower[j - 1].y) * t + 1e-9) fail(what + ": the upper contour passes below the lower one");
        }
    }
  };
  above(look.lips_upper_outer, look.lips_upper_inner, "the upper lip");
  above(look.lips_upper_inner, look.lips_lower_inner, "the lips");
  above(look.lips_lower_inner, look.lips_lower_outer, "the lower lip");
  for (int side = 0; side < 2; ++side) above(look.eye_upper[side], look.eye_lower[side], side == 0 ? "the left eye" : "the right eye");
  return look;
}

}  // namespace avspeech::display
