// The C API beyond stepping: version, loading a scene file, precision, ids, radii,
// writes by id, external forces and stats, each against a closed form or the contract
// in drape_c.h.
#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "drape/drape_c.h"

namespace {

// Three free particles falling, symplectic Euler: after k steps v = g·k·dt exactly.
const char* const kScene = R"({ "time": { "dt": 0.01, "steps": 10 }, "gravity": [0, -10, 0],
  "particles": [ { "positions": [[0, 1, 0], [1, 1, 0], [2, 1, 0]], "mass": 2.0, "radius": 0.25 } ] })";

struct Sim {
  drape_sim* sim;
  explicit Sim(drape_sim* s) : sim(s) {}
  ~Sim() { drape_destroy(sim); }
};

std::vector<double> positions(drape_sim* sim) {
  std::vector<double> xyz(static_cast<std::size_t>(3 * drape_particle_count(sim)));
  EXPECT_EQ(drape_copy_positions(sim, xyz.data(), static_cast<int64_t>(xyz.size())), 0) << drape_last_error();
  return xyz;
}

TEST(CApi, VersionIsTheProjects) {
  EXPECT_STREQ(drape_version(), DRAPE_PROJECT_VERSION);  // tests/CMakeLists.txt defines it
  int major = -1, minor = -1, patch = -1;
  EXPECT_EQ(std::sscanf(drape_version(), "%d.%d.%d", &major, &minor, &patch), 3);
}

TEST(CApi, IdsRadiiAndStatsMatchTheScene) {
  Sim s(drape_create_ex(kScene, "cpu", "float64", nullptr));
  ASSERT_NE(s.sim, nullptr) << drape_last_error();
  EXPECT_STREQ(drape_backend(s.sim), "cpu");
  EXPECT_STREQ(drape_precision(s.sim), "float64");
  int64_t ids[3] = {-1, -1, -1};
  double radii[3] = {0, 0, 0};
  ASSERT_EQ(drape_copy_ids(s.sim, ids, 3), 0);
  EXPECT_EQ(ids[0], 0);
  EXPECT_EQ(ids[1], 1);
  EXPECT_EQ(ids[2], 2);
  ASSERT_EQ(drape_copy_radii(s.sim, radii, 3), 0);
  EXPECT_EQ(radii[2], 0.25);
  EXPECT_EQ(drape_copy_ids(s.sim, ids, 2), 2);  // too small
  EXPECT_NE(std::strstr(drape_last_error(), "capacity 2, 3 needed"), nullptr) << drape_last_error();

  ASSERT_EQ(drape_step(s.sim, 10), 0);
  drape_stats stats;
  ASSERT_EQ(drape_get_stats(s.sim, &stats), 0) << drape_last_error();
  const double v = -10.0 * 10 * 0.01;  // g k dt
  EXPECT_EQ(stats.step, 10);
  EXPECT_EQ(drape_step_index(s.sim), 10);
  EXPECT_NEAR(stats.time, 0.1, 1e-15);
  EXPECT_EQ(stats.particles, 3);
  EXPECT_NEAR(stats.kinetic_energy, 3 * 0.5 * 2.0 * v * v, 1e-12);
  EXPECT_NEAR(stats.momentum[1], 3 * 2.0 * v, 1e-12);
  EXPECT_NEAR(stats.max_speed, std::fabs(v), 1e-12);
  EXPECT_EQ(drape_get_stats(nullptr, &stats), 2);
}

