#include "bench/scaling.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <map>

#include "bench/plot.hpp"
#include "bench/progress.hpp"
#include "bench/scenes.hpp"
#include "bench/table.hpp"
#include "bench/traffic.hpp"

namespace drape::bench {
namespace {

using Clock = std::chrono::steady_clock;

struct ScalingCase {
  std::string scene;  // particles | springs
  double dt;
  Scene (*build)(std::int64_t, Integrator);
};

const std::vector<ScalingCase>& scaling_cases() {
  static const std::vector<ScalingCase> cases = {{"particles", 1e-3, particle_lattice}, {"springs", 1e-4, spring_network}};
  return cases;
}

struct Point {
  std::string scene, backend, precision;
  std::int64_t particles = 0, springs = 0, steps = 0;
  double setup_s = 0, step_s = 0, particle_steps_per_s = 0;
  std::map<std::string, double> stage_s;  // per step
  double bytes_per_particle = 0, effective_bw = 0, copy_bw = 0;
};

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

Point measure(const ScalingCase& c, std::int64_t size, const BackendChoice& b, Precision precision,
              const ScalingConfig& config) {
  Point p;
  p.scene = c.scene;
  p.backend = b.name;
  p.precision = to_string(precision);
  const auto setup_start = Clock::now();
  Scene s = c.build(size, Integrator::SymplecticEuler);
  s.time.dt = c.dt;
  s.time.steps = 1'000'000'000;  // never done: the loop below decides
  s.time.output_every = 1'000'000'000;
  RunOptions o;
  o.backend = b.kind;
  o.precision = precision;
  Simulation sim(s, o);
  for (int warm = 0; warm < 2; ++warm) sim.advance();  // first-launch costs (JIT, page faults)
  sim.stats();                                          // restarts the stage timers
  p.setup_s = seconds_since(setup_start);
  const auto start = Clock::now();
  double elapsed = 0.0;
  while (p.steps < config.max_steps && (p.steps < 3 || elapsed < config.seconds_per_point)) {
    sim.advance();
    ++p.steps;
    elapsed = seconds_since(start);
  }
  const SimulationStats st = sim.stats();
  p.particles = st.particles;
  p.springs = static_cast<std::int64_t>(s.springs.size());
  p.step_s = elapsed / static_cast<double>(p.steps);
  p.particle_steps_per_s = static_cast<double>(p.particles) / p.step_s;
  for (const auto& [name, seconds] : st.stage_seconds) p.stage_s[name] = seconds / static_cast<double>(p.steps);
  StepTraffic t;
  t.links_per_particle = 2.0 * static_cast<double>(p.springs) / static_cast<double>(p.particles);
  t.colliders = !s.planes.empty();
  p.bytes_per_particle = symplectic_step_bytes_per_particle(t, precision);
  p.effective_bw = p.bytes_per_particle * p.particle_steps_per_s;
  return p;
}

void plot_scaling(const BenchOptions& options, const std::vector<Point>& points, const std::vector<BackendChoice>& backends) {
  Panel time{"whole step time (symplectic Euler)", "particles", "seconds per step", true, true, {}, "inside left top"};
  Panel rate{"throughput", "particles", "particle-steps per second", true, true, {}, "inside left bottom"};
  int colour = 0;
  for (const auto& c : scaling_cases())
    for (std::size_t bi = 0; bi < backends.size(); ++bi, ++colour)
      for (const char* prec : {"float64", "float32"}) {
        Series t;
        t.title = fmt::format("{} {} {}", c.scene, backends[bi].name, prec);
        t.style = line_style(colour, std::string(prec) == "float32");
        Series r = t;
        for (const auto& p : points)
          if (p.scene == c.scene && p.backend == backends[bi].name && p.precision == prec) {
            t.points.emplace_back(static_cast<double>(p.particles), p.step_s);
            r.points.emplace_back(static_cast<double>(p.particles), p.particle_steps_per_s);
          }
        time.series.push_back(t);
        rate.series.push_back(r);
      }
  Figure fig{"scaling | " + devices_label(backends), {time, rate}, 800, 600};
  if (options.plots) render_figure(options.out, "scaling", fig);
}

}  // namespace

ScalingConfig scaling_config(bool quick) {
  ScalingConfig c;
  if (quick) {
    c.sizes = {1'000, 10'000, 100'000};
    c.seconds_per_point = 0.15;
    c.max_steps = 500;
  } else {
    c.sizes = {1'000, 3'000, 10'000, 30'000, 100'000, 300'000, 1'000'000};
    c.seconds_per_point = 1.0;
    c.max_steps = 5000;
  }
  return c;
}

int run_scaling(const BenchOptions& options) { return run_scaling(options, scaling_config(options.quick)); }

int run_scaling(const BenchOptions& options, const ScalingConfig& config) {
  std::vector<std::string> skipped;
  const auto backends = usable_backends(options.backends, skipped);
  for (const auto& s : skipped) fmt::print(stderr, "scaling: skipping {}\n", s);
  const std::vector<Precision> precisions = {Precision::Float64, Precision::Float32};
  Progress progress("scaling", static_cast<long>(backends.size() * precisions.size() * (scaling_cases().size() * config.sizes.size() + 1)),
                    options.progress);
  std::vector<Point> points;
  for (const auto& b : backends)
    for (Precision prec : precisions) {
      progress.step(fmt::format("copy bandwidth {} {}", b.name, to_string(prec)));
      const double copy_bw = copy_bandwidth(b.kind, prec, config.copy_entries);
      for (const auto& c : scaling_cases())
        for (std::int64_t size : config.sizes) {
          progress.step(fmt::format("{} {} {} {} particles", c.scene, b.name, to_string(prec), size));
          Point p = measure(c, size, b, prec, config);
          p.copy_bw = copy_bw;
          points.push_back(std::move(p));
        }
    }
  progress.finish();

  Table table({"scene", "backend", "precision", "particles", "springs", "steps", "step_seconds",
               "particle_steps_per_second", "integrate_seconds", "collide_seconds", "check_seconds",
               "bytes_per_particle_step", "effective_GBps", "copy_GBps", "fraction_of_copy_bandwidth", "setup_seconds"});
  auto stage = [](const Point& p, const char* name) {
    const auto it = p.stage_s.find(name);
    return it == p.stage_s.end() ? 0.0 : it->second;
  };
  for (const auto& p : points)
    table.add({p.scene, p.backend, p.precision, p.particles, p.springs, p.steps, p.step_s, p.particle_steps_per_s,
               stage(p, "integrate"), stage(p, "collide"), stage(p, "check"), p.bytes_per_particle,
               p.effective_bw * 1e-9, p.copy_bw * 1e-9, p.effective_bw / p.copy_bw, p.setup_s});
  write_table(options.out, "scaling", table, meta_json("scaling", options, backends));
  plot_scaling(options, points, backends);

  fmt::print("scaling (symplectic Euler) on {}\n", devices_label(backends));
  fmt::print("{:<9} {:<7} {:<7} {:>9} {:>11} {:>12} {:>28} {:>8} {:>8} {:>7}\n", "scene", "backend", "prec", "particles",
             "step (ms)", "part-steps/s", "integrate/collide/check (%)", "B/part", "GB/s", "of copy");
  for (const auto& p : points) {
    const double i = stage(p, "integrate"), co = stage(p, "collide"), ch = stage(p, "check");
    fmt::print("{:<9} {:<7} {:<7} {:>9} {:>11.4g} {:>12.3g} {:>28} {:>8.0f} {:>8.3g} {:>6.0f}%\n", p.scene, p.backend,
               p.precision, p.particles, p.step_s * 1e3, p.particle_steps_per_s,
               fmt::format("{:.0f}/{:.0f}/{:.0f}", 100 * i / p.step_s, 100 * co / p.step_s, 100 * ch / p.step_s),
               p.bytes_per_particle, p.effective_bw * 1e-9, 100 * p.effective_bw / p.copy_bw);
  }
  fmt::print("copy bandwidth: Backend::copy of {} entries (bytes read + written); small sizes run from cache, so can pass 100%\n", config.copy_entries);
  fmt::print("wrote {}/scaling.csv, scaling.json{}\n", options.out.string(),
             options.plots && gnuplot_available() ? ", scaling.png" : "");
  return 0;
}

}  // namespace drape::bench
