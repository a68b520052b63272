// Quaternion math on xyzw arrays, written out explicitly so the Python twin
// (models/waypoint_controller.py) can mirror it operation for operation.
#pragma once

#include <array>

#include <Eigen/Core>

namespace hydra::quat {

using Quat = std::array<double, 4>;  // x, y, z, w
using Vec3 = std::array<double, 3>;

double Dot(const Quat& a, const Quat& b);
double Norm(const Quat& q);
Quat Normalized(const Quat& q);
Quat Conjugate(const Quat& q);

// Hamilton product a ⊗ b (apply b, then a).
Quat Multiply(const Quat& a, const Quat& b);

// Rotation angle in [0, pi] between unit quaternions a and b, sign-invariant:
// 2·atan2(|v|, |w|) of conj(a) ⊗ b, accurate for tiny and near-pi angles.
double AngleBetween(const Quat& a, const Quat& b);

// Shortest-path slerp of unit quaternions: b is negated when a·b < 0, so
// t = 1 returns b or -b, whichever is on a's hemisphere.
Quat Slerp(const Quat& a, const Quat& b, double t);

// Roll, pitch, yaw (R = Rz(yaw)·Ry(pitch)·Rx(roll)) of a unit quaternion;
// invariant to the quaternion's sign.
Vec3 ToRpy(const Quat& q);
Quat FromRpy(const Vec3& rpy);

// Rotation matrix of a unit quaternion (for FCL).
Eigen::Matrix3d ToRotationMatrix(const Quat& q);

}  // namespace hydra::quat
