#include "hydra/segment_checker.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <optional>
#include <string>
#include <vector>

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/continuous_collision.h>

#include "control/fcl_geometry.h"
#include "control/linear_motion.h"
#include "control/quaternion.h"
#include "control/scene_validate.h"

namespace hydra {
namespace {

struct GripperPart {
  std::string name;
  std::shared_ptr<fcl::CollisionGeometryd> geometry;  // inflated by the margin
  fcl::Transform3d in_ee;                             // part pose in the end-effector frame
  fcl::Vector3d pivot;                                // end-effector origin in the part frame
  double reach = 0.0;  // farthest point of the part from the end-effector origin
};

struct Obstacle {
  std::string name;
  std::unique_ptr<fcl::CollisionObjectd> object;
};

// The earliest contact of one piece, if any.
struct Contact {
  double time = 1.0;
  const Obstacle* obstacle = nullptr;
};

bool CollectCandidate(fcl::CollisionObjectd* tree_object, fcl::CollisionObjectd*, void* data) {
  static_cast<std::vector<const Obstacle*>*>(data)->push_back(
      static_cast<const Obstacle*>(tree_object->getUserData()));
  return false;  // keep going
}

Pose Interpolate(const Pose& a, const Pose& b, double t) {
  Pose p;
  for (int i = 0; i < 3; ++i) p.position[i] = a.position[i] + t * (b.position[i] - a.position[i]);
  p.quat_xyzw = quat::Slerp(a.quat_xyzw, b.quat_xyzw, t);
  return p;
}

// Fraction of a -> b at which the point leaves [lo, hi] (0 if a is outside).
std::optional<double> WorkspaceExit(const Workspace& ws, const Pose& a, const Pose& b) {
  double exit = 2.0;
  for (int i = 0; i < 3; ++i) {
    const double pa = a.position[i], pb = b.position[i];
    if (pa < ws.min[i] || pa > ws.max[i]) return 0.0;
    if (pb > ws.max[i]) exit = std::min(exit, (ws.max[i] - pa) / (pb - pa));
    if (pb < ws.min[i]) exit = std::min(exit, (ws.min[i] - pa) / (pb - pa));
  }
  if (exit > 1.0) return std::nullopt;
  return exit;
}

}  // namespace

const char* SegmentVerdictName(SegmentVerdict verdict) {
  switch (verdict) {
    case SegmentVerdict::kFree:
      return "free";
    case SegmentVerdict::kCollision:
      return "collision";
    case SegmentVerdict::kStartsInContact:
      return "starts_in_contact";
    case SegmentVerdict::kOutsideWorkspace:
      return "outside_workspace";
  }
  return "unknown";
}

struct SegmentChecker::Impl {
  double margin = 0.0;
  double reach = 0.0;  // the largest part reach
  std::vector<GripperPart> gripper;
  std::vector<Obstacle> obstacles;
  std::optional<Workspace> workspace;
  fcl::DynamicAABBTreeCollisionManagerd broadphase;

