// The CLI's subcommands. Each file defines `add_<name>_command(app)`, which declares its
// options on `app` and returns the action to run when it was chosen; the action returns
// the process exit code (drape::ExitCode values).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <memory>

namespace drape::cli {

struct Subcommand {
  CLI::App* command = nullptr;
  std::function<int()> action;
  bool parsed() const { return command && command->parsed(); }
};

Subcommand add_run_command(CLI::App& app);
Subcommand add_validate_command(CLI::App& app);
Subcommand add_info_command(CLI::App& app);
Subcommand add_bench_command(CLI::App& app);

// The default scene compiled into the binary (scenes/fountain.json).
const char* default_scene_text();

}  // namespace drape::cli
