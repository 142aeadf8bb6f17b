#include "client/display/photo_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>
#include <utility>

#include "client/display/mouth_geometry.hpp"

namespace avspeech::display {
namespace {

// Pixels of the picture from the head's outline to the fixed ring round it: more than the
// head's furthest turn and rise move its outline (about 13 pixels at a photo's turn share of 0.4).
constexpr double kHeadRingDistance = 18;

// `c` (left to right) at n points evenly spaced in x from its first point to its last.
Contour resampled_by_x(const Contour& c, int n) {
  Contour out;
  std::size_t k = 0;
  for (int i = 0; i < n; ++i) {
    const double x = c.front().x + (c.back().x - c.front().x) * i / (n - 1);
    while (k + 2 < c.size() && c[k + 1].x < x) ++k;
    const FPoint a = c[k], b = c[k + 1];
    const double t = std::clamp((x - a.x) / (b.x - a.x), 0.0, 1.0);
    out.push_back({x, a.y + (b.y - a.y) * t});
  }
  return out;
}

bool inside(const Contour& polygon, FPoint p) {
  bool in = false;
  for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    const FPoint a = polygon[i], b = polygon[j];
    if ((a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x) in = !in;
  }
  return in;
}

// The Delaunay triangulation of `points` (Bowyer-Watson), each triangle of positive doubled_area.
std::vector<std::array<int, 3>> delaunay(const std::vector<MeshPoint>& points) {
  double min_x = 1e300, min_y = 1e300, max_x = -1e300, max_y = -1e300;
  for (const auto& p : points) {
    min_x = std::min(min_x, p.at.x), max_x = std::max(max_x, p.at.x);
    min_y = std::min(min_y, p.at.y), max_y = std::max(max_y, p.at.y);
  }
  const double span = std::max(max_x - min_x, max_y - min_y) * 20, cx = (min_x + max_x) / 2, cy = (min_y + max_y) / 2;
  std::vector<FPoint> at;
  for (const auto& p : points) at.push_back(p.at);
  const int n = static_cast<int>(at.size());
  at.push_back({cx - span, cy - span});
  at.push_back({cx + span, cy - span});
  at.push_back({cx, cy + span});
  struct Triangle {
    std::array<int, 3> v;
    double ccx, ccy, r2;
  };
  const auto make = [&](int a, int b, int c) {
    if (doubled_area(at[a], at[b], at[c]) < 0) std::swap(b, c);
    const FPoint A = at[a], B = at[b], C = at[c];
    const double d = 2 * (A.x * (B.y - C.y) + B.x * (C.y - A.y) + C.x * (A.y - B.y));
    const double a2 = A.x * A.x + A.y * A.y, b2 = B.x * B.x + B.y * B.y, c2 = C.x * C.x + C.y * C.y;
    const double ux = (a2 * (B.y - C.y) + b2 * (C.y - A.y) + c2 * (A.y - B.y)) / d;
    const double uy = (a2 * (C.x - B.x) + b2 * (A.x - C.x) + c2 * (B.x - A.x)) / d;
    return Triangle{{a, b, c}, ux, uy, (A.x - ux) * (A.x - ux) + (A.y - uy) * (A.y - uy)};
  };
  std::vector<Triangle> triangles{make(n, n + 1, n + 2)};
  for (int p = 0; p < n; ++p) {
    std::vector<std::pair<int, int>> edges;
    std::vector<Triangle> kept;
    for (const Triangle& t : triangles) {
      const double dx = at[p].x - t.ccx, dy = at[p].y - t.ccy;
      if (dx * dx + dy * dy < t.r2 * (1 - 1e-12)) {
        for (int e = 0; e < 3; ++e) edges.emplace_back(t.v[e], t.v[(e + 1) % 3]);
      } else {
        kept.push_back(t);
      }
    }
    // The hole's boundary: the edges that only one removed triangle had.
    for (const auto& edge_ab : edges) {
      const int a = edge_ab.first, b = edge_ab.second;  // (clang 14's lambdas cannot take structured bindings)
      const int shared = static_cast<int>(std::count_if(edges.begin(), edges.end(), [&](const auto& e) {
        return (e.first == a && e.second == b) || (e.first == b && e.second == a);
      }));
      if (shared == 1) kept.push_back(make(a, b, p));
    }
    triangles = std::move(kept);
  }
  std::vector<std::array<int, 3>> out;
  for (const Triangle& t : triangles)
    if (t.v[0] < n && t.v[1] < n && t.v[2] < n && doubled_area(at[t.v[0]], at[t.v[1]], at[t.v[2]]) > 1e-9)
      out.push_back(t.v);
  return out;
}

class MeshBuilder {
 public:
  explicit MeshBuilder(PhotoMesh& mesh) : mesh_(mesh) {}
  int add(FPoint at, PointRole role, int contour = 0, double sample = 0, double share = 1) {
    check_inside(at);
    mesh_.points.push_back({at, role, contour, sample, share, {}, false});
    return static_cast<int>(mesh_.points.size()) - 1;
  }
  // A skin point `share` of the way from lip `contour`'s point at `sample` to `anchor`.
  void add_skin(int contour, double sample, FPoint anchor, double share, bool anchor_with_chin = false) {
    const FPoint lip = mesh_.lips[contour][static_cast<std::size_t>(sample)];
    const FPoint at{lip.x + (anchor.x - lip.x) * share, lip.y + (anchor.y - lip.y) * share};
    check_inside(at);
    mesh_.points.push_back({at, PointRole::skin, contour, sample, share, anchor, anchor_with_chin});
  }
  void check_inside(FPoint at) const {
    if (at.x < 0 || at.y < 0 || at.x > mesh_.width || at.y > mesh_.height)
      throw std::invalid_argument("photo landmarks: a point (" + std::to_string(at.x) + ", " + std::to_string(at.y) +
                                  ") lies outside the picture");
  }
  // Points along a contour, each made an edge of the mesh with the one before.
  void add_contour_edges(const std::vector<int>& indices) {
    for (std::size_t i = 1; i < indices.size(); ++i) constraints_.emplace_back(indices[i - 1], indices[i]);
  }
  // Triangulates, splitting each contour edge the triangulation lacks at its middle until none is lacking.
  void triangulate() {
    for (int round = 0;; ++round) {
      mesh_.triangles = delaunay(mesh_.points);
      std::set<std::pair<int, int>> edges;
      for (const auto& t : mesh_.triangles)
        for (int e = 0; e < 3; ++e) edges.insert(std::minmax(t[e], t[(e + 1) % 3]));
      std::vector<std::pair<int, int>> next;
      bool split = false;
      for (const auto& [a, b] : constraints_) {
        if (edges.count(std::minmax(a, b))) {
          next.emplace_back(a, b);
          continue;
        }
        if (round == 12)
          throw std::invalid_argument("photo landmarks: a lip's or lid's contour cannot be made an edge of the mesh "
                                      "(do two contours cross, or come within a fraction of a pixel?)");
        const FPoint pa = mesh_.points[a].at, pb = mesh_.points[b].at;
        const int m = add({(pa.x + pb.x) / 2, (pa.y + pb.y) / 2}, PointRole::between, a, b);
        next.emplace_back(a, m);
        next.emplace_back(m, b);
        split = true;
      }
      constraints_ = std::move(next);
      if (!split) return;
    }
  }

