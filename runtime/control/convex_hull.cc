#include "control/convex_hull.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <set>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "hydra/scene.h"

namespace hydra {
namespace {

static_assert(kMaxConvexPoints <= 64, "face membership is a 64-bit mask");

using Vec = Eigen::Vector3d;

// Points with near-duplicates (within eps) dropped.
std::vector<Vec> Distinct(const std::vector<std::array<double, 3>>& points, double eps) {
  std::vector<Vec> out;
  for (const auto& p : points) {
    const Vec v(p[0], p[1], p[2]);
    bool seen = false;
    for (const Vec& q : out) seen = seen || (v - q).norm() <= eps;
    if (!seen) out.push_back(v);
  }
  return out;
}

double Cross2(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
}

// Corners of the face with outward normal n through points `on`,
// counter-clockwise seen from outside (Andrew's monotone chain in the plane).
std::vector<int> FacePolygon(const std::vector<Vec>& pts, const std::vector<int>& on, const Vec& n,
                             double eps) {
  const Vec u = n.unitOrthogonal();
  const Vec v = n.cross(u);  // (u, v, n) is right-handed: CCW in (u, v) is CCW from outside
  std::vector<std::pair<Eigen::Vector2d, int>> q;
  for (int i : on) q.push_back({Eigen::Vector2d(pts[i].dot(u), pts[i].dot(v)), i});
  std::sort(q.begin(), q.end(), [](const auto& a, const auto& b) {
    return a.first.x() < b.first.x() || (a.first.x() == b.first.x() && a.first.y() < b.first.y());
  });
  std::vector<std::pair<Eigen::Vector2d, int>> hull;
  const double area_eps = eps * eps;
  for (int pass = 0; pass < 2; ++pass) {
    const size_t base = hull.size();
    for (const auto& p : q) {
      while (hull.size() >= base + 2 &&
             Cross2(hull[hull.size() - 2].first, hull.back().first, p.first) <= area_eps) {
        hull.pop_back();
      }
      hull.push_back(p);
    }
    hull.pop_back();  // the last point starts the other chain
    std::reverse(q.begin(), q.end());
  }
  std::vector<int> out;
  for (const auto& h : hull) out.push_back(h.second);
  return out;
}

}  // namespace

Status ComputeConvexHull(const std::vector<std::array<double, 3>>& points, ConvexHull* out) {
  if (points.size() < 4 || points.size() > kMaxConvexPoints) {
    return Status(StatusCode::kInvalidArgument,
                  "convex hull needs 4 to " + std::to_string(kMaxConvexPoints) + " points, got " +
                      std::to_string(points.size()));
  }
  Eigen::AlignedBox3d box;
  for (const auto& p : points) box.extend(Vec(p[0], p[1], p[2]));
  const double eps = 1e-9 * std::max(box.diagonal().norm(), 1e-300);
  const std::vector<Vec> pts = Distinct(points, eps);
  const int n = static_cast<int>(pts.size());

  // Every plane through three points with all points on one side is a face
  // plane; the set of points lying on it identifies the face.
  std::set<uint64_t> seen;
  std::vector<std::vector<int>> faces;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      for (int k = j + 1; k < n; ++k) {
        Vec normal = (pts[j] - pts[i]).cross(pts[k] - pts[i]);
        if (normal.norm() <= eps * box.diagonal().norm()) continue;  // collinear
        normal.normalize();
        // Most planes have points on both sides: stop at the first pair.
        bool below = false, above = false;
        for (int m = 0; m < n && !(below && above); ++m) {
          const double s = normal.dot(pts[m] - pts[i]);
          below = below || s < -eps;
          above = above || s > eps;
        }
        if (below && above) continue;
        if (!below && !above) {
          return Status(StatusCode::kInvalidArgument, "convex hull points are coplanar (flat)");
        }
        uint64_t mask = 0;
        std::vector<int> on;
        for (int m = 0; m < n; ++m) {
          if (std::fabs(normal.dot(pts[m] - pts[i])) <= eps) {
            mask |= uint64_t{1} << m;
            on.push_back(m);
          }
        }
        if (!seen.insert(mask).second) continue;
        faces.push_back(FacePolygon(pts, on, above ? Vec(-normal) : normal, eps));
      }
    }
  }
  if (faces.empty()) {
    return Status(StatusCode::kInvalidArgument, "convex hull points are collinear or coincide");
  }

  // Keep only the corners, renumbered in input order.
  std::vector<bool> corner(n, false);
  for (const auto& face : faces) {
    for (int c : face) corner[c] = true;
  }
  std::vector<int> index(n, -1);
  ConvexHull hull;
  for (int m = 0; m < n; ++m) {
    if (!corner[m]) continue;
    index[m] = static_cast<int>(hull.vertices.size());
    hull.vertices.push_back({pts[m].x(), pts[m].y(), pts[m].z()});
  }
  for (auto& face : faces) {
    for (int& c : face) c = index[c];
  }
  hull.faces = std::move(faces);
  *out = std::move(hull);
  return Status::Ok();
}

}  // namespace hydra
