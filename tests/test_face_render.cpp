// Headless rendering of the parametric face: mouth opening per viseme, f/v teeth on the lower
// lip, no skin showing through inside the mouth, blinking, scale independence, anti-aliasing,
// whole opaque frames and drawing through a window's renderer, measured on the pixels.
// ctest-labels: display
// Under LeakSanitizer, SDL's offscreen video driver loads and unloads EGL/Mesa, whose
// allocations LSan can only attribute to an "<unknown module>"; our own code's leaks are
// covered by the tests without a video subsystem, which run with leak detection on.
// ctest-env: ASAN_OPTIONS=detect_leaks=0:halt_on_error=1
// ctest-link: avspeech_face_render
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "client/display/face_renderer.hpp"
#include "client/display/mouth_geometry.hpp"
#include "client/display/renderer_face.hpp"
#include "client/display/sdl.hpp"
#include "common/animation/pose.hpp"
#include "tests/support/shipped_look.hpp"

using avspeech::animation::Pose;
using avspeech::animation::PoseParam;
using avspeech::display::FaceLook;
using avspeech::display::FPoint;
using avspeech::display::OffscreenFace;
using avspeech::display::Rgba;
using avspeech::test::shipped_look;

namespace {

// Viseme poses like the shipped face's (jaw, spread, protrusion, upper-lip raise, tuck, closure,
// teeth, tongue); of the face data file only the look is used here.
Pose viseme(double jaw, double spread, double prot, double up, double tuck, double close,
            double teeth, double tongue) {
  Pose p;
  p[PoseParam::jaw] = jaw;
  p[PoseParam::spread] = spread;
  p[PoseParam::protrusion] = prot;
  p[PoseParam::upper_lip_raise] = up;
  p[PoseParam::lower_lip_tuck] = tuck;
  p[PoseParam::lip_closure] = close;
  p[PoseParam::teeth] = teeth;
  p[PoseParam::tongue] = tongue;
  return p;
}

const std::map<std::string, Pose>& visemes() {
  static const std::map<std::string, Pose> v = {
      {"sil", viseme(0.03, 0, 0, 0, 0, 0.3, 0, 0)},
      {"PP", viseme(0, 0, 0.1, 0, 0, 1.0, 0, 0)},
      {"FF", viseme(0.08, 0.2, 0, 0.3, 1.0, 0, 0.8, 0)},
      {"TH", viseme(0.25, 0.1, 0, 0.2, 0, 0, 0.9, 0.6)},
      {"DD", viseme(0.2, 0.1, 0, 0.1, 0, 0, 0.6, 0.15)},
      {"kk", viseme(0.25, 0, 0, 0.1, 0, 0, 0.5, 0)},
      {"CH", viseme(0.15, -0.5, 0.6, 0.3, 0, 0, 0.8, 0)},
      {"SS", viseme(0.08, 0.5, 0, 0.2, 0, 0, 1.0, 0)},
      {"nn", viseme(0.2, 0.1, 0, 0.1, 0, 0, 0.6, 0.3)},
      {"RR", viseme(0.2, -0.4, 0.4, 0.1, 0, 0, 0.4, 0)},
      {"aa", viseme(1.0, 0.1, 0, 0.3, 0, 0, 0.6, 0.2)},
      {"E", viseme(0.5, 0.5, 0, 0.2, 0, 0, 0.8, 0)},
      {"ih", viseme(0.3, 0.8, 0, 0.2, 0, 0, 0.9, 0)},
      {"oh", viseme(0.45, -0.7, 0.5, 0, 0, 0, 0.2, 0)},
      {"ou", viseme(0.15, -1.0, 0.9, 0, 0, 0, 0, 0)},
  };
  return v;
}

// Cavity pixels: within 50 per channel of the cavity colour, i.e. roughly half covered or more
// at the edges, so that counts at different sizes compare.
constexpr int kCavityTol = 50;

bool near(Rgba a, Rgba b, int tol) {
  return std::abs(a.r - b.r) <= tol && std::abs(a.g - b.g) <= tol && std::abs(a.b - b.b) <= tol;
}

long count(const OffscreenFace& f, Rgba colour, int tol = 10) {
  long n = 0;
  for (int y = 0; y < f.height(); ++y)
    for (int x = 0; x < f.width(); ++x)
      if (near(f.pixel(x, y), colour, tol)) ++n;
  return n;
}

// Pixels of `colour` in the mouth's neighbourhood only (the hair is dark too).
long count_in_mouth(OffscreenFace& f, Rgba colour, int tol) {
  const auto place = f.renderer().placement(f.width(), f.height());
  const double my = place.cy + f.renderer().look().mouth_y * place.scale;
  const int x0 = static_cast<int>(place.cx - 0.2 * place.scale), x1 = static_cast<int>(place.cx + 0.2 * place.scale);
  const int y0 = static_cast<int>(my - 0.1 * place.scale), y1 = static_cast<int>(my + 0.2 * place.scale);
  long n = 0;
  for (int y = std::max(0, y0); y < std::min(f.height(), y1); ++y)
    for (int x = std::max(0, x0); x < std::min(f.width(), x1); ++x)
      if (near(f.pixel(x, y), colour, tol)) ++n;
  return n;
}

// Pixels of the RGBA32 `shot` (at least as large as `expected`) more than 3 per channel away
// from `expected`'s.
long differing_pixels(const SDL_Surface& shot, const OffscreenFace& expected) {
  long n = 0;
  for (int y = 0; y < expected.height(); ++y) {
    const auto* row = static_cast<const std::uint8_t*>(shot.pixels) + y * shot.pitch;
    for (int x = 0; x < expected.width(); ++x) {
      const Rgba p{row[4 * x], row[4 * x + 1], row[4 * x + 2], 255};
      if (!near(p, expected.pixel(x, y), 3)) ++n;
    }
  }
  return n;
}

std::filesystem::path png_dir() {
  auto dir = std::filesystem::temp_directory_path() / "avspeech-face-render";
  std::filesystem::create_directories(dir);
  return dir;
}

// SDL as the display uses it without a screen: the offscreen (or dummy) video driver; the
// drawing itself goes to a software renderer on a surface.
struct HeadlessSdl {
  HeadlessSdl() { avspeech::sdl::Context::prefer_headless_video(); }
  avspeech::sdl::Context context{SDL_INIT_VIDEO};
};

// Columns where a run of teeth pixels has the upper lip right above it and the lower lip
// right below it (no cavity between): the upper teeth resting on the lower lip, as in f/v.
int teeth_on_lower_lip_columns(const OffscreenFace& f, const FaceLook& look) {
  const int reach = std::max(2, f.height() / 120);
  auto lip_within = [&](int x, int y, int step, Rgba lip) {
    for (int k = 1; k <= reach; ++k) {
      const int yy = y + step * k;
      if (yy < 0 || yy >= f.height()) return false;
      const Rgba p = f.pixel(x, yy);
      if (near(p, lip, 14)) return true;
      if (near(p, look.cavity, 50)) return false;
    }
    return false;
  };
  int columns = 0;
  for (int x = 0; x < f.width(); ++x) {
    for (int y = 0; y < f.height(); ++y) {
      if (!near(f.pixel(x, y), look.teeth, 12)) continue;
      int end = y;
      while (end + 1 < f.height() && near(f.pixel(x, end + 1), look.teeth, 12)) ++end;
      if (lip_within(x, y, -1, look.upper_lip) && lip_within(x, end, +1, look.lower_lip)) {
        ++columns;
        break;
      }
      y = end;
    }
  }
  return columns;
}

// Within `tol` of a point strictly inside the segment between colours a and b: a blend.
bool between(Rgba p, Rgba a, Rgba b, double tol = 5) {
  if (near(p, a, 6) || near(p, b, 6)) return false;
  const double d[3] = {double(b.r - a.r), double(b.g - a.g), double(b.b - a.b)};
  const double v[3] = {double(p.r - a.r), double(p.g - a.g), double(p.b - a.b)};
  const double dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
  const double t = (v[0] * d[0] + v[1] * d[1] + v[2] * d[2]) / dd;
  if (t <= 0 || t >= 1) return false;
  double e = 0;
  for (int i = 0; i < 3; ++i) e += (v[i] - t * d[i]) * (v[i] - t * d[i]);
  return std::sqrt(e) <= tol;
}

// The mouth's silhouette in pixels: the upper lip's outer edge, then the lower lip's
// backwards.
std::vector<FPoint> mouth_silhouette(OffscreenFace& f, const Pose& pose) {
  const auto m = avspeech::display::mouth_outlines(pose.clamped(), f.renderer().look());
  const auto place = f.renderer().placement(f.width(), f.height());
  std::vector<FPoint> poly;
  for (const auto& p : m.upper_lip.a) poly.push_back({place.cx + p.x * place.scale, place.cy + p.y * place.scale});
  for (auto it = m.lower_lip.b.rbegin(); it != m.lower_lip.b.rend(); ++it)
    poly.push_back({place.cx + it->x * place.scale, place.cy + it->y * place.scale});
  return poly;
}

bool inside(const std::vector<FPoint>& poly, FPoint q) {
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++)
    if ((poly[i].y > q.y) != (poly[j].y > q.y) &&
        q.x < (poly[j].x - poly[i].x) * (q.y - poly[i].y) / (poly[j].y - poly[i].y) + poly[i].x)
      in = !in;
  return in;
}

