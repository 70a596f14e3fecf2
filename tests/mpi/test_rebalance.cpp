// Load balance (docs/mpi.md): a pile drifting across the cut is re-cut at rebuilds, the
// ids stay conserved and the trajectories still match the single-process run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "drift_scene.hpp"
#include "mpi/comm.hpp"
#include "mpi/decomposed_simulation.hpp"
#include "one_process_agreement.hpp"

namespace drape::mpi {
namespace {

constexpr double kThreshold = 1.1;

TEST(Rebalance, APileDriftingAcrossTheCutIsRecutAndStillMatchesOneProcess) {
  const Scene scene = drift_scene(Integrator::SymplecticEuler);
  DecomposedSimulation sim(scene, {}, MPI_COMM_WORLD, DecompositionOptions{kThreshold});
  double worst_imbalance = 0.0;
  const Agreement a = step_beside_one_process(scene, sim, [&] { worst_imbalance = std::max(worst_imbalance, sim.imbalance()); });
  EXPECT_EQ(a.frames, 6);
  EXPECT_GT(a.most_contacts, 20) << "the pile must touch itself, across the cut too";
  if (sim.ranks() < 2) return;
  EXPECT_GE(sim.rebalances(), 1);
  // Ownership changes only at rebuilds, where a count past the threshold is re-cut: the
  // load never exceeds it at any step.
  EXPECT_LE(worst_imbalance, kThreshold);
  if (sim.rank() == 0) {
    EXPECT_LT(a.worst, 1e-10);
    EXPECT_GT(a.migrations, 5);
  }
  // The same run with the boxes fixed: the drift does load one rank far more.
  DecomposedSimulation fixed(scene, {}, MPI_COMM_WORLD, DecompositionOptions{0.0});
  while (!fixed.done()) fixed.advance();
  EXPECT_EQ(fixed.rebalances(), 0);
  EXPECT_GT(fixed.imbalance(), 1.5);
  if (sim.rank() == 0)
    std::printf("rebalances %lld, worst imbalance %.4f (fixed boxes: %.4f), worst difference %.3g, migrations %lld, contacts %lld\n",
                static_cast<long long>(sim.rebalances()), worst_imbalance, fixed.imbalance(), a.worst,
                static_cast<long long>(a.migrations), static_cast<long long>(a.most_contacts));
}

}  // namespace
}  // namespace drape::mpi
