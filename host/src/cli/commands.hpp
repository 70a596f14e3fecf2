// The CLI's subcommands. Each returns the process exit code (drape::ExitCode values).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace drape::cli {

struct RunArguments {
  std::string scene_path;  // empty: the embedded default scene
  std::string backend;     // empty: the scene's
  std::string precision;   // empty: the scene's
  std::string out_dir = "drape-out";
  std::string format = "ply";
  std::optional<std::int64_t> steps;
  bool overwrite = false;
  bool quiet = false;
  bool verbose = false;
};

int run_command(const RunArguments& args);
int validate_command(const std::string& scene_path);
int info_command(bool json);

// The default scene compiled into the binary (scenes/fountain.json).
const char* default_scene_text();

}  // namespace drape::cli