double distance_to_outline(const std::vector<FPoint>& poly, FPoint q) {
  double best = 1e9;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const double dx = poly[i].x - poly[j].x, dy = poly[i].y - poly[j].y;
    const double len2 = dx * dx + dy * dy;
    const double t = len2 > 0 ? std::clamp(((q.x - poly[j].x) * dx + (q.y - poly[j].y) * dy) / len2, 0.0, 1.0) : 0;
    best = std::min(best, std::hypot(q.x - poly[j].x - t * dx, q.y - poly[j].y - t * dy));
  }
  return best;
}

}  // namespace

TEST_CASE("no skin shows through inside the mouth, where the lips meet each other or the cavity") {
  HeadlessSdl sdl;
  // Skin pure green, everything in the mouth without green: any green inside the mouth's
  // silhouette is skin showing through.
  FaceLook look = shipped_look();
  look.skin = {0, 255, 0};
  look.upper_lip = {200, 0, 40};
  look.lower_lip = {230, 0, 60};
  look.lip_line = {120, 0, 30};
  look.cavity = {40, 0, 10};
  look.teeth = {250, 0, 250};
  look.tongue = {250, 0, 120};
  int worst = 0;
  std::string worst_at;
  for (auto [w, h] : {std::pair{320, 240}, std::pair{640, 480}, std::pair{1280, 960}}) {
    int worst_here = 0;
    std::string worst_here_at;
    OffscreenFace face(w, h, look);
    for (const auto& [name, viseme_pose] : visemes()) {
      for (const double corners : {0.0, 1.0, -1.0}) {
        Pose pose = viseme_pose;
        pose[PoseParam::mouth_corners] = corners;
        face.render(pose);
        const auto poly = mouth_silhouette(face, pose);
        double x0 = w, x1 = 0, y0 = h, y1 = 0;
        for (const FPoint& p : poly) x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
        for (int y = std::max(0, static_cast<int>(y0)); y < std::min(h, static_cast<int>(y1) + 1); ++y)
          for (int x = std::max(0, static_cast<int>(x0)); x < std::min(w, static_cast<int>(x1) + 1); ++x) {
            const FPoint centre{x + 0.5, y + 0.5};
            // whole pixels inside the silhouette only (a pixel's half-diagonal is 0.71)
            if (!inside(poly, centre) || distance_to_outline(poly, centre) < 0.75) continue;
            const int green = face.pixel(x, y).g;
            if (green > worst_here) {
              worst_here = green;
              worst_here_at = name + " corners " + std::to_string(static_cast<int>(corners)) + " at pixel " +
                              std::to_string(x) + "," + std::to_string(y);
            }
          }
      }
    }
    std::cout << "most skin showing inside the mouth at " << w << "x" << h << ": " << worst_here * 100 / 255
              << " % of a pixel (" << worst_here_at << ")\n";
    if (worst_here > worst) {
      worst = worst_here;
      worst_at = std::to_string(w) + "x" + std::to_string(h) + " " + worst_here_at;
    }
  }
  INFO("worst " << worst << "/255 at " << worst_at);
  // Painted one over the other, two shapes sharing an edge let up to 25 % of the skin
  // beneath show on it (the lips at the corners did). What is left is at the mouth's tips,
  // thinner there than a pixel, whose edge pixels blend with the skin by right.
  CHECK(worst <= 10);  // 4 %
}

