// A pinhole camera that looks at the scene from above and in front, placed so that a
// box (the whole run's extent, see Bounds) fills the picture.
#pragma once

#include "drape/scene.hpp"
#include "drape/simulation.hpp"

namespace drape::preview {

// A world point in camera terms: pixel coordinates (x right, y down) and depth along
// the view axis (<= near: behind the camera).
struct Projected {
  double x = 0.0, y = 0.0, depth = 0.0;
};

struct Camera {
  int width = 640, height = 480;
  Vec3 eye{0, 0, 10};
  Vec3 forward{0, 0, -1}, right{1, 0, 0}, up{0, 1, 0};  // orthonormal
  double focal = 500.0;  // pixels
  double near = 1e-3;    // m

  Projected project(const Vec3& p) const;
  // Direction through the centre of pixel (x, y), scaled so that its component along
  // `forward` is 1: eye + t·ray is at depth t.
  Vec3 ray(double x, double y) const;
  // World vector in camera axes (right, up, forward).
  Vec3 to_view(const Vec3& v) const;
};

// Axis-aligned box; `empty` until a point is added.
struct Bounds {
  Vec3 min{0, 0, 0}, max{0, 0, 0};
  bool empty = true;
  void add(const Vec3& p);
  void add_sphere(const Vec3& c, double r);
};

// What a picture of this scene must show before it has run: its declared particles,
// spheres, mesh colliders (along their motions), the paths of what emitters emit, and
// the foot of all that on the first plane (the floor things land on).
Bounds initial_bounds(const Scene& scene);

// Grows `bounds` by every particle of a frame (as a sphere of its radius). Non-finite
// positions (a run that blew up) are left out: they have no place in a picture.
void add_particles(Bounds& bounds, const ParticleSnapshot& particles);

// Grows `bounds` by the foot of its centre on the scene's first plane, if it has one,
// so that the floor under everything is in the picture.
void add_floor_foot(Bounds& bounds, const Scene& scene);

// Looks at `bounds` across its longer horizontal side, from 25° above the horizon and
// 30° round, "up" against gravity, with a 40° vertical field of view, as near as keeps
// the box in the picture.
Camera frame_bounds(const Bounds& bounds, const Vec3& gravity, int width, int height);

}  // namespace drape::preview
