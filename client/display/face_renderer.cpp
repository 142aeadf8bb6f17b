#include "client/display/face_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

namespace avspeech::display {
namespace {

using animation::Pose;
using animation::PoseParam;
constexpr double kPi = std::numbers::pi;

double clamp01(double v) { return std::clamp(v, 0.0, 1.0); }
double lerp(double a, double b, double t) { return a + (b - a) * t; }
double smoothstep(double e0, double e1, double x) {
  const double t = clamp01((x - e0) / (e1 - e0));
  return t * t * (3 - 2 * t);
}

Rgba with_alpha(Rgba c, std::uint8_t a) {
  c.a = a;
  return c;
}
Rgba shade(Rgba c, double k) {  // k < 1 darker
  auto ch = [k](std::uint8_t v) {
    return static_cast<std::uint8_t>(std::clamp(std::lround(v * k), 0L, 255L));
  };
  return {ch(c.r), ch(c.g), ch(c.b), c.a};
}

FPoint cubic(FPoint p0, FPoint p1, FPoint p2, FPoint p3, double t) {
  const double u = 1 - t;
  const double a = u * u * u, b = 3 * u * u * t, c = 3 * u * t * t, d = t * t * t;
  return {a * p0.x + b * p1.x + c * p2.x + d * p3.x, a * p0.y + b * p1.y + c * p2.y + d * p3.y};
}

// Samples along [-1, 1], denser towards the ends where the contours curve most.
constexpr int kMouthSamples = 41;
double mouth_u(int i) { return -std::cos(kPi * i / (kMouthSamples - 1)); }

}  // namespace

FaceRenderer::FaceRenderer(FaceLook look) : look_(look) { validate(look_); }

void FaceRenderer::set_look(const FaceLook& look) {
  validate(look);
  look_ = look;
  unchanging_.clear();
}

void FaceRenderer::set_antialiasing(bool on) {
  if (on != raster_.antialiasing()) unchanging_.clear();
  raster_.set_antialiasing(on);
}

FaceRenderer::Placement FaceRenderer::placement(int width, int height) const {
  const double view_h = look_.view_bottom - look_.view_top;
  const double view_w = 2 * look_.view_half_width;
  Placement p;
  p.scale = std::min(height / view_h, width / view_w);
  p.cx = width / 2.0;
  p.cy = height / 2.0 - (look_.view_top + look_.view_bottom) / 2 * p.scale;
  return p;
}

// Neck, shirt and the base of the neck: behind everything else, moved by no pose.
void FaceRenderer::paint_neck_and_shirt() {
  const FaceLook& L = look_;
  const double nw = L.neck_half_width;
  const FPoint neck[] = {{-nw, 0.25}, {nw, 0.25}, {nw * 1.12, 0.9}, {-nw * 1.12, 0.9}};
  raster_.fill_convex(neck, L.skin_shadow);
  raster_.fill_ellipse({0, L.shoulders_y + 0.42}, 0.66, 0.42, L.shirt);
  const double neck_at_shoulders = nw * (1 + 0.12 * (L.shoulders_y - 0.25) / 0.65);
  raster_.fill_ellipse({0, L.shoulders_y + 0.004}, neck_at_shoulders, 0.06, L.skin_shadow);
}

// The shadow under the chin follows the jaw.
void FaceRenderer::paint_chin_shadow(const Pose& pose) {
  const FaceLook& L = look_;
  const double ry = 0.5;
  const double chin = clamp01(pose[PoseParam::jaw]) * L.chin_drop;
  raster_.fill_radial({0, ry + chin - 0.01}, L.neck_half_width * 1.3, 0.09,
                      with_alpha(shade(L.skin_shadow, 0.86), 200), with_alpha(shade(L.skin_shadow, 0.86), 0));
}

// The hair behind the head, its sheen and the ears: drawn after the chin shadow and before the
// head, and moved by no pose.
void FaceRenderer::paint_hair_and_ears() {
  const FaceLook& L = look_;
  const double rx = L.head_half_width, ry = 0.5;
  // hair behind the head: a slightly larger outline from the crown down past the ears, ending
  // in rounded points at the sides
  {
    a_.clear();
    b_.clear();
    const double hx = rx + L.hair_volume, hy = ry + L.hair_volume;
    constexpr int rows = 40;
    constexpr double end = 0.42;  // radians below the horizontal
    for (int i = 0; i <= rows; ++i) {
      const double t = -kPi / 2 + (kPi / 2 + end) * i / rows;
      const double x = hx * std::cos(t), y = hy * std::sin(t) - 0.012;
      a_.push_back({-x, y});
      b_.push_back({x, y});
    }
    raster_.fill_strip(a_, b_, L.hair);
  }

  // a soft sheen on the hair
  {
    c_.clear();
    w_.clear();
    constexpr int n = 24;
    for (int i = 0; i < n; ++i) {
      const double t = kPi * (1.22 + 0.36 * i / (n - 1));
      c_.push_back({(rx - 0.03) * std::cos(t), (ry - 0.005) * std::sin(t) - 0.01});
      w_.push_back(0.012 * std::sin(kPi * i / (n - 1)));
    }
    raster_.stroke(c_, w_, with_alpha(shade(L.hair, 1.35), 70));
  }

  // ears
  for (double side : {-1.0, 1.0}) {
    const FPoint c{side * (rx - 0.004), L.ear_y};
    raster_.fill_ellipse(c, L.ear_half_width, L.ear_half_height, L.skin_shadow);
    raster_.fill_ellipse({c.x + side * 0.012, c.y + 0.004}, L.ear_half_width * 0.5, L.ear_half_height * 0.62, L.ear_inner);
  }
}

// Whether the chin shadow, whatever the jaw does, stays clear of the hair and the ears, so that
// painting it after them changes nothing and they can go into the unchanging layer.
bool FaceRenderer::hair_and_ears_unchanging() const {
  const FaceLook& L = look_;
  const double ry = 0.5;
  const double shadow_top = ry - 0.01 - 0.09;
  const double hair_bottom = (ry + L.hair_volume) * std::sin(0.42) - 0.012;
  const double ear_bottom = L.ear_y + 0.004 + L.ear_half_height;
  const double margin = 2 / raster_.placement().scale;  // anti-aliased edges reach a pixel further
  return shadow_top > std::max(hair_bottom, ear_bottom) + margin;
}

void FaceRenderer::paint_head(const Pose& pose) {
  const FaceLook& L = look_;
  const double rx = L.head_half_width, ry = 0.5;
  const double chin = clamp01(pose[PoseParam::jaw]) * L.chin_drop;

  // head outline: an egg, narrower towards the chin, the chin following the jaw
  {
    a_.clear();
    b_.clear();
    constexpr int rows = 64;
    for (int i = 0; i <= rows; ++i) {
      const double t = -kPi / 2 + kPi * i / rows;
      const double s = std::sin(t), c = std::cos(t);
      const double low = std::max(0.0, s);
      // fuller cheeks than an ellipse below the eyes, then a rounded chin
      const double x = rx * std::pow(c, 1 - 0.3 * low) * (1 - L.chin_taper * low * low);
      const double y = ry * s + chin * low * low * low;
      a_.push_back({-x, y});
      b_.push_back({x, y});
    }
    raster_.fill_strip(a_, b_, L.skin);
  }

  // fringe: the part of the head above a side-swept hairline
  {
    a_.clear();
    b_.clear();
    constexpr int n = 48;
    for (int i = 0; i <= n; ++i) {
      const double t = kPi + kPi * i / n;
      const FPoint top{(rx + 0.006) * std::cos(t), (ry + 0.012) * std::sin(t)};
      const double u = top.x / rx;
      const double hairline = L.hairline + 0.19 * u * u - 0.035 * u + 0.03 * std::exp(-std::pow((u + 0.35) / 0.3, 2));
      a_.push_back(top);
      b_.push_back({top.x, std::max(top.y, hairline)});
    }
    raster_.fill_strip(a_, b_, L.hair);
  }

  // cheeks
  for (double side : {-1.0, 1.0}) {
    raster_.fill_radial({side * 0.205, 0.145}, 0.075, 0.048, L.blush, with_alpha(L.blush, 0));
  }
}

void FaceRenderer::paint_eye(const Pose& pose, double side) {
  const FaceLook& L = look_;
  const double ex = side * L.eye_dx, ey = L.eye_y;
  const double hw = L.eye_width / 2, hh = L.eye_height / 2;
  constexpr int n = 25;
  a_.clear();  // top contour, u = -1..1 (viewer's left to right)
  b_.clear();  // bottom contour
  for (int i = 0; i < n; ++i) {
    const double u = -std::cos(kPi * i / (n - 1));
    const double x = ex + u * hw;
    const double tilt = -0.007 * u * side;  // outer corners slightly up
    const double q = std::max(0.0, 1 - u * u);
    // the top's highest point a little towards the nose
    const double lift = 1 + 0.10 * (-u * side);
    a_.push_back({x, ey - hh * std::pow(q, 0.72) * lift + tilt});
    b_.push_back({x, ey + hh * 0.82 * std::pow(q, 0.9) + tilt});
  }
  raster_.fill_strip(a_, b_, L.eye_white);

  const FPoint iris{ex, ey + 0.002};
  raster_.fill_ellipse(iris, L.iris_radius * 1.06, L.iris_radius * 1.06, shade(L.iris, 0.62));
  raster_.fill_ellipse(iris, L.iris_radius, L.iris_radius, L.iris);
  raster_.fill_ellipse(iris, L.pupil_radius, L.pupil_radius, L.pupil);
  raster_.fill_ellipse({iris.x + L.iris_radius * 0.38, iris.y - L.iris_radius * 0.42}, L.pupil_radius * 0.42,
                       L.pupil_radius * 0.42, L.eye_highlight);

  // skin around the eye hides whatever of the iris lies outside the eye's outline
  c_.clear();
  d_.clear();
  for (int i = 0; i < n; ++i) c_.push_back(a_[i]);
  for (int i = n - 2; i > 0; --i) c_.push_back(b_[i]);
  for (const auto& p : c_) {
    const double ang = std::atan2((p.y - ey) / hh, (p.x - ex) / hw);
    d_.push_back({ex + std::cos(ang) * hw * 1.5, ey + std::sin(ang) * hh * 2.3});
  }
  raster_.fill_ring(c_, d_, L.skin);

  // upper lid: from above the top contour down to the lid edge
  const double cover = lerp(L.lid_rest, 1.0, clamp01(pose[PoseParam::blink]));
  c_.clear();
  d_.clear();
  w_.clear();
  for (int i = 0; i < n; ++i) {
    c_.push_back({a_[i].x, a_[i].y - 0.004});
    d_.push_back({a_[i].x, lerp(a_[i].y, b_[i].y + 0.0015 * cover, cover)});
  }
  raster_.fill_strip(c_, d_, L.lid);
  // crease above the lid
  {
    std::vector<FPoint>& crease = c_;
    crease.clear();
    w_.clear();
    for (int i = 4; i < n - 3; ++i) {
      const double u = -std::cos(kPi * i / (n - 1));
      crease.push_back({a_[i].x, a_[i].y - 0.016 + 0.008 * u * u});
      w_.push_back(0.0022 * std::sqrt(std::max(0.0, 1 - u * u)));
    }
    raster_.stroke(crease, w_, with_alpha(shade(L.lid, 0.82), 170));
  }
  // lower lid line
  {
    c_.clear();
    w_.clear();
    for (int i = 3; i < n - 3; ++i) {
      const double u = -std::cos(kPi * i / (n - 1));
      c_.push_back({b_[i].x, b_[i].y + 0.001});
      w_.push_back(0.0018 * std::sqrt(std::max(0.0, 1 - u * u)));
    }
    raster_.stroke(c_, w_, with_alpha(shade(L.lid, 0.85), 200));
  }
  // lashes along the lid edge, heavier towards the outer corner, with a small flick
  {
    c_.clear();
    w_.clear();
    for (int i = 0; i < n; ++i) {
      const double u = -std::cos(kPi * i / (n - 1));
      const double outer = std::max(0.0, u * side);
      c_.push_back(d_[i]);
      w_.push_back(L.lash_width / 2 * (0.45 + 0.75 * outer) * std::pow(std::max(0.0, 1 - u * u), 0.25) + 0.0008);
    }
    const FPoint corner = side > 0 ? d_[n - 1] : d_[0];
    const FPoint flick{corner.x + side * 0.014, corner.y - 0.010};
    if (side > 0) {
      c_.push_back(flick);
      w_.push_back(0.0006);
    } else {
      c_.insert(c_.begin(), flick);
      w_.insert(w_.begin(), 0.0006);
    }
    raster_.stroke(c_, w_, L.lash);
  }
}

void FaceRenderer::paint_brow(const Pose& pose, double side) {
  const FaceLook& L = look_;
  const double raise = std::clamp(pose[PoseParam::brow_raise], -1.0, 1.0);
  const double furrow = clamp01(pose[PoseParam::brow_furrow]);
  const double inner_x = side * (L.eye_dx - L.brow_width * 0.45);
  const double outer_x = side * (L.eye_dx + L.brow_width * 0.55);
  const double base = L.eye_y + L.brow_y;
  const double arch = 0.017 + 0.008 * std::max(raise, 0.0);
  constexpr int n = 20;
  c_.clear();
  w_.clear();
  for (int i = 0; i < n; ++i) {
    const double u = static_cast<double>(i) / (n - 1);  // 0 inner .. 1 outer
    double x = lerp(inner_x, outer_x, u);
    double y = base - arch * std::sin(kPi * (0.18 + 0.72 * u)) + 0.006 * u;
    y -= raise * L.brow_raise_range * (1.0 - 0.25 * u);
    const double inner_w = (1 - u) * (1 - u);
    y += furrow * L.brow_furrow_range * inner_w;
    x -= side * furrow * 0.012 * inner_w;
    c_.push_back({x, y});
    const double ends = std::min(1.0, u * 7 + 0.35) * std::min(1.0, (1 - u) * 5 + 0.2);
    w_.push_back(L.brow_thickness / 2 * (0.5 + 0.5 * (1 - u)) * ends);
  }
  raster_.stroke(c_, w_, L.brow);
}

void FaceRenderer::paint_nose() {
  const FaceLook& L = look_;
  const double ny = L.nose_y, hw = L.nose_width / 2;
  constexpr int n = 14;
  auto curve = [&](FPoint p0, FPoint p1, FPoint p2, FPoint p3, double width, Rgba colour) {
    c_.clear();
    w_.clear();
    for (int i = 0; i < n; ++i) {
      const double t = static_cast<double>(i) / (n - 1);
      c_.push_back(cubic(p0, p1, p2, p3, t));
      w_.push_back(width * (0.35 + 0.65 * std::sin(kPi * t)));
    }
    raster_.stroke(c_, w_, colour);
  };
  // soft shadow on one side of the bridge
  curve({-0.022, ny - 0.085}, {-0.026, ny - 0.06}, {-0.032, ny - 0.035}, {-0.034, ny - 0.02},
        0.0028, with_alpha(L.nose, 70));
  // nostril wings and the tip's underside
  for (double side : {-1.0, 1.0}) {
    curve({side * hw * 0.82, ny - 0.022}, {side * hw * 1.12, ny - 0.008}, {side * hw * 1.02, ny + 0.010},
          {side * hw * 0.55, ny + 0.007}, 0.0034, L.nose);
  }
  curve({-hw * 0.42, ny + 0.010}, {-hw * 0.2, ny + 0.019}, {hw * 0.2, ny + 0.019}, {hw * 0.42, ny + 0.010},
        0.0032, L.nose);
}

void FaceRenderer::paint_mouth(const Pose& pose) {
  const FaceLook& L = look_;
  const double jaw = clamp01(pose[PoseParam::jaw]);
  const double spread = std::clamp(pose[PoseParam::spread], -1.0, 1.0);
  const double prot = clamp01(pose[PoseParam::protrusion]);
  const double raise = clamp01(pose[PoseParam::upper_lip_raise]);
  const double tuck = clamp01(pose[PoseParam::lower_lip_tuck]);
  const double closure = clamp01(pose[PoseParam::lip_closure]);
  const double corners = std::clamp(pose[PoseParam::mouth_corners], -1.0, 1.0);
  const double tongue = clamp01(pose[PoseParam::tongue]);
  const double teeth = clamp01(pose[PoseParam::teeth]);

  const double rounding = clamp01(std::max(-spread, 0.0) * 0.7 + prot * 0.5);
  const double spreading = std::max(spread, 0.0);

  // outer half-width: spread widens, rounding and protrusion narrow
  const double w_out = L.mouth_width / 2 * (spread >= 0 ? 1 + 0.24 * spread : 1 + 0.36 * spread) *
                       (1 - 0.18 * prot) * (1 - 0.05 * jaw);
  // inner gap: the jaw opens it, rounded lips keep a small hole, closure seals it
  const double open = L.max_opening * (jaw + 0.10 * prot * (1 - jaw)) * (1 - closure);
  const double lift = 0.016 * raise * (1 - closure);
  const double my = L.mouth_y;
  const double y_u0 = my - 0.22 * open - lift;
  double y_l0 = my + 0.78 * open;
  // f/v: the lower lip comes up under the upper teeth
  y_l0 = std::max(y_u0, lerp(y_l0, y_u0 + L.tooth_height * 0.42, tuck));
  double corner_y = my + 0.35 * open - corners * L.corner_range;
  corner_y = lerp(corner_y, (y_u0 + y_l0) / 2 - corners * L.corner_range, tuck);
  const double w_in = w_out * (0.90 - 0.40 * rounding);
  const double shape_p = 0.55 + 0.35 * spreading - 0.10 * rounding;
  const double t_up = L.upper_lip_thickness * (1 + 0.5 * prot) * (1 - 0.2 * spreading) * (1 - 0.12 * closure);
  const double t_low = L.lower_lip_thickness * (1 + 0.45 * prot) * (1 - 0.2 * spreading) *
                       (1 - 0.40 * tuck) * (1 - 0.12 * closure);

  auto profile = [&](double u) { return std::pow(std::max(0.0, 1 - u * u), shape_p); };
  auto upper_in = [&](double x) { return corner_y + (y_u0 - corner_y) * profile(x / w_in); };
  auto lower_in = [&](double x) { return corner_y + (y_l0 - corner_y) * profile(x / w_in); };
  const double teeth_hw = L.teeth_width / 2;
  auto teeth_window = [&](double x) {
    const double v = x / teeth_hw;
    return std::sqrt(std::max(0.0, 1 - v * v * v * v));
  };

  constexpr int n = kMouthSamples;
  const double gap = y_l0 - y_u0;

  // cavity
  a_.clear();
  b_.clear();
  for (int i = 0; i < n; ++i) {
    const double x = mouth_u(i) * w_in;
    a_.push_back({x, upper_in(x)});
    b_.push_back({x, lower_in(x)});
  }
  // Reaching a little under both lips, so that their anti-aliased edges blend with the
  // cavity alone: along an edge two shapes share, the skin beneath would show through.
  if (gap > 1e-5) {
    const double under = 0.75 / raster_.placement().scale;
    c_.clear();
    d_.clear();
    for (int i = 0; i < n; ++i) {
      c_.push_back({a_[i].x, a_[i].y - under});
      d_.push_back({b_[i].x, b_[i].y + under});
    }
    raster_.fill_strip(c_, d_, L.cavity);
  }

  // tongue, lying on the floor of the mouth
  if (tongue > 0.01 && gap > 1e-4) {
    const double half = w_in * 0.72;
    const double height = gap * (0.12 + 0.55 * tongue);
    c_.clear();
    d_.clear();
    for (int i = 0; i < n; ++i) {
      const double x = mouth_u(i) * half;
      const double v = x / half;
      const double bottom = lower_in(x) + 0.002;
      c_.push_back({x, std::max(upper_in(x), bottom - 0.002 - height * std::sqrt(std::max(0.0, 1 - v * v)))});
      d_.push_back({x, bottom});
    }
    raster_.fill_strip(c_, d_, L.tongue);
  }

  // lower teeth: shown by `teeth` as the jaw opens, hidden by a tucked lower lip
  const double low_h = L.lower_tooth_height * teeth * (0.35 + 0.65 * jaw) * (1 - tuck);
  if (low_h > 1e-4 && gap > 1e-4) {
    c_.clear();
    d_.clear();
    for (int i = 0; i < n; ++i) {
      const double x = mouth_u(i) * std::min(w_in, teeth_hw);
      const double bottom = lower_in(x) + 0.002;
      c_.push_back({x, std::max(upper_in(x), bottom - 0.002 - low_h * teeth_window(x))});
      d_.push_back({x, bottom});
    }
    raster_.fill_strip(c_, d_, L.teeth);
  }

  // lower lip
  c_.clear();
  d_.clear();
  for (int i = 0; i < n; ++i) {
    const double u = mouth_u(i);
    c_.push_back(b_[i]);
    const double x = u * w_out;
    d_.push_back({x, corner_y + (y_l0 - corner_y) * profile(u) + t_low * std::pow(std::max(0.0, 1 - u * u), 0.6)});
  }
  raster_.fill_strip(c_, d_, L.lower_lip);
  // a soft highlight on the lower lip
  {
    const double top = lower_in(0), bottom = top + t_low;
    raster_.fill_radial({w_out * 0.12, lerp(top, bottom, 0.45)}, w_out * 0.36, t_low * 0.28,
                        with_alpha(shade(L.lower_lip, 1.12), 110), with_alpha(shade(L.lower_lip, 1.12), 0));
  }

  // upper teeth: hang from the upper lip, end at the lower lip unless it is tucked behind them
  const double up_h = L.tooth_height * teeth;
  if (up_h > 1e-4 && (gap > 1e-4 || tuck > 0.01)) {
    c_.clear();
    d_.clear();
    for (int i = 0; i < n; ++i) {
      const double x = mouth_u(i) * std::min(w_in, teeth_hw);
      const double top = upper_in(x) - 0.002;
      const double limit = lower_in(x) + tuck * L.tooth_height;
      c_.push_back({x, top});
      d_.push_back({x, std::clamp(top + 0.002 + up_h * teeth_window(x), top, std::max(top, limit))});
    }
    raster_.fill_strip(c_, d_, L.teeth);
  }

  // a high tongue (th, l) shows its tip between the teeth, in front of them
  const double tip = smoothstep(0.3, 0.75, tongue);
  if (tip > 0.01 && gap > 1e-4) {
    const double half = std::min(w_in, teeth_hw) * 0.42;
    const double height = (gap + tuck * L.tooth_height) * 0.55 * tip;
    c_.clear();
    d_.clear();
    for (int i = 0; i < n; ++i) {
      const double x = mouth_u(i) * half;
      const double v = x / half;
      const double bottom = lower_in(x) + 0.002;
      c_.push_back({x, std::max(upper_in(x), bottom - 0.002 - height * std::pow(std::max(0.0, 1 - v * v), 0.6))});
      d_.push_back({x, bottom});
    }
    raster_.fill_strip(c_, d_, L.tongue);
  }

  // upper lip with a cupid's bow
  c_.clear();
  d_.clear();
  for (int i = 0; i < n; ++i) {
    const double u = mouth_u(i);
    const double x = u * w_out;
    const double bow = 1 - 0.24 * std::exp(-std::pow(u / 0.13, 2)) + 0.06 * std::exp(-std::pow((std::abs(u) - 0.3) / 0.15, 2));
    c_.push_back({x, corner_y + (y_u0 - corner_y) * profile(u) - t_up * std::pow(std::max(0.0, 1 - u * u), 0.55) * bow});
    d_.push_back(a_[i]);
  }
  raster_.fill_strip(c_, d_, L.upper_lip);

  // where closed lips meet
  const double closed = 1 - smoothstep(0.0, 0.012, gap);
  if (closed > 0.01) {
    c_.clear();
    w_.clear();
    for (int i = 0; i < n; ++i) {
      const double u = mouth_u(i);
      c_.push_back({a_[i].x * 1.02, (a_[i].y + b_[i].y) / 2});
      w_.push_back(0.0026 * closed * std::pow(std::max(0.0, 1 - u * u), 0.3) + 0.0006);
    }
    raster_.stroke(c_, w_, L.lip_line);
  }
  // smile/frown creases beyond the corners
  const double crease = std::abs(corners);
  if (crease > 0.15) {
    for (double side : {-1.0, 1.0}) {
      const FPoint p0{side * (w_out + 0.004), corner_y};
      const FPoint p3{side * (w_out + 0.016), corner_y - 0.022 * (corners > 0 ? 1 : -1)};
      c_.clear();
      w_.clear();
      for (int i = 0; i < 8; ++i) {
        const double t = i / 7.0;
        c_.push_back(cubic(p0, {p0.x + side * 0.008, p0.y}, {p3.x, p3.y + 0.01 * (corners > 0 ? 1 : -1)}, p3, t));
        w_.push_back(0.0022 * std::sin(kPi * (0.15 + 0.7 * t)) * smoothstep(0.15, 0.6, crease));
      }
      raster_.stroke(c_, w_, with_alpha(L.lip_line, 150));
    }
  }
}

// ---------------------------------------------------------------------------------------
// drawing

void FaceRenderer::paint_unchanging(const Canvas& canvas) {
  const std::size_t row_bytes = static_cast<std::size_t>(canvas.width) * 4;
  if (!unchanging_.empty() && unchanging_width_ == canvas.width && unchanging_height_ == canvas.height) {
    for (int y = 0; y < canvas.height; ++y)
      std::memcpy(canvas.pixels + static_cast<std::size_t>(y) * canvas.pitch, unchanging_.data() + y * row_bytes, row_bytes);
    return;
  }
  raster_.fill(look_.background);
  paint_neck_and_shirt();
  if (hair_and_ears_unchanging()) paint_hair_and_ears();
  unchanging_.resize(row_bytes * canvas.height);
  for (int y = 0; y < canvas.height; ++y)
    std::memcpy(unchanging_.data() + y * row_bytes, canvas.pixels + static_cast<std::size_t>(y) * canvas.pitch, row_bytes);
  unchanging_width_ = canvas.width;
  unchanging_height_ = canvas.height;
}

void FaceRenderer::paint(const Canvas& canvas, const Pose& pose) {
  raster_.set_target(canvas, placement(canvas.width, canvas.height));
  const Pose p = pose.clamped();
  paint_unchanging(canvas);
  paint_chin_shadow(p);
  if (!hair_and_ears_unchanging()) paint_hair_and_ears();
  paint_head(p);
  paint_eye(p, -1);
  paint_eye(p, +1);
  paint_brow(p, -1);
  paint_brow(p, +1);
  paint_nose();
  paint_mouth(p);
}

void FaceRenderer::draw_into(SDL_Surface* surface, const Pose& pose) {
  if (surface->w <= 0 || surface->h <= 0) return;
  if (surface->format->format != SDL_PIXELFORMAT_RGBA32) {
    if (!frame_ || frame_->w != surface->w || frame_->h != surface->h) {
      frame_ = sdl::create_rgba_surface(surface->w, surface->h);
      sdl::check(SDL_SetSurfaceBlendMode(frame_.get(), SDL_BLENDMODE_NONE), "SDL_SetSurfaceBlendMode");
    }
    draw_into(frame_.get(), pose);
    sdl::check(SDL_BlitSurface(frame_.get(), nullptr, surface, nullptr), "SDL_BlitSurface");
    return;
  }
  if (SDL_MUSTLOCK(surface)) sdl::check(SDL_LockSurface(surface), "SDL_LockSurface");
  try {
    paint({static_cast<std::uint8_t*>(surface->pixels), surface->pitch, surface->w, surface->h}, pose);
  } catch (...) {
    if (SDL_MUSTLOCK(surface)) SDL_UnlockSurface(surface);
    throw;
  }
  if (SDL_MUSTLOCK(surface)) SDL_UnlockSurface(surface);
}

void FaceRenderer::draw(SDL_Renderer* renderer, const Pose& pose, int width, int height) {
  if (width <= 0 || height <= 0) return;
  if (!frame_ || frame_->w != width || frame_->h != height) {
    frame_ = sdl::create_rgba_surface(width, height);
    sdl::check(SDL_SetSurfaceBlendMode(frame_.get(), SDL_BLENDMODE_NONE), "SDL_SetSurfaceBlendMode");
  }
  draw_into(frame_.get(), pose);
  if (texture_for_ != renderer) {
    // The old renderer, perhaps destroyed already, frees its texture: only let go of it.
    texture_.reset();
    texture_for_ = renderer;
  }
  if (!texture_ || texture_width_ != width || texture_height_ != height) {
    // `renderer` is alive (we are drawing with it), so its texture can be destroyed now.
    if (texture_) SDL_DestroyTexture(texture_.release());
    texture_.reset(
        sdl::create_texture(renderer, SDL_PIXELFORMAT_RGBA32, SDL_TEXTUREACCESS_STREAMING, width, height).release());
    sdl::check(SDL_SetTextureBlendMode(texture_.get(), SDL_BLENDMODE_NONE), "SDL_SetTextureBlendMode");
    texture_width_ = width;
    texture_height_ = height;
  }
  sdl::check(SDL_UpdateTexture(texture_.get(), nullptr, frame_->pixels, frame_->pitch), "SDL_UpdateTexture");
  const SDL_Rect dst{0, 0, width, height};
  sdl::check(SDL_RenderCopy(renderer, texture_.get(), nullptr, &dst), "SDL_RenderCopy");
}

// ---------------------------------------------------------------------------------------
// offscreen

OffscreenFace::OffscreenFace(int width, int height, FaceLook look)
    : surface_(sdl::create_rgba_surface(width, height)),
      renderer_(sdl::create_software_renderer(surface_.get())),
      face_(look) {}

void OffscreenFace::render(const Pose& pose) { render(pose, {}); }

void OffscreenFace::render(const Pose& pose, const std::function<void(SDL_Renderer*, int, int)>& overlay) {
  // the face goes straight into the surface, under whatever the renderer draws next
  sdl::check(SDL_RenderFlush(renderer_.get()), "SDL_RenderFlush");
  face_.draw_into(surface_.get(), pose);
  if (overlay) overlay(renderer_.get(), surface_->w, surface_->h);
  SDL_RenderPresent(renderer_.get());
}

std::span<const std::uint8_t> OffscreenFace::pixels() const {
  return {static_cast<const std::uint8_t*>(surface_->pixels),
          static_cast<std::size_t>(surface_->pitch) * static_cast<std::size_t>(surface_->h)};
}

Rgba OffscreenFace::pixel(int x, int y) const {
  const auto* p = static_cast<const std::uint8_t*>(surface_->pixels) +
                  static_cast<std::size_t>(y) * surface_->pitch + static_cast<std::size_t>(x) * 4;
  return {p[0], p[1], p[2], p[3]};
}

void OffscreenFace::save_png(const std::filesystem::path& path) const { sdl::save_png(surface_.get(), path); }

}  // namespace avspeech::display
