#include "control/quaternion.h"

#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Geometry>

namespace hydra::quat {
namespace {

Quat AxisAngle(double x, double y, double z, double angle) {
  const double n = std::sqrt(x * x + y * y + z * z);
  const double s = std::sin(angle / 2) / n;
  return {x * s, y * s, z * s, std::cos(angle / 2)};
}

TEST(Quaternion, MultiplyIsHamiltonProductInXyzwOrder) {
  const Quat a = AxisAngle(1, 2, 3, 0.7), b = AxisAngle(-1, 0.5, 2, 2.1);
  const Eigen::Quaterniond ea(a[3], a[0], a[1], a[2]), eb(b[3], b[0], b[1], b[2]);
  const Eigen::Quaterniond e = ea * eb;
  const Quat m = Multiply(a, b);
  EXPECT_NEAR(m[0], e.x(), 1e-15);
  EXPECT_NEAR(m[1], e.y(), 1e-15);
  EXPECT_NEAR(m[2], e.z(), 1e-15);
  EXPECT_NEAR(m[3], e.w(), 1e-15);
}

TEST(Quaternion, RotationMatrixReadsXyzw) {
  // 90 degrees about z sends x to y; read as wxyz it would be a 180-degree turn.
  const Eigen::Matrix3d r = ToRotationMatrix(AxisAngle(0, 0, 1, M_PI / 2));
  const Eigen::Vector3d y = r * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(y.x(), 0.0, 1e-15);
  EXPECT_NEAR(y.y(), 1.0, 1e-15);
}

TEST(Quaternion, AngleBetweenIsSignInvariantAndAccurateAtBothEnds) {
  const Quat a = AxisAngle(0.3, -1, 0.2, 1.1);
  const Quat tiny = Multiply(a, AxisAngle(1, 1, 0, 1e-10));
  EXPECT_NEAR(AngleBetween(a, tiny), 1e-10, 1e-16);
  const Quat neg = {-tiny[0], -tiny[1], -tiny[2], -tiny[3]};
  EXPECT_EQ(AngleBetween(a, neg), AngleBetween(a, tiny));
  EXPECT_NEAR(AngleBetween(a, Multiply(a, AxisAngle(0, 1, 0, M_PI))), M_PI, 1e-15);
  EXPECT_NEAR(AngleBetween(a, a), 0.0, 1e-15);
}

TEST(Quaternion, SlerpTakesTheShortestPath) {
  const Quat a = AxisAngle(0, 0, 1, 0.0), b = AxisAngle(0, 0, 1, 1.0);
  const Quat neg_b = {-b[0], -b[1], -b[2], -b[3]};
  for (const Quat& target : {b, neg_b}) {
    const Quat mid = Slerp(a, target, 0.5);
    EXPECT_NEAR(AngleBetween(mid, AxisAngle(0, 0, 1, 0.5)), 0.0, 1e-12);
    EXPECT_GT(Dot(mid, a), 0.0);
  }
  EXPECT_EQ(Slerp(a, b, 0.0), a);
  EXPECT_NEAR(AngleBetween(Slerp(a, neg_b, 1.0), b), 0.0, 1e-12);
}

TEST(Quaternion, RpyRoundTripsAndIgnoresSign) {
  const Vec3 rpy = {0.3, -0.4, 2.5};
  const Quat q = FromRpy(rpy);
  const Vec3 back = ToRpy(q);
  const Vec3 back_neg = ToRpy({-q[0], -q[1], -q[2], -q[3]});
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(back[i], rpy[i], 1e-14);
    EXPECT_NEAR(back_neg[i], rpy[i], 1e-14);
  }
  // Roll about x, pitch about y, yaw about z, applied in that order.
  const Quat expected = Multiply(AxisAngle(0, 0, 1, 2.5),
                                 Multiply(AxisAngle(0, 1, 0, -0.4), AxisAngle(1, 0, 0, 0.3)));
  EXPECT_NEAR(AngleBetween(q, expected), 0.0, 1e-14);
}

}  // namespace
}  // namespace hydra::quat
