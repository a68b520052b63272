// SegmentChecker: may the gripper sweep from one pose to another without
// touching the scene or leaving the workspace?
//
// Motion model: each path piece moves the controlled point (the gripper's
// end-effector origin) on a straight line and the orientation on the shortest
// SO(3) geodesic about that point, both at constant rate: the waypoint
// controller's motion (WaypointController::Path gives its pieces). Every
// gripper part is checked against the obstacles that a broadphase tree (FCL
// dynamic AABB tree, queried with the box the part can reach along the piece)
// keeps, by FCL conservative advancement with the independent GJK solver on
// primitive shapes, so thin obstacles are not stepped over. The safety margin
// inflates the gripper: box sides + 2·margin, sphere/capsule radius + margin,
// cylinder radius + margin and length + 2·margin.
//
// Verdicts, for the first violation along the path (pieces in order; within a
// piece the earlier of contact and workspace exit, contact on a tie; contact
// is looked for only up to the exit, so however far outside the piece ends,
// it is kOutsideWorkspace unless it touches something before leaving):
//   kFree             nothing touched; time_of_contact = 1.0, no obstacle.
//   kCollision        the inflated gripper touches `obstacle` at
//                     `time_of_contact` (in [0, 1]) of piece `piece`; FCL may
//                     stop up to 1e-4 of the motion bound early, never late.
//                     Equal times go to the obstacle listed first.
//   kStartsInContact  start-in-contact rule: the inflated gripper already
//                     touches `obstacle` at the path's start pose (FCL reports
//                     contact at t = 0; that includes gaps under 1e-4 of the
//                     first piece's motion bound, ~0.1 mm per metre), in
//                     whatever direction the path moves, even away. Piece 0,
//                     time 0. Such a path is never safe: ModeMachine will not
//                     latch it and the dense action runs instead (contact is
//                     the dense head's job), so sparse mode resumes once the
//                     gripper is clear by the margin. Objects the gripper holds
//                     or grasps must not be listed as obstacles.
//   kOutsideWorkspace the controlled point leaves the workspace box at
//                     `time_of_contact` of piece `piece` (a start outside:
//                     piece 0, time 0). The workspace bounds the point, not
//                     the gripper's volume.
//
// Error contract: nothing throws. Create() fails with kInvalidArgument for an
// invalid scene (see ValidateScene) or a negative/non-finite margin. The
// checks fail with kInvalidArgument for a non-finite pose or non-unit
// quaternion (kUnitQuatTolerance), and with kUnsupported when FCL throws or
// cannot handle a shape pair; callers must then treat the path as unsafe.
#pragma once

#include <memory>
#include <string>

#include "hydra/export.h"
#include "hydra/pose.h"
#include "hydra/scene.h"
#include "hydra/status.h"

namespace hydra {

enum class SegmentVerdict { kFree, kCollision, kStartsInContact, kOutsideWorkspace };

// "free", "collision", "starts_in_contact", "outside_workspace".
HYDRA_API const char* SegmentVerdictName(SegmentVerdict verdict);

struct SegmentCheck {
  SegmentVerdict verdict = SegmentVerdict::kFree;
  int piece = 0;
  double time_of_contact = 1.0;
  std::string obstacle;  // empty unless an obstacle was touched; a copy, safe to keep

  bool safe() const { return verdict == SegmentVerdict::kFree; }
};

struct SegmentCheckerOptions {
  double margin = 0.0;  // m
};

class HYDRA_API SegmentChecker {
 public:
  static Status Create(const Scene& scene, const SegmentCheckerOptions& options,
                       std::unique_ptr<SegmentChecker>* out);
  ~SegmentChecker();

  // One piece: from -> to.
  Status CheckSegment(const Pose& from, const Pose& to, SegmentCheck* out) const;
  Status CheckPath(const PosePath& path, SegmentCheck* out) const;

  // For a kCollision or kOutsideWorkspace result of CheckPath(path): the pose
  // on the violating piece `margin` of gripper travel (position change plus
  // angle times the gripper's reach) before the violation, or that piece's
  // start pose if the piece is shorter. False when nothing of the path can be
  // kept (a violation within the margin of the start, or another verdict).
  // The stop pose is only a candidate: check the path to it before using it.
  bool StopBefore(const PosePath& path, const SegmentCheck& check, Pose* stop) const;

 private:
  struct Impl;
  explicit SegmentChecker(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace hydra
