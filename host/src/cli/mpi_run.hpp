// `mpirun -np N drape run SCENE` with N > 1: the domain-decomposed run (docs/mpi.md).
// run_command.cpp hands over here when the launcher says there are several ranks.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <optional>
#include <string>

#include "cli/preview_request.hpp"

namespace drape::cli {

// The ranks an MPI launcher started this process among (its environment: Open MPI's
// OMPI_COMM_WORLD_SIZE, else PMI_SIZE of MPICH/Slurm); 1 when not launched by one.
// Read before MPI is initialised, so that a plain `drape run` never starts MPI.
inline int launcher_world_size() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"})
    if (const char* v = std::getenv(name)) {
      const int n = std::atoi(v);
      if (n > 0) return n;
    }
  return 1;
}

struct MpiRunRequest {
  std::string scene_path;  // empty: the embedded default scene
  std::string backend, precision, out_dir, format;
  std::optional<std::int64_t> steps;
  bool overwrite = false, quiet = false, verbose = false;
  std::optional<double> rebalance_threshold;  // unset: DecompositionOptions' default
  // --checkpoint-every N: a file a rank and a manifest every N steps
  // (output/rank_checkpoints.hpp); --resume DIR continues from them on as many ranks.
  std::int64_t checkpoint_every = 0;
  std::string resume_dir;
  PreviewRequest preview;  // drawn on rank 0 from the gathered frames
  // The first option given that the decomposed run does not take yet ("--surface");
  // refused with exit 2.
  std::string unsupported;
};

// The run on every rank; returns the process's exit code. Built without MPI it refuses
// (exit 2) with the fix.
int mpi_run_command(const MpiRunRequest& request);

}  // namespace drape::cli
