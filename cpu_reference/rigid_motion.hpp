// Rigid poses along a keyframed motion (drape::MotionKey, docs/meshes.md): translation
// interpolated linearly between keys, rotation by slerp (constant angular velocity along
// the shorter arc), both held before the first key and after the last. The body's
// velocity follows from the same interpolation: within a segment the origin moves at
// (T_{k+1} − T_k) / Δt and the body turns at a constant world angular velocity.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "drape/scene.hpp"

namespace drape::reference {

struct RigidPose {
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  // displacement of the origin, m
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();          // of the origin, m/s
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  // world frame, rad/s
};

Eigen::Quaterniond to_quaternion(const std::array<double, 4>& wxyz);

// q(u) = sin((1 − u)θ)/sin θ · a + sin(uθ)/sin θ · b along the shorter arc (b turned to
// a·b ≥ 0); the normalised chord where θ is too small for the quotient.
Eigen::Quaterniond slerp(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b, double u);

// The pose at time t; a key's own time belongs to the segment that starts there (the
// velocity is the one leaving the key), the last key's to the hold after it.
RigidPose pose_at(const std::vector<MotionKey>& motion, double t);

}  // namespace drape::reference