TEST_CASE("mouth opening ranks aa > E > ih > PP at any size, PP closed") {
  HeadlessSdl sdl;
  const FaceLook& look = shipped_look();
  const auto dir = png_dir();
  std::map<std::string, double> share_small;
  for (auto [w, h] : {std::pair{320, 240}, std::pair{1280, 960}}) {
    OffscreenFace face(w, h, look);
    std::map<std::string, long> cavity;
    for (const auto& [name, pose] : visemes()) {
      face.render(pose);
      cavity[name] = count_in_mouth(face, look.cavity, kCavityTol);
      if (w == 320) {
        face.save_png(dir / ("viseme-" + name + ".png"));
        share_small[name] = static_cast<double>(cavity[name]) / (w * h);
      } else if (name == "aa" || name == "FF" || name == "PP" || name == "ou") {
        face.save_png(dir / ("viseme-" + name + "-1280.png"));
      }
    }
    std::cout << "cavity pixels at " << w << "x" << h << " (anti-aliasing: " << face.renderer().antialiasing_method()
              << "):";
    for (const auto& [name, n] : cavity) std::cout << ' ' << name << '=' << n;
    std::cout << "\n";
    CHECK(cavity["aa"] > cavity["E"]);
    CHECK(cavity["E"] > cavity["ih"]);
    CHECK(cavity["ih"] > cavity["PP"]);
    CHECK(cavity["PP"] <= w * h / 20000);  // (almost) none
    CHECK(cavity["ih"] > 10 * std::max(1L, cavity["PP"]));
    if (w == 1280) {
      for (const char* name : {"aa", "E", "ih"}) {
        const double share = static_cast<double>(cavity[name]) / (w * h);
        INFO(name << ": " << share << " of the image at 1280x960, " << share_small[name] << " at 320x240");
        CHECK(std::abs(share - share_small[name]) <= 0.20 * share_small[name]);
      }
    }
  }
  std::cout << "PNGs in " << dir << "\n";
}

