#include "cpu_reference/posed_colliders.hpp"

#include "cpu_reference/rigid_motion.hpp"

namespace drape::reference {
namespace {

Eigen::Vector3d v3(const Vec3& v) { return {v[0], v[1], v[2]}; }

bool is_identity(const std::array<double, 4>& q) { return q[0] == 1.0 && q[1] == 0.0 && q[2] == 0.0 && q[3] == 0.0; }

}  // namespace

BodyFrame PosedCollider::frame(double t) const {
  BodyFrame f;
  const RigidPose pose = pose_at(motion, t);
  f.centre = origin + pose.translation;
  f.rotation = (pose.rotation * fixed).normalized().toRotationMatrix();
  f.velocity = pose.velocity;
  f.angular_velocity = pose.angular_velocity;
  return f;
}

void PosedColliders::build(std::vector<Sphere>& spheres, std::vector<Box>& boxes, std::vector<CollisionMesh>& meshes) {
  colliders_.clear();
  body_meshes_.clear();
  obstacles_.clear();
  std::vector<Sphere> still_spheres;
  for (const Sphere& s : spheres) {
    if (s.motion.size() < 2) {
      still_spheres.push_back(s);
      continue;
    }
    PosedCollider c;
    c.shape = PosedCollider::Shape::Sphere;
    c.sphere = s;
    c.sphere.center = {0, 0, 0};
    c.sphere.motion.clear();
    c.origin = v3(s.center);
    c.motion = s.motion;
    c.restitution = s.restitution;
    c.friction = s.friction;
    colliders_.push_back(std::move(c));
  }
  std::vector<Box> still_boxes;
  for (const Box& b : boxes) {
    if (b.motion.size() < 2 && is_identity(b.rotation)) {
      still_boxes.push_back(b);
      continue;
    }
    PosedCollider c;
    c.shape = PosedCollider::Shape::Box;
    c.box = b;
    c.box.center = {0, 0, 0};
    c.box.rotation = {1, 0, 0, 0};
    c.box.motion.clear();
    c.origin = v3(b.center);
    c.fixed = to_quaternion(b.rotation);
    if (b.motion.size() >= 2) c.motion = b.motion;
    c.restitution = b.restitution;
    c.friction = b.friction;
    colliders_.push_back(std::move(c));
  }
  std::vector<CollisionMesh> still_meshes;
  for (const CollisionMesh& m : meshes) {
    if (m.motion.size() < 2) {
      still_meshes.push_back(m);
      continue;
    }
    CollisionMesh body = m;
    for (auto& t : body.triangles)
      for (Vec3& x : t)
        for (int k = 0; k < 3; ++k) x[k] -= m.origin[k];
    body_meshes_.push_back(std::move(body));
    obstacles_.push_back({&body_meshes_.back(), build_triangle_bvh(body_meshes_.back().triangles)});
    PosedCollider c;
    c.shape = PosedCollider::Shape::Mesh;
    c.mesh = &obstacles_.back();
    c.origin = v3(m.origin);
    c.motion = m.motion;
    c.restitution = m.restitution;
    c.friction = m.friction;
    colliders_.push_back(std::move(c));
  }
  spheres = std::move(still_spheres);
  boxes = std::move(still_boxes);
  meshes = std::move(still_meshes);
  start_.assign(colliders_.size(), BodyFrame{});
  end_.assign(colliders_.size(), BodyFrame{});
  prepare(0.0, 0.0);
}

void PosedColliders::prepare(double t0, double t1) {
  t0_ = t0;
  t1_ = t1;
  for (std::size_t i = 0; i < colliders_.size(); ++i) {
    start_[i] = colliders_[i].frame(t0);
    end_[i] = colliders_[i].frame(t1);
  }
}

}  // namespace drape::reference
