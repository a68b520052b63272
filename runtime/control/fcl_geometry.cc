#include "control/fcl_geometry.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <string>
#include <vector>

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/convex.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>

#include "control/convex_hull.h"
#include "control/quaternion.h"

namespace hydra {
namespace {

Status MakeConvex(const ConvexHull& hull, std::shared_ptr<fcl::CollisionGeometryd>* out) {
  auto vertices = std::make_shared<std::vector<fcl::Vector3d>>();
  for (const auto& v : hull.vertices) vertices->emplace_back(v[0], v[1], v[2]);
  auto faces = std::make_shared<std::vector<int>>();
  for (const auto& face : hull.faces) {
    faces->push_back(static_cast<int>(face.size()));
    faces->insert(faces->end(), face.begin(), face.end());
  }
  // throw_if_invalid: FCL checks the hull is watertight (its edge walk needs it).
  *out = std::make_shared<fcl::Convexd>(vertices, static_cast<int>(hull.faces.size()), faces,
                                        /*throw_if_invalid=*/true);
  return Status::Ok();
}

}  // namespace

Status MakeFclGeometry(const Shape& shape, double inflate, const ConvexHull* hull,
                       std::shared_ptr<fcl::CollisionGeometryd>* out) {
  try {
    switch (shape.type) {
      case ShapeType::kBox:
        *out = std::make_shared<fcl::Boxd>(shape.size[0] + 2 * inflate, shape.size[1] + 2 * inflate,
                                           shape.size[2] + 2 * inflate);
        break;
      case ShapeType::kSphere:
        *out = std::make_shared<fcl::Sphered>(shape.radius + inflate);
        break;
      case ShapeType::kCapsule:
        *out = std::make_shared<fcl::Capsuled>(shape.radius + inflate, shape.length);
        break;
      case ShapeType::kCylinder:
        *out = std::make_shared<fcl::Cylinderd>(shape.radius + inflate, shape.length + 2 * inflate);
        break;
      case ShapeType::kConvex:
        if (inflate != 0.0) {
          return Status(StatusCode::kInvalidArgument, "convex shapes cannot be inflated");
        }
        if (hull == nullptr || hull->faces.empty()) {
          return Status(StatusCode::kInvalidArgument, "convex shape without its hull");
        }
        return MakeConvex(*hull, out);
    }
  } catch (const std::exception& e) {
    return Status(StatusCode::kUnsupported,
                  std::string("FCL rejected a ") + ShapeTypeName(shape.type) + ": " + e.what());
  }
  return Status::Ok();
}

double ReachOf(const Shape& shape, double inflate) {
  const double r = shape.radius + inflate;
  switch (shape.type) {
    case ShapeType::kBox: {
      double sq = 0.0;
      for (double side : shape.size) sq += 0.25 * (side + 2 * inflate) * (side + 2 * inflate);
      return std::sqrt(sq);
    }
    case ShapeType::kSphere:
      return r;
    case ShapeType::kCapsule:
      return r + 0.5 * shape.length;
    case ShapeType::kCylinder:
      return std::hypot(r, 0.5 * shape.length + inflate);
    case ShapeType::kConvex: {
      double reach = 0.0;
      for (const auto& p : shape.points) reach = std::max(reach, std::hypot(p[0], p[1], p[2]));
      return reach;
    }
  }
  return 0.0;
}

fcl::Transform3d ToTransform(const Pose& pose) {
  fcl::Transform3d t = fcl::Transform3d::Identity();
  t.linear() = quat::ToRotationMatrix(pose.quat_xyzw);
  t.translation() = fcl::Vector3d(pose.position[0], pose.position[1], pose.position[2]);
  return t;
}

}  // namespace hydra
