// The preview draws a keyframed sphere where its motion has it at the frame's time: the
// displacement interpolates the keys linearly and holds outside them, and a frame drawn
// at time t is the very image of a static sphere placed there.
#include <gtest/gtest.h>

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

}  // namespace
