#include "preview/camera.hpp"

#include <algorithm>
#include <cmath>

#include "preview/vec3_ops.hpp"

namespace drape::preview {

Projected Camera::project(const Vec3& p) const {
  const Vec3 v = to_view(p - eye);
  Projected out;
  out.depth = v[2];
  if (v[2] <= near) return out;
  out.x = 0.5 * width + focal * v[0] / v[2];
  out.y = 0.5 * height - focal * v[1] / v[2];
  return out;
}

Vec3 Camera::ray(double x, double y) const {
  return forward + ((x - 0.5 * width) / focal) * right - ((y - 0.5 * height) / focal) * up;
}

Vec3 Camera::to_view(const Vec3& v) const { return {dot(v, right), dot(v, up), dot(v, forward)}; }

void Bounds::add(const Vec3& p) {
  for (std::size_t k = 0; k < 3; ++k) {
    min[k] = empty ? p[k] : std::min(min[k], p[k]);
    max[k] = empty ? p[k] : std::max(max[k], p[k]);
  }
  empty = false;
}

void Bounds::add_sphere(const Vec3& c, double r) {
  add(c - Vec3{r, r, r});
  add(c + Vec3{r, r, r});
}

Bounds initial_bounds(const Scene& scene) {
  Bounds b;
  for (const auto& group : scene.particles)
    for (const auto& p : group.positions) b.add_sphere(p, group.radius);
  for (const auto& s : scene.spheres) b.add_sphere(s.center, s.radius);
  const double g = norm(scene.gravity);
  for (const auto& e : scene.emitters) {
    // A projectile's range is at most v²/g, and it flies at most speed·lifetime.
    const double reach = std::min(e.speed * e.lifetime, g > 0 ? e.speed * e.speed / g : e.speed * e.lifetime);
    b.add_sphere(e.position, reach);
  }
  if (b.empty) b.add_sphere({0, 0, 0}, 1.0);
  if (!scene.planes.empty()) {
    const Plane& floor = scene.planes.front();
    const Vec3 center = 0.5 * (b.min + b.max);
    b.add(center - dot(center - floor.point, floor.normal) * floor.normal);
  }
  return b;
}

Camera frame_bounds(const Bounds& bounds, const Vec3& gravity, int width, int height) {
  const double kPi = 3.14159265358979323846;
  const double fov = 40.0 * kPi / 180.0, elevation = 25.0 * kPi / 180.0, azimuth = 35.0 * kPi / 180.0;
  const Vec3 world_up = normalized(-1.0 * gravity, {0, 1, 0});
  // A horizontal reference: the world z axis flattened onto the ground (x if z is up).
  Vec3 ahead = Vec3{0, 0, 1} - world_up[2] * world_up;
  if (norm(ahead) < 1e-6) ahead = Vec3{1, 0, 0} - world_up[0] * world_up;
  ahead = normalized(ahead);
  const Vec3 side = cross(world_up, ahead);

  const Vec3 center = 0.5 * (bounds.min + bounds.max);
  const double radius = std::max(0.5 * norm(bounds.max - bounds.min), 1e-3);
  const double distance = 1.1 * radius / std::sin(0.5 * fov);
  const Vec3 toward_eye = std::cos(elevation) * (std::cos(azimuth) * ahead + std::sin(azimuth) * side) +
                          std::sin(elevation) * world_up;

  Camera cam;
  cam.width = width;
  cam.height = height;
  cam.eye = center + distance * toward_eye;
  cam.forward = normalized(center - cam.eye);
  cam.right = normalized(cross(cam.forward, world_up), {1, 0, 0});
  cam.up = cross(cam.right, cam.forward);
  cam.focal = 0.5 * height / std::tan(0.5 * fov);
  cam.near = 1e-3 * distance;
  return cam;
}

}  // namespace drape::preview
