#include "cpu_reference/pbf_projection.hpp"

#include <algorithm>
#include <cmath>

#include "cpu_reference/fluid_boundary.hpp"
#include "cpu_reference/sph_common.hpp"

namespace drape::reference {

using sph::at;
using sph::V3;

namespace {

// The constraint's relaxation ε in λ = −C / (Σ|∇C|² + ε): |∇C| is of order 1/h, so a
// thousandth of 1/h² only keeps a particle with vanishing gradients finite.
constexpr double kRelaxation = 1e-3;

}  // namespace

template <typename Real>
FluidReport project_fluid(std::vector<Vec4Of<Real>>& state, const SystemDesc& desc, const std::vector<Real>& radius,
                          double dt, std::vector<double>* pressure) {
  const FluidDesc& f = desc.fluid;
  const std::int64_t n = f.count(), first = f.begin;
  const sph::FluidFrame<Real> fr(f);
  const Real m_over_rho0 = fr.mass / fr.rho0;
  const Real eps = Real(kRelaxation) / (fr.w.h * fr.w.h);

  std::vector<V3<Real>> p = sph::fluid_positions(state, f);
  const std::vector<V3<Real>> start = p;
  const NeighbourLists nb = find_neighbours<Real>(p, fr.w.h);
  std::vector<Real> rho(at(n)), err(at(n)), lambda(at(n));
  std::vector<V3<Real>> delta(at(n));
  if (pressure) pressure->assign(at(n), 0.0);

  if (f.hydrostatic_walls) {
    // The walls' depth term (WallPressure::Hydrostatic) once a step, as the displacement
    // dt² a its pressure force gives: it does not depend on the multipliers (the walls'
    // own λ_b stays 0), so it moves the predicted positions before the iterations.
    const V3<Real> gravity(Real(desc.gravity[0]), Real(desc.gravity[1]), Real(desc.gravity[2]));
    for (std::int64_t i = 0; i < n; ++i) {
      if (state[at(first + i)][3] == Real(0)) continue;  // pinned
      const sph::WallShare<Real> solid = sph::nearest_wall(p[at(i)], desc.planes, fr.wall);
      p[at(i)] += Real(dt * dt) * solid.hydrostatic(gravity);
    }
  }
  FluidReport report;
  for (;;) {
    sph::densities(p, nb, fr, desc.planes, rho, err);
    sph::summarise(err, report);
    if (report.average_error <= f.max_density_error || report.iterations >= f.max_iterations) break;
    ++report.iterations;
#pragma omp parallel for schedule(static) if (n >= kFluidParallelFrom)
    for (std::int64_t i = 0; i < n; ++i) {
      const Real c = err[at(i)];
      if (c == Real(0)) {
        lambda[at(i)] = Real(0);
        continue;
      }
      V3<Real> grad_i = V3<Real>::Zero();
      Real grad_sq = Real(0);
      for (std::int64_t k = nb.offsets[at(i)]; k < nb.offsets[at(i) + 1]; ++k) {
        const V3<Real> g = m_over_rho0 * fr.w.gradient(p[at(i)] - p[at(nb.index[at(k)])]);
        grad_i += g;
        grad_sq += g.squaredNorm();
      }
      const sph::WallShare<Real> solid = sph::nearest_wall(p[at(i)], desc.planes, fr.wall);
      grad_i -= solid.slope * solid.normal;  // the wall's share (the wall does not move)
      lambda[at(i)] = -c / (grad_sq + grad_i.squaredNorm() + eps);
    }
    if (pressure)
      for (std::int64_t i = 0; i < n; ++i) (*pressure)[at(i)] -= double(fr.rho0) * double(lambda[at(i)]) / (dt * dt);
#pragma omp parallel for schedule(static) if (n >= kFluidParallelFrom)
    for (std::int64_t i = 0; i < n; ++i) {
      V3<Real> d = V3<Real>::Zero();
      const Real li = lambda[at(i)];
      for (std::int64_t k = nb.offsets[at(i)]; k < nb.offsets[at(i) + 1]; ++k) {
        const std::int32_t j = nb.index[at(k)];
        d += (li + lambda[at(j)]) * fr.w.gradient(p[at(i)] - p[at(j)]);
      }
      delta[at(i)] = m_over_rho0 * d;
      // The solid's push, λ_i ∇_i C_i of its term (only the particle moves).
      const sph::WallShare<Real> solid = sph::nearest_wall(p[at(i)], desc.planes, fr.wall);
      delta[at(i)] -= li * solid.slope * solid.normal;
    }
#pragma omp parallel for schedule(static) if (n >= kFluidParallelFrom)
    for (std::int64_t i = 0; i < n; ++i) {
      if (state[at(first + i)][3] == Real(0)) continue;  // pinned
      p[at(i)] += delta[at(i)];
      push_out_of_colliders<Real>(p[at(i)], radius[at(first + i)], desc.planes, desc.spheres, desc.boxes);
    }
  }
  sph::finish_step(state, desc.capacity, f, p, start, nb, fr, rho, dt);
  return report;
}

template FluidReport project_fluid<float>(std::vector<Vec4Of<float>>&, const SystemDesc&, const std::vector<float>&, double,
                                          std::vector<double>*);
template FluidReport project_fluid<double>(std::vector<Vec4Of<double>>&, const SystemDesc&, const std::vector<double>&,
                                           double, std::vector<double>*);

}  // namespace drape::reference
