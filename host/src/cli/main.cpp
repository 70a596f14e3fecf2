// drape's command line: run, validate, info (CLI11).
#include <CLI/CLI.hpp>
#include <cstdio>

#include "cli/commands.hpp"
#include "drape/error.hpp"

int main(int argc, char** argv) {
  using namespace drape::cli;
  CLI::App app{"drape: particle and cloth simulator (cpu, opencl, cuda backends)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "drape 0.1.0");

  RunArguments run;
  auto* run_cmd = app.add_subcommand("run", "Run a scene (the embedded default scene when SCENE is omitted)");
  run_cmd->add_option("SCENE", run.scene_path, "Scene file (JSON)");
  run_cmd->add_option("--backend", run.backend, "Backend: auto, cpu, opencl, cuda (default: the scene's)")
      ->check(CLI::IsMember({"auto", "cpu", "opencl", "cuda"}));
  run_cmd->add_option("--precision", run.precision, "float32 or float64 (default: the scene's)")
      ->check(CLI::IsMember({"float32", "float64"}));
  run_cmd->add_option("--out", run.out_dir, "Output folder")->capture_default_str();
  run_cmd->add_option("--format", run.format, "Frame format: ply, vtk, csv, none")
      ->check(CLI::IsMember({"ply", "vtk", "csv", "none"}))
      ->capture_default_str();
  run_cmd->add_option("--steps", run.steps, "Number of steps (overrides the scene's steps/duration)")
      ->check(CLI::PositiveNumber);
  run_cmd->add_flag("--overwrite", run.overwrite, "Replace drape output already in the output folder");
  auto* quiet = run_cmd->add_flag("--quiet", run.quiet, "Print only errors");
  run_cmd->add_flag("--verbose", run.verbose, "Print the backend, device and stage list")->excludes(quiet);

  std::string validate_path;
  auto* validate_cmd = app.add_subcommand("validate", "Check a scene file and report what it holds");
  validate_cmd->add_option("SCENE", validate_path, "Scene file (JSON)")->required();

  bool info_json = false;
  auto* info_cmd = app.add_subcommand("info", "List the backends and devices found, and why one is missing");
  info_cmd->add_flag("--json", info_json, "Print {\"backends\": [...]} as JSON");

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
  if (*run_cmd) return run_command(run);
  if (*validate_cmd) return validate_command(validate_path);
  if (*info_cmd) return info_command(info_json);
  return static_cast<int>(drape::ExitCode::BadInput);
}
