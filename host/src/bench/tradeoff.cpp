#include "bench/tradeoff.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "bench/plot.hpp"
#include "bench/problems.hpp"
#include "bench/progress.hpp"
#include "bench/table.hpp"

namespace drape::bench {
namespace {

// One way of stepping: a scheme at fixed dt, or with an adaptive controller.
struct Method {
  std::string label;  // "rk4", "dopri5 (embedded)", ...
  Integrator integrator;
  bool adaptive = false;
  AdaptiveMethod controller = AdaptiveMethod::Embedded;
  std::int64_t iterations = 0;  // xpbd sweeps / vbd iterations a step; 0: the scene default (10)
};

std::vector<Method> methods() {
  std::vector<Method> m;
  for (Integrator i : {Integrator::ExplicitEuler, Integrator::SymplecticEuler, Integrator::Verlet, Integrator::Rk4,
                       Integrator::Dopri5, Integrator::CashKarp, Integrator::ImplicitEuler, Integrator::Xpbd,
                       Integrator::Vbd})
    m.push_back({to_string(i), i});
  // The position solvers' other knob: fewer or more iterations at each dt.
  m.push_back({"xpbd (40 sweeps)", Integrator::Xpbd, false, AdaptiveMethod::Embedded, 40});
  m.push_back({"vbd (3 iterations)", Integrator::Vbd, false, AdaptiveMethod::Embedded, 3});
  m.push_back({"vbd (40 iterations)", Integrator::Vbd, false, AdaptiveMethod::Embedded, 40});
  m.push_back({"dopri5 (embedded)", Integrator::Dopri5, true, AdaptiveMethod::Embedded});
  m.push_back({"cash_karp (embedded)", Integrator::CashKarp, true, AdaptiveMethod::Embedded});
  m.push_back({"rk4 (step doubling)", Integrator::Rk4, true, AdaptiveMethod::StepDoubling});
  return m;
}

struct SweepPlan {
  int levels;                      // fixed dt: coarse_steps · 2^k, k < levels
  std::vector<double> tolerances;  // adaptive
  double run_budget_s;             // a sweep stops refining after a run this long
  std::int64_t adaptive_step_cap;
};

SweepPlan plan_for(bool quick) {
  SweepPlan p;
  p.levels = quick ? 5 : 10;
  for (int e = 2; e <= (quick ? 10 : 12); e += quick ? 2 : 1) p.tolerances.push_back(std::pow(10.0, -e));
  p.run_budget_s = quick ? 0.1 : 1.5;
  p.adaptive_step_cap = quick ? 20'000 : 500'000;
  return p;
}

// Refining further only measures rounding: stop once the error is at the precision's
// floor, or has not improved by 1.5× over the best of the last two points.
class RefinementStop {
 public:
  explicit RefinementStop(Precision p) : floor_(p == Precision::Float32 ? 1e-7 : 1e-14) {}
  bool after(double error, double wall_s, double budget_s) {
    if (wall_s > budget_s) return true;
    if (!std::isfinite(error)) return false;  // unstable at this dt: a smaller one may not be
    if (error < floor_) return true;
    stalls_ = (error * 1.5 > best_) ? stalls_ + 1 : 0;
    best_ = std::min(best_, error);
    return stalls_ >= 2;
  }

