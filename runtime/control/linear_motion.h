// LinearMotion: FCL's InterpMotion (a reference point on a straight line, the
// rotation on the SO(3) geodesic about it), built so that every field is set.
// FCL 0.7.0's (tf1, tf2) constructor leaves reference_p uninitialised (PR
// #662) and its (tf1, tf2, O) constructor never computes the velocities
// (issue #638); computeVelocity() is protected, hence this subclass. Motions
// are stateful (integrate() moves them): use a fresh one per query.
#pragma once

#include <fcl/math/motion/interp_motion.h>

namespace hydra {

class LinearMotion : public fcl::InterpMotion<double> {
 public:
  // `pivot` is the point, in the moved object's local frame, that travels on
  // the straight line and that the rotation turns about.
  LinearMotion(const fcl::Transform3d& from, const fcl::Transform3d& to, const fcl::Vector3d& pivot)
      : fcl::InterpMotion<double>(from, to, pivot) {
    computeVelocity();
  }
};

}  // namespace hydra
