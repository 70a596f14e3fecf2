#include "integrators/stepper.hpp"

#include <cmath>
#include <stdexcept>

#include "integrators/conjugate_gradient.hpp"

namespace drape {

Stepper::Stepper(Backend& backend, const StepperOptions& options) : backend_(backend), options_(options) {
  int stage_count = 1;
  switch (options.integrator) {
    case Integrator::Rk4: stage_count = rk4_tableau().stages; break;
    case Integrator::Dopri5: stage_count = dopri5_tableau().stages; break;
    case Integrator::CashKarp: stage_count = cash_karp_tableau().stages; break;
    case Integrator::Verlet: stage_count = 2; break;
    default: break;
  }
  for (int i = 0; i < stage_count; ++i) stages_.push_back(backend_.allocate(options.size));
  scratch_ = backend_.allocate(options.size);
  cached_derivative_ = backend_.allocate(options.size);
  if (options.integrator == Integrator::ImplicitEuler)
    for (int i = 0; i < kConjugateGradientVectors; ++i) cg_.push_back(backend_.allocate(options.size / 2));
  if (options.integrator == Integrator::Xpbd) {
    xpbd_lambda_ = backend_.allocate(options.spring_links);
    if (options.xpbd_substeps > 1) xpbd_start_ = backend_.allocate(options.size);
  }
  if (options.integrator == Integrator::Vbd) vbd_target_ = backend_.allocate(options.size);
}

int Stepper::order() const {
  switch (options_.integrator) {
    case Integrator::ExplicitEuler:
    case Integrator::SymplecticEuler:
    case Integrator::ImplicitEuler:
    case Integrator::Xpbd:
    case Integrator::Vbd: return 1;
    case Integrator::Verlet: return 2;
    case Integrator::Rk4: return 4;
    case Integrator::Dopri5:
    case Integrator::CashKarp: return 5;
  }
  return 1;
}

bool Stepper::has_embedded_error() const {
  return options_.integrator == Integrator::Dopri5 || options_.integrator == Integrator::CashKarp;
}

int Stepper::error_order() const { return has_embedded_error() ? 4 : order(); }

void Stepper::accept() {
  start_stage_of_ = nullptr;
  // Copied only now: until the step is accepted the cache still holds F(u0), which a
  // retry of a rejected step (or step doubling's half step) starts from.
  if (pending_cache_) backend_.copy(*cached_derivative_, *stages_[pending_stage_]);
  cache_valid_ = pending_cache_;
  pending_cache_ = false;
}

void Stepper::derivative_at_start(const DeviceVector& u0, DeviceVector& k, StepCounters& c) {
  if (start_stage_of_ == &u0 && &k == stages_[0].get()) return;  // k already holds F(u0)
  if (cache_valid_) {
    backend_.copy(k, *cached_derivative_);
  } else {
    backend_.derivative(u0, k);
    ++c.force_evaluations;
  }
  start_stage_of_ = &k == stages_[0].get() ? &u0 : nullptr;
}

void Stepper::step(const DeviceVector& u0, DeviceVector& u1, double h, StepCounters& counters,
                   DeviceVector* error) {
  if (error && !has_embedded_error()) throw std::logic_error("Stepper::step: no embedded error for this scheme");
  pending_cache_ = false;
  switch (options_.integrator) {
    case Integrator::ExplicitEuler: explicit_euler(u0, u1, h, counters); break;
    case Integrator::SymplecticEuler: symplectic_euler(u0, u1, h, counters); break;
    case Integrator::Verlet: verlet(u0, u1, h, counters); break;
    case Integrator::Rk4: runge_kutta(rk4_tableau(), u0, u1, h, counters, error); break;
    case Integrator::Dopri5: runge_kutta(dopri5_tableau(), u0, u1, h, counters, error); break;
    case Integrator::CashKarp: runge_kutta(cash_karp_tableau(), u0, u1, h, counters, error); break;
    case Integrator::ImplicitEuler: implicit_euler(u0, u1, h, counters); break;
    case Integrator::Xpbd: xpbd(u0, u1, h, counters); break;
    case Integrator::Vbd: vbd(u0, u1, h, counters); break;
  }
  if (options_.colliders_in_step && !collided_in_pass_) backend_.collide(u0, u1, h);
  collided_in_pass_ = false;
}

void Stepper::explicit_euler(const DeviceVector& u0, DeviceVector& u1, double h, StepCounters& c) {
  DeviceVector& k = *stages_[0];
  derivative_at_start(u0, k, c);
  backend_.combine(u1, u0, {h}, {&k});
}

void Stepper::symplectic_euler(const DeviceVector& u0, DeviceVector& u1, double h, StepCounters& c) {
  DeviceVector& k = *stages_[0];
  if (!cache_valid_) {  // one fused pass where the backend has it, colliders included
    start_stage_of_ = nullptr;
    if (options_.colliders_in_step) {
      backend_.symplectic_euler_collide_step(u0, u1, k, h);
      collided_in_pass_ = true;
    } else {
      backend_.symplectic_euler_step(u0, u1, k, h);
    }
    ++c.force_evaluations;
    return;
  }
  derivative_at_start(u0, k, c);
  backend_.copy(u1, u0);
  backend_.kick_drift(u1, k, h, h);
}

// Velocity Verlet: half kick, drift, new acceleration, half kick. Velocity-dependent
// forces are evaluated at the half-step velocity (so their contribution is first order);
// without them the end acceleration is exact and is reused by the next step.
void Stepper::verlet(const DeviceVector& u0, DeviceVector& u1, double h, StepCounters& c) {
  DeviceVector& a0 = *stages_[0];
  DeviceVector& a1 = *stages_[1];
  derivative_at_start(u0, a0, c);
  backend_.copy(u1, u0);
  backend_.kick_drift(u1, a0, 0.5 * h, h);
  backend_.derivative(u1, a1);
  ++c.force_evaluations;
  backend_.kick_drift(u1, a1, 0.5 * h, 0.0);
  if (!options_.velocity_dependent_forces) {
    pending_cache_ = true;
    pending_stage_ = 1;
  }
}

void Stepper::runge_kutta(const ButcherTableau& t, const DeviceVector& u0, DeviceVector& u1, double h,
                          StepCounters& c, DeviceVector* error) {
  derivative_at_start(u0, *stages_[0], c);
  auto weighted = [&](const std::vector<double>& w, int count, std::vector<double>& coef,
                      std::vector<const DeviceVector*>& terms) {
    coef.clear();
    terms.clear();
    for (int j = 0; j < count && j < static_cast<int>(w.size()); ++j)
      if (w[j] != 0.0) {
        coef.push_back(h * w[j]);
        terms.push_back(stages_[j].get());
      }
  };
  std::vector<double> coef;
  std::vector<const DeviceVector*> terms;
  const int last = t.fsal ? t.stages - 1 : t.stages;  // FSAL: the last stage is F(u1)
  for (int i = 1; i < last; ++i) {
    weighted(t.a[i], i, coef, terms);
    backend_.combine(*scratch_, u0, coef, terms);
    backend_.derivative(*scratch_, *stages_[i]);
    ++c.force_evaluations;
  }
  weighted(t.b, t.stages, coef, terms);
  backend_.combine(u1, u0, coef, terms);
  if (t.fsal) {
    backend_.derivative(u1, *stages_[t.stages - 1]);
    ++c.force_evaluations;
    pending_cache_ = true;
    pending_stage_ = t.stages - 1;
  }
  if (error) {
    weighted(t.b_error, t.stages, coef, terms);
    // error = 0 · u0 + h Σ (b − b̂) k: combine adds onto a base, so start from zero.
    backend_.combine(*error, u0, {-1.0}, {&u0});
    backend_.combine(*error, *error, coef, terms);
  }
}

void Stepper::implicit_euler(const DeviceVector& u0, DeviceVector& u1, double h, StepCounters& c) {
  ConjugateGradientWorkspace ws{cg_[0].get(), cg_[1].get(), cg_[2].get(), cg_[3].get(), cg_[4].get(), cg_[5].get()};
  const bool warm = options_.cg_warm_start && guess_valid_;
  // Δv is about h times an acceleration: a guess from a step of another size (adaptive
  // steps, step doubling's halves) is scaled to this one.
  if (warm && h != guess_h_) backend_.combine(*ws.solution, *ws.solution, {h / guess_h_ - 1.0}, {ws.solution});
  const ConjugateGradientResult r = solve_implicit_euler_system(
      backend_, u0, h, options_.cg_tolerance, options_.cg_max_iterations, ws, warm ? CgStart::Guess : CgStart::Zero);
  guess_valid_ = options_.cg_warm_start;
  guess_h_ = h;
  ++c.force_evaluations;  // the right-hand side evaluates f once
  c.cg_iterations += r.iterations;
  c.cg_residual = std::max(c.cg_residual, r.relative_residual);
  if (!r.converged) ++c.cg_failures;
  backend_.copy(u1, u0);
  backend_.implicit_update(u1, *ws.solution, h);
}

}  // namespace drape
