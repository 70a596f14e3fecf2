// Draws one frame of a run: the floor (the scene's first plane), the spheres and mesh
// colliders (where their motion has them at the frame's time), cloth triangles, particle
// trails and the particles themselves.
#pragma once

#include <array>
#include <vector>

#include "drape/scene.hpp"
#include "preview/camera.hpp"
#include "preview/canvas.hpp"

namespace drape::preview {

// Recent positions of one particle, oldest first.
using Trail = std::vector<Vec3>;

class Renderer {
 public:
  // The camera is fixed for the whole run, framed on `bounds` (the preview writer gives
  // it the extent of every frame of the run).
  Renderer(const Scene& scene, const Bounds& bounds, int width, int height);
  // Framed on the scene's initial extent.
  Renderer(const Scene& scene, int width, int height) : Renderer(scene, initial_bounds(scene), width, height) {}

  Image render(const ParticleSnapshot& particles, const std::vector<Trail>& trails = {}, double time = 0.0) const;
  const Camera& camera() const { return camera_; }

 private:
  Camera camera_;
  std::vector<Sphere> spheres_;
  std::vector<MeshCollider> meshes_;
  std::vector<Plane> floor_;  // none or the first plane
  Vec3 center_{0, 0, 0};
  double extent_ = 1.0;  // scene radius
};

// Where a keyframed collider's origin is displaced at time t (translation linear between
// keys, held outside them; zero without a motion). A sphere looks the same turned.
Vec3 displacement_at(const std::vector<MotionKey>& motion, double t);

// A mesh collider's triangles where the simulation has them at time t: each placed corner
// x at origin + T + R·(x − origin), (T, R) its motion's pose then (the cpu backend's
// interpolation, cpu_reference/rigid_motion.cpp); the placement itself without a motion.
std::vector<std::array<Vec3, 3>> posed_mesh(const MeshCollider& mesh, double t);

}  // namespace drape::preview
