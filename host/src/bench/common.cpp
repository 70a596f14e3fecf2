#include "bench/common.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>

#include "backends/registry.hpp"

namespace drape::bench {
namespace {

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(line.find_first_not_of(" \t", colon + 1));
    }
  return {};
}

// First line of a shell command's output, or empty.
std::string first_line_of(const char* command) {
  std::FILE* pipe = popen(command, "r");
  if (!pipe) return {};
  std::array<char, 256> buf{};
  std::string out;
  if (std::fgets(buf.data(), static_cast<int>(buf.size()), pipe)) out = buf.data();
  pclose(pipe);
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

}  // namespace

std::vector<BackendChoice> usable_backends(const std::vector<BackendKind>& requested,
                                           std::vector<std::string>& skipped) {
  std::vector<BackendChoice> out;
  for (const auto& a : probe_backends()) {
    BackendKind kind = BackendKind::Cpu;
    if (a.name == "opencl") kind = BackendKind::OpenCL;
    if (a.name == "cuda") kind = BackendKind::Cuda;
    const bool wanted = requested.empty() || std::find(requested.begin(), requested.end(), kind) != requested.end();
    if (!wanted) continue;
    if (!a.available) {
      skipped.push_back(a.name + ": " + a.reason);
      continue;
    }
    // The device as the backend itself names it (what a Simulation would report).
    Scene probe;
    probe.time.dt = 1.0;
    probe.time.steps = 1;
    probe.particles.push_back({{{0, 0, 0}}, {}, 1.0, 0.0, false});
    RunOptions o;
    o.backend = kind;
    std::string device;
    try {
      device = Simulation(probe, o).device();
    } catch (const std::exception& e) {
      skipped.push_back(a.name + ": " + e.what());
      continue;
    }
    if (kind == BackendKind::Cpu) {
      const std::string model = cpu_model();
      if (!model.empty()) device += ", " + model;
    }
    out.push_back({kind, a.name, device});
  }
  return out;
}

std::string device_label(const BackendChoice& b) { return b.name + ": " + b.device; }

std::string devices_label(const std::vector<BackendChoice>& backends) {
  std::string s;
  for (const auto& b : backends) s += (s.empty() ? "" : "; ") + device_label(b);
  return s;
}

std::string meta_json(const std::string& benchmark, const BenchOptions& options,
                      const std::vector<BackendChoice>& backends) {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", &utc);
  nlohmann::ordered_json m;
  m["benchmark"] = benchmark;
  m["date"] = date;
  const std::string commit = first_line_of("git rev-parse --short HEAD 2>/dev/null");
  m["commit"] = commit.empty() ? "unknown" : commit;
  m["quick"] = options.quick;
  // Timings on a shared machine mean little without its load beside them.
  m["load_average"] = first_line_of("cut -d' ' -f1-3 /proc/loadavg 2>/dev/null");
  const char* omp = std::getenv("OMP_NUM_THREADS");
  m["OMP_NUM_THREADS"] = omp ? omp : "";
  m["devices"] = nlohmann::ordered_json::object();
  for (const auto& b : backends) m["devices"][b.name] = b.device;
  return m.dump();
}

RunResult timed_run(const Scene& scene, const RunOptions& options, double min_seconds, int max_repeats) {
  RunResult best;
  double total = 0.0;
  for (int repeat = 0; repeat < std::max(1, max_repeats); ++repeat) {
    RunResult r;
    Simulation sim(scene, options);
    const auto start = std::chrono::steady_clock::now();
    try {
      while (!sim.done()) sim.advance();
      r.completed = true;
    } catch (const UnstableError& e) {
      r.failure = e.what();
    }
    r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    // An adaptive run capped by options.steps stops short of its end time.
    if (r.completed && scene.time.duration && sim.time() < *scene.time.duration * (1.0 - 1e-12)) {
      r.completed = false;
      r.failure = fmt::format("step cap {} reached at t = {:g} s", sim.step_index(), sim.time());
    }
    const SimulationStats st = sim.stats();
    r.steps = st.step;
    r.force_evaluations = st.force_evaluations;
    r.rejected_steps = st.rejected_steps;
    r.cg_iterations = st.cg_iterations;
    r.final_state = sim.particles();
    total += r.wall_seconds;
    if (repeat == 0 || r.wall_seconds < best.wall_seconds) best = std::move(r);
    if (total >= min_seconds || !best.completed) break;
  }
  return best;
}

void set_fixed_steps(Scene& scene, double duration, std::int64_t steps) {
  scene.time.adaptive.enabled = false;
  scene.time.dt = duration / static_cast<double>(steps);
  scene.time.steps = steps;
  scene.time.duration.reset();
  scene.time.frame_dt.reset();
  scene.time.output_every = steps;
}

void set_adaptive(Scene& scene, double duration, AdaptiveMethod method, double tolerance, double first_dt) {
  scene.time.adaptive.enabled = true;
  scene.time.adaptive.method = method;
  scene.time.adaptive.tolerance = tolerance;
  scene.time.adaptive.min_dt = duration * 1e-12;
  scene.time.dt = first_dt;
  scene.time.steps.reset();
  scene.time.duration = duration;
  scene.time.frame_dt.reset();
  scene.time.output_every = 1 << 30;
}

}  // namespace drape::bench
