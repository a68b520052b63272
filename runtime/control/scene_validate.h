// ValidateScene (hydra/scene.h) keeping the convex hull it computes for each
// obstacle: the segment checker builds its FCL geometry from them instead of
// computing every hull a second time.
#pragma once

#include <vector>

#include "control/convex_hull.h"
#include "hydra/scene.h"

namespace hydra {

// The checks of ValidateScene(scene); (*obstacle_hulls)[i] is obstacle i's
// hull (empty for shapes other than convex).
Status ValidateScene(const Scene& scene, std::vector<ConvexHull>* obstacle_hulls);

}  // namespace hydra
