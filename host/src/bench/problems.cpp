#include "bench/problems.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "bench/scenes.hpp"

namespace drape::bench {
namespace {

constexpr double kPi = 3.14159265358979323846;

// `copies` oscillators of one frequency at evenly spread phases (amplitude 0.1 m), so
// the error is not a lucky zero crossing and a run does enough work to time.
std::vector<Oscillator> phased_bank(double stiffness, double damping, int copies) {
  std::vector<Oscillator> bank;
  const double w = std::sqrt(stiffness);
  for (int j = 0; j < copies; ++j) {
    const double phase = 2.0 * kPi * j / copies;
    Oscillator o;
    o.stiffness = stiffness;
    o.damping = damping;
    o.displacement = 0.1 * std::cos(phase);
    o.velocity = -0.1 * w * std::sin(phase);
    bank.push_back(o);
  }
  return bank;
}

ReferenceProblem oscillator_problem(const std::string& name, double zeta) {
  const double k = 4.0 * kPi * kPi;  // 1 Hz
  const double mu = 2.0 * zeta * std::sqrt(k);
  const auto bank = phased_bank(k, mu, 32);
  ReferenceProblem p;
  p.name = name;
  p.description = zeta == 0.0 ? "32 undamped springs, 1 Hz, m = 1, amplitude 0.1 m, 2 s; closed form"
                              : fmt::format("32 damped springs, 1 Hz, damping ratio {}, m = 1, 2 s; closed form", zeta);
  p.duration = 2.0;
  p.coarse_steps = 16;
  p.scale = 0.1;
  p.build = [bank](Integrator i) { return oscillator_bank(bank, i); };
  const Scene s = oscillator_bank(bank, Integrator::Rk4);
  for (const auto& g : s.particles)
    for (const auto& x : g.positions) p.answer.push_back(x);
  const std::size_t n = bank.size();
  for (std::size_t j = 0; j < n; ++j) p.answer[n + j][0] = bank[j].rest_length + oscillator_exact(bank[j], p.duration).first;
  p.answer_note = "closed form";
  return p;
}

// The converged float64 answer of a problem without a closed form (see the header).
void compute_reference(ReferenceProblem& p, int levels, Progress& progress) {
  if (p.levels > 0) levels = p.levels;
  const std::int64_t finest = p.coarse_steps << (levels - 1);
  RunOptions o;
  o.backend = BackendKind::Cpu;
  o.precision = Precision::Float64;
  o.stop_when_unstable = false;
  auto run = [&](std::int64_t steps) {
    progress.step(fmt::format("{} reference: rk4 float64 cpu, {} steps", p.name, steps));
    Scene s = p.build(Integrator::Rk4);
    set_fixed_steps(s, p.duration, steps);
    return timed_run(s, o).final_state.positions;
  };
  const auto check = run(8 * finest);
  p.answer = run(16 * finest);
  double diff = 0.0;
  for (std::size_t i = 0; i < p.answer.size(); ++i)
    for (int k = 0; k < 3; ++k) diff = std::max(diff, std::abs(p.answer[i][k] - check[i][k]));
  p.answer_uncertainty = diff / 15.0 / p.scale;
  p.answer_note = fmt::format(
      "rk4 float64 cpu at dt = {:.3g} s ({} steps); vs dt = {:.3g} s: max difference {:.2g} (relative), "
      "so its own error is about {:.2g}",
      p.duration / static_cast<double>(16 * finest), 16 * finest, p.duration / static_cast<double>(8 * finest),
      diff / p.scale, p.answer_uncertainty);
}

// The cloth solvers' curve (issue 16 part 3): springs stiff enough that symplectic Euler
// needs about 1300 steps a second, swept from dt = 1/60 s (where the implicit solvers are
// meant to run) down to where explicit is stable and accurate. The air drag all but stops
// the swing by the end (amplitude e^-4 of the first), so the error is mostly how well a
// solver gets the cloth's sag, what a game or a garment preview needs, rather than the
// phase of a swing that first-order schemes damp away.
ReferenceProblem stiff_cloth_problem(int levels, Progress& progress) {
  ReferenceProblem p;
  p.name = "stiff_cloth";
  p.description =
      "12×12 cloth patch, 0.05 m spacing, 0.005 kg per vertex, structural + shear springs of 2000 N/m, pinned at "
      "two corners, falling from horizontal under air drag 8/s; 1 s, dt 1/60 to 1/7680 s";
  p.duration = 1.0;
  p.coarse_steps = 60;
  p.levels = 8;
  p.scale = 0.55;  // the patch's width
  p.build = [](Integrator i) {
    Scene s = cloth_patch(12, 12, 0.05, 0.005, 2000.0, i);
    s.drag = 8.0;
    return s;
  };
  compute_reference(p, levels, progress);
  return p;
}

}  // namespace

const std::vector<std::string>& reference_problem_names() {
  static const std::vector<std::string> names = {"oscillator", "damped_oscillator", "chain", "cloth", "stiff_cloth"};
  return names;
}

std::vector<ReferenceProblem> reference_problems(int levels, Progress& progress, const std::vector<std::string>& only) {
  auto wanted = [&](const char* name) { return only.empty() || std::find(only.begin(), only.end(), name) != only.end(); };
  std::vector<ReferenceProblem> problems;
  if (wanted("oscillator")) problems.push_back(oscillator_problem("oscillator", 0.0));
  if (wanted("damped_oscillator")) problems.push_back(oscillator_problem("damped_oscillator", 0.1));
  if (wanted("chain")) {
    ReferenceProblem chain;
    chain.name = "chain";
    chain.description = "16 masses of 0.05 kg on springs of 200 N/m, 1 m long, fixed top, released under gravity; 1 s";
    chain.duration = 1.0;
    chain.coarse_steps = 128;  // h ω_max ≈ 1 (ω_max ≈ 2 √(K/m) ≈ 126 rad/s)
    chain.scale = 1.0;         // the chain's length
    chain.build = [](Integrator i) { return hanging_chain(16, 0.05, 200.0, 1.0 / 16.0, i); };
    compute_reference(chain, levels, progress);
    problems.push_back(std::move(chain));
  }
  if (wanted("cloth")) {
    ReferenceProblem cloth;
    cloth.name = "cloth";
    cloth.description =
        "10×10 cloth patch, 0.1 m spacing, 0.01 kg per vertex, structural + shear springs of 20 N/m, pinned at two "
        "corners, falling from horizontal; 0.5 s";
    cloth.duration = 0.5;
    cloth.coarse_steps = 128;
    cloth.scale = 0.9;  // the patch's width
    cloth.build = [](Integrator i) { return cloth_patch(10, 10, 0.1, 0.01, 20.0, i); };
    compute_reference(cloth, levels, progress);
    problems.push_back(std::move(cloth));
  }
  if (wanted("stiff_cloth")) problems.push_back(stiff_cloth_problem(levels, progress));
  return problems;
}

double relative_error(const ReferenceProblem& p, const ParticleSnapshot& final_state) {
  double worst = 0.0;
  for (std::size_t i = 0; i < p.answer.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const double d = std::abs(final_state.positions[i][k] - p.answer[i][k]);
      if (!std::isfinite(d)) return std::numeric_limits<double>::infinity();
      worst = std::max(worst, d);
    }
  return worst / p.scale;
}

}  // namespace drape::bench
