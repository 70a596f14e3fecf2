// GoogleTest under MPI: every rank runs every test (the decomposition's calls are
// collective); only rank 0 prints, and the exit code is failed on any rank.
#include <gtest/gtest.h>

#include "mpi/comm.hpp"

int main(int argc, char** argv) {
  drape::mpi::Session session(&argc, &argv);
  ::testing::InitGoogleTest(&argc, argv);
  const int rank = drape::mpi::rank(MPI_COMM_WORLD);
  if (rank != 0) {
    auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());
  }
  const int failed = RUN_ALL_TESTS();
  return drape::mpi::allreduce_max(MPI_COMM_WORLD, failed);
}
