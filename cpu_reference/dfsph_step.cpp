// Divergence-free SPH (Backend::solve_fluid, model "dfsph"; Bender & Koschier 2015, 2017).
// DFSPH's loop is: densities and factors α_i; the divergence-free solve on v; non-pressure
// forces (gravity, XSPH) and the predicted velocity v*; the constant-density solve on v*;
// x += dt v. drape's integrator has already done the gravity and the prediction when the
// fluid stage runs (it hands over p = x + dt v*), so one step here is that loop begun at
// the constant-density solve: density solve, positions, densities and factors at the new
// positions, divergence-free solve, XSPH. The next step's integrator adds gravity, as
// the papers' loop does after the divergence solve (their Algorithm 1 has the same cut).
//
// Both solves are Jacobi iterations of one symmetric pressure shift (sph::pressure_shift,
// PBF's): a multiplier λ_i per particle moves the velocities by
//   Δv_i = (m/ρ0) Σ_j (λ_i + λ_j) ∇W_ij − λ_i slope n     (λ = −dt ρ0 κ_i/ρ_i in the
// papers' κ), and λ_i is chosen so that particle i's own share of it cancels its error:
// that share is λ_i Σ_k |∇_k C_i|² (sph::constraint_gradient_sq, PBF's denominator), so
// the papers' factor α_i is 1/(that sum) up to ρ0² (DFSPH's α and PBF's λ are one thing).
// The planes are handled as in PBF: they lend density and are boundary particles that
// carry no multiplier of their own.
#include "cpu_reference/dfsph_step.hpp"

#include <algorithm>
#include <cmath>

#include "cpu_reference/fluid_boundary.hpp"
#include "cpu_reference/sph_common.hpp"

