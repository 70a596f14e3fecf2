#include "cpu_reference/pbf_projection.hpp"

#include <algorithm>
#include <cmath>

#include "cpu_reference/fluid_boundary.hpp"
#include "cpu_reference/sph_common.hpp"

namespace drape::reference {

using sph::at;
using sph::V3;

template <typename Real>
FluidReport project_fluid(std::vector<Vec4Of<Real>>& state, const SystemDesc& desc, const std::vector<Real>& radius,
                          double dt, std::vector<double>* pressure) {
  const FluidDesc& f = desc.fluid;
  const std::int64_t n = f.count(), first = f.begin;
  const sph::FluidFrame<Real> fr(f);
  const Real eps = Real(sph::kRelaxation) / (fr.w.h * fr.w.h);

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
      lambda[at(i)] = c == Real(0) ? Real(0) : -c / (sph::constraint_gradient_sq(p, nb, fr, desc.planes, i) + eps);
    }
    if (pressure)
      for (std::int64_t i = 0; i < n; ++i) (*pressure)[at(i)] -= double(fr.rho0) * double(lambda[at(i)]) / (dt * dt);
#pragma omp parallel for schedule(static) if (n >= kFluidParallelFrom)
    for (std::int64_t i = 0; i < n; ++i) delta[at(i)] = sph::pressure_shift(p, nb, fr, desc.planes, lambda, i);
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
