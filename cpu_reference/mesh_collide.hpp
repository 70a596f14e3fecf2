// Particles against static triangle meshes (docs/meshes.md): the contact a mesh gives
// the collide loop of collide.cpp. A particle of radius r touches a mesh of thickness t
// when its centre is r + t/2 from the nearest triangle (the shell's outer surface);
// contacts are found along the step's segment (continuous collision detection).
#pragma once

#include <vector>

#include "backends/backend.hpp"
#include "cpu_reference/triangle_bvh.hpp"

namespace drape::reference {

struct MeshObstacle {
  const CollisionMesh* mesh = nullptr;  // triangles by input index, surface coefficients
  TriangleBvh bvh;
};

std::vector<MeshObstacle> build_mesh_obstacles(const std::vector<CollisionMesh>& meshes);

// The earliest contact of the segment x0 -> x1 (centre of a particle of radius r) with
// any of the meshes, at s <= s_limit: the centre there, pushed to exactly the contact
// distance along the normal (from the triangle's nearest point to the centre; on the
// triangle itself, the face's normal against the motion).
struct MeshContact {
  double s = kNoContact;
  Point3 point = Point3::Zero();
  Point3 normal = Point3::UnitY();
  double restitution = 0.0, friction = 0.0;
};
MeshContact first_mesh_contact(const std::vector<MeshObstacle>& meshes, const Point3& x0, const Point3& x1, double r);
MeshContact first_mesh_contact(const MeshObstacle& mesh, const Point3& x0, const Point3& x1, double r);

}  // namespace drape::reference
