// A run decomposed over the ranks of a communicator (docs/mpi.md): each rank owns the
// particles inside its box of a recursive bisection, steps them in its own backend
// together with ghost copies of the neighbours' particles within the halo, refreshes the
// ghosts every step and migrates particles that crossed a face at each rebuild. Every
// call is collective: all ranks call it in the same order.
//
//   drape::mpi::DecomposedSimulation sim(scene, options, MPI_COMM_WORLD);
//   while (!sim.done()) { sim.advance(); if (sim.frame_due()) use(sim.gather()); }
#pragma once

#include <mpi.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "drape/simulation.hpp"
#include "mpi/bisection.hpp"
#include "mpi/local_system.hpp"
#include "mpi/particle_record.hpp"
#include "pipeline/time_control.hpp"

namespace drape::mpi {

// What the halo exchanges cost, for stats and the benchmark.
struct HaloCounters {
  std::int64_t rebuilds = 0;       // migrations (each also re-selects the ghosts)
  std::int64_t ghost_refreshes = 0;
  std::int64_t bytes_sent = 0;     // by this rank to others: migration, ghosts, refreshes
  std::int64_t ghosts = 0;         // ghosts held now
};

// How the run is split, beyond the scene and the single-process options.
struct DecompositionOptions {
  // At a rebuild, when the largest rank's owned count exceeds this many times the mean,
  // the boxes are cut afresh from the current positions (docs/mpi.md); 0: never.
  double rebalance_threshold = 1.1;
};

class DecomposedSimulation {
 public:
  // Throws Error(BadInput) on every rank, with the same message, for a scene the
  // decomposition cannot run (mpi/decomposable.hpp). Every rank passes the same scene.
  DecomposedSimulation(const Scene& scene, const RunOptions& options, MPI_Comm comm,
                       const DecompositionOptions& decomposition = {});
  ~DecomposedSimulation();

  int rank() const { return rank_; }
  int ranks() const { return ranks_; }
  const Scene& scene() const { return scene_; }
  std::string backend_name() const { return "cpu"; }
  Precision precision() const { return precision_; }

  bool done() const { return clock_.finished(); }
  // One step on every rank. A rank that goes unstable (a non-finite or runaway owned
  // particle) or fails stops them all: every rank throws, UnstableError (exit 3) or
  // Error with the failing rank's code; the failing rank's message names the particle
  // by its id, the others' say which rank stopped the run.
  void advance();
  bool frame_due() const { return clock_.frame_is_due(); }
  std::int64_t step_index() const { return clock_.step(); }
  double time() const { return clock_.time(); }

  // Rank 0: every particle in id order (the others: empty).
  ParticleSnapshot gather();
  // Reduced over the ranks (the same on every rank): energies, momentum, counts; the
  // contact count is each pair once, found by the rank owning its lower id;
  // stage_seconds are rank 0's own.
  SimulationStats stats();

  // The particles this rank owns now (ids, ascending).
  std::vector<std::int64_t> owned_ids() const;
  const HaloCounters& halo() const { return halo_; }
  // After advance() threw: the rank that stopped the run (its message is the one to print).
  int failed_rank() const { return failed_rank_; }
  // The halo width of the last rebuild, m.
  double halo_width() const { return halo_width_; }
  // The largest rank's owned count over the mean (1: even), as of the last rebuild,
  // which is when ownership changes; the same on every rank.
  double imbalance() const { return imbalance_; }
  // How often the boxes were cut afresh (the initial cut not counted).
  std::int64_t rebalances() const { return rebalances_; }
  const Partition& partition() const { return *partition_; }

  // Checkpoints, one per rank: this rank's state (the clock, the partition, its owned
  // particles, the counters). It also makes the next step a rebuild, which is where
  // restore_state() puts a resumed run, so the two continue bitwise alike.
  std::string checkpoint_state();
  // On a DecomposedSimulation just built from the same scene and options over as many
  // ranks; collective (it rebuilds). Throws Error(BadInput) on every rank if any rank's
  // bytes are not its own checkpoint of such a run.
  void restore_state(const std::string& bytes);

 private:
  void rebuild(double h);
  // Each owned particle to the rank whose box holds it now.
  void migrate();
  // The owned counts over the ranks: the largest and the mean.
  struct Load {
    double largest = 0.0, mean = 0.0;
    double imbalance() const { return mean > 0.0 ? largest / mean : 1.0; }
  };
  Load measure_load();
  // The boxes cut again from every rank's owned positions: gathered on rank 0, cut
  // there, the cut tree broadcast, so all ranks hold the identical partition.
  void rebalance();
  void refresh_ghosts();
  // Pairs (i owned, j owned or ghost) in contact, each counted by one rank only.
  std::int64_t count_contacts() const;
  [[noreturn]] void stop(int code, int bad_rank, const std::string& message);

  Scene scene_;
  RunOptions options_;
  MPI_Comm comm_;
  int rank_ = 0, ranks_ = 1;
  Precision precision_ = Precision::Float64;
  TimeControl clock_;
  std::unique_ptr<Partition> partition_;
  int depth_ = 1;             // dependency_depth of the integrator
  double contact_width_ = 0;  // the largest contact diameter (0 without contacts)
  Vec3 box_center_{0, 0, 0};
  double runaway_distance_ = 0.0;

  std::vector<ParticleRecord> owned_;   // ascending id after each rebuild
  std::vector<ParticleRecord> ghosts_;  // as received
  std::vector<Vec3> build_positions_;   // owned_ at the last rebuild
  // Ghost refresh lists: send_[r] = indices into owned_ whose states rank r holds as ghosts.
  std::vector<std::vector<std::size_t>> send_;
  std::unique_ptr<LocalSystem> local_;
  bool need_rebuild_ = true;
  double built_h_ = 0.0;  // the step size of the last rebuild (the local systems' dt)
  bool ghosts_current_ = false;  // ghost states equal their owners' (after a refresh)
  double halo_width_ = 0.0;
  double margin_ = 0.0;  // halo width beyond the dependency reach (the migration skin)
  std::int64_t force_evaluations_ = 0;  // of the local systems built before this one
  HaloCounters halo_;
  int failed_rank_ = -1;
  DecompositionOptions decomposition_;
  double imbalance_ = 1.0;
  std::int64_t rebalances_ = 0;
};

}  // namespace drape::mpi
