// Adaptive Dormand–Prince 5(4) in drape beside Boost.Odeint's controlled
// runge_kutta_dopri5 on one system: an undamped spring of rest length 3 from a pinned
// particle, omega = 2 pi, amplitude 1, float64, 10 s, first step 0.01 s, max_dt 1.
// Both use a max-norm error test of absolute and relative tolerance `tol`; the error is
// hypot(x - x_exact, v - v_exact) at t = 10. Odeint is a comparison here, never a
// dependency of drape.
//
//   drape_odeint_compare [cpu|opencl|cuda] [dopri5|cash_karp]
#include <array>
#include <cmath>
#include <cstdio>
#include <string>

#include <boost/numeric/odeint.hpp>

#include "drape/scene.hpp"
#include "drape/simulation.hpp"

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kOmega = 2.0 * kPi, kRest = 3.0, kAmplitude = 1.0, kDuration = 10.0, kFirstDt = 0.01;

struct Outcome {
  double error = 0.0;
  long evaluations = 0, steps = 0, rejected = 0;
};

double error_at_end(double x, double v) {
  const double xe = kRest + kAmplitude * std::cos(kOmega * kDuration);
  const double ve = -kAmplitude * kOmega * std::sin(kOmega * kDuration);
  return std::hypot(x - xe, v - ve);
}

Outcome run_drape(double tol, drape::BackendKind backend, drape::Integrator integrator) {
  drape::Scene s;
  s.name = "oscillator";
  s.gravity = {0, 0, 0};
  s.time.dt = kFirstDt;
  s.time.duration = kDuration;
  s.time.integrator = integrator;
  s.time.output_every = 1 << 30;
  s.time.adaptive.enabled = true;
  s.time.adaptive.method = drape::AdaptiveMethod::Embedded;
  s.time.adaptive.tolerance = tol;
  s.time.adaptive.min_dt = 1e-12;
  s.time.adaptive.max_dt = 1.0;
  drape::ParticleGroup anchor, end;
  anchor.mass = 1.0;
  anchor.pinned = true;
  anchor.positions = {{0, 0, 0}};
  end.mass = 1.0;
  end.positions = {{kRest + kAmplitude, 0, 0}};
  s.particles = {anchor, end};
  s.springs.push_back({0, 1, kOmega * kOmega, 0.0, kRest});
  drape::RunOptions o;
  o.backend = backend;
  o.precision = drape::Precision::Float64;
  drape::Simulation sim(s, o);
  while (!sim.done()) sim.advance();
  const auto p = sim.particles();
  const auto st = sim.stats();
  Outcome r;
  r.error = error_at_end(p.positions[1][0], p.velocities[1][0]);
  r.evaluations = st.force_evaluations;
  r.steps = st.step;
  r.rejected = st.rejected_steps;
  return r;
}

using State = std::array<double, 2>;

Outcome run_odeint(double tol) {
  namespace odeint = boost::numeric::odeint;
  Outcome r;
  auto system = [&r](const State& u, State& dudt, double) {
    ++r.evaluations;
    dudt[0] = u[1];
    dudt[1] = -kOmega * kOmega * (u[0] - kRest);
  };
  auto stepper = odeint::make_controlled(tol, tol, odeint::runge_kutta_dopri5<State>());
  State u{kRest + kAmplitude, 0.0};
  double t = 0.0, dt = kFirstDt;
  // integrate_adaptive's loop, with the rejections counted.
  while (t < kDuration) {
    if (t + dt > kDuration) dt = kDuration - t;
    if (stepper.try_step(system, u, t, dt) == odeint::success)
      ++r.steps;
    else
      ++r.rejected;
  }
  r.error = error_at_end(u[0], u[1]);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string b = argc > 1 ? argv[1] : "cpu";
  const std::string i = argc > 2 ? argv[2] : "dopri5";
  const drape::BackendKind backend =
      b == "opencl" ? drape::BackendKind::OpenCL : b == "cuda" ? drape::BackendKind::Cuda : drape::BackendKind::Cpu;
  const drape::Integrator integrator = i == "cash_karp" ? drape::Integrator::CashKarp : drape::Integrator::Dopri5;
  std::printf("%-9s | %-9s %-7s %-6s %-9s | %-9s %-7s %-6s %-9s\n", "tolerance", "drape err", "evals", "steps",
              "rejected", "odeint", "evals", "steps", "rejected");
  for (int e = 4; e <= 11; ++e) {
    const double tol = std::pow(10.0, -e);
    const Outcome d = run_drape(tol, backend, integrator), o = run_odeint(tol);
    std::printf("%-9.0e | %-9.2g %-7ld %-6ld %-4ld %3.0f%% | %-9.2g %-7ld %-6ld %-4ld %3.0f%%\n", tol, d.error,
                d.evaluations, d.steps, d.rejected, 100.0 * d.rejected / double(d.steps + d.rejected), o.error,
                o.evaluations, o.steps, o.rejected, 100.0 * o.rejected / double(o.steps + o.rejected));
  }
  return 0;
}
