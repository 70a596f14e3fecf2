// One rank's share of the run as an ordinary single-process Simulation: the particles it
// owns plus ghost copies of its neighbours' particles within the halo. Built afresh at
// each migration; between them only the ghosts' states are overwritten, every step.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "drape/simulation.hpp"
#include "mpi/particle_record.hpp"

namespace drape::mpi {

class LocalSystem {
 public:
  // `base`: the whole scene (its forces, colliders, contact law); its particles are
  // replaced by `owned` then `ghosts`. Stepped by h with the scene's integrator, no
  // frames, no end, no instability check (the decomposition checks the owned particles
  // against the whole run's bounding box itself).
  LocalSystem(const Scene& base, const RunOptions& options, const std::vector<ParticleRecord>& owned,
              const std::vector<ParticleRecord>& ghosts, double h);

  double dt() const { return dt_; }
  void advance() { sim_->advance(); }
  // Overwrites the ghosts' positions and velocities (ghosts in the order given at build).
  void set_ghosts(const std::vector<GhostState>& states);
  // The owned particles' positions and velocities after the last step, into `owned`
  // (same order as given at build).
  void read_owned(std::vector<ParticleRecord>& owned) const;
  // The same for the ghosts (x, v only: the rest did not change).
  std::vector<GhostState> read_ghosts() const;
  Simulation& simulation() { return *sim_; }

 private:
  std::unique_ptr<Simulation> sim_;
  double dt_ = 0.0;
  std::size_t owned_count_ = 0, ghost_count_ = 0;
  // The local Simulation numbers its particles by group; local_of_[k] is the local id of
  // the k-th particle (owned first, then ghosts, as given).
  std::vector<std::int64_t> local_of_;
  std::vector<std::int64_t> ghost_local_ids_;
};

}  // namespace drape::mpi
