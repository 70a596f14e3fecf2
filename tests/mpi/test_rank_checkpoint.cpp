// Checkpoints of a decomposed run (docs/mpi.md): each rank saves its own state; a run
// restored from it on as many ranks continues bitwise as the checkpointed run does, and
// bytes that are not a rank's own checkpoint stop every rank with exit 2.
#include <gtest/gtest.h>

#include "drift_scene.hpp"
#include "mpi/comm.hpp"
#include "mpi/decomposed_simulation.hpp"
#include "one_process_agreement.hpp"

namespace drape::mpi {
namespace {

// The drifting pile is re-cut before step 50, so the boxes saved there are not the
// scene's initial cut.
constexpr std::int64_t kCheckpointStep = 50;

TEST(RankCheckpoint, ARestoredRunContinuesBitwiseAsTheCheckpointedOne) {
  const Scene scene = drift_scene(Integrator::Verlet);
  // The checkpointed run, beside the single process: saving (which makes the next step a
  // rebuild) changes nothing beyond rounding.
  DecomposedSimulation run(scene, {}, MPI_COMM_WORLD);
  std::string saved;
  std::int64_t rebalances_at_save = 0;
  const Agreement a = step_beside_one_process(scene, run, [&] {
    if (run.step_index() != kCheckpointStep) return;
    saved = run.checkpoint_state();
    rebalances_at_save = run.rebalances();
  });
  if (run.rank() == 0) {
    EXPECT_LT(a.worst, 1e-10);
  }
  if (run.ranks() > 1) {
    EXPECT_GE(rebalances_at_save, 1) << "the saved boxes must be a re-cut";
  }
  ASSERT_FALSE(saved.empty());

  DecomposedSimulation resumed(scene, {}, MPI_COMM_WORLD);
  resumed.restore_state(saved);
  EXPECT_EQ(resumed.step_index(), kCheckpointStep);
  while (!resumed.done()) resumed.advance();
  EXPECT_EQ(resumed.owned_ids(), run.owned_ids());
  EXPECT_EQ(resumed.rebalances(), run.rebalances());
  const SimulationStats want = run.stats(), got = resumed.stats();
  EXPECT_EQ(got.step, want.step);
  EXPECT_EQ(got.time, want.time);
  EXPECT_EQ(got.kinetic_energy, want.kinetic_energy);
  EXPECT_EQ(got.contacts, want.contacts);
  EXPECT_EQ(got.force_evaluations, want.force_evaluations);
  const ParticleSnapshot x = run.gather(), y = resumed.gather();
  if (run.rank() != 0) return;
  ASSERT_EQ(x.ids, y.ids);
  for (std::size_t i = 0; i < x.ids.size(); ++i) {
    EXPECT_EQ(x.positions[i], y.positions[i]) << "particle " << x.ids[i];
    EXPECT_EQ(x.velocities[i], y.velocities[i]) << "particle " << x.ids[i];
  }
}

TEST(RankCheckpoint, BytesThatAreNotThisRanksCheckpointStopEveryRank) {
  const Scene scene = drift_scene(Integrator::Verlet);
  DecomposedSimulation run(scene, {}, MPI_COMM_WORLD);
  std::string saved = run.checkpoint_state();
  // The last rank gets garbage; the others their own bytes. All must stop, none hang.
  if (run.rank() == run.ranks() - 1) saved = "not a checkpoint";
  DecomposedSimulation resumed(scene, {}, MPI_COMM_WORLD);
  try {
    resumed.restore_state(saved);
    FAIL() << "restored from garbage";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::BadInput);
    EXPECT_EQ(resumed.failed_rank(), resumed.ranks() - 1);
    if (resumed.rank() == resumed.failed_rank()) {
      EXPECT_NE(std::string(e.what()).find("not a decomposed run's state"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace drape::mpi
