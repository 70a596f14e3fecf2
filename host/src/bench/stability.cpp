#include "bench/stability.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "bench/plot.hpp"
#include "bench/progress.hpp"
#include "bench/scenes.hpp"
#include "bench/table.hpp"

namespace drape::bench {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A system × scheme whose limit is measured. zeta < 0: a pure damper (v' = −(µ/m) v,
// the negative real axis); zeta = 0: an undamped spring (the imaginary axis); else a
// damped spring of that damping ratio.
struct LimitCase {
  std::string system;
  Integrator integrator;
  double zeta;
  double theory;  // in h|λ| (docs/numerics.md, correction 5); NaN: none useful
};

std::vector<LimitCase> limit_cases() {
  const double nan = kNaN;
  // Explicit Euler on the damped spring: dt < µ/K (underdamped) = 2ζ/ω, and
  // 4m/(µ + √(µ² − 4Km)) (overdamped) = 2/(ζ + √(ζ² − 1)) / ω.
  const double overdamped = 2.0 / (2.0 + std::sqrt(3.0));
  return {
      {"undamped_spring", Integrator::SymplecticEuler, 0.0, 2.0},
      {"undamped_spring", Integrator::Verlet, 0.0, 2.0},
      {"undamped_spring", Integrator::Rk4, 0.0, 2.0 * std::sqrt(2.0)},
      // The 5th-order pairs grow very slowly past h ω ≈ 1 on the imaginary axis: what a
      // finite run calls stable is a matter of its length, not a limit.
      {"undamped_spring", Integrator::Dopri5, 0.0, nan},
      {"undamped_spring", Integrator::CashKarp, 0.0, nan},
      {"damper", Integrator::ExplicitEuler, -1.0, 2.0},
      {"damper", Integrator::SymplecticEuler, -1.0, 2.0},  // v is explicit Euler
      {"damper", Integrator::Verlet, -1.0, 4.0},           // v ← v (1 − hc/2)²: two half kicks
      {"damper", Integrator::Rk4, -1.0, 2.785},
      {"damper", Integrator::Dopri5, -1.0, 3.307},
      {"damper", Integrator::CashKarp, -1.0, 3.734},
      {"damped_spring_zeta0.1", Integrator::ExplicitEuler, 0.1, 0.2},
      {"damped_spring_zeta2", Integrator::ExplicitEuler, 2.0, overdamped},
  };
}

// The run holds `h_lambda.size()` independent members at dt = 1/rate, member i at
// h|λ| = h_lambda[i]: a spring of stiffness (h_lambda[i]·rate)² (m = 1) or a damper of
// rate h_lambda[i]·rate. Returns the first unstable member, or −1: one that grew over
// the run, on a dissipative system (inside the limit every mode of it decays, so any
// growth is the unstable mode, and slow growth just past the limit still counts); one
// that grew by more than 100× on an undamped spring (inside the limit the symplectic
// schemes' amplitude is bounded, but swings up to 1/√(1 − (hω/2)²)).
int first_unstable(const LimitCase& c, double rate, const std::vector<double>& h_lambda, std::int64_t steps,
                   const BackendChoice& b, Precision precision) {
  std::vector<Oscillator> members;
  for (double hl : h_lambda) {
    Oscillator o;
    const double lambda = hl * rate;
    if (c.zeta < 0.0) {
      o.stiffness = 0.0;
      o.damping = lambda;
      o.rest_length = 1000.0;  // far from the anchor: the spring direction stays fixed
      o.displacement = 0.0;
      o.velocity = 1e-3;
    } else {
      o.stiffness = lambda * lambda;
      o.damping = 2.0 * c.zeta * lambda;
      o.displacement = 1e-3;
    }
    members.push_back(o);
  }
  Scene s = oscillator_bank(members, c.integrator);
  set_fixed_steps(s, static_cast<double>(steps) / rate, steps);
  RunOptions o;
  o.backend = b.kind;
  o.precision = precision;
  o.stop_when_unstable = false;  // the unstable members are the point
  const RunResult r = timed_run(s, o);
  const double growth = c.zeta == 0.0 ? 100.0 : 1.0;
  const std::size_t n = members.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Oscillator& m = members[i];
    const double x = r.final_state.positions[n + i][0] - m.rest_length, v = r.final_state.velocities[n + i][0];
    // sqrt(2 × energy) for springs, |v| for dampers (K = 0): one measure for both.
    const double now = std::sqrt(m.stiffness * x * x + m.mass * v * v);
    const double then = std::sqrt(m.stiffness * m.displacement * m.displacement + m.mass * m.velocity * m.velocity);
    if (!(now < growth * then)) return static_cast<int>(i);
  }
  return -1;
}

std::vector<double> geometric(double lo, double hi, int count) {
  std::vector<double> v;
  for (int i = 0; i < count; ++i) v.push_back(lo * std::pow(hi / lo, double(i) / double(count - 1)));
  return v;
}

// Two sweeps: a wide bracket (×4 around theory, 0.5% apart), then 0.01% apart around
// the first unstable member. Returns the largest stable h|λ| found, or NaN.
double measure_limit(const LimitCase& c, double rate, const StabilityConfig& config, const BackendChoice& b,
                     Precision precision) {
  const double centre = std::isnan(c.theory) ? 1.0 : c.theory;
  const auto coarse = geometric(centre / 2.0, centre * 2.0, config.members);
  const int i = first_unstable(c, rate, coarse, config.steps, b, precision);
  if (i <= 0) return kNaN;  // unstable everywhere, or nowhere, in the bracket
  const auto fine = geometric(coarse[static_cast<std::size_t>(i - 1)], coarse[static_cast<std::size_t>(i)], config.members);
  const int j = first_unstable(c, rate, fine, config.steps, b, precision);
  if (j == 0) return coarse[static_cast<std::size_t>(i - 1)];
  return fine[static_cast<std::size_t>(j < 0 ? config.members - 1 : j - 1)];
}

// ---- explicit and implicit Euler: amplification per step on the undamped spring -----

struct Amplification {
  Integrator integrator;
  double h_omega, measured, theory;
};

// One step on members at hω from 0.01 to 100 (float64, cpu-exact enough: the
// amplification matrix in (ωx, v) is a scaled rotation, so one step shows it exactly).
std::vector<Amplification> measure_amplification(const BackendChoice& b) {
  std::vector<Amplification> out;
  const auto hw = geometric(1e-2, 1e2, 41);
  for (Integrator integrator : {Integrator::ExplicitEuler, Integrator::ImplicitEuler}) {
    std::vector<Oscillator> members;
    for (double h : hw) members.push_back({h * h, 0.0, 1.0, 1.0, 1e-3, 0.0});
    Scene s = oscillator_bank(members, integrator);
    s.time.cg_tolerance = 1e-12;  // the CG solve's error would otherwise show at small hω
    set_fixed_steps(s, 1.0, 1);
    RunOptions o;
    o.backend = b.kind;
    o.precision = Precision::Float64;
    o.stop_when_unstable = false;
    const RunResult r = timed_run(s, o);
    const std::size_t n = members.size();
    for (std::size_t i = 0; i < n; ++i) {
      const Oscillator& m = members[i];
      const double x = r.final_state.positions[n + i][0] - m.rest_length, v = r.final_state.velocities[n + i][0];
      const double rho = std::sqrt(m.stiffness * x * x + v * v) / std::sqrt(m.stiffness) / m.displacement;
      const double theory = integrator == Integrator::ExplicitEuler ? std::sqrt(1 + hw[i] * hw[i])
                                                                    : 1.0 / std::sqrt(1 + hw[i] * hw[i]);
      out.push_back({integrator, hw[i], rho, theory});
    }
  }
  return out;
}

void plot_limits(const BenchOptions& options, const std::vector<StabilityLimit>& limits,
                 const std::vector<BackendChoice>& backends) {
  const auto cases = limit_cases();
  Panel dt{"largest stable dt (points: measured; lines: theory)", "|lambda| = sqrt(K/m) or mu/m (1/s)",
           "largest stable dt (s)", true, true, {}, "inside right top"};
  Panel ratio{"measured / theory", "|lambda| (1/s)", "measured h|lambda| / theory", true, false, {}, "off"};
  for (std::size_t ci = 0; ci < cases.size(); ++ci) {
    const auto& c = cases[ci];
    const std::string name = fmt::format("{} {}", c.system, to_string(c.integrator));
    for (std::size_t bi = 0; bi < backends.size(); ++bi)
      for (const char* prec : {"float64", "float32"}) {
        Series m;
        m.title = fmt::format("{} {} {}", name, prec, backends[bi].name);
        m.style = line_style(static_cast<int>(ci), std::string(prec) == "float32", 7 - 2 * static_cast<int>(bi));
        m.style.replace(0, 11, "points");  // "linespoints" -> "points": measured values are points
        Series r = m;
        for (const auto& l : limits)
          if (l.system == c.system && l.integrator == c.integrator && l.backend == backends[bi].name &&
              l.precision == prec) {
            m.points.emplace_back(l.rate, l.dt_max);
            r.points.emplace_back(l.rate, l.measured / l.theory);
          }
        dt.series.push_back(m);
        ratio.series.push_back(r);
      }
    if (!std::isnan(c.theory)) {
      Series t{name + " theory", {}, line_style(static_cast<int>(ci), false)};
      t.style.replace(0, 11, "lines");
      for (double rate : {1.0, 1e4}) t.points.emplace_back(rate, c.theory / rate);
      dt.series.push_back(t);
    }
  }
  Figure fig{"stability limits of the explicit schemes | " + devices_label(backends), {dt, ratio}, 900, 700};
  if (options.plots) render_figure(options.out, "stability", fig);
}

void plot_amplification(const BenchOptions& options, const std::vector<Amplification>& amp, const BackendChoice& b) {
  Panel rho{"amplification per step on an undamped spring", "h omega", "|amplification| per step", true, true, {},
            "inside left top"};
  Panel zeta{"numerical damping of implicit Euler", "h omega", "equivalent damping ratio -ln|A| / (h omega)", true,
             true, {}, "inside left top"};
  int colour = 0;
  for (Integrator integrator : {Integrator::ExplicitEuler, Integrator::ImplicitEuler}) {
    Series measured{std::string(to_string(integrator)) + " measured", {}, line_style(colour, false)};
    Series theory{std::string(to_string(integrator)) + (integrator == Integrator::ExplicitEuler ? " theory sqrt(1+(h omega)^2)"
                                                                                                : " theory 1/sqrt(1+(h omega)^2)"),
                  {}, line_style(colour, true)};
    measured.style.replace(0, 11, "points");
    theory.style.replace(0, 11, "lines");
    Series z{"implicit_euler measured", {}, measured.style};
    Series zt{"implicit_euler theory", {}, theory.style};
    for (const auto& a : amp)
      if (a.integrator == integrator) {
        measured.points.emplace_back(a.h_omega, a.measured);
        theory.points.emplace_back(a.h_omega, a.theory);
        if (integrator == Integrator::ImplicitEuler) {
          z.points.emplace_back(a.h_omega, -std::log(a.measured) / a.h_omega);
          zt.points.emplace_back(a.h_omega, -std::log(a.theory) / a.h_omega);
        }
      }
    rho.series.push_back(measured);
    rho.series.push_back(theory);
    if (integrator == Integrator::ImplicitEuler) zeta.series = {z, zt};
    ++colour;
  }
  Figure fig{"explicit vs implicit Euler, float64 | " + device_label(b), {rho, zeta}, 800, 600};
  if (options.plots) render_figure(options.out, "amplification", fig);
}

}  // namespace

