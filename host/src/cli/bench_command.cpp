// `drape bench tradeoff|stability|scaling|all`: the measurements of host/src/bench/ on
// this machine, written to --out (default ./drape-bench). No timing is ever a pass/fail
// condition: the exit code is 0 unless something could not run or be written.
#include <fmt/format.h>

#include <filesystem>
#include <string>
#include <vector>

#include "bench/plot.hpp"
#include "bench/problems.hpp"
#include "bench/scaling.hpp"
#include "bench/stability.hpp"
#include "bench/tradeoff.hpp"
#include "cli/commands.hpp"
#include "cli/load_warning.hpp"
#include "drape/error.hpp"

namespace drape::cli {
namespace {

struct BenchArguments {
  std::string what;
  bool quick = false;
  bool no_plots = false;
  std::string out = "drape-bench";
  std::vector<std::string> backends;
  std::vector<std::string> problems;
};

int bench_command(const BenchArguments& args) {
  bench::BenchOptions o;
  o.quick = args.quick;
  o.out = args.out;
  o.plots = !args.no_plots;
  o.problems = args.problems;
  for (const auto& b : args.backends)
    o.backends.push_back(b == "opencl" ? BackendKind::OpenCL : b == "cuda" ? BackendKind::Cuda : BackendKind::Cpu);
  try {
    std::filesystem::create_directories(o.out);
    if (const auto warning = load_warning_now()) fmt::print(stderr, "{}\n", *warning);
    if (o.plots && !bench::gnuplot_available())
      fmt::print(stderr, "drape bench: gnuplot not found (apt-get install gnuplot-nox): writing .dat/.gp, no PNG\n");
    int rc = 0;
    if (args.what == "tradeoff" || args.what == "all") rc |= bench::run_tradeoff(o);
    if (args.what == "stability" || args.what == "all") rc |= bench::run_stability(o);
    if (args.what == "scaling" || args.what == "all") rc |= bench::run_scaling(o);
    return rc;
  } catch (const Error& e) {
    fmt::print(stderr, "drape bench: {}\n", e.what());
    return static_cast<int>(e.code());
  } catch (const std::exception& e) {
    fmt::print(stderr, "drape bench: {}\n", e.what());
    return static_cast<int>(ExitCode::Failure);
  }
}

}  // namespace

Subcommand add_bench_command(CLI::App& app) {
  auto args = std::make_shared<BenchArguments>();
  auto* cmd = app.add_subcommand("bench", "Measure speed against accuracy, stability limits and scaling on this machine");
  cmd->add_option("what", args->what, "tradeoff | stability | scaling | all")
      ->required()
      ->check(CLI::IsMember({"tradeoff", "stability", "scaling", "all"}));
  cmd->add_flag("--quick", args->quick, "About a minute in all: fewer sizes, steps and tolerances");
  cmd->add_option("--out", args->out, "Folder for the CSV, JSON and PNG files (created if missing)")
      ->capture_default_str();
  cmd->add_option("--backend", args->backends, "Backend to measure (repeatable); default: every one usable here")
      ->check(CLI::IsMember({"cpu", "opencl", "cuda"}));
  cmd->add_option("--problem", args->problems, "tradeoff: problem to sweep (repeatable); default: all")
      ->check(CLI::IsMember(bench::reference_problem_names()));
  cmd->add_flag("--no-plots", args->no_plots, "Write the plot data and scripts but do not run gnuplot");
  return {cmd, [args] { return bench_command(*args); }};
}

}  // namespace drape::cli