TEST_CASE("FF shows the upper teeth on the lower lip") {
  HeadlessSdl sdl;
  const FaceLook& look = shipped_look();
  for (auto [w, h] : {std::pair{320, 240}, std::pair{1280, 960}}) {
    OffscreenFace face(w, h, look);
    const double px_per_unit = face.renderer().placement(w, h).scale;
    face.render(visemes().at("FF"));
    const int ff = teeth_on_lower_lip_columns(face, look);
    const long ff_teeth = count(face, look.teeth, 12);
    face.render(visemes().at("aa"));
    const int aa = teeth_on_lower_lip_columns(face, look);
    face.render(visemes().at("PP"));
    const int pp = teeth_on_lower_lip_columns(face, look);
    std::cout << w << "x" << h << ": columns with teeth on the lower lip FF=" << ff << " aa=" << aa
              << " PP=" << pp << "; FF teeth pixels " << ff_teeth << "\n";
    // at least half the visible teeth width rests on the lip
    CHECK(ff >= static_cast<int>(0.5 * look.teeth_width * px_per_unit));
    CHECK(aa <= ff / 10);
    CHECK(pp == 0);
  }
}

TEST_CASE("a blink hides the eyes") {
  HeadlessSdl sdl;
  const FaceLook& look = shipped_look();
  OffscreenFace face(640, 480, look);
  Pose open = visemes().at("sil");
  Pose closed = open;
  closed[PoseParam::blink] = 1;
  Pose half = open;
  half[PoseParam::blink] = 0.5;
  face.render(open);
  const long iris_open = count(face, look.iris, 12), white_open = count(face, look.eye_white, 4);
  face.render(half);
  const long iris_half = count(face, look.iris, 12);
  face.save_png(png_dir() / "blink-half.png");
  face.render(closed);
  const long iris_closed = count(face, look.iris, 12), white_closed = count(face, look.eye_white, 4);
  face.save_png(png_dir() / "blink-closed.png");
  std::cout << "iris pixels: open " << iris_open << ", half " << iris_half << ", closed " << iris_closed
            << "; eye white: open " << white_open << ", closed " << white_closed << "\n";
  CHECK(iris_open > 500);
  CHECK(iris_half < iris_open);
  CHECK(iris_half > iris_closed);
  CHECK(iris_closed <= 2);
  CHECK(white_closed <= 2);
}