namespace drape::reference {

using sph::at;
using sph::V3;

namespace {

constexpr double kWarmStartShare = 0.5;  // of last step's divergence-free multipliers

// (1/ρ0) Dρ_i/Dt for the velocities u: Σ_j (m/ρ0)(u_i − u_j)·∇W_ij, plus the wall's
// ∇(share)·u_i = −slope n·u_i (the wall is at rest).
template <typename Real>
Real density_rate(const std::vector<V3<Real>>& p, const std::vector<V3<Real>>& u, const NeighbourLists& nb,
                  const sph::FluidFrame<Real>& fr, const std::vector<Plane>& planes, std::int64_t i) {
  Real sum = Real(0);
  for (std::int64_t k = nb.offsets[at(i)]; k < nb.offsets[at(i) + 1]; ++k) {
    const std::int32_t j = nb.index[at(k)];
    sum += (u[at(i)] - u[at(j)]).dot(fr.w.gradient(p[at(i)] - p[at(j)]));
  }
  const sph::WallShare<Real> solid = sph::nearest_wall(p[at(i)], planes, fr.wall);
  return (fr.mass / fr.rho0) * sum - solid.slope * solid.normal.dot(u[at(i)]);
}

// u += the shift of the multipliers λ on every unpinned particle (Jacobi: all from the
// same λ; the shift does not read u, so it can be added in place).
template <typename Real>
void apply_shift(const std::vector<V3<Real>>& p, const NeighbourLists& nb, const sph::FluidFrame<Real>& fr,
                 const std::vector<Plane>& planes, const std::vector<Real>& lambda, const std::vector<bool>& pinned,
                 std::vector<V3<Real>>& u) {
  const auto n = static_cast<std::int64_t>(p.size());
#pragma omp parallel for schedule(static) if (n >= kFluidParallelFrom)
  for (std::int64_t i = 0; i < n; ++i)
    if (!pinned[at(i)]) u[at(i)] += sph::pressure_shift(p, nb, fr, planes, lambda, i);
}

}  // namespace

template <typename Real>
FluidReport dfsph_step(std::vector<Vec4Of<Real>>& state, const SystemDesc& desc, const std::vector<Real>& radius,
                       double dt, std::vector<double>* pressure, DfsphWarmStart* warm) {
  const FluidDesc& f = desc.fluid;
  const std::int64_t n = f.count(), first = f.begin;
  const sph::FluidFrame<Real> fr(f);
  const Real eps = Real(sph::kRelaxation) / (fr.w.h * fr.w.h);
  const Real step = Real(dt), tolerance = Real(f.max_density_error);

  std::vector<V3<Real>> p = sph::fluid_positions(state, f);
  std::vector<V3<Real>> v = sph::fluid_velocities(state, desc.capacity, f);
  std::vector<bool> pinned(at(n));
  for (std::int64_t i = 0; i < n; ++i) pinned[at(i)] = state[at(first + i)][3] == Real(0);
  const NeighbourLists nb = find_neighbours<Real>(p, fr.w.h);  // at the predicted positions, kept all step
  std::vector<Real> rho(at(n)), err(at(n)), diag(at(n)), error(at(n)), lambda(at(n)), total(at(n), Real(0));
  const auto factors = [&] {  // ρ_i, and the Jacobi diagonal Σ_k |∇_k C_i|² + ε (the papers' 1/α_i)
    sph::densities(p, nb, fr, desc.planes, rho, err);
#pragma omp parallel for schedule(static) if (n >= kFluidParallelFrom)
    for (std::int64_t i = 0; i < n; ++i) diag[at(i)] = sph::constraint_gradient_sq(p, nb, fr, desc.planes, i) + eps;
  };

  if (f.hydrostatic_walls) {
    // The walls' depth term (WallPressure::Hydrostatic), a force independent of the
    // multipliers (the walls carry none): once, as a non-pressure force of the step.
    const V3<Real> gravity(Real(desc.gravity[0]), Real(desc.gravity[1]), Real(desc.gravity[2]));
    for (std::int64_t i = 0; i < n; ++i) {
      if (pinned[at(i)]) continue;
      const V3<Real> a = sph::nearest_wall(p[at(i)], desc.planes, fr.wall).hydrostatic(gravity);
      v[at(i)] += step * a;
      p[at(i)] += step * step * a;
    }
  }
  factors();

  // Constant density (Bender & Koschier 2017, Algorithm 3). The unknown is the velocity
  // change dv the pressure adds over the step, the particles ending at p + dt dv; the
  // density there predicted to first order, ρ*_i/ρ0 − 1 = (ρ_i/ρ0 − 1) + dt Dρ_i(dv)/Dt/ρ0,
  // its error max(·, 0) (unilateral, as PBF: the free surface is not pulled in). ρ_i is
  // taken at p = x + dt v* itself, not predicted from x: the integrator has moved there.
  // Re-linearised: the prediction's second-order error was as large as the tolerance at
  // drape's steps (on the test column, predicted 0.001 measured 0.0027 after the move:
  // docs/fluids.md), so after the particles move their density is measured, and while it
  // misses max_density_error the solve starts again from there (within max_iterations
  // in all). The errors reported are the measured ones.
  FluidReport report;
  std::vector<V3<Real>> dv(at(n));
  std::int64_t density_iterations = 0;
  for (;;) {
    std::fill(dv.begin(), dv.end(), V3<Real>::Zero());
    for (;;) {
#pragma omp parallel for schedule(static) if (n >= kFluidParallelFrom)
      for (std::int64_t i = 0; i < n; ++i)
        error[at(i)] =
            std::max(Real(0), rho[at(i)] / fr.rho0 - Real(1) + step * density_rate(p, dv, nb, fr, desc.planes, i));
      sph::summarise(error, report);
      if (report.average_error <= double(tolerance) || density_iterations >= f.max_iterations) break;
      ++density_iterations;
      // Own share of λ_i: dt · λ_i · diag_i on ρ*_i/ρ0, so λ_i = −error_i / (dt diag_i).
      for (std::int64_t i = 0; i < n; ++i) {
        lambda[at(i)] = -error[at(i)] / (step * diag[at(i)]);
        total[at(i)] += lambda[at(i)];
      }
      apply_shift(p, nb, fr, desc.planes, lambda, pinned, dv);
    }
    for (std::int64_t i = 0; i < n; ++i) {
      if (pinned[at(i)]) continue;
      const V3<Real> moved = p[at(i)] + step * dv[at(i)];
      V3<Real> pushed = moved;
      push_out_of_colliders<Real>(pushed, radius[at(first + i)], desc.planes, desc.spheres, desc.boxes);
      v[at(i)] += dv[at(i)] + (pushed - moved) / step;  // a wall takes the motion into it
      p[at(i)] = pushed;
    }
    // The densities and factors at the new positions (the step's neighbour lists, as
    // PBF's iterations keep them), measured.
    factors();
    sph::summarise(err, report);
    if (report.average_error <= double(tolerance) || density_iterations >= f.max_iterations) break;
  }

  // Divergence-free velocities (Algorithm 2): Dρ_i/Dt → 0 where the fluid is compressing,
  // so the velocity handed to the next step does not compress it further. Only particles
  // at or above rest density count (ρ_i > ρ0: a particle short of neighbours, at the free
  // surface, may still approach), and only compression (Dρ/Dt > 0), as the unilateral
  // density constraint. Stops when the average relative density rate Dρ/Dt/ρ0 is at most
  // max_density_error per second (SPlisHSPlasH's convention: its divergence tolerance is
  // the density tolerance's number per second), or after max_iterations. Per step instead
  // (dt Dρ/Dt/ρ0 <= max_density_error) it never iterated on the tests' scenes (dt 0.002-
  // 0.004 s): the density solve already left less than that.
  // Warm start: half of last step's multipliers are applied first and then corrected.
  // Half, not all: the solve is unilateral, so it never takes back an expansion that a
  // too large warm start causes; with all of them the Martin & Moyce front ran 14–33%
  // ahead of the experiment (docs/fluids.md), with half it is within PBF's agreement.
  std::vector<Real> divergence(at(n), Real(0));
  if (warm && warm->divergence.size() == at(n)) {
    for (std::int64_t i = 0; i < n; ++i) divergence[at(i)] = Real(kWarmStartShare * warm->divergence[at(i)]);
    apply_shift(p, nb, fr, desc.planes, divergence, pinned, v);
  }
  std::int64_t divergence_iterations = 0;
  for (;;) {
    double sum = 0.0;
#pragma omp parallel for schedule(static) if (n >= kFluidParallelFrom)
    for (std::int64_t i = 0; i < n; ++i)
      error[at(i)] = err[at(i)] > Real(0) ? std::max(Real(0), density_rate(p, v, nb, fr, desc.planes, i)) : Real(0);
    for (std::int64_t i = 0; i < n; ++i) sum += double(error[at(i)]);  // 1/s
    if (n == 0 || sum / double(n) <= double(tolerance) || divergence_iterations >= f.max_iterations) break;
    ++divergence_iterations;
    // Own share: λ_i diag_i on Dρ_i/Dt/ρ0, so λ_i = −rate_i / diag_i.
    for (std::int64_t i = 0; i < n; ++i) {
      lambda[at(i)] = -error[at(i)] / diag[at(i)];
      divergence[at(i)] += lambda[at(i)];
    }
    apply_shift(p, nb, fr, desc.planes, lambda, pinned, v);
  }
  if (warm) warm->divergence.assign(divergence.begin(), divergence.end());
  report.iterations = density_iterations + divergence_iterations;

  // The pressure whose SPH force gives the same velocity change over dt: Δv = shift(λ)
  // is dt · (−Σ_j m (P_i + P_j)/ρ0² ∇W_ij) for P = −ρ0 λ / dt (docs/fluids.md, PBF's).
  if (pressure) {
    pressure->assign(at(n), 0.0);
    for (std::int64_t i = 0; i < n; ++i)
      (*pressure)[at(i)] = -double(fr.rho0) * (double(total[at(i)]) + double(divergence[at(i)])) / dt;
  }

  // Non-pressure forces: XSPH viscosity (as the other models), gravity next step.
  sph::write_back(state, desc.capacity, f, p, sph::xsph(f, p, v, nb, fr, rho));
  return report;
}

template FluidReport dfsph_step<float>(std::vector<Vec4Of<float>>&, const SystemDesc&, const std::vector<float>&, double,
                                       std::vector<double>*, DfsphWarmStart*);
template FluidReport dfsph_step<double>(std::vector<Vec4Of<double>>&, const SystemDesc&, const std::vector<double>&,
                                        double, std::vector<double>*, DfsphWarmStart*);

}  // namespace drape::reference
