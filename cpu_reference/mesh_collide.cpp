#include "cpu_reference/mesh_collide.hpp"

namespace drape::reference {
namespace {

Point3 point_of(const Vec3& v) { return {v[0], v[1], v[2]}; }

// The outward normal of a contact whose centre lies on the triangle itself (distance 0):
// the face's, turned against the motion; for a degenerate triangle, against the motion.
Point3 normal_on_triangle(const std::array<Vec3, 3>& t, const Point3& d) {
  const Point3 n = (point_of(t[1]) - point_of(t[0])).cross(point_of(t[2]) - point_of(t[0]));
  if (n.squaredNorm() > 0) return (n.dot(d) > 0 ? -n : n).normalized();
  return d.squaredNorm() > 0 ? Point3(-d.normalized()) : Point3(Point3::UnitY());
}

}  // namespace

std::vector<MeshObstacle> build_mesh_obstacles(const std::vector<CollisionMesh>& meshes) {
  std::vector<MeshObstacle> obstacles;
  obstacles.reserve(meshes.size());
  for (const CollisionMesh& mesh : meshes) obstacles.push_back({&mesh, build_triangle_bvh(mesh.triangles)});
  return obstacles;
}

MeshContact first_mesh_contact(const MeshObstacle& obstacle, const Point3& x0, const Point3& x1, double r) {
  MeshContact best;
  const double reach = r + 0.5 * obstacle.mesh->thickness;
  const FirstContact hit = first_contact(obstacle.bvh, x0, x1, reach);
  if (hit.triangle < 0 || !(hit.s < best.s)) return best;
  const auto& t = obstacle.mesh->triangles[static_cast<std::size_t>(hit.triangle)];
  const Point3 at = x0 + hit.s * (x1 - x0);
  const Point3 q = closest_point_on_triangle(at, point_of(t[0]), point_of(t[1]), point_of(t[2]));
  const double distance = (at - q).norm();
  best.s = hit.s;
  best.normal = distance > 0 ? Point3((at - q) / distance) : normal_on_triangle(t, x1 - x0);
  best.point = q + reach * best.normal;
  best.restitution = obstacle.mesh->restitution;
  best.friction = obstacle.mesh->friction;
  return best;
}

MeshContact first_mesh_contact(const std::vector<MeshObstacle>& meshes, const Point3& x0, const Point3& x1, double r) {
  MeshContact best;
  for (const MeshObstacle& obstacle : meshes) {
    const MeshContact hit = first_mesh_contact(obstacle, x0, x1, r);
    if (hit.s < best.s) best = hit;
  }
  return best;
}

}  // namespace drape::reference
