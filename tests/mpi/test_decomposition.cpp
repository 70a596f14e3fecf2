// The decomposed run on the ranks of MPI_COMM_WORLD (ctest runs this with 2) against the
// single-process Simulation of the same scene, which every rank also runs: ownership
// after every step, the contact count at every frame, the trajectories, the instability
// check and the refusals.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "drape/scene_io.hpp"
#include "mpi/comm.hpp"
#include "mpi/decomposed_simulation.hpp"
#include "one_process_agreement.hpp"

namespace drape::mpi {
namespace {

// Two blocks of DEM spheres (different radii and masses) thrown at each other at 4 m/s
// across the middle, where the two-rank cut falls, over a floor: particles cross the
// cut at speed, and contacts straddle it from step ~25 on.
const char* const kCollision = R"({
  "name": "collision",
  "backend": "cpu",
  "time": {"dt": 0.0005, "steps": 120, "output_every": 10, "integrator": "INTEGRATOR"},
  "particles": [
    {"lattice": {"min": [-0.4, 0.03, -0.05], "max": [-0.05, 0.2, 0.05], "spacing": 0.05, "jitter": 0.005, "seed": 1},
     "mass": 0.01, "radius": 0.024, "velocity": [4, 0, 0]},
    {"lattice": {"min": [0.05, 0.03, -0.05], "max": [0.4, 0.2, 0.05], "spacing": 0.05, "jitter": 0.005, "seed": 2},
     "mass": 0.02, "radius": 0.02, "velocity": [-4, 0, 0]},
    {"positions": [[0.0, 0.5, 0.0]], "mass": 1, "radius": 0.03, "pinned": true}
  ],
  "planes": [{"point": [0, 0, 0], "normal": [0, 1, 0], "restitution": 0.3, "friction": 0.2}],
  "contacts": {"model": "dem", "stiffness": 2000, "damping": 0.5, "friction": 0.2, "skin": 0.01}
})";

Scene collision(const std::string& integrator = "symplectic_euler") {
  std::string text = kCollision;
  text.replace(text.find("INTEGRATOR"), 10, integrator);
  return parse_scene(text, "collision");
}

MPI_Comm world() { return MPI_COMM_WORLD; }

void expect_agreement(const std::string& integrator) {
  const Scene scene = collision(integrator);
  DecomposedSimulation sim(scene, {}, world());
  const Agreement a = step_beside_one_process(scene, sim);
  EXPECT_EQ(a.frames, 12);
  if (sim.ranks() > 1 && sim.rank() == 0) {
    // The sums of the forces run in another order on each rank: rounding, not physics.
    EXPECT_LT(a.worst, 1e-10) << integrator;
    EXPECT_GT(a.migrations, 5) << "the scene must move particles across the cut";
    EXPECT_GT(a.fastest_migrant, 1.0) << "some at speed";
  }
  if (sim.ranks() > 1) {
    EXPECT_GT(sim.halo().ghosts + allreduce_sum(world(), sim.halo().ghosts), 0);
    EXPECT_GT(sim.halo().bytes_sent, 0);
  }
}

TEST(Decomposition, OwnershipContactsAndTrajectoriesMatchOneProcessSymplecticEuler) {
  expect_agreement("symplectic_euler");
}
// Four force evaluations a step: the halo is four contact widths deep.
TEST(Decomposition, OwnershipContactsAndTrajectoriesMatchOneProcessRk4) { expect_agreement("rk4"); }

