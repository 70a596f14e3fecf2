// What one rank's checkpoint file of a decomposed run holds (docs/mpi.md): the run's
// request and scene text, rank 0's frame bookkeeping and stats records (empty on the
// others), and the rank's DecomposedSimulation state. No MPI here: the collective order
// of writing and reading is cli/mpi_run.cpp's.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cli/mpi_run.hpp"
#include "cli/scene_source.hpp"

namespace drape::cli {

struct MpiResumePoint {
  MpiRunRequest request;  // out_dir replaced by the folder resumed from
  SceneSource scene;
  std::int64_t frame_index = 0;      // frames written so far
  std::vector<double> frame_times;   // their times (frames.pvd)
  double wall_seconds = 0.0;         // of the run up to the checkpoint
  std::vector<std::string> stats_records;
  std::string simulation;            // DecomposedSimulation::checkpoint_state()
};

std::string encode_mpi_checkpoint(const MpiResumePoint& point);
// Throws Error(BadInput) naming `what` (the file) when the payload is not one.
MpiResumePoint decode_mpi_checkpoint(const std::string& payload, const std::string& what);

}  // namespace drape::cli
