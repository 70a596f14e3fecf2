// libgomp's default in the CLI and in programs that link libdrape (issue 16, part 4):
// without OMP_WAIT_POLICY and GOMP_SPINCOUNT in the environment they run with a short
// spin (idle threads sleep soon instead of competing for the cores of a busy machine); a
// user's own setting is left alone. Read from libgomp itself: OMP_DISPLAY_ENV=verbose
// prints the settings it took when it was loaded.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "omp_defaults/spin_count.hpp"

namespace {

// stderr of `env ENV PROGRAM ARGS` without the user's OpenMP wait settings.
std::string libgomp_settings(const std::string& env, const std::string& program = DRAPE_CLI_PATH,
                             const std::string& args = "--version") {
  const auto path = std::filesystem::temp_directory_path() / ("drape_omp_env_" + std::to_string(::getpid()));
  const std::string cmd = "env -u OMP_WAIT_POLICY -u GOMP_SPINCOUNT OMP_DISPLAY_ENV=verbose " + env + " '" + program +
                          "' " + args + " >/dev/null 2>'" + path.string() + "'";
  const int status = std::system(cmd.c_str());
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << cmd;
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  std::filesystem::remove(path);
  return s.str();
}

std::string spin_count_line(const std::string& settings) {
  const auto at = settings.find("GOMP_SPINCOUNT");
  if (at == std::string::npos) return "";
  return settings.substr(at, settings.find('\n', at) - at);
}

TEST(OmpDefaults, CliSpinsBrieflyUnlessTheUserChose) {
  const std::string mine = spin_count_line(libgomp_settings(""));
  ASSERT_FALSE(mine.empty()) << "libgomp printed no GOMP_SPINCOUNT";
  EXPECT_NE(mine.find(std::string("'") + drape::kDefaultSpinCount + "'"), std::string::npos) << mine;
  EXPECT_NE(spin_count_line(libgomp_settings("GOMP_SPINCOUNT=1234")).find("'1234'"), std::string::npos);
  // OMP_WAIT_POLICY alone: libgomp's own choice for it (active spins far longer than ours).
  const std::string active = spin_count_line(libgomp_settings("OMP_WAIT_POLICY=active"));
  EXPECT_EQ(active.find(std::string("'") + drape::kDefaultSpinCount + "'"), std::string::npos) << active;
}

// This test program links libdrape and nothing of the CLI's: libdrape's own default.
TEST(OmpDefaults, ProgramsLinkingLibdrapeSpinBriefly) {
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  const std::string line = spin_count_line(libgomp_settings("", self, "--gtest_list_tests"));
  EXPECT_NE(line.find(std::string("'") + drape::kDefaultSpinCount + "'"), std::string::npos) << line;
}

}  // namespace
