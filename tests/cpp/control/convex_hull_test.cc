#include "control/convex_hull.h"

#include <gtest/gtest.h>

#include <map>
#include <random>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace hydra {
namespace {

using Points = std::vector<std::array<double, 3>>;

Eigen::Vector3d V(const std::array<double, 3>& p) { return {p[0], p[1], p[2]}; }

// Every face is planar, wound counter-clockwise seen from outside, has all
// vertices on its inner side, and every edge is shared by exactly two faces.
void ExpectValidHull(const ConvexHull& hull) {
  std::map<std::pair<int, int>, int> edges;
  for (const auto& face : hull.faces) {
    ASSERT_GE(face.size(), 3u);
    const Eigen::Vector3d a = V(hull.vertices[face[0]]);
    const Eigen::Vector3d n =
        (V(hull.vertices[face[1]]) - a).cross(V(hull.vertices[face[2]]) - a).normalized();
    for (size_t i = 0; i < face.size(); ++i) {
      const int u = face[i], w = face[(i + 1) % face.size()];
      ++edges[{std::min(u, w), std::max(u, w)}];
      EXPECT_NEAR(n.dot(V(hull.vertices[u]) - a), 0.0, 1e-12);  // planar
    }
    for (const auto& v : hull.vertices) EXPECT_LE(n.dot(V(v) - a), 1e-12);  // outward normal
  }
  for (const auto& [edge, count] : edges) EXPECT_EQ(count, 2) << edge.first << "-" << edge.second;
}

TEST(ConvexHull, CubeWithInteriorAndEdgePointsKeepsEightCornersAndSixFaces) {
  Points pts;
  for (int i = 0; i < 8; ++i)
    pts.push_back({i & 1 ? 1.0 : -1.0, i & 2 ? 1.0 : -1.0, i & 4 ? 1.0 : -1.0});
  pts.push_back({0, 0, 0});  // interior
  pts.push_back({1, 0, 0});  // face centre
  pts.push_back({1, 1, 0});  // edge midpoint
  pts.push_back({1, 1, 1});  // duplicate corner
  ConvexHull hull;
  ASSERT_TRUE(ComputeConvexHull(pts, &hull).ok());
  EXPECT_EQ(hull.vertices.size(), 8u);
  EXPECT_EQ(hull.faces.size(), 6u);
  for (const auto& face : hull.faces) EXPECT_EQ(face.size(), 4u);
  ExpectValidHull(hull);
}

TEST(ConvexHull, RandomPointCloudsGiveValidHulls) {
  std::mt19937 rng(11);
  std::normal_distribution<double> n;
  for (int trial = 0; trial < 20; ++trial) {
    Points pts;
    for (int i = 0; i < 64; ++i) pts.push_back({n(rng), n(rng), 0.2 * n(rng)});
    ConvexHull hull;
    ASSERT_TRUE(ComputeConvexHull(pts, &hull).ok());
    ExpectValidHull(hull);
    for (const auto& face : hull.faces) {  // every input point is inside or on the hull
      const Eigen::Vector3d a = V(hull.vertices[face[0]]);
      const Eigen::Vector3d nrm =
          (V(hull.vertices[face[1]]) - a).cross(V(hull.vertices[face[2]]) - a).normalized();
      for (const auto& p : pts) EXPECT_LE(nrm.dot(V(p) - a), 1e-12);
    }
    size_t edges = 0;  // Euler: V - E + F = 2
    for (const auto& f : hull.faces) edges += f.size();
    EXPECT_EQ(hull.vertices.size() + hull.faces.size(), edges / 2 + 2);
  }
}

TEST(ConvexHull, RejectsTooFewTooManyFlatAndCoincidentPoints) {
  ConvexHull hull;
  EXPECT_FALSE(ComputeConvexHull({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, &hull).ok());
  Points many(65, {0, 0, 0});
  EXPECT_FALSE(ComputeConvexHull(many, &hull).ok());
  const Status flat = ComputeConvexHull({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}}, &hull);
  EXPECT_NE(flat.message().find("coplanar"), std::string::npos) << flat.message();
  EXPECT_FALSE(ComputeConvexHull({{0, 0, 0}, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}}, &hull).ok());
  EXPECT_FALSE(ComputeConvexHull({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}}, &hull).ok());
}

}  // namespace
}  // namespace hydra