 private:
  double floor_;
  double best_ = std::numeric_limits<double>::infinity();
  int stalls_ = 0;
};

const std::vector<std::string> kColumns = {
    "problem", "backend", "precision", "method", "integrator", "adaptive", "dt", "tolerance", "mean_dt", "steps",
    "rejected_steps", "force_evaluations", "cg_iterations", "wall_seconds", "error", "completed", "note"};

struct Row {  // the typed view of a table row the summary and plots read
  std::string problem, backend, precision, method;
  double dt, tolerance, wall, error;
  std::int64_t steps, evals, rejected;
  bool completed;
};

void sweep_one(const ReferenceProblem& p, const Method& m, const BackendChoice& b, Precision precision,
               const SweepPlan& plan, Progress& progress, Table& table, std::vector<Row>& rows) {
  RunOptions o;
  o.backend = b.kind;
  o.precision = precision;
  o.stop_when_unstable = false;  // a blow-up is a data point (error = inf), not an abort
  RefinementStop stop(precision);
  const int points = m.adaptive ? static_cast<int>(plan.tolerances.size()) : p.levels > 0 ? p.levels : plan.levels;
  for (int k = 0; k < points; ++k) {
    Scene s = p.build(m.integrator);
    if (m.iterations > 0) s.time.xpbd_iterations = s.time.vbd_iterations = m.iterations;
    const double coarse_dt = p.duration / static_cast<double>(p.coarse_steps);
    double dt = coarse_dt, tol = std::numeric_limits<double>::quiet_NaN();
    if (m.adaptive) {
      tol = plan.tolerances[static_cast<std::size_t>(k)];
      set_adaptive(s, p.duration, m.controller, tol, coarse_dt);
      o.steps = plan.adaptive_step_cap;
    } else {
      set_fixed_steps(s, p.duration, p.coarse_steps << k);
      dt = s.time.dt;
      o.steps.reset();
    }
    progress.step(fmt::format("{} {} {} {} {}", p.name, m.label, to_string(precision), b.name,
                              m.adaptive ? fmt::format("tol={:g}", tol) : fmt::format("dt={:.3g}", dt)));
    const RunResult r = timed_run(s, o, 0.02, 3);
    const double error = r.completed ? relative_error(p, r.final_state) : std::numeric_limits<double>::infinity();
    const double mean_dt = r.steps > 0 ? p.duration / static_cast<double>(r.steps) : 0.0;
    table.add({p.name, b.name, std::string(to_string(precision)), m.label, std::string(to_string(m.integrator)),
               std::string(m.adaptive ? to_string(m.controller) : "none"), dt, tol, mean_dt, r.steps,
               r.rejected_steps, r.force_evaluations, r.cg_iterations, r.wall_seconds, error, std::int64_t{r.completed ? 1 : 0},
               r.failure});
    rows.push_back({p.name, b.name, to_string(precision), m.label, dt, tol, r.wall_seconds, error, r.steps,
                    r.force_evaluations, r.rejected_steps, r.completed});
    if (!r.completed && m.adaptive) break;  // a tighter tolerance fails the same way
    if (stop.after(error, r.wall_seconds, plan.run_budget_s)) break;
  }
}

void plot_problem(const BenchOptions& options, const ReferenceProblem& p, const std::vector<Row>& rows,
                  const std::vector<BackendChoice>& backends) {
  const auto all = methods();
  Figure fig;
  fig.title = fmt::format("work-precision, {}: {} | {}", p.name, p.description, devices_label(backends));
  Panel by_time{"error against wall time", "wall time of the run (s)", "max position error / scale", true, true, {}};
  Panel by_evals{"error against force evaluations", "force evaluations", "max position error / scale", true, true, {}};
  for (std::size_t mi = 0; mi < all.size(); ++mi)
    for (std::size_t bi = 0; bi < backends.size(); ++bi)
      for (Precision prec : {Precision::Float64, Precision::Float32}) {
        Series t, e;
        t.title = e.title = fmt::format("{} {} {}", all[mi].label, to_string(prec), backends[bi].name);
        t.style = e.style = line_style(static_cast<int>(mi), prec == Precision::Float32, 7 - 2 * static_cast<int>(bi));
        for (const Row& r : rows)
          if (r.problem == p.name && r.method == all[mi].label && r.backend == backends[bi].name &&
              r.precision == to_string(prec) && r.completed) {
            t.points.emplace_back(r.wall, r.error);
            e.points.emplace_back(static_cast<double>(r.evals), r.error);
          }
        by_time.series.push_back(t);
        by_evals.series.push_back(e);
      }
  by_time.legend = by_evals.legend = "off";
  // One legend, on the second panel, is enough.
  by_evals.legend = "outside right top";
  fig.panels = {by_time, by_evals};
  fig.width = 800;
  if (options.plots) render_figure(options.out, "tradeoff_" + p.name, fig);
}

std::string choice_text(const Row& r) {
  const std::string step = std::isnan(r.tolerance) ? fmt::format("dt={:.3g}", r.dt) : fmt::format("tol={:.0e}", r.tolerance);
  return fmt::format("{} {} {} {}", r.method, r.precision, r.backend, step);
}

// Per problem and target error: the cheapest run (wall time) reaching it, and the
// cheapest of another method beside it, so the table says by how much the winner wins.
void print_summary(const std::vector<ReferenceProblem>& problems, const std::vector<Row>& rows) {
  fmt::print("{:<18} {:>7}  {:<44} {:>9} {:>8} {:>10}   {}\n", "problem", "target", "cheapest choice", "evals",
             "rejected", "time", "runner-up (another method)");
  for (const auto& p : problems)
    for (double target : {1e-2, 1e-4, 1e-6, 1e-8}) {
      const Row* best = nullptr;
      for (const Row& r : rows)
        if (r.problem == p.name && r.completed && r.error <= target && (!best || r.wall < best->wall)) best = &r;
      if (!best) {
        fmt::print("{:<18} {:>7.0e}  {:<44}\n", p.name, target, "(none reached it)");
        continue;
      }
      const Row* second = nullptr;
      for (const Row& r : rows)
        if (r.problem == p.name && r.completed && r.error <= target && r.method != best->method &&
            (!second || r.wall < second->wall))
          second = &r;
      const std::string runner =
          second ? fmt::format("{}: {:.3g} ms ({:.1f}x)", choice_text(*second), second->wall * 1e3, second->wall / best->wall)
                 : "-";
      fmt::print("{:<18} {:>7.0e}  {:<44} {:>9} {:>8} {:>8.3g}ms   {}\n", p.name, target, choice_text(*best),
                 best->evals, best->rejected, best->wall * 1e3, runner);
    }
}

}  // namespace

int run_tradeoff(const BenchOptions& options) {
  std::vector<std::string> skipped;
  const auto backends = usable_backends(options.backends, skipped);
  const SweepPlan plan = plan_for(options.quick);
  const auto all = methods();
  const long runs_estimate = static_cast<long>(4 * all.size() * 2 * backends.size()) * plan.levels;
  Progress progress("tradeoff", runs_estimate + 4, options.progress);
  for (const auto& s : skipped) progress.message("tradeoff: skipping " + s);
  const auto problems = reference_problems(plan.levels, progress, options.problems);

  Table table(kColumns);
  std::vector<Row> rows;
  for (const auto& p : problems)
    for (const auto& b : backends)
      for (Precision prec : {Precision::Float64, Precision::Float32})
        for (const auto& m : all) sweep_one(p, m, b, prec, plan, progress, table, rows);
  progress.finish();

  // The problems and how good their answers are, beside the rows.
  auto meta = nlohmann::ordered_json::parse(meta_json("tradeoff", options, backends));
  for (const auto& p : problems)
    meta["problems"].push_back({{"name", p.name}, {"description", p.description}, {"duration_s", p.duration},
                                {"scale_m", p.scale}, {"answer", p.answer_note},
                                {"answer_uncertainty", p.answer_uncertainty}});
  write_table(options.out, "tradeoff", table, meta.dump());
  for (const auto& p : problems) plot_problem(options, p, rows, backends);

  fmt::print("tradeoff on {}\n", devices_label(backends));
  for (const auto& p : problems) fmt::print("  {}: {}; answer: {}\n", p.name, p.description, p.answer_note);
  print_summary(problems, rows);
  fmt::print("wrote {}/tradeoff.csv, tradeoff.json{}\n", options.out.string(),
             options.plots && gnuplot_available() ? ", tradeoff_<problem>.png" : " (no gnuplot: .gp/.dat only)");
  return 0;
}

}  // namespace drape::bench
