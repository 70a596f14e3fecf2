#include "mpi/comm.hpp"

#include <limits>
#include <string>

#include "drape/error.hpp"

namespace drape::mpi {

namespace {
std::int64_t g_bytes_sent = 0;

int checked_int(std::int64_t bytes) {
  // MPI counts are int: a single message over 2 GiB would need a derived datatype.
  if (bytes > std::numeric_limits<int>::max())
    throw Error(ExitCode::Failure, "mpi: a halo or migration message over 2 GiB; run with more ranks");
  return static_cast<int>(bytes);
}
}  // namespace

Session::Session(int* argc, char*** argv) {
  int provided = 0;
  MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
}
Session::~Session() { MPI_Finalize(); }

int rank(MPI_Comm comm) {
  int r = 0;
  MPI_Comm_rank(comm, &r);
  return r;
}
int size(MPI_Comm comm) {
  int s = 1;
  MPI_Comm_size(comm, &s);
  return s;
}

std::int64_t take_bytes_sent() {
  const std::int64_t b = g_bytes_sent;
  g_bytes_sent = 0;
  return b;
}

std::vector<std::uint8_t> exchange_bytes(MPI_Comm comm, const std::vector<std::vector<std::uint8_t>>& out,
                                         std::vector<std::int64_t>* from_counts) {
  const int n = size(comm), me = rank(comm);
  std::vector<int> send_counts(static_cast<std::size_t>(n), 0), recv_counts(static_cast<std::size_t>(n), 0);
  std::vector<int> send_displs(static_cast<std::size_t>(n), 0), recv_displs(static_cast<std::size_t>(n), 0);
  std::int64_t send_total = 0;
  for (int r = 0; r < n; ++r) {
    send_counts[static_cast<std::size_t>(r)] = checked_int(static_cast<std::int64_t>(out[static_cast<std::size_t>(r)].size()));
    send_displs[static_cast<std::size_t>(r)] = checked_int(send_total);
    send_total += send_counts[static_cast<std::size_t>(r)];
    if (r != me) g_bytes_sent += send_counts[static_cast<std::size_t>(r)];
  }
  MPI_Alltoall(send_counts.data(), 1, MPI_INT, recv_counts.data(), 1, MPI_INT, comm);
  std::int64_t recv_total = 0;
  for (int r = 0; r < n; ++r) {
    recv_displs[static_cast<std::size_t>(r)] = checked_int(recv_total);
    recv_total += recv_counts[static_cast<std::size_t>(r)];
  }
  std::vector<std::uint8_t> send(static_cast<std::size_t>(send_total));
  for (int r = 0; r < n; ++r) {
    const auto& o = out[static_cast<std::size_t>(r)];
    if (!o.empty()) std::memcpy(send.data() + send_displs[static_cast<std::size_t>(r)], o.data(), o.size());
  }
  std::vector<std::uint8_t> recv(static_cast<std::size_t>(recv_total));
  MPI_Alltoallv(send.data(), send_counts.data(), send_displs.data(), MPI_BYTE, recv.data(), recv_counts.data(),
                recv_displs.data(), MPI_BYTE, comm);
  if (from_counts) from_counts->assign(recv_counts.begin(), recv_counts.end());
  return recv;
}

void allreduce_max(MPI_Comm comm, std::vector<double>& values) {
  MPI_Allreduce(MPI_IN_PLACE, values.data(), static_cast<int>(values.size()), MPI_DOUBLE, MPI_MAX, comm);
}
void allreduce_sum(MPI_Comm comm, std::vector<double>& values) {
  MPI_Allreduce(MPI_IN_PLACE, values.data(), static_cast<int>(values.size()), MPI_DOUBLE, MPI_SUM, comm);
}
std::int64_t allreduce_sum(MPI_Comm comm, std::int64_t value) {
  long long v = value;
  MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_LONG_LONG, MPI_SUM, comm);
  return v;
}
int allreduce_min(MPI_Comm comm, int value) {
  MPI_Allreduce(MPI_IN_PLACE, &value, 1, MPI_INT, MPI_MIN, comm);
  return value;
}
int allreduce_max(MPI_Comm comm, int value) {
  MPI_Allreduce(MPI_IN_PLACE, &value, 1, MPI_INT, MPI_MAX, comm);
  return value;
}

std::string broadcast(MPI_Comm comm, std::string text) {
  long long n = static_cast<long long>(text.size());
  MPI_Bcast(&n, 1, MPI_LONG_LONG, 0, comm);
  text.resize(static_cast<std::size_t>(n));
  MPI_Bcast(text.data(), checked_int(n), MPI_BYTE, 0, comm);
  return text;
}

}  // namespace drape::mpi
