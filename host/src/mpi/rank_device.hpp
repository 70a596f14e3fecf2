// Which GPU a rank of a decomposed run takes (docs/mpi.md, "One GPU per rank"): the
// rank's place among the ranks on its host picks one of the devices visible to the
// process. A pure function of the environment, so it is tested without GPUs or MPI.
// Not applied yet: the decomposition runs the cpu backend only so far; it is the rule
// the GPU-per-rank slice sets CUDA_VISIBLE_DEVICES by before the CUDA runtime starts.
#pragma once

#include <functional>
#include <string>

namespace drape::mpi {

// getenv's shape: nullptr when the variable is not set.
using Environment = std::function<const char*(const char*)>;

struct RankDevice {
  int local_rank = 0;   // among the ranks on this host
  int local_ranks = 1;  // ranks on this host (local_rank + 1 when no launcher says)
  int device = 0;       // index into the devices visible before the rule
  int visible = 1;      // how many were visible
  // What the rank sets CUDA_VISIBLE_DEVICES to: the one device it takes (an index or
  // a GPU-/MIG- UUID, as given), so that device is device 0 inside the process.
  std::string cuda_visible_devices;
  bool shared = false;  // more ranks on this host than devices: some share one
};

// The local rank is the first of OMPI_COMM_WORLD_LOCAL_RANK (Open MPI),
// MPI_LOCALRANKID (MPICH's Hydra) and SLURM_LOCALID (srun) that is set, else 0; the
// local size OMPI_COMM_WORLD_LOCAL_SIZE or MPI_LOCALNRANKS. The visible devices are the
// entries of CUDA_VISIBLE_DEVICES when it is set (a launcher that binds one GPU a rank
// leaves one: it is kept), else 0 .. device_count-1 (what the runtime counts). The rank
// takes entry local_rank mod visible. Throws Error(BadInput) naming the variable for a
// local rank that is not a non-negative integer, an empty or malformed
// CUDA_VISIBLE_DEVICES, or no device at all (device_count < 1).
RankDevice choose_rank_device(const Environment& env, int device_count);

}  // namespace drape::mpi
