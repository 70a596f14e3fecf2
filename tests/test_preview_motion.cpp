// The preview draws a keyframed sphere where its motion has it at the frame's time: the
// displacement interpolates the keys linearly and holds outside them, and a frame drawn
// at time t is the very image of a static sphere placed there. Mesh colliders are drawn
// too, at their pose (translation and turn) for the frame's time.
#include <gtest/gtest.h>

#include <cmath>

#include "preview/renderer.hpp"

using namespace drape;
using namespace drape::preview;

namespace {

TEST(PreviewMotion, DisplacementInterpolatesAndHolds) {
  const std::vector<MotionKey> motion = {{1.0, {0, 0, 0}, {1, 0, 0, 0}}, {3.0, {2, 4, -6}, {1, 0, 0, 0}}};
  EXPECT_EQ(displacement_at({}, 2.0), (Vec3{0, 0, 0}));
  EXPECT_EQ(displacement_at(motion, -1.0), (Vec3{0, 0, 0}));
  EXPECT_EQ(displacement_at(motion, 2.0), (Vec3{1, 2, -3}));
  EXPECT_EQ(displacement_at(motion, 3.0), (Vec3{2, 4, -6}));
  EXPECT_EQ(displacement_at(motion, 9.0), (Vec3{2, 4, -6}));
}

TEST(PreviewMotion, AMovingSphereIsDrawnAtItsPoseForTheFramesTime) {
  Scene moving;
  moving.planes.push_back(Plane{{0, 0, 0}, {0, 1, 0}, 0.0, 0.0});
  Sphere s;
  s.center = {-0.5, 0.3, 0};
  s.radius = 0.2;
  s.motion = {{0.0, {0, 0, 0}, {1, 0, 0, 0}}, {1.0, {1.0, 0, 0}, {1, 0, 0, 0}}};
  moving.spheres.push_back(s);
  Scene placed = moving;
  placed.spheres[0].center = {0.5, 0.3, 0};
  placed.spheres[0].motion.clear();
  const Bounds bounds = initial_bounds(moving);  // one camera for both
  const ParticleSnapshot none;
  const Image start = Renderer(moving, bounds, 96, 64).render(none, {}, 0.0);
  const Image end = Renderer(moving, bounds, 96, 64).render(none, {}, 1.5);
  EXPECT_NE(start.rgb, end.rgb);
  EXPECT_EQ(end.rgb, Renderer(placed, bounds, 96, 64).render(none).rgb);
}

// A bar 0.6 m long along x (a closed box of 12 triangles) that turns 90° about y and
// moves 0.5 m along x over a second: at t = 1.5 s it is drawn as the bar placed at that
// pose without a motion (to a few edge pixels: the two ways of placing a corner round
// differently), and not as at the start.
TEST(PreviewMotion, AMeshColliderIsDrawnAtItsPoseForTheFramesTime) {
  MeshCollider bar;
  bar.path = "bar";
  for (int i = 0; i < 8; ++i) bar.vertices.push_back({i & 1 ? 0.3 : -0.3, i & 2 ? 0.1 : -0.1, i & 4 ? 0.05 : -0.05});
  bar.triangles = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                   {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  bar.translation = {0, 0.3, 0};
  const double h = std::sqrt(0.5);
  Scene moving;
  moving.planes.push_back(Plane{{0, 0, 0}, {0, 1, 0}, 0.0, 0.0});
  moving.meshes.push_back(bar);
  moving.meshes[0].motion = {{0.0, {0, 0, 0}, {1, 0, 0, 0}}, {1.0, {0.5, 0, 0}, {h, 0, h, 0}}};
  Scene placed = moving;
  placed.meshes[0].motion.clear();
  placed.meshes[0].translation = {0.5, 0.3, 0};
  placed.meshes[0].rotation = {h, 0, h, 0};
  Scene none = moving;
  none.meshes.clear();
  const Bounds bounds = initial_bounds(moving);
  const ParticleSnapshot no_particles;
  const auto image = [&](const Scene& s, double t) { return Renderer(s, bounds, 96, 64).render(no_particles, {}, t).rgb; };
  const auto differing = [](const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
    int n = 0;
    for (std::size_t i = 0; i < a.size(); i += 3) n += a[i] != b[i] || a[i + 1] != b[i + 1] || a[i + 2] != b[i + 2];
    return n;
  };
  const auto start = image(moving, 0.0), end = image(moving, 1.5);
  EXPECT_GT(differing(start, image(none, 0.0)), 100) << "the bar is drawn";
  EXPECT_GT(differing(start, end), 100) << "and moves";
  EXPECT_LE(differing(end, image(placed, 0.0)), 6) << "to its pose at the frame's time";
  // The camera frames the bar along its whole path: its ends at both keys.
  for (const Vec3& x : {Vec3{-0.3, 0.3, 0}, Vec3{0.5, 0.3, 0.3}, Vec3{0.5, 0.3, -0.3}})
    for (int k = 0; k < 3; ++k) {
      EXPECT_LE(bounds.min[k], x[k]);
      EXPECT_GE(bounds.max[k], x[k]);
    }
}

}  // namespace