TEST_CASE("edges are anti-aliased") {
  HeadlessSdl sdl;
  const FaceLook& look = shipped_look();
  OffscreenFace face(320, 240, look);
  face.render(visemes().at("aa"));
  // at each change of colour some pixels lie between the two colours
  int bg_hair = 0, lip_cavity = 0;
  for (int x = 0; x < face.width(); ++x) {
    for (int y = 0; y < face.height(); ++y) {
      const Rgba p = face.pixel(x, y);
      if (between(p, look.background, look.hair)) ++bg_hair;
      if (between(p, look.upper_lip, look.cavity) || between(p, look.lower_lip, look.cavity)) ++lip_cavity;
    }
  }
  std::cout << "intermediate pixels: background/hair " << bg_hair << ", lips/cavity " << lip_cavity << "\n";
  CHECK(bg_hair > 50);
  CHECK(lip_cavity > 20);

  // and without anti-aliasing there are (almost) none at the background/hair edge
  face.renderer().set_antialiasing(false);
  face.render(visemes().at("aa"));
  int aliased = 0;
  for (int x = 0; x < face.width(); ++x)
    for (int y = 0; y < face.height(); ++y)
      if (between(face.pixel(x, y), look.background, look.hair)) ++aliased;
  CHECK(aliased < bg_hair / 4);
}

// (How long a frame takes is bench/render's figure, not a test's.)
TEST_CASE("every frame covers the whole output, opaque, and depends on its pose alone") {
  HeadlessSdl sdl;
  for (auto [w, h] : {std::pair{640, 480}, std::pair{1920, 1080}}) {
    OffscreenFace face(w, h, shipped_look());
    const auto frame = [&](const Pose& pose) {
      face.render(pose);
      return std::vector<std::uint8_t>(face.pixels().begin(), face.pixels().end());
    };
    // a surface that starts transparent black: every pixel must be painted
    const auto first = frame(visemes().at("aa"));
    long transparent = 0;
    for (std::size_t i = 3; i < first.size(); i += 4) transparent += first[i] != 255;
    CHECK(transparent == 0);
    // the cached unchanging layer carries nothing of one frame into the next
    const auto other = frame(visemes().at("ou"));
    CHECK(other != first);
    CHECK(frame(visemes().at("aa")) == first);
    // nor does a frame of another size in between (the layer is made again for it, and again
    // on the way back)
    const auto smaller = avspeech::sdl::create_rgba_surface(w / 2, h / 2);
    face.renderer().draw_into(smaller.get(), visemes().at("aa"));
    CHECK(frame(visemes().at("ou")) == other);
  }
}

TEST_CASE("frame after frame, only what moved is painted again, and each frame is the one painted whole") {
  // The offscreen face paints over its last frame when nothing else has drawn on it since;
  // a frame with an overlay makes the next one painted whole.
  HeadlessSdl sdl;
  std::vector<Pose> poses;
  for (int k = 0; k < 12; ++k) {
    Pose p = visemes().at(k % 3 == 0 ? "aa" : k % 3 == 1 ? "ou" : "PP");
    p[PoseParam::head_yaw] = -0.9 + 0.15 * k;
    p[PoseParam::head_pitch] = 0.5 - 0.1 * k;
    p[PoseParam::head_roll] = k % 2 ? 0.3 : -0.2;
    p[PoseParam::gaze_yaw] = 0.1 * k - 0.5;
    p[PoseParam::blink] = k == 5 ? 1.0 : 0.0;
    poses.push_back(p);
  }
  for (auto [w, h] : {std::pair{640, 480}, std::pair{320, 240}}) {
    OffscreenFace moving(w, h, shipped_look());
    for (std::size_t k = 0; k < poses.size(); ++k) {
      if (k == 7) {  // an overlay over this frame
        moving.render(poses[k], [](SDL_Renderer* r, int width, int height) {
          SDL_SetRenderDrawColor(r, 255, 0, 255, 255);
          const SDL_Rect bar{0, 0, width, height / 10};
          SDL_RenderFillRect(r, &bar);
        });
        continue;
      }
      moving.render(poses[k]);
      OffscreenFace whole(w, h, shipped_look());
      whole.render(poses[k]);
      INFO(w << "x" << h << ", frame " << k);
      CHECK(std::equal(moving.pixels().begin(), moving.pixels().end(), whole.pixels().begin(), whole.pixels().end()));
    }
  }
}

