// The files of a decomposed run's checkpoint (docs/mpi.md): one file a rank,
// DIR/checkpoint.rank<R>.step<S>.bin (the checkpoint_file format), and the manifest
// DIR/checkpoint.ranks.json naming the rank count and the step of the last complete set.
// The manifest is written after every rank's file is durable and is the commit point: a
// run killed while writing leaves the manifest naming the previous, complete set. No MPI
// here; the collective order of the writes is the caller's (cli/mpi_run.cpp).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace drape {

inline constexpr const char* kRankManifestName = "checkpoint.ranks.json";

struct RankManifest {
  int ranks = 0;
  std::int64_t step = 0;
};

std::filesystem::path rank_checkpoint_path(const std::filesystem::path& dir, int rank, std::int64_t step);

// Atomically and durably (output/atomic_file.hpp).
void write_rank_manifest(const std::filesystem::path& dir, const RankManifest& manifest);
// Throws Error(BadInput) naming the file: missing, not JSON, or without a rank count
// >= 2 and a step >= 0.
RankManifest read_rank_manifest(const std::filesystem::path& dir);
bool has_rank_manifest(const std::filesystem::path& dir);

// Deletes rank `rank`'s checkpoint files in `dir` of every step but `keep_step` (the
// set before the last one, or a newer set a killed run left incomplete).
void remove_other_rank_checkpoints(const std::filesystem::path& dir, int rank, std::int64_t keep_step);

}  // namespace drape
