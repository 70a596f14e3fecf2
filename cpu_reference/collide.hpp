// Particle–collider response by backtracking to the time of impact (docs/numerics.md, correction 6):
// the straight segment a particle travels in a step is intersected with each collider,
// the velocity at the impact is reflected (normal part scaled by -restitution,
// tangential part reduced by Coulomb friction), and the rest of the step is replayed from
// the impact point with the step's mean acceleration. Nothing tunnels at any speed.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "cpu_reference/posed_colliders.hpp"
#include "drape/scene.hpp"

namespace drape::reference {

template <typename Real>
struct ParticleMotion {
  using V3 = Eigen::Matrix<Real, 3, 1>;
  V3 x0, v0;  // at the start of the (remaining) step
  V3 x1, v1;  // at its end, as the integrator left them
};

// Resolves up to a few successive impacts within one step of length dt for a particle of
// radius r; writes the corrected end state into motion.x1 / motion.v1. Boxes are solid
// axis-aligned boxes, inflated by r (square edges: the normal is that of the face hit).
// Meshes are thin shells (mesh_collide.hpp), computed in double in either precision.
// `posed`: moving or turned colliders over the step posed->prepare() set (their contacts
// relative to the moving surface; resting ones slide with it, docs/meshes.md).
template <typename Real>
void resolve_collider_impacts(ParticleMotion<Real>& motion, Real r, Real dt, const std::vector<Plane>& planes,
                              const std::vector<Sphere>& spheres, const std::vector<Box>& boxes = {},
                              const std::vector<MeshObstacle>& meshes = {}, const PosedColliders* posed = nullptr);

// A plane in the backend's precision (the values plane_impact converts it to).
template <typename Real>
struct RealPlane {
  Eigen::Matrix<Real, 3, 1> normal, point;
};
template <typename Real>
std::vector<RealPlane<Real>> real_planes(const std::vector<Plane>& planes) {
  std::vector<RealPlane<Real>> out;
  for (const Plane& pl : planes)
    out.push_back({{Real(pl.normal[0]), Real(pl.normal[1]), Real(pl.normal[2])},
                   {Real(pl.point[0]), Real(pl.point[1]), Real(pl.point[2])}});
  return out;
}

// Whether a step that ends at x1 ends clear of every plane, by the very test
// resolve_collider_impacts makes first ((x1 − p)·n − r ≥ 0 for each): with planes only,
// it then changes nothing, so a particle in the open can skip it. Most particles of a
// pile in a box are in the open.
template <typename Real>
bool clear_of_planes(const std::vector<RealPlane<Real>>& planes, const Eigen::Matrix<Real, 3, 1>& x1, Real r) {
  for (const RealPlane<Real>& pl : planes)
    if (!((x1 - pl.point).dot(pl.normal) - r >= 0)) return false;
  return true;
}

}  // namespace drape::reference