  Status PieceContact(const Pose& from, const Pose& to, Contact* out) const;
};

SegmentChecker::SegmentChecker(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SegmentChecker::~SegmentChecker() = default;

Status SegmentChecker::Create(const Scene& scene, const SegmentCheckerOptions& options,
                              std::unique_ptr<SegmentChecker>* out) {
  if (!std::isfinite(options.margin) || options.margin < 0.0) {
    return Status(
        StatusCode::kInvalidArgument,
        "segment checker: margin must be finite and >= 0, got " + std::to_string(options.margin));
  }
  std::vector<ConvexHull> hulls;  // one per obstacle, computed once
  Status s = ValidateScene(scene, &hulls);
  if (!s.ok()) return s;
  auto impl = std::make_unique<Impl>();
  impl->margin = options.margin;
  impl->workspace = scene.workspace;
  for (const ScenePart& part : scene.gripper) {
    GripperPart g;
    g.name = part.name;
    s = MakeFclGeometry(part.shape, options.margin, nullptr, &g.geometry);
    if (!s.ok()) return Status(s.code(), "gripper part \"" + part.name + "\": " + s.message());
    g.in_ee = ToTransform(Normalized(part.pose));
    g.pivot = g.in_ee.inverse() * fcl::Vector3d::Zero();
    g.reach = g.in_ee.translation().norm() + ReachOf(part.shape, options.margin);
    impl->reach = std::max(impl->reach, g.reach);
    impl->gripper.push_back(std::move(g));
  }
  impl->obstacles.reserve(scene.obstacles.size());  // user data points into this vector
  for (size_t i = 0; i < scene.obstacles.size(); ++i) {
    const ScenePart& part = scene.obstacles[i];
    std::shared_ptr<fcl::CollisionGeometryd> geometry;
    s = MakeFclGeometry(part.shape, 0.0, &hulls[i], &geometry);
    if (!s.ok()) return Status(s.code(), "obstacle \"" + part.name + "\": " + s.message());
    Obstacle o;
    o.name = part.name;
    o.object =
        std::make_unique<fcl::CollisionObjectd>(geometry, ToTransform(Normalized(part.pose)));
    o.object->computeAABB();
    impl->obstacles.push_back(std::move(o));
    impl->obstacles.back().object->setUserData(&impl->obstacles.back());
  }
  for (Obstacle& o : impl->obstacles) impl->broadphase.registerObject(o.object.get());
  impl->broadphase.setup();
  out->reset(new SegmentChecker(std::move(impl)));
  return Status::Ok();
}

Status SegmentChecker::Impl::PieceContact(const Pose& from, const Pose& to, Contact* out) const {
  const GripperPart* part = nullptr;  // the pair being checked, for error messages
  const Obstacle* obstacle = nullptr;
  try {
    fcl::ContinuousCollisionRequestd request;
    request.ccd_solver_type = fcl::CCDC_CONSERVATIVE_ADVANCEMENT;  // the default samples 10 poses
    request.gjk_solver_type = fcl::GST_INDEP;  // libccd over-estimates box-box distance (#508)
    const fcl::Transform3d ee_from = ToTransform(from), ee_to = ToTransform(to);
    Contact best;
    std::vector<const Obstacle*> candidates;
    for (const GripperPart& p : gripper) {
      part = &p;
      obstacle = nullptr;
      // Broadphase: the end-effector origin stays in the box spanned by the
      // piece's end positions, and every point of the part within its reach.
      fcl::Vector3d lo, hi;
      for (int i = 0; i < 3; ++i) {
        lo[i] = std::min(from.position[i], to.position[i]) - p.reach;
        hi[i] = std::max(from.position[i], to.position[i]) + p.reach;
      }
      fcl::Transform3d box_pose = fcl::Transform3d::Identity();
      box_pose.translation() = 0.5 * (lo + hi);
      fcl::CollisionObjectd sweep(std::make_shared<fcl::Boxd>(hi - lo), box_pose);
      sweep.computeAABB();
      candidates.clear();
      broadphase.collide(&sweep, &candidates, CollectCandidate);
      for (const Obstacle* o : candidates) {
        obstacle = o;
        const fcl::Transform3d& at = o->object->getTransform();
        LinearMotion part_motion(ee_from * p.in_ee, ee_to * p.in_ee, p.pivot);
        LinearMotion still(at, at, fcl::Vector3d::Zero());
        fcl::ContinuousCollisionResultd result;
        const double ret =
            fcl::continuousCollide(p.geometry.get(), &part_motion,
                                   o->object->collisionGeometry().get(), &still, request, result);
        if (ret < 0.0 || (result.is_collide && !std::isfinite(result.time_of_contact))) {
          return Status(StatusCode::kUnsupported, "FCL cannot check gripper part \"" + p.name +
                                                      "\" vs obstacle \"" + o->name + "\"");
        }
        if (result.is_collide) {
          const double t = std::clamp(result.time_of_contact, 0.0, 1.0);
          // Ties go to the obstacle listed first (they are stored in scene order).
          if (best.obstacle == nullptr || t < best.time || (t == best.time && o < best.obstacle)) {
            best = {t, o};
          }
        }
      }
    }
    *out = best;
    return Status::Ok();
  } catch (const std::exception& e) {
    std::string where;
    if (part != nullptr) where = " on gripper part \"" + part->name + "\"";
    if (obstacle != nullptr) where += " vs obstacle \"" + obstacle->name + "\"";
    return Status(StatusCode::kUnsupported, "FCL failed" + where + ": " + e.what());
  }
}

Status SegmentChecker::CheckSegment(const Pose& from, const Pose& to, SegmentCheck* out) const {
  PosePath path;
  path.poses[0] = from;
  path.poses[1] = to;
  path.size = 2;
  return CheckPath(path, out);
}

Status SegmentChecker::CheckPath(const PosePath& path, SegmentCheck* out) const {
  if (path.size < 2 || path.size > PosePath::kMaxPoses) {
    return Status(StatusCode::kInvalidArgument,
                  "segment checker: a path needs 2 to 4 poses, got " + std::to_string(path.size));
  }
  for (int i = 0; i < path.size; ++i) {
    Status s = ValidatePose(path.poses[i], ("path pose " + std::to_string(i)).c_str());
    if (!s.ok()) return s;
  }
  SegmentCheck check;
  for (int piece = 0; piece + 1 < path.size; ++piece) {
    const Pose from = Normalized(path.poses[piece]);
    const Pose to = Normalized(path.poses[piece + 1]);
    const std::optional<double> exit =
        impl_->workspace ? WorkspaceExit(*impl_->workspace, from, to) : std::nullopt;
    // Contact is looked for up to the workspace exit only: past it the piece
    // is unsafe anyway, and a far-off end would swamp FCL's motion bound.
    const bool exits = exit.has_value();
    const double searched = exit.value_or(1.0);  // the exit time when it exits
    Contact contact;
    Status s = impl_->PieceContact(from, exits ? Interpolate(from, to, searched) : to, &contact);
    if (!s.ok()) return s;
    contact.time *= searched;
    if (contact.obstacle != nullptr) {
      check.verdict = piece == 0 && contact.time == 0.0 ? SegmentVerdict::kStartsInContact
                                                        : SegmentVerdict::kCollision;
      check.piece = piece;
      check.time_of_contact = contact.time;
      check.obstacle = contact.obstacle->name;
      break;
    }
    if (exits) {
      check.verdict = SegmentVerdict::kOutsideWorkspace;
      check.piece = piece;
      check.time_of_contact = searched;
      break;
    }
  }
  *out = check;
  return Status::Ok();
}

bool SegmentChecker::StopBefore(const PosePath& path, const SegmentCheck& check, Pose* stop) const {
  if (check.verdict != SegmentVerdict::kCollision &&
      check.verdict != SegmentVerdict::kOutsideWorkspace) {
    return false;
  }
  if (check.piece < 0 || check.piece + 1 >= path.size) return false;
  const Pose a = Normalized(path.poses[check.piece]);
  const Pose b = Normalized(path.poses[check.piece + 1]);
  const double travel = std::hypot(b.position[0] - a.position[0], b.position[1] - a.position[1],
                                   b.position[2] - a.position[2]) +
                        quat::AngleBetween(a.quat_xyzw, b.quat_xyzw) * impl_->reach;
  const double t = travel > 0.0 ? check.time_of_contact - impl_->margin / travel : 0.0;
  if (t > 0.0) {
    *stop = Interpolate(a, b, t);
    return true;
  }
  if (check.piece == 0) return false;
  *stop = a;
  return true;
}

}  // namespace hydra
