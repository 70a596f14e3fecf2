// The checks of the shipped garment scene, scenes/garment_drape.json (docs/meshes.md, "The
// garment scene"), shared by the fast suite (cpu, tests/test_garment_scene.cpp) and the
// long one (every backend, tests/long/test_garment_long.cpp): over the whole run no cloth
// vertex is inside the closed body at the checked times, and at the end the poncho still
// hangs from the shoulders and has turned with the body.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "backend_matrix.hpp"
#include "cpu_reference/rigid_motion.hpp"
#include "drape/scene_io.hpp"
#include "drape/simulation.hpp"
#include "mesh_fixtures.hpp"
#include "scene/mesh_geometry.hpp"

namespace drape::testing {

inline std::filesystem::path garment_scene_path() {
  return std::filesystem::path(DRAPE_SOURCE_DIR) / "scenes" / "garment_drape.json";
}

// The body's triangles where its motion has them at time t (origin + T + R·(x − origin),
// the pose of cpu_reference/rigid_motion.cpp, as the simulation places it).
inline std::vector<std::array<Vec3, 3>> body_at(const MeshCollider& body, double t) {
  std::vector<std::array<Vec3, 3>> triangles = world_triangles(body);
  const reference::RigidPose pose = reference::pose_at(body.motion, t);
  const Eigen::Vector3d origin(body.translation[0], body.translation[1], body.translation[2]);
  for (auto& triangle : triangles)
    for (Vec3& x : triangle) {
      const Eigen::Vector3d y = origin + pose.translation + pose.rotation * (Eigen::Vector3d(x[0], x[1], x[2]) - origin);
      x = {y[0], y[1], y[2]};
    }
  return triangles;
}

// Cloth vertices inside the posed body: winding number above one half (it is 0 or 1 up to
// rounding for a closed mesh, mesh_fixtures.hpp).
inline int vertices_inside(const std::vector<std::array<Vec3, 3>>& body, const ParticleSnapshot& p) {
  int inside = 0;
  for (const Vec3& x : p.positions) inside += winding_number(body, x) > 0.5;
  return inside;
}

// The angle in degrees (about +y, through the body's axis x = z = 0) of the rotation that
// best maps the points of a onto those of b in the horizontal plane (2-D Procrustes): how
// far the poncho turned between two snapshots. +90° takes +x to −z.
inline double turn_about_y(const ParticleSnapshot& a, const ParticleSnapshot& b) {
  double sin_part = 0, cos_part = 0;
  for (std::size_t i = 0; i < a.positions.size(); ++i) {
    const Vec3 &p = a.positions[i], &q = b.positions[i];
    sin_part += p[2] * q[0] - p[0] * q[2];
    cos_part += p[0] * q[0] + p[2] * q[2];
  }
  return std::atan2(sin_part, cos_part) * 180.0 / 3.14159265358979323846;
}

inline void run_until(Simulation& sim, double t) {
  while (!sim.done() && sim.time() < t - 1e-9) sim.advance();
}

// The whole run. No vertex inside the body when the poncho has landed (0.4 s), when the
// turn starts, halfway through it, when it ends and at the end; then the poncho's top at
// the shoulders' height (their top ring is at ~1.49 m, the neck hole's rim rests there),
// nothing below the body's lowest point (0.86 m), and a turn of most of the body's 90°.
inline void check_garment_run(const Scene& s, const RunOptions& options) {
  ASSERT_EQ(s.meshes.size(), 1u);
  ASSERT_EQ(s.meshes[0].motion.size(), 2u);
  Simulation sim(s, options);
  const MeshCollider& body = s.meshes[0];
  const double turn_start = body.motion.front().time, turn_end = body.motion.back().time;
  ParticleSnapshot before_turn;
  for (double t : {0.4, turn_start, 0.5 * (turn_start + turn_end), turn_end, s.time.duration.value()}) {
    run_until(sim, t);
    const ParticleSnapshot p = sim.particles();
    EXPECT_EQ(vertices_inside(body_at(body, sim.time()), p), 0) << "at t = " << sim.time();
    if (std::abs(t - turn_start) < 1e-9) before_turn = p;
  }
  EXPECT_TRUE(sim.done());
  const ParticleSnapshot end = sim.particles();
  double top = -1e9, bottom = 1e9;
  for (const Vec3& x : end.positions) {
    top = std::max(top, x[1]);
    bottom = std::min(bottom, x[1]);
  }
  const double turned = turn_about_y(before_turn, end);
  std::printf("poncho turned %.2f deg with the body's 90; top %.4f m, bottom %.4f m\n", turned, top, bottom);
  EXPECT_GT(top, 1.45) << "the poncho should rest on the shoulders";
  EXPECT_LT(top, 1.53) << "it starts at 1.53 m and should have come down onto them";
  EXPECT_GT(bottom, 0.86) << "some of the poncho fell below the body";
  EXPECT_GT(turned, 60.0) << "the turning body should drag the poncho round";
  EXPECT_LT(turned, 95.0);
}

}  // namespace drape::testing
