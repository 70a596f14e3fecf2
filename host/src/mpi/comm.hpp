// The few MPI calls the decomposition makes, typed: start/stop, all-to-all exchange of
// plain records, reductions and the gather to rank 0. Everything else in host/src/mpi
// speaks through these.
#pragma once

#include <mpi.h>

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace drape::mpi {

// MPI_Init_thread (funneled: only the main thread calls MPI; OpenMP threads compute)
// and MPI_Finalize. One per process.
class Session {
 public:
  Session(int* argc, char*** argv);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
};

int rank(MPI_Comm comm);
int size(MPI_Comm comm);

// Bytes moved by exchange() since the counter was last taken (sent by this rank to
// other ranks; what a rank keeps for itself is not counted).
std::int64_t take_bytes_sent();

// All-to-all of raw bytes: out[r] goes to rank r; returns what every rank sent here, in
// rank order (rank 0's first). Counts go first by MPI_Alltoall, data by MPI_Alltoallv.
std::vector<std::uint8_t> exchange_bytes(MPI_Comm comm, const std::vector<std::vector<std::uint8_t>>& out,
                                         std::vector<std::int64_t>* from_counts = nullptr);

// The same for trivially copyable records; `from_counts` (optional) receives how many
// came from each rank.
template <typename T>
std::vector<T> exchange_records(MPI_Comm comm, const std::vector<std::vector<T>>& out,
                        std::vector<std::int64_t>* from_counts = nullptr) {
  static_assert(std::is_trivially_copyable_v<T>);
  std::vector<std::vector<std::uint8_t>> bytes(out.size());
  for (std::size_t r = 0; r < out.size(); ++r) {
    bytes[r].resize(out[r].size() * sizeof(T));
    if (!out[r].empty()) std::memcpy(bytes[r].data(), out[r].data(), bytes[r].size());
  }
  std::vector<std::int64_t> byte_counts;
  const std::vector<std::uint8_t> in = exchange_bytes(comm, bytes, &byte_counts);
  std::vector<T> result(in.size() / sizeof(T));
  if (!in.empty()) std::memcpy(result.data(), in.data(), in.size());
  if (from_counts) {
    from_counts->clear();
    for (auto b : byte_counts) from_counts->push_back(b / static_cast<std::int64_t>(sizeof(T)));
  }
  return result;
}

// Element-wise reductions over all ranks, in place.
void allreduce_max(MPI_Comm comm, std::vector<double>& values);
void allreduce_sum(MPI_Comm comm, std::vector<double>& values);
std::int64_t allreduce_sum(MPI_Comm comm, std::int64_t value);
int allreduce_min(MPI_Comm comm, int value);
int allreduce_max(MPI_Comm comm, int value);

// Rank 0 receives every rank's records in rank order; the others get an empty vector.
template <typename T>
std::vector<T> gather_to_root(MPI_Comm comm, const std::vector<T>& mine) {
  static_assert(std::is_trivially_copyable_v<T>);
  const int n = size(comm), me = rank(comm);
  const long long bytes = static_cast<long long>(mine.size() * sizeof(T));
  std::vector<long long> counts(static_cast<std::size_t>(n), 0);
  MPI_Gather(&bytes, 1, MPI_LONG_LONG, counts.data(), 1, MPI_LONG_LONG, 0, comm);
  std::vector<int> icounts(static_cast<std::size_t>(n), 0), displs(static_cast<std::size_t>(n), 0);
  long long total = 0;
  for (int r = 0; r < n; ++r) {
    icounts[static_cast<std::size_t>(r)] = static_cast<int>(counts[static_cast<std::size_t>(r)]);
    displs[static_cast<std::size_t>(r)] = static_cast<int>(total);
    total += counts[static_cast<std::size_t>(r)];
  }
  std::vector<T> all(me == 0 ? static_cast<std::size_t>(total) / sizeof(T) : 0);
  MPI_Gatherv(mine.data(), static_cast<int>(bytes), MPI_BYTE, all.data(), icounts.data(), displs.data(), MPI_BYTE, 0,
              comm);
  return all;
}

// Rank 0's records on every rank (the others' `values` are replaced).
template <typename T>
void broadcast_records(MPI_Comm comm, std::vector<T>& values) {
  static_assert(std::is_trivially_copyable_v<T>);
  long long n = static_cast<long long>(values.size());
  MPI_Bcast(&n, 1, MPI_LONG_LONG, 0, comm);
  values.resize(static_cast<std::size_t>(n));
  const long long bytes = n * static_cast<long long>(sizeof(T));
  if (bytes > 0x7fffffff) throw std::length_error("mpi: a broadcast over 2 GiB");
  MPI_Bcast(values.data(), static_cast<int>(bytes), MPI_BYTE, 0, comm);
}

// Rank 0's string on every rank.
std::string broadcast(MPI_Comm comm, std::string text);

}  // namespace drape::mpi