// drape_run_stats: the fluid numbers for a fluid run (and has_fluid 0 otherwise), the
// rejected steps of an adaptive one, and drape_get_stats' record unchanged beside them.
TEST(CApi, RunStatsCarryTheFluidNumbersAndTheRejectedSteps) {
  const char* const fluid = R"({ "time": { "dt": 0.002, "steps": 20 }, "gravity": [0, -9.81, 0],
    "fluids": [ { "block": { "min": [0, 0, 0], "max": [0.12, 0.12, 0.12] }, "spacing": 0.02 } ],
    "fluid": { "model": "pbf", "max_density_error": 0.001, "max_iterations": 50 },
    "planes": [ { "point": [0, 0, 0], "normal": [0, 1, 0] } ] })";
  Sim f(drape_create_ex(fluid, "cpu", "float64", nullptr));
  ASSERT_NE(f.sim, nullptr) << drape_last_error();
  ASSERT_EQ(drape_step(f.sim, 20), 0);
  drape_stats stats;
  drape_run_stats extra;
  ASSERT_EQ(drape_get_run_stats(f.sim, &stats, &extra), 0) << drape_last_error();
  EXPECT_EQ(stats.step, 20);
  EXPECT_EQ(stats.particles, 216);  // 6^3 cells of the block, one particle each
  EXPECT_EQ(extra.has_fluid, 1);
  EXPECT_GE(extra.pressure_iterations, 1);
  EXPECT_LE(extra.pressure_iterations, 20 * 50);
  EXPECT_LE(0.0, extra.density_error_average);
  EXPECT_LE(extra.density_error_average, extra.density_error_max);
  EXPECT_LT(extra.density_error_max, 0.05);  // the projection held the block together
  // "since" counters: read once by the call above, so a second call right after has none.
  ASSERT_EQ(drape_get_run_stats(f.sim, &stats, &extra), 0);
  EXPECT_EQ(extra.pressure_iterations, 0);

  Sim fall(drape_create_ex(kScene, "cpu", "float64", nullptr));
  ASSERT_EQ(drape_step(fall.sim, 10), 0);
  ASSERT_EQ(drape_get_run_stats(fall.sim, &stats, nullptr), 0);  // extra may be NULL
  ASSERT_EQ(drape_get_run_stats(fall.sim, &stats, &extra), 0);
  EXPECT_EQ(extra.has_fluid, 0);
  EXPECT_EQ(extra.rejected_steps, 0);
  EXPECT_EQ(drape_get_run_stats(fall.sim, nullptr, &extra), 2);

  // An undamped spring at a loose tolerance with a first step far too large: rejections.
  const char* const adaptive = R"({ "time": { "dt": 0.5, "duration": 2, "integrator": "dopri5",
    "adaptive": { "tolerance": 1e-6 } }, "gravity": [0, 0, 0],
    "particles": [ { "positions": [[0, 0, 0]], "mass": 1, "radius": 0, "pinned": true },
                   { "positions": [[1.5, 0, 0]], "mass": 1, "radius": 0 } ],
    "springs": [ { "a": 0, "b": 1, "stiffness": 100, "rest_length": 1 } ] })";
  Sim a(drape_create_ex(adaptive, "cpu", "float64", nullptr));
  ASSERT_NE(a.sim, nullptr) << drape_last_error();
  while (drape_done(a.sim) == 0) ASSERT_EQ(drape_step(a.sim, 1), 0) << drape_last_error();
  ASSERT_EQ(drape_get_run_stats(a.sim, &stats, &extra), 0);
  EXPECT_GE(extra.rejected_steps, 1);
  EXPECT_LT(extra.rejected_steps, stats.step);
}

TEST(CApi, Float32IsChosenAndKeepsFloat32Accuracy) {
  Sim s(drape_create_ex(kScene, "cpu", "float32", nullptr));
  ASSERT_NE(s.sim, nullptr) << drape_last_error();
  EXPECT_STREQ(drape_precision(s.sim), "float32");
  ASSERT_EQ(drape_step(s.sim, 10), 0);
  // Symplectic Euler: y_k = y0 + g dt^2 k(k+1)/2.
  const double y = 1.0 - 10.0 * 0.01 * 0.01 * 55;
  const auto xyz = positions(s.sim);
  EXPECT_NEAR(xyz[1], y, 1e-6);
  EXPECT_NE(xyz[1], 0.0);
  EXPECT_EQ(drape_create_ex(kScene, "cpu", "float16", nullptr), nullptr);
  EXPECT_NE(std::strstr(drape_last_error(), "unknown precision \"float16\""), nullptr) << drape_last_error();
}