TEST_CASE("a RendererFace draws through a window renderer what the offscreen helper draws") {
  HeadlessSdl sdl;
  constexpr int w = 320, h = 240;
  auto window = avspeech::sdl::create_window("face test", w, h, SDL_WINDOW_HIDDEN);
  auto renderer = avspeech::sdl::create_renderer(window.get(), SDL_RENDERER_SOFTWARE | SDL_RENDERER_TARGETTEXTURE);
  avspeech::display::RendererFace face(renderer.get(), shipped_look());
  const Pose& pose = visemes().at("E");
  face.draw(pose, w, h);
  auto shot = avspeech::sdl::create_rgba_surface(w, h);
  avspeech::sdl::check(SDL_RenderReadPixels(renderer.get(), nullptr, SDL_PIXELFORMAT_RGBA32, shot->pixels, shot->pitch),
                       "SDL_RenderReadPixels");
  SDL_RenderPresent(renderer.get());
  OffscreenFace offscreen(w, h, shipped_look());
  offscreen.render(pose);
  CHECK(differing_pixels(*shot, offscreen) <= w * h / 1000);
  // a second frame at another size re-creates the texture and still matches
  face.draw(visemes().at("aa"), w / 2, h / 2);
  avspeech::sdl::check(SDL_RenderReadPixels(renderer.get(), nullptr, SDL_PIXELFORMAT_RGBA32, shot->pixels, shot->pitch),
                       "SDL_RenderReadPixels");
  OffscreenFace smaller(w / 2, h / 2, shipped_look());
  smaller.render(visemes().at("aa"));
  CHECK(differing_pixels(*shot, smaller) <= w * h / 4000);
}

TEST_CASE("a RendererFace per renderer: a new renderer where a destroyed one was gets a texture of its own") {
  // Software renderers on surfaces: no video subsystem needed. SDL frees a renderer's textures
  // with it; a face that took a new renderer at a freed one's address for the old one would
  // draw through a freed texture ("Invalid texture", or worse where its memory was reused).
  constexpr int w = 160, h = 120;
  const Pose& pose = visemes().at("E");
  OffscreenFace expected(w, h, shipped_look());
  expected.render(pose);
  SDL_Renderer* first_address = nullptr;
  bool same_address = false;
  for (int round = 0; round < 3; ++round) {
    const auto target = avspeech::sdl::create_rgba_surface(w, h);
    auto renderer = avspeech::sdl::create_software_renderer(target.get());
    if (round == 0) first_address = renderer.get();
    same_address = same_address || (round > 0 && renderer.get() == first_address);
    {
      avspeech::display::RendererFace face(renderer.get(), shipped_look());
      SDL_ClearError();
      face.draw(pose, w, h);
      avspeech::sdl::check(SDL_RenderFlush(renderer.get()), "SDL_RenderFlush");
      CHECK(std::string(SDL_GetError()).empty());
      CHECK(differing_pixels(*target, expected) <= w * h / 1000);
      face.draw(pose, w / 2, h / 2);  // another size: a new texture of the same renderer
      avspeech::sdl::check(SDL_RenderFlush(renderer.get()), "SDL_RenderFlush");
      CHECK(std::string(SDL_GetError()).empty());
    }  // the face and its texture go first, while the renderer lives
    renderer.reset();
    CHECK(std::string(SDL_GetError()).empty());
  }
  // (Whether the allocator hands out the same address again is its business; it usually does.)
  std::cout << "a later renderer at the first one's address: " << (same_address ? "yes" : "no") << "\n";
}
