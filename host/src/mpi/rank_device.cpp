#include "mpi/rank_device.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <initializer_list>
#include <vector>

#include "drape/error.hpp"

namespace drape::mpi {

namespace {

// The value of the first variable of `names` that is set, as a count >= 0; `fallback`
// when none is.
int first_count(const Environment& env, std::initializer_list<const char*> names, int fallback) {
  for (const char* name : names) {
    const char* text = env(name);
    if (!text) continue;
    char* end = nullptr;
    const long value = std::strtol(text, &end, 10);
    if (end == text || *end != '\0' || value < 0 || value > 1 << 20)
      throw Error(ExitCode::BadInput,
                  fmt::format("{}=\"{}\": not a rank number (a non-negative integer); the MPI launcher sets it, so "
                              "unset it if it was set by hand",
                              name, text));
    return static_cast<int>(value);
  }
  return fallback;
}

std::vector<std::string> split_devices(const std::string& list) {
  std::vector<std::string> entries;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = list.find(',', start);
    std::string entry = list.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const auto first = entry.find_first_not_of(' '), last = entry.find_last_not_of(' ');
    entry = first == std::string::npos ? std::string() : entry.substr(first, last - first + 1);
    if (entry.empty())
      throw Error(ExitCode::BadInput, fmt::format("CUDA_VISIBLE_DEVICES=\"{}\": {}; list the GPUs as 0,1,... (or their "
                                                  "UUIDs) or unset it",
                                                  list, list.empty() ? "empty, so this rank sees no GPU" : "an empty entry"));
    entries.push_back(entry);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return entries;
}

}  // namespace

RankDevice choose_rank_device(const Environment& env, int device_count) {
  RankDevice d;
  d.local_rank = first_count(env, {"OMPI_COMM_WORLD_LOCAL_RANK", "MPI_LOCALRANKID", "SLURM_LOCALID"}, 0);
  d.local_ranks = first_count(env, {"OMPI_COMM_WORLD_LOCAL_SIZE", "MPI_LOCALNRANKS"}, d.local_rank + 1);
  std::vector<std::string> devices;
  if (const char* list = env("CUDA_VISIBLE_DEVICES")) {
    devices = split_devices(list);
  } else {
    if (device_count < 1)
      throw Error(ExitCode::BadInput, fmt::format("rank {} on this host sees no GPU; run with --backend cpu",
                                                  d.local_rank));
    for (int k = 0; k < device_count; ++k) devices.push_back(std::to_string(k));
  }
  d.visible = static_cast<int>(devices.size());
  d.device = d.local_rank % d.visible;
  d.cuda_visible_devices = devices[static_cast<std::size_t>(d.device)];
  d.shared = std::max(d.local_ranks, d.local_rank + 1) > d.visible;
  return d;
}

}  // namespace drape::mpi
