#include "preview/camera.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "preview/renderer.hpp"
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
  for (const auto& s : scene.spheres) {
    b.add_sphere(s.center, s.radius);
    for (const MotionKey& key : s.motion) b.add_sphere(s.center + key.translation, s.radius);  // where it goes
  }
  for (const auto& m : scene.meshes) {
    // Where the mesh goes: its poses at the keys and at eight times between each two
    // (a turn can sweep beyond the keys' poses).
    std::vector<double> times = {0.0};
    for (std::size_t k = 0; k < m.motion.size(); ++k) {
      times.push_back(m.motion[k].time);
      if (k + 1 < m.motion.size())
        for (int i = 1; i < 8; ++i)
          times.push_back(m.motion[k].time + (m.motion[k + 1].time - m.motion[k].time) * i / 8.0);
    }
    for (double t : times)
      for (const auto& triangle : posed_mesh(m, t))
        for (const Vec3& x : triangle) b.add(x);
  }
  const Plane* floor = scene.planes.empty() ? nullptr : &scene.planes.front();
  // What the emitted particles can land on before the floor: the boxes and meshes as
  // they are at the start (a bowl under a nozzle, mesh_bowl.json).
  Bounds catchers;
  for (const auto& box : scene.boxes) {
    catchers.add(box.center - norm(box.half_extents) * Vec3{1, 1, 1});
    catchers.add(box.center + norm(box.half_extents) * Vec3{1, 1, 1});
  }
  for (const auto& m : scene.meshes)
    for (const auto& triangle : posed_mesh(m, 0.0))
      for (const Vec3& x : triangle) catchers.add(x);
  const auto caught = [&](const Vec3& p) {
    return !catchers.empty && p[0] >= catchers.min[0] && p[0] <= catchers.max[0] && p[1] >= catchers.min[1] &&
           p[1] <= catchers.max[1] && p[2] >= catchers.min[2] && p[2] <= catchers.max[2];
  };
  const double run_end = scene.time.duration ? *scene.time.duration
                                             : scene.time.dt * static_cast<double>(scene.time.steps.value_or(0));
  const double kPi = 3.14159265358979323846;
  for (const auto& e : scene.emitters) {
    // Where the emitted particles go: the central ballistic path (gravity only) with the
    // cone's width around it, until the lifetime or the run ends or the path reaches the
    // floor or the region of a box or mesh it may land in.
    const double widening = std::sin(std::min(e.spread_deg, 89.0) * kPi / 180.0);
    const double flight = run_end > 0.0 ? std::min(e.lifetime, run_end) : e.lifetime;
    const int samples = 16;
    b.add_sphere(e.position, e.radius);
    for (int i = 1; i <= samples; ++i) {
      const double t = flight * i / samples;
      const Vec3 p = e.position + (e.speed * t) * e.direction + (0.5 * t * t) * scene.gravity;
      if (floor && dot(p - floor->point, floor->normal) < 0.0) break;
      b.add_sphere(p, e.speed * t * widening + e.radius);
      if (caught(p)) break;
    }
  }
  if (b.empty) b.add_sphere({0, 0, 0}, 1.0);
  add_floor_foot(b, scene);
  return b;
}

void add_particles(Bounds& bounds, const ParticleSnapshot& particles) {
  for (std::size_t i = 0; i < particles.positions.size(); ++i) {
    const Vec3& p = particles.positions[i];
    const double r = i < particles.radii.size() ? particles.radii[i] : 0.0;
    if (std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]) && std::isfinite(r)) bounds.add_sphere(p, r);
  }
}

void add_floor_foot(Bounds& bounds, const Scene& scene) {
  if (scene.planes.empty() || bounds.empty) return;
  const Plane& floor = scene.planes.front();
  const Vec3 center = 0.5 * (bounds.min + bounds.max);
  bounds.add(center - dot(center - floor.point, floor.normal) * floor.normal);
}

Camera frame_bounds(const Bounds& bounds, const Vec3& gravity, int width, int height) {
  const double kPi = 3.14159265358979323846;
  const double fov = 40.0 * kPi / 180.0, elevation = 25.0 * kPi / 180.0, azimuth = 30.0 * kPi / 180.0;
  const Vec3 world_up = normalized(-1.0 * gravity, {0, 1, 0});
  // Two horizontal axes: the world z axis flattened onto the ground (x if z is up), and
  // the one across it.
  Vec3 ahead = Vec3{0, 0, 1} - world_up[2] * world_up;
  if (norm(ahead) < 1e-6) ahead = Vec3{1, 0, 0} - world_up[0] * world_up;
  ahead = normalized(ahead);
  Vec3 side = cross(world_up, ahead);

  const Vec3 center = 0.5 * (bounds.min + bounds.max);
  std::vector<Vec3> corners;
  for (int i = 0; i < 8; ++i)
    corners.push_back({(i & 1) ? bounds.max[0] : bounds.min[0], (i & 2) ? bounds.max[1] : bounds.min[1],
                       (i & 4) ? bounds.max[2] : bounds.min[2]});
  // Look across the scene's longer horizontal extent (a fountain is seen from the side).
  double extent_ahead = 0.0, extent_side = 0.0;
  for (const Vec3& p : corners) {
    extent_ahead = std::max(extent_ahead, std::abs(dot(p - center, ahead)));
    extent_side = std::max(extent_side, std::abs(dot(p - center, side)));
  }
  if (extent_ahead > extent_side) std::swap(ahead, side);
  const Vec3 toward_eye = std::cos(elevation) * (std::cos(azimuth) * ahead + std::sin(azimuth) * side) +
                          std::sin(elevation) * world_up;

  Camera cam;
  cam.width = width;
  cam.height = height;
  cam.forward = -1.0 * toward_eye;
  cam.right = normalized(cross(cam.forward, world_up), {1, 0, 0});
  cam.up = cross(cam.right, cam.forward);
  cam.focal = 0.5 * height / std::tan(0.5 * fov);
  // Near enough that the box's corners fill 84% of the picture: with a corner at (x, y,
  // z) in camera axes around the centre, the eye must be at least f|x|/(0.42 W) - z back.
  const double radius = std::max(0.5 * norm(bounds.max - bounds.min), 1e-3);
  double distance = 1.05 * radius;  // outside the box
  for (const Vec3& p : corners) {
    const Vec3 v = cam.to_view(p - center);
    distance = std::max({distance, cam.focal * std::abs(v[0]) / (0.42 * width) - v[2],
                         cam.focal * std::abs(v[1]) / (0.42 * height) - v[2]});
  }
  cam.eye = center + distance * toward_eye;
  cam.near = 1e-3 * distance;
  return cam;
}

}  // namespace drape::preview
