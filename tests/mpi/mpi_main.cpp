// GoogleTest under MPI: every rank runs every test (the decomposition's calls are
// collective); rank 0 prints the usual report, the others only their failed assertions
// (tagged with the rank: an assertion that fails on rank 1 alone is otherwise silent),
// and the exit code is failed on any rank.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "mpi/comm.hpp"

namespace {

class FailurePrinter : public ::testing::EmptyTestEventListener {
 public:
  explicit FailurePrinter(int rank) : rank_(rank) {}
  // The name is kept here: asking the UnitTest for it inside OnTestPartResult would
  // take the lock it already holds.
  void OnTestStart(const ::testing::TestInfo& test) override {
    test_ = std::string(test.test_suite_name()) + "." + test.name();
  }
  void OnTestPartResult(const ::testing::TestPartResult& result) override {
    if (!result.failed()) return;
    std::fprintf(stderr, "[rank %d] %s: %s:%d: Failure\n%s\n", rank_, test_.c_str(),
                 result.file_name() ? result.file_name() : "?", result.line_number(), result.message());
  }

 private:
  int rank_;
  std::string test_;
};

}  // namespace

int main(int argc, char** argv) {
  drape::mpi::Session session(&argc, &argv);
  ::testing::InitGoogleTest(&argc, argv);
  const int rank = drape::mpi::rank(MPI_COMM_WORLD);
  if (rank != 0) {
    auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());
    listeners.Append(new FailurePrinter(rank));
  }
  const int failed = RUN_ALL_TESTS();
  return drape::mpi::allreduce_max(MPI_COMM_WORLD, failed);
}
