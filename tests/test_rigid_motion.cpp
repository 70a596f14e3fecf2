// Keyframed rigid motion (cpu_reference/rigid_motion.hpp) against closed forms: slerp
// turns at a constant rate about the keys' relative axis along the shorter arc,
// translation is linear, the pose is held outside the keys, and the velocities pose_at
// reports are the derivatives of its own poses.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cpu_reference/rigid_motion.hpp"

using namespace drape;
using namespace drape::reference;

namespace {

std::array<double, 4> wxyz(const Eigen::Quaterniond& q) { return {q.w(), q.x(), q.y(), q.z()}; }

// The angle between two rotations to first order (|a − b| = 2 sin(θ/4) for unit
// quaternions), whatever their signs; acos of the dot product would floor at 3e-8.
double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return 2 * std::min((a.coeffs() - b.coeffs()).norm(), (a.coeffs() + b.coeffs()).norm());
}

TEST(RigidMotion, SlerpTurnsAtAConstantRateAboutTheRelativeAxis) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Quaterniond a = Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized();
    Eigen::Quaterniond b = Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized();
    if (trial % 2) b.coeffs() = -b.coeffs();  // the same rotation: slerp must take the shorter arc either way
    Eigen::Quaterniond rel = a.conjugate() * b;
    if (rel.w() < 0) rel.coeffs() = -rel.coeffs();
    const Eigen::AngleAxisd turn(rel);  // angle in [0, π]: the shorter arc
    for (double u : {0.0, 0.25, 0.5, 0.9, 1.0}) {
      const Eigen::Quaterniond closed = a * Eigen::Quaterniond(Eigen::AngleAxisd(u * turn.angle(), turn.axis()));
      EXPECT_LT(angle_between(slerp(a, b, u), closed), 1e-12) << "trial " << trial << " u " << u;
    }
  }
}

// 120° about z from t = 1 to t = 3, translation (0, 0, 0) -> (4, -2, 6).
TEST(RigidMotion, PoseAtInterpolatesAndHoldsOutsideTheKeys) {
  const double third = 2 * M_PI / 3;
  const std::vector<MotionKey> motion = {
      {1.0, {0, 0, 0}, {1, 0, 0, 0}},
      {3.0, {4, -2, 6}, wxyz(Eigen::Quaterniond(Eigen::AngleAxisd(third, Eigen::Vector3d::UnitZ())))}};
  for (double t : {1.0, 1.5, 2.0, 2.9}) {
    const RigidPose p = pose_at(motion, t);
    const double u = (t - 1.0) / 2.0;
    EXPECT_LT((p.translation - u * Eigen::Vector3d(4, -2, 6)).norm(), 1e-14);
    const Eigen::Quaterniond closed(Eigen::AngleAxisd(u * third, Eigen::Vector3d::UnitZ()));
    EXPECT_LT(angle_between(p.rotation, closed), 1e-12) << t;
    EXPECT_LT((p.velocity - Eigen::Vector3d(2, -1, 3)).norm(), 1e-14);
    EXPECT_LT((p.angular_velocity - Eigen::Vector3d(0, 0, third / 2)).norm(), 1e-12);
  }
  for (double t : {-5.0, 0.999}) {
    const RigidPose p = pose_at(motion, t);
    EXPECT_EQ(p.translation, Eigen::Vector3d::Zero());
    EXPECT_EQ(p.velocity, Eigen::Vector3d::Zero());
    EXPECT_EQ(p.angular_velocity, Eigen::Vector3d::Zero());
    EXPECT_LT(angle_between(p.rotation, Eigen::Quaterniond::Identity()), 1e-15);
  }
  for (double t : {3.0, 10.0}) {
    const RigidPose p = pose_at(motion, t);
    EXPECT_EQ(p.translation, Eigen::Vector3d(4, -2, 6));
    EXPECT_EQ(p.velocity, Eigen::Vector3d::Zero());
    EXPECT_EQ(p.angular_velocity, Eigen::Vector3d::Zero());
  }
}

// Over three keys of general rotations the reported velocities are the central
// differences of the poses themselves (ω from R(t + h) R(t − h)ᵀ ≈ I + 2h [ω]×).
TEST(RigidMotion, VelocitiesAreTheDerivativesOfThePoses) {
  std::mt19937 rng(11);
  std::normal_distribution<double> normal;
  std::vector<MotionKey> motion;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Quaterniond q = Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized();
    motion.push_back({0.5 * k + 0.1 * k * k, {normal(rng), normal(rng), normal(rng)}, wxyz(q)});
  }
  const double h = 1e-6;
  for (double t : {0.1, 0.3, 0.45, 0.7, 1.0}) {
    const RigidPose p = pose_at(motion, t), before = pose_at(motion, t - h), after = pose_at(motion, t + h);
    EXPECT_LT((p.velocity - (after.translation - before.translation) / (2 * h)).norm(), 1e-6) << t;
    const Eigen::Matrix3d d = after.rotation.toRotationMatrix() * before.rotation.toRotationMatrix().transpose();
    const Eigen::Vector3d omega(d(2, 1) - d(1, 2), d(0, 2) - d(2, 0), d(1, 0) - d(0, 1));
    EXPECT_LT((p.angular_velocity - omega / (4 * h)).norm(), 1e-5 * (1 + p.angular_velocity.norm())) << t;
  }
}

}  // namespace
