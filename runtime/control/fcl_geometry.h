// Scene shapes as FCL geometry, optionally inflated by a safety margin.
#pragma once

#include <memory>

#include <fcl/common/types.h>
#include <fcl/geometry/collision_geometry.h>

#include "control/convex_hull.h"
#include "hydra/pose.h"
#include "hydra/scene.h"
#include "hydra/status.h"

namespace hydra {

// Inflation grows box sides by 2·inflate, radii by inflate and cylinder length
// by 2·inflate, so the result contains every point within `inflate` of the
// shape. Convex shapes take inflate = 0 only (kInvalidArgument otherwise) and
// their hull, as ValidateScene computed it (control/scene_validate.h); other
// shapes ignore `hull`. The shape must have passed ValidateScene; FCL
// exceptions become kUnsupported.
Status MakeFclGeometry(const Shape& shape, double inflate, const ConvexHull* hull,
                       std::shared_ptr<fcl::CollisionGeometryd>* out);

// Largest distance from the shape's origin to a point of the inflated shape.
double ReachOf(const Shape& shape, double inflate);

// Pose as an FCL rigid transform.
fcl::Transform3d ToTransform(const Pose& pose);

}  // namespace hydra
