// Stage timing (stats.json `stage_seconds`): on every backend the stages of a contact
// scene get non-negative, finite seconds that add up to no more than the wall time of
// the run (the stages run one after another on one device queue, so their intervals do
// not overlap); the cuda backend times them by device timestamps instead of a wait for
// the device after every stage.
#include <chrono>
#include <cmath>
#include <map>

#include "backend_matrix.hpp"
#include "backends/registry.hpp"
#include "contact_helpers.hpp"
#include "pipeline/stage_timer.hpp"

namespace drape::testing {
namespace {

class StageTiming : public BackendTest {};

Scene falling_lattice() {
  Scene s = contact_scene(ContactModel::Dem, 1e-3, 600);
  s.gravity = {0, -9.81, 0};
  s.time.output_every = 150;
  std::vector<Vec3> at, v;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      for (int k = 0; k < 6; ++k) {
        at.push_back({0.021 * i, 0.05 + 0.021 * j, 0.021 * k});
        v.push_back({0, 0, 0});
      }
  s.particles.push_back(particles_at(at, v, 0.01, 0.01));
  s.planes.push_back(Plane{});  // the floor y = 0
  return s;
}

TEST_P(StageTiming, StagesAddUpToNoMoreThanTheWallTime) {
  const Scene scene = falling_lattice();
  const auto start = std::chrono::steady_clock::now();
  Simulation sim(scene, options());
  std::map<std::string, double> total;
  std::size_t frames = 0;
  while (!sim.done()) {
    sim.advance();
    if (!sim.frame_due()) continue;
    ++frames;
    for (const auto& [stage, seconds] : sim.stats().stage_seconds) {
      ASSERT_TRUE(std::isfinite(seconds)) << stage;
      ASSERT_GE(seconds, 0.0) << stage;
      total[stage] += seconds;
    }
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(frames, 4u);
  double sum = 0.0;
  for (const auto& [stage, seconds] : total) sum += seconds;
  for (const char* stage : {"integrate", "broad phase", "check"}) {
    ASSERT_TRUE(total.count(stage)) << "no stage " << stage;
    EXPECT_GT(total[stage], 0.0) << stage;
  }
  EXPECT_EQ(total.count("collide"), 0u) << "fixed steps resolve the colliders inside integrate";
  EXPECT_LE(sum, wall) << "stage seconds overlap or are counted twice";
}

TEST_P(StageTiming, OnlyCudaTimesByDeviceMarks) {
  auto backend = create_backend(GetParam().backend, precision());
  StageTimer timer(*backend);
  EXPECT_EQ(timer.uses_device_marks(), GetParam().backend == BackendKind::Cuda);
}

INSTANTIATE_TEST_SUITE_P(AllBackends, StageTiming, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace
}  // namespace drape::testing
