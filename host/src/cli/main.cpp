// drape's command line (CLI11). Each subcommand lives in its own file and registers
// itself here through a `Subcommand` (cli/commands.hpp).
#include <CLI/CLI.hpp>

#include "cli/commands.hpp"
#include "drape/error.hpp"

int main(int argc, char** argv) {
  using namespace drape::cli;
  CLI::App app{"drape: particle and cloth simulator (cpu, opencl, cuda backends)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "drape 0.1.0");

  const std::vector<Subcommand> subcommands = {add_run_command(app), add_validate_command(app),
                                               add_info_command(app), add_bench_command(app)};
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return static_cast<int>(drape::ExitCode::BadInput);
  }
  for (const auto& s : subcommands)
    if (s.parsed()) return s.action();
  return static_cast<int>(drape::ExitCode::BadInput);
}