 private:
  PhotoMesh& mesh_;
  std::vector<std::pair<int, int>> constraints_;
};

}  // namespace

PhotoMesh build_photo_mesh(const PhotoLook& photo, int width, int height) {
  PhotoMesh mesh;
  mesh.width = width;
  mesh.height = height;
  const Contour* lip_contours[4] = {&photo.lips_upper_outer, &photo.lips_upper_inner, &photo.lips_lower_inner,
                                    &photo.lips_lower_outer};
  for (int c = 0; c < 4; ++c) mesh.lips[c] = resampled_by_x(*lip_contours[c], kMouthSamples);
  for (int side = 0; side < 2; ++side) {
    mesh.lids[side * 2] = resampled_by_x(photo.eye_upper[side], kLidSamples);
    mesh.lids[side * 2 + 1] = resampled_by_x(photo.eye_lower[side], kLidSamples);
  }
  MeshBuilder b(mesh);

  // The border, every 32 pixels, and the neck and clothes: fixed.
  for (int x = 0; x < width; x += 32) b.add({static_cast<double>(x), 0}, PointRole::fixed), b.add({static_cast<double>(x), static_cast<double>(height)}, PointRole::fixed);
  for (int y = 32; y < height; y += 32) b.add({0, static_cast<double>(y)}, PointRole::fixed), b.add({static_cast<double>(width), static_cast<double>(y)}, PointRole::fixed);
  b.add({static_cast<double>(width), 0}, PointRole::fixed);
  b.add({static_cast<double>(width), static_cast<double>(height)}, PointRole::fixed);
  for (const FPoint p : photo.neck) b.add(p, PointRole::fixed);

  // The lips: the corners shared by the four contours, every other drawn sample between.
  const int left_corner = b.add(mesh.lips[0].front(), PointRole::lip, 0, 0);
  const int right_corner = b.add(mesh.lips[0].back(), PointRole::lip, 0, kMouthSamples - 1);
  for (int c = 0; c < 4; ++c) {
    std::vector<int> line{left_corner};
    for (int i = kLipSampleStep; i < kMouthSamples - 1; i += kLipSampleStep) line.push_back(b.add(mesh.lips[c][i], PointRole::lip, c, i));
    line.push_back(right_corner);
    b.add_contour_edges(line);
  }
  // Skin round the mouth: above the upper lip (towards the nose), below the lower lip
  // (towards the chin) and beyond the corners, following the lips partly.
  const double mouth_width = mesh.lips[0].back().x - mesh.lips[0].front().x;
  double nose_bottom = 0, chin = 0;
  for (const FPoint p : photo.nose) nose_bottom = std::max(nose_bottom, p.y);
  for (const FPoint p : photo.jaw) chin = std::max(chin, p.y);
  mesh.nose_bottom = nose_bottom;
  // (the skin above the lips' middle is anchored under the nose; nearer the corners, on the cheeks)
  for (int i : {10, 16, 20, 24, 30}) {
    const FPoint up = mesh.lips[0][i];
    if (up.y - nose_bottom > 2) b.add_skin(0, i, {up.x, nose_bottom}, 0.45);
  }
  for (int i : {4, 36}) {
    const FPoint up = mesh.lips[0][i];
    b.add_skin(0, i, {up.x, up.y - mouth_width * 0.6}, 0.2);
  }
  for (int i : {10, 16, 20, 24, 30}) {  // (nearer the corners the corners' own skin points serve)
    const FPoint down = mesh.lips[3][i];
    b.add_skin(3, i, {down.x, chin}, 0.35, true);
  }
  for (const int side : {0, 1}) {
    const FPoint corner = side ? mesh.lips[0].back() : mesh.lips[0].front();
    const double out = side ? 1 : -1;
    const double sample = side ? kMouthSamples - 1 : 0;
    b.add_skin(0, sample, {corner.x + out * mouth_width * 0.6, corner.y}, 0.37);
    b.add_skin(0, sample, {corner.x + out * mouth_width * 0.6, corner.y - mouth_width * 0.6}, 0.5);
    b.add_skin(3, sample, {corner.x + out * mouth_width * 0.5, corner.y + mouth_width * 0.6}, 0.5);
  }

  // The eyes: corners and the lids between, each lid's edge an edge of the mesh; creases
  // above the upper lids, which follow them partly.
  for (int side = 0; side < 2; ++side) {
    const Contour& upper = mesh.lids[side * 2];
    const int first = b.add(upper.front(), PointRole::head), last = b.add(upper.back(), PointRole::head);
    const double eye_height = std::abs(mesh.lids[side * 2 + 1][kLidSamples / 2].y - upper[kLidSamples / 2].y);
    for (int lid = 0; lid < 2; ++lid) {
      std::vector<int> line{first};
      for (int i = 1; i < kLidSamples - 1; ++i) line.push_back(b.add(mesh.lids[side * 2 + lid][i], PointRole::lid, side * 2 + lid, i));
      line.push_back(last);
      b.add_contour_edges(line);
    }
    for (int i = 2; i < kLidSamples - 1; i += 2)
      b.add({upper[i].x, upper[i].y - eye_height * 0.5}, PointRole::crease, side * 2, i, 0.35);
    for (std::size_t i = 0; i < photo.brow[side].size(); ++i)
      b.add(photo.brow[side][i], PointRole::brow, side, static_cast<double>(i));
  }
  for (const FPoint p : photo.nose) b.add(p, PointRole::head);

  // The head's outline: the jaw follows the chin below the mouth, in proportion to its
  // height below the corners; the hair moves with the head.
  const double corner_y = (mesh.lips[0].front().y + mesh.lips[0].back().y) / 2;
  for (const FPoint p : photo.jaw) {
    const double share = std::clamp((p.y - corner_y) / std::max(1.0, chin - corner_y), 0.0, 1.0);
    if (share > 0) b.add(p, PointRole::jaw, 0, 0, share);
    else b.add(p, PointRole::head);
  }
  for (std::size_t i = 1; i + 1 < photo.hair.size(); ++i) b.add(photo.hair[i], PointRole::head);  // its ends are the jaw's
  // A fixed ring round the head, beyond where its turns and rise take it: only the background
  // between moves with the head, not all of it to the picture's border (a third of the
  // pixels each frame paints again at 1920x1080).
  FPoint centre;
  for (const FPoint p : photo.hair) centre = {centre.x + p.x / static_cast<double>(photo.hair.size()), centre.y + p.y / static_cast<double>(photo.hair.size())};
  for (std::size_t i = 1; i + 1 < photo.hair.size(); ++i) {
    const FPoint p = photo.hair[i];
    const double dx = p.x - centre.x, dy = p.y - centre.y, d = std::hypot(dx, dy);
    const FPoint ring{p.x + dx / d * kHeadRingDistance, p.y + dy / d * kHeadRingDistance};
    if (ring.x > kHeadRingDistance / 2 && ring.y > kHeadRingDistance / 2 && ring.x < width - kHeadRingDistance / 2 &&
        ring.y < height - kHeadRingDistance / 2)
      b.add(ring, PointRole::fixed);
  }

  // Points on one another would leave a hole in the triangulation.
  for (std::size_t i = 0; i < mesh.points.size(); ++i)
    for (std::size_t j = i + 1; j < mesh.points.size(); ++j)
      if (std::hypot(mesh.points[i].at.x - mesh.points[j].at.x, mesh.points[i].at.y - mesh.points[j].at.y) < 0.25)
        throw std::invalid_argument("photo landmarks: two points lie within a quarter of a pixel of each other, at (" +
                                    std::to_string(mesh.points[i].at.x) + ", " + std::to_string(mesh.points[i].at.y) +
                                    "): move one apart");
  b.triangulate();

  Contour opening = mesh.lips[1];
  opening.insert(opening.end(), mesh.lips[2].rbegin(), mesh.lips[2].rend());
  for (const auto& t : mesh.triangles) {
    const FPoint a = mesh.points[t[0]].at, bb = mesh.points[t[1]].at, c = mesh.points[t[2]].at;
    mesh.in_mouth.push_back(inside(opening, {(a.x + bb.x + c.x) / 3, (a.y + bb.y + c.y) / 3}));
  }
  return mesh;
}

}  // namespace avspeech::display
