// Convex hull of a small 3-D point set, as the vertex and face lists
// fcl::Convex needs. Brute force over point triples (O(n^4) at worst; a plane
// is dropped at the first pair of points on both sides of it): meant for the
// <= kMaxConvexPoints points of one scene part, computed at load.
#pragma once

#include <array>
#include <vector>

#include "hydra/status.h"

namespace hydra {

struct ConvexHull {
  std::vector<std::array<double, 3>> vertices;  // the hull's corners only
  // Each face lists vertex indices counter-clockwise seen from outside.
  std::vector<std::vector<int>> faces;
};

// kInvalidArgument when the points are fewer than 4, more than
// kMaxConvexPoints, or (within
// 1e-9 of their extent) coplanar.
Status ComputeConvexHull(const std::vector<std::array<double, 3>>& points, ConvexHull* out);

}  // namespace hydra