TEST(Decomposition, TheInstabilityCheckOnOneRankStopsAllWithTheSameMessage) {
  // Particle 3 (far right: the last rank's box) is thrown at 1e12 m/s: after one step it
  // is past the runaway distance. The others are well behaved.
  const Scene scene = parse_scene(R"({
    "backend": "cpu", "time": {"dt": 0.001, "steps": 5},
    "particles": [
      {"positions": [[-1, 0, 0], [-0.5, 0, 0], [0.5, 0, 0]], "mass": 1, "radius": 0.1},
      {"positions": [[1, 0, 0]], "velocities": [[1e12, 0, 0]], "mass": 1, "radius": 0.1}
    ],
    "contacts": {"model": "dem"}
  })", "runaway");
  std::string want;
  try {
    Simulation reference(scene);
    while (!reference.done()) reference.advance();
  } catch (const UnstableError& e) {
    want = e.what();
  }
  ASSERT_NE(want.find("particle 3"), std::string::npos) << want;
  DecomposedSimulation sim(scene, {}, world());
  std::string got;
  int code = 0;
  try {
    while (!sim.done()) sim.advance();
  } catch (const Error& e) {
    code = static_cast<int>(e.code());
    got = e.what();
  }
  EXPECT_EQ(code, 3) << "every rank stops with exit 3";
  EXPECT_EQ(sim.step_index(), 1);
  EXPECT_EQ(sim.failed_rank(), sim.ranks() - 1);
  if (sim.rank() == sim.failed_rank())
    EXPECT_EQ(got, want);  // the single-process message, naming particle 3
  else
    EXPECT_NE(got.find("stopped the run"), std::string::npos) << got;
}

// One particle: the cut leaves a rank empty, and the particle crosses into it. The ranks
// must still make the same collective calls (a rank without particles steps nothing).
TEST(Decomposition, ARankWithoutParticlesTakesPartAndReceivesAMigrant) {
  const Scene scene = parse_scene(R"({
    "backend": "cpu", "time": {"dt": 0.01, "steps": 40, "output_every": 10},
    "particles": [{"positions": [[0, 1, 0]], "velocities": [[-2, 0, 0]], "mass": 1, "radius": 0.1}],
    "planes": [{"point": [0, 0, 0], "normal": [0, 1, 0], "restitution": 0.5}],
    "contacts": {"model": "dem"}
  })", "lonely");
  Simulation reference(scene);
  DecomposedSimulation sim(scene, {}, world());
  std::vector<std::int64_t> owners_seen;
  while (!sim.done()) {
    reference.advance();
    sim.advance();
    const auto mine = sim.owned_ids();
    EXPECT_EQ(allreduce_sum(world(), static_cast<std::int64_t>(mine.size())), 1) << "step " << sim.step_index();
    if (!mine.empty()) owners_seen.push_back(sim.step_index());
    if (sim.frame_due()) {
      const SimulationStats st = sim.stats();
      EXPECT_EQ(st.particles, 1);
      const ParticleSnapshot got = sim.gather();
      if (sim.rank() == 0) {
        const ParticleSnapshot want = reference.particles();
        ASSERT_EQ(got.ids, want.ids);
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(got.positions[0][k], want.positions[0][k], 1e-12);
      }
    }
  }
  // It started right of the cut (the last rank) and ends left of it, on rank 0.
  if (sim.ranks() > 1) {
    EXPECT_EQ(sim.rank() == 0, !sim.owned_ids().empty());
    EXPECT_LT(static_cast<std::int64_t>(owners_seen.size()), 40) << "it changed owner";
  }
}

TEST(Decomposition, ScenesItCannotSplitAreRefusedOnEveryRank) {
  if (size(world()) < 2) GTEST_SKIP() << "refusals apply to several ranks";
  const Scene scene = parse_scene(R"({
    "time": {"dt": 0.001, "steps": 5},
    "particles": [{"positions": [[0, 0, 0], [1, 0, 0]], "mass": 1, "radius": 0.1}],
    "springs": [{"a": 0, "b": 1, "stiffness": 10}]
  })", "spring");
  try {
    DecomposedSimulation sim(scene, {}, world());
    FAIL() << "a spring scene was decomposed";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::BadInput);
    EXPECT_NE(std::string(e.what()).find("springs:"), std::string::npos) << e.what();
  }
  Scene impulse = collision();
  impulse.contacts.model = ContactModel::Impulse;
  EXPECT_THROW(DecomposedSimulation(impulse, {}, world()), Error);
}

}  // namespace
}  // namespace drape::mpi