StabilityConfig stability_config(bool quick) {
  StabilityConfig c;
  if (quick) {
    c.rates = {1.0, 1e2, 1e4};  // K = 1, 1e4, 1e8 N/m
    c.steps = 1500;
    c.members = 200;
  } else {
    for (int e = 0; e <= 8; ++e) c.rates.push_back(std::pow(10.0, 0.5 * e));  // K = 1 .. 1e8
    c.steps = 3000;
    c.members = 300;
  }
  return c;
}

std::vector<StabilityLimit> measure_stability_limits(const StabilityConfig& config,
                                                     const std::vector<BackendChoice>& backends, bool progress_on) {
  const auto cases = limit_cases();
  std::vector<Precision> precisions = {Precision::Float64};
  if (config.float32) precisions.push_back(Precision::Float32);
  Progress progress("stability", static_cast<long>(backends.size() * precisions.size() * cases.size() * config.rates.size()),
                    progress_on);
  std::vector<StabilityLimit> out;
  for (const auto& b : backends)
    for (Precision p : precisions)
      for (const auto& c : cases)
        for (double rate : config.rates) {
          progress.step(fmt::format("{} {} {} {} |lambda|={:g}", c.system, to_string(c.integrator), to_string(p), b.name, rate));
          StabilityLimit l;
          l.system = c.system;
          l.integrator = c.integrator;
          l.backend = b.name;
          l.precision = to_string(p);
          l.rate = rate;
          l.stiffness = c.zeta < 0.0 ? 0.0 : rate * rate;
          l.theory = c.theory;
          l.measured = measure_limit(c, rate, config, b, p);
          l.dt_max = l.measured / rate;
          out.push_back(l);
        }
  return out;
}

