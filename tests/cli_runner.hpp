#pragma once
// Runs the drape CLI (DRAPE_CLI_PATH, set by tests/CMakeLists.txt) with `args` through the
// shell, its stdout and stderr captured in files under `dir`.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace drape::testing {

struct CliOutcome {
  int code = -1;  // the exit code; -1 when it did not exit normally
  std::string out, err;
};

inline CliOutcome run_cli(const std::filesystem::path& dir, const std::string& args) {
  const std::filesystem::path out = dir / "stdout", err = dir / "stderr";
  const std::string cmd = std::string(DRAPE_CLI_PATH) + " " + args + " >'" + out.string() + "' 2>'" + err.string() + "'";
  const int status = std::system(cmd.c_str());
  const auto slurp = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
}

}  // namespace drape::testing
