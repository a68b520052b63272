#include "control/quaternion.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace hydra::quat {

double Dot(const Quat& a, const Quat& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
}

double Norm(const Quat& q) { return std::sqrt(Dot(q, q)); }

Quat Normalized(const Quat& q) {
  const double n = Norm(q);
  return {q[0] / n, q[1] / n, q[2] / n, q[3] / n};
}

Quat Conjugate(const Quat& q) { return {-q[0], -q[1], -q[2], q[3]}; }

Quat Multiply(const Quat& a, const Quat& b) {
  return {a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1],
          a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0],
          a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3],
          a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2]};
}

double AngleBetween(const Quat& a, const Quat& b) {
  const Quat r = Multiply(Conjugate(a), b);
  const double v = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
  return 2.0 * std::atan2(v, std::fabs(r[3]));
}

Quat Slerp(const Quat& a, const Quat& b, double t) {
  const double sign = Dot(a, b) < 0.0 ? -1.0 : 1.0;
  const Quat bb = {sign * b[0], sign * b[1], sign * b[2], sign * b[3]};
  const double half = 0.5 * AngleBetween(a, bb);
  if (half == 0.0) return a;
  const double s = std::sin(half);
  const double ka = std::sin((1.0 - t) * half) / s;
  const double kb = std::sin(t * half) / s;
  return Normalized({ka * a[0] + kb * bb[0], ka * a[1] + kb * bb[1], ka * a[2] + kb * bb[2],
                     ka * a[3] + kb * bb[3]});
}

Vec3 ToRpy(const Quat& q) {
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  const double roll = std::atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
  const double pitch = std::asin(std::clamp(2.0 * (w * y - z * x), -1.0, 1.0));
  const double yaw = std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
  return {roll, pitch, yaw};
}

Quat FromRpy(const Vec3& rpy) {
  const Quat qx = {std::sin(0.5 * rpy[0]), 0.0, 0.0, std::cos(0.5 * rpy[0])};
  const Quat qy = {0.0, std::sin(0.5 * rpy[1]), 0.0, std::cos(0.5 * rpy[1])};
  const Quat qz = {0.0, 0.0, std::sin(0.5 * rpy[2]), std::cos(0.5 * rpy[2])};
  return Multiply(qz, Multiply(qy, qx));
}

Eigen::Matrix3d ToRotationMatrix(const Quat& q) {
  // Eigen's constructor takes (w, x, y, z); our arrays are x, y, z, w.
  return Eigen::Quaterniond(q[3], q[0], q[1], q[2]).normalized().toRotationMatrix();
}

}  // namespace hydra::quat