int run_stability(const BenchOptions& options) { return run_stability(options, stability_config(options.quick)); }

int run_stability(const BenchOptions& options, const StabilityConfig& config) {
  std::vector<std::string> skipped;
  const auto backends = usable_backends(options.backends, skipped);
  for (const auto& s : skipped) fmt::print(stderr, "stability: skipping {}\n", s);
  const auto limits = measure_stability_limits(config, backends, options.progress);

  Table table({"system", "integrator", "backend", "precision", "rate_per_s", "stiffness", "dt_max", "h_lambda_max",
               "theory_h_lambda", "measured_over_theory"});
  for (const auto& l : limits)
    table.add({l.system, std::string(to_string(l.integrator)), l.backend, l.precision, l.rate, l.stiffness, l.dt_max,
               l.measured, l.theory, l.measured / l.theory});
  write_table(options.out, "stability", table, meta_json("stability", options, backends));
  plot_limits(options, limits, backends);

  Table amp_table({"integrator", "backend", "h_omega", "amplification", "theory", "equivalent_damping_ratio"});
  for (const auto& b : backends) {
    const auto amp = measure_amplification(b);
    for (const auto& a : amp)
      amp_table.add({std::string(to_string(a.integrator)), b.name, a.h_omega, a.measured, a.theory,
                     -std::log(a.measured) / a.h_omega});
    if (&b == &backends.front()) plot_amplification(options, amp, b);
  }
  write_table(options.out, "amplification", amp_table, meta_json("amplification", options, backends));

  // The table: the spread over |λ| of the measured limit, against theory.
  fmt::print("stability limits in h|lambda| over |lambda| = {:g} .. {:g} 1/s, on {}\n", config.rates.front(),
             config.rates.back(), devices_label(backends));
  fmt::print("{:<22} {:<17} {:<8} {:<7} {:>9} {:>9} {:>9}\n", "system", "integrator", "precision", "backend", "min",
             "max", "theory");
  for (std::size_t i = 0; i < limits.size();) {
    std::size_t j = i;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    while (j < limits.size() && limits[j].system == limits[i].system && limits[j].integrator == limits[i].integrator &&
           limits[j].precision == limits[i].precision && limits[j].backend == limits[i].backend) {
      lo = std::min(lo, limits[j].measured);
      hi = std::max(hi, limits[j].measured);
      ++j;
    }
    fmt::print("{:<22} {:<17} {:<8} {:<7} {:>9.4f} {:>9.4f} {:>9}\n", limits[i].system, to_string(limits[i].integrator),
               limits[i].precision, limits[i].backend, lo, hi,
               std::isnan(limits[i].theory) ? std::string("none") : fmt::format("{:.4f}", limits[i].theory));
    i = j;
  }
  fmt::print("explicit Euler on an undamped spring grows at every dt (|A| = sqrt(1+(h omega)^2)); implicit Euler "
             "decays (1/sqrt(1+(h omega)^2)): amplification.csv\n");
  fmt::print("wrote {}/stability.csv, stability.json, amplification.csv{}\n", options.out.string(),
             options.plots && gnuplot_available() ? ", stability.png, amplification.png" : "");
  return 0;
}

}  // namespace drape::bench