TEST(CApi, PositionWritesByIdAndBadIdsChangeNothing) {
  Sim s(drape_create(kScene, "cpu"));
  ASSERT_NE(s.sim, nullptr) << drape_last_error();
  const int64_t ids[2] = {2, 0};
  const double xyz[6] = {5, 6, 7, -1, -2, -3};
  ASSERT_EQ(drape_set_positions(s.sim, ids, xyz, 2), 0) << drape_last_error();
  auto p = positions(s.sim);
  EXPECT_EQ(p[6], 5.0);
  EXPECT_EQ(p[8], 7.0);
  EXPECT_EQ(p[0], -1.0);
  EXPECT_EQ(p[3], 1.0);  // id 1 untouched
  const int64_t bad[2] = {1, 99};
  EXPECT_EQ(drape_set_positions(s.sim, bad, xyz, 2), 2);
  EXPECT_NE(std::string(drape_last_error()).find("99"), std::string::npos) << drape_last_error();
  EXPECT_EQ(positions(s.sim)[3], 1.0);
  const double velocity[3] = {3, 0, 0};
  const int64_t one[1] = {1};
  ASSERT_EQ(drape_set_velocities(s.sim, one, velocity, 1), 0);
  ASSERT_EQ(drape_step(s.sim, 1), 0);
  EXPECT_NEAR(positions(s.sim)[3], 1.0 + 3 * 0.01, 1e-15);
  EXPECT_EQ(drape_set_positions(s.sim, nullptr, xyz, 1), 2);
  EXPECT_EQ(drape_set_positions(s.sim, ids, xyz, -1), 2);
}

// A force equal to the weight holds a particle still, exactly with velocity Verlet (the
// forces act as half kicks around each step); the others fall.
TEST(CApi, ExternalForcesBalanceGravity) {
  std::string verlet = kScene;
  verlet.replace(verlet.find(R"("steps": 10)"), 11, R"("steps": 10, "integrator": "verlet")");
  Sim s(drape_create(verlet.c_str(), "cpu"));
  ASSERT_NE(s.sim, nullptr) << drape_last_error();
  const int64_t id[1] = {1};
  const double lift[3] = {0, 2.0 * 10.0, 0};
  ASSERT_EQ(drape_set_external_forces(s.sim, id, lift, 1), 0) << drape_last_error();
  ASSERT_EQ(drape_step(s.sim, 10), 0);
  const auto p = positions(s.sim);
  EXPECT_NEAR(p[4], 1.0, 1e-12);
  EXPECT_NEAR(p[1], 1.0 - 0.5 * 10.0 * 0.1 * 0.1, 1e-12);  // verlet: exact free fall
}

// A scene file's relative mesh resolves against its folder, whatever the working
// directory; the same text through drape_create resolves against the working directory.
TEST(CApi, LoadResolvesFilesAgainstTheScenesFolder) {
  const std::filesystem::path scene = std::filesystem::path(DRAPE_SOURCE_DIR) / "scenes" / "fold.json";
  Sim loaded(drape_load(scene.string().c_str(), "cpu", nullptr));
  ASSERT_NE(loaded.sim, nullptr) << drape_last_error();
  EXPECT_GT(drape_particle_count(loaded.sim), 0);
  EXPECT_EQ(drape_load("no/such/scene.json", "cpu", nullptr), nullptr);
  EXPECT_NE(std::strstr(drape_last_error(), "cannot open scene file"), nullptr) << drape_last_error();
  EXPECT_EQ(drape_load(nullptr, nullptr, nullptr), nullptr);
}

}  // namespace
