#include "preview/renderer.hpp"

#include <cmath>

#include "cpu_reference/rigid_motion.hpp"
#include "preview/vec3_ops.hpp"
#include "scene/mesh_geometry.hpp"

namespace drape::preview {
namespace {

constexpr Rgb kParticle{232, 120, 40};
constexpr Rgb kCloth{70, 130, 200};
constexpr Rgb kCollider{175, 180, 190};
constexpr Rgb kTrail{120, 140, 190};

// A tidy tile size near a fifth of the scene: 1, 2 or 5 times a power of ten.
double checker_square(double radius) {
  const double target = std::max(radius / 5.0, 1e-6);
  const double decade = std::pow(10.0, std::floor(std::log10(target)));
  for (double m : {1.0, 2.0, 5.0})
    if (m * decade >= target) return m * decade;
  return 10.0 * decade;
}

}  // namespace

Vec3 displacement_at(const std::vector<MotionKey>& motion, double t) {
  if (motion.empty()) return {0, 0, 0};
  if (!(t > motion.front().time)) return motion.front().translation;
  for (std::size_t k = 1; k < motion.size(); ++k)
    if (t < motion[k].time) {
      const double u = (t - motion[k - 1].time) / (motion[k].time - motion[k - 1].time);
      return motion[k - 1].translation + u * (motion[k].translation - motion[k - 1].translation);
    }
  return motion.back().translation;
}

std::vector<std::array<Vec3, 3>> posed_mesh(const MeshCollider& mesh, double t) {
  std::vector<std::array<Vec3, 3>> triangles = world_triangles(mesh);
  if (mesh.motion.empty()) return triangles;
  const reference::RigidPose pose = reference::pose_at(mesh.motion, t);
  const Eigen::Vector3d origin(mesh.translation[0], mesh.translation[1], mesh.translation[2]);
  for (auto& triangle : triangles)
    for (Vec3& x : triangle) {
      const Eigen::Vector3d y = origin + pose.translation + pose.rotation * (Eigen::Vector3d(x[0], x[1], x[2]) - origin);
      x = {y[0], y[1], y[2]};
    }
  return triangles;
}

Renderer::Renderer(const Scene& scene, const Bounds& bounds, int width, int height)
    : spheres_(scene.spheres), meshes_(scene.meshes) {
  camera_ = frame_bounds(bounds, scene.gravity, width, height);
  center_ = 0.5 * (bounds.min + bounds.max);
  extent_ = std::max(0.5 * norm(bounds.max - bounds.min), 1e-3);
  if (!scene.planes.empty()) floor_.push_back(scene.planes.front());
}

Image Renderer::render(const ParticleSnapshot& frame, const std::vector<Trail>& trails, double time) const {
  Canvas canvas(camera_);
  for (const Plane& p : floor_) canvas.floor(p, center_, 3.0 * extent_, checker_square(extent_));
  for (const Sphere& s : spheres_) canvas.sphere(s.center + displacement_at(s.motion, time), s.radius, kCollider);
  for (const MeshCollider& m : meshes_)
    for (const auto& t : posed_mesh(m, time)) canvas.triangle(t[0], t[1], t[2], kCollider);
  for (const auto& t : frame.triangles)
    canvas.triangle(frame.positions[static_cast<std::size_t>(t[0])], frame.positions[static_cast<std::size_t>(t[1])],
                    frame.positions[static_cast<std::size_t>(t[2])], kCloth);
  for (const Trail& trail : trails)
    for (std::size_t k = 1; k < trail.size(); ++k) canvas.line(trail[k - 1], trail[k], kTrail);
  for (std::size_t i = 0; i < frame.positions.size(); ++i) {
    const double r = i < frame.radii.size() ? frame.radii[i] : 0.0;
    canvas.sphere(frame.positions[i], r, kParticle);
  }
  return canvas.image();
}

}  // namespace drape::preview
