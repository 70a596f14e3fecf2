// Colliders that move (a motion of two keys or more) or are turned (a box's rotation),
// in their own body frame: a sphere or box centred at the origin and axis-aligned there,
// a mesh's triangles relative to its origin. The collide loop (collide.cpp) maps the
// particle's segment into the body frame with the poses at its two ends and sweeps that
// against the fixed shape, so no tree is refitted: exact for a body that translates
// within the step, the chord of the relative path for one that turns.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <deque>
#include <vector>

#include "backends/backend.hpp"
#include "cpu_reference/mesh_collide.hpp"

namespace drape::reference {

// Where a posed collider is at one time: x_world = centre + rotation · x_body; a point p
// of its surface moves at velocity + angular_velocity × (p − centre).
struct BodyFrame {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();

  Eigen::Vector3d to_body(const Eigen::Vector3d& x) const { return rotation.transpose() * (x - centre); }
  Eigen::Vector3d to_world(const Eigen::Vector3d& y) const { return centre + rotation * y; }
  Eigen::Vector3d surface_velocity(const Eigen::Vector3d& p) const {
    return velocity + angular_velocity.cross(p - centre);
  }
};

struct PosedCollider {
  enum class Shape { Sphere, Box, Mesh };
  Shape shape = Shape::Sphere;
  Sphere sphere;                       // centre 0 (body frame)
  Box box;                             // centre 0, axis-aligned (body frame)
  const MeshObstacle* mesh = nullptr;  // triangles relative to the origin
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Quaterniond fixed = Eigen::Quaterniond::Identity();  // a box's own rotation, before the motion
  std::vector<MotionKey> motion;       // fewer than two keys: the fixed pose
  double restitution = 0.0, friction = 0.0;

  BodyFrame frame(double t) const;
};

// The posed colliders of a system and their frames at the ends of the current step.
class PosedColliders {
 public:
  // Takes the posed ones out of spheres, boxes and meshes (what is left there is static
  // and axis-aligned, and keeps the collide loop's original path bit for bit).
  void build(std::vector<Sphere>& spheres, std::vector<Box>& boxes, std::vector<CollisionMesh>& meshes);
  bool empty() const { return colliders_.empty(); }
  std::size_t size() const { return colliders_.size(); }
  const PosedCollider& operator[](std::size_t i) const { return colliders_[i]; }

  // The step [t0, t1] that the next collide loops run over; frames at both ends.
  void prepare(double t0, double t1);
  double t0() const { return t0_; }
  double t1() const { return t1_; }
  const BodyFrame& start(std::size_t i) const { return start_[i]; }
  const BodyFrame& end(std::size_t i) const { return end_[i]; }

 private:
  std::vector<PosedCollider> colliders_;
  std::deque<CollisionMesh> body_meshes_;  // stable addresses: the obstacles point into them
  std::deque<MeshObstacle> obstacles_;
  std::vector<BodyFrame> start_, end_;
  double t0_ = 0.0, t1_ = 0.0;
};

}  // namespace drape::reference
