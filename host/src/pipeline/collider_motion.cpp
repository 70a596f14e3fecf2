#include "pipeline/collider_motion.hpp"

#include "scene/mesh_geometry.hpp"

namespace drape {
namespace {

Vec3 plus(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }

}  // namespace

Sphere placed_sphere(const Sphere& sphere) {
  Sphere out = sphere;
  if (out.motion.size() == 1) {
    out.center = plus(out.center, out.motion[0].translation);  // a sphere turned about its centre is itself
    out.motion.clear();
  }
  return out;
}

Box placed_box(const Box& box) {
  Box out = box;
  if (out.motion.size() == 1) {
    out.center = plus(out.center, out.motion[0].translation);
    out.rotation = quaternion_product(out.motion[0].rotation, out.rotation);
    out.motion.clear();
  }
  return out;
}

CollisionMesh placed_mesh(const MeshCollider& mesh) {
  MeshCollider placed = mesh;
  if (placed.motion.size() == 1) {
    // origin + T + R_key · (x − origin) with x = origin + R · (scale · v): the mesh placed
    // at origin + T and turned by R_key R.
    placed.translation = plus(placed.translation, placed.motion[0].translation);
    placed.rotation = quaternion_product(placed.motion[0].rotation, placed.rotation);
    placed.motion.clear();
  }
  CollisionMesh out;
  out.triangles = world_triangles(placed);
  out.restitution = placed.restitution;
  out.friction = placed.friction;
  out.thickness = placed.thickness;
  out.origin = placed.translation;
  out.motion = placed.motion;
  return out;
}

}  // namespace drape
