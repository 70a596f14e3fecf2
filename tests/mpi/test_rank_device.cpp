// The GPU-per-rank rule (mpi/rank_device.hpp) over made-up environments: no GPU, no
// launcher and no communication involved.
#include <gtest/gtest.h>

#include <map>
#include <string>

#include "drape/error.hpp"
#include "mpi/rank_device.hpp"

namespace drape::mpi {
namespace {

Environment env(const std::map<std::string, std::string>& vars) {
  return [vars](const char* name) -> const char* {
    auto it = vars.find(name);
    return it == vars.end() ? nullptr : it->second.c_str();
  };
}

TEST(RankDevice, TheLocalRankPicksOneOfTheDevicesTheRuntimeCounts) {
  // Open MPI, 4 ranks on a host with 4 GPUs: one each.
  for (int r = 0; r < 4; ++r) {
    const RankDevice d = choose_rank_device(
        env({{"OMPI_COMM_WORLD_LOCAL_RANK", std::to_string(r)}, {"OMPI_COMM_WORLD_LOCAL_SIZE", "4"}}), 4);
    EXPECT_EQ(d.local_rank, r);
    EXPECT_EQ(d.device, r);
    EXPECT_EQ(d.cuda_visible_devices, std::to_string(r));
    EXPECT_FALSE(d.shared);
  }
  // 3 ranks, 2 GPUs: the third shares the first.
  const RankDevice third =
      choose_rank_device(env({{"OMPI_COMM_WORLD_LOCAL_RANK", "2"}, {"OMPI_COMM_WORLD_LOCAL_SIZE", "3"}}), 2);
  EXPECT_EQ(third.device, 0);
  EXPECT_TRUE(third.shared);
  // No launcher variable: rank 0 of 1.
  const RankDevice alone = choose_rank_device(env({}), 8);
  EXPECT_EQ(alone.local_rank, 0);
  EXPECT_EQ(alone.cuda_visible_devices, "0");
  EXPECT_FALSE(alone.shared);
}

TEST(RankDevice, CudaVisibleDevicesIsTheListToPickFrom) {
  // The user's list, with UUIDs, is indexed by the local rank (MPICH's variables here).
  const RankDevice d = choose_rank_device(
      env({{"CUDA_VISIBLE_DEVICES", "3, GPU-8f2a,5"}, {"MPI_LOCALRANKID", "1"}, {"MPI_LOCALNRANKS", "3"}}), 0);
  EXPECT_EQ(d.visible, 3);
  EXPECT_EQ(d.device, 1);
  EXPECT_EQ(d.cuda_visible_devices, "GPU-8f2a");
  // A launcher that bound one GPU to each rank leaves one entry: every rank keeps its own.
  const RankDevice bound = choose_rank_device(env({{"CUDA_VISIBLE_DEVICES", "6"}, {"SLURM_LOCALID", "3"}}), 1);
  EXPECT_EQ(bound.cuda_visible_devices, "6");
  EXPECT_EQ(bound.local_rank, 3);
  // Open MPI's variable comes first when several launchers' are set.
  EXPECT_EQ(choose_rank_device(env({{"OMPI_COMM_WORLD_LOCAL_RANK", "1"}, {"SLURM_LOCALID", "0"}}), 2).device, 1);
}

TEST(RankDevice, BadEnvironmentsAreRefusedNamingTheVariable) {
  auto refusal = [](const std::map<std::string, std::string>& vars, int count) -> std::string {
    try {
      choose_rank_device(env(vars), count);
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::BadInput);
      return e.what();
    }
    return "";
  };
  EXPECT_NE(refusal({{"OMPI_COMM_WORLD_LOCAL_RANK", "one"}}, 2).find("OMPI_COMM_WORLD_LOCAL_RANK=\"one\""),
            std::string::npos);
  EXPECT_NE(refusal({{"SLURM_LOCALID", "-1"}}, 2).find("SLURM_LOCALID"), std::string::npos);
  EXPECT_NE(refusal({{"CUDA_VISIBLE_DEVICES", ""}}, 2).find("sees no GPU"), std::string::npos);
  EXPECT_NE(refusal({{"CUDA_VISIBLE_DEVICES", "0,,1"}}, 2).find("an empty entry"), std::string::npos);
  EXPECT_NE(refusal({}, 0).find("--backend cpu"), std::string::npos);
}

}  // namespace
}  // namespace drape::mpi
