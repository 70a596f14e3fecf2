#include "cpu_reference/rigid_motion.hpp"

#include <algorithm>
#include <cmath>

namespace drape::reference {

Eigen::Quaterniond to_quaternion(const std::array<double, 4>& q) { return {q[0], q[1], q[2], q[3]}; }

Eigen::Quaterniond slerp(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b_in, double u) {
  Eigen::Quaterniond b = b_in;
  double c = a.dot(b);
  if (c < 0) {  // q and −q are the same rotation: take the shorter way round
    b.coeffs() = -b.coeffs();
    c = -c;
  }
  c = std::min(c, 1.0);
  const double theta = std::acos(c);
  const double s = std::sin(theta);
  Eigen::Quaterniond q;
  if (s < 1e-9) {
    q.coeffs() = (1 - u) * a.coeffs() + u * b.coeffs();
  } else {
    q.coeffs() = (std::sin((1 - u) * theta) / s) * a.coeffs() + (std::sin(u * theta) / s) * b.coeffs();
  }
  return q.normalized();
}

RigidPose pose_at(const std::vector<MotionKey>& motion, double t) {
  RigidPose pose;
  if (motion.empty()) return pose;
  const auto held = [&](const MotionKey& key) {
    pose.translation = Eigen::Vector3d(key.translation[0], key.translation[1], key.translation[2]);
    pose.rotation = to_quaternion(key.rotation);
    return pose;
  };
  if (t < motion.front().time) return held(motion.front());
  if (t >= motion.back().time) return held(motion.back());
  // The segment [k, k + 1) holding t: the last key at or before t.
  const auto after = std::upper_bound(motion.begin(), motion.end(), t,
                                      [](double time, const MotionKey& key) { return time < key.time; });
  const MotionKey& k0 = *(after - 1);
  const MotionKey& k1 = *after;
  const double span = k1.time - k0.time;
  const double u = (t - k0.time) / span;
  const Eigen::Vector3d t0(k0.translation[0], k0.translation[1], k0.translation[2]);
  const Eigen::Vector3d t1(k1.translation[0], k1.translation[1], k1.translation[2]);
  pose.translation = t0 + u * (t1 - t0);
  pose.velocity = (t1 - t0) / span;
  const Eigen::Quaterniond q0 = to_quaternion(k0.rotation);
  Eigen::Quaterniond q1 = to_quaternion(k1.rotation);
  if (q0.dot(q1) < 0) q1.coeffs() = -q1.coeffs();
  pose.rotation = slerp(q0, q1, u);
  // q(u) = q0 · exp(u φ a / 2) with q0⁻¹ q1 = (cos φ/2, sin φ/2 · a): the body turns about
  // a (body frame) at φ / span, which is R(q0) a in the world at every u.
  const Eigen::Quaterniond rel = q0.conjugate() * q1;
  const double sin_half = rel.vec().norm();
  if (sin_half > 0) {
    const double phi = 2 * std::atan2(sin_half, rel.w());
    pose.angular_velocity = q0 * (rel.vec() / sin_half) * (phi / span);
  }
  return pose;
}

}  // namespace drape::reference
