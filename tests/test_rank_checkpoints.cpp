// The files of a decomposed run's checkpoint (output/rank_checkpoints.hpp): the manifest
// round trip and its refusals, and the clean-up that keeps the committed set only.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "drape/error.hpp"
#include "output/rank_checkpoints.hpp"

namespace fs = std::filesystem;

namespace {

class RankCheckpoints : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("drape_rank_ckpt_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void touch(const std::string& name) { std::ofstream(dir_ / name) << "x"; }
  std::string refusal() {
    try {
      drape::read_rank_manifest(dir_);
    } catch (const drape::Error& e) {
      EXPECT_EQ(e.code(), drape::ExitCode::BadInput);
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(RankCheckpoints, TheManifestRoundTripsAndBadOnesAreRefusedNamingTheFile) {
  EXPECT_FALSE(drape::has_rank_manifest(dir_));
  EXPECT_NE(refusal().find("no such file"), std::string::npos);
  drape::write_rank_manifest(dir_, {3, 250});
  ASSERT_TRUE(drape::has_rank_manifest(dir_));
  const drape::RankManifest m = drape::read_rank_manifest(dir_);
  EXPECT_EQ(m.ranks, 3);
  EXPECT_EQ(m.step, 250);
  for (const char* text : {"{\"ranks\": 2", "{\"ranks\": 1, \"step\": 5}", "{\"ranks\": 2, \"step\": -1}",
                           "{\"ranks\": 2.5, \"step\": 5}"}) {
    std::ofstream(dir_ / drape::kRankManifestName) << text;
    const std::string why = refusal();
    EXPECT_NE(why.find(drape::kRankManifestName), std::string::npos) << text << ": " << why;
  }
}

TEST_F(RankCheckpoints, CleanUpRemovesThisRanksOtherStepsOnly) {
  for (const char* name : {"checkpoint.rank1.step50.bin", "checkpoint.rank1.step100.bin", "checkpoint.rank0.step50.bin",
                           "checkpoint.rank11.step50.bin", "checkpoint.rank1.step50.bin.notes"})
    touch(name);
  drape::remove_other_rank_checkpoints(dir_, 1, 100);
  EXPECT_FALSE(fs::exists(dir_ / "checkpoint.rank1.step50.bin"));
  for (const char* kept : {"checkpoint.rank1.step100.bin", "checkpoint.rank0.step50.bin", "checkpoint.rank11.step50.bin",
                           "checkpoint.rank1.step50.bin.notes"})
    EXPECT_TRUE(fs::exists(dir_ / kept)) << kept;
  EXPECT_EQ(drape::rank_checkpoint_path(dir_, 1, 100), dir_ / "checkpoint.rank1.step100.bin");
}

}  // namespace
