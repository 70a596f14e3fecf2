// Weakly compressible SPH (Backend::solve_fluid, model "wcsph"): one explicit pressure
// pass a step at the predicted positions. Tait's stiff equation of state keeps the
// density within about (|v|/c)² of rest for a speed of sound c well above the flow's.
#include <algorithm>
#include <cmath>

#include "cpu_reference/fluid_boundary.hpp"
#include "cpu_reference/pbf_projection.hpp"
#include "cpu_reference/sph_common.hpp"

namespace drape::reference {

using sph::at;
using sph::V3;

namespace {

constexpr double kTaitExponent = 7.0;

}  // namespace

template <typename Real>
FluidReport wcsph_step(std::vector<Vec4Of<Real>>& state, const SystemDesc& desc, const std::vector<Real>& radius,
                       double dt, std::vector<double>* pressure) {
  const FluidDesc& f = desc.fluid;
  const std::int64_t n = f.count(), first = f.begin;
  const sph::FluidFrame<Real> fr(f);
  const double stiffness = f.rest_density * f.speed_of_sound * f.speed_of_sound / kTaitExponent;

  std::vector<V3<Real>> p = sph::fluid_positions(state, f);
  const std::vector<V3<Real>> start = p;
  const NeighbourLists nb = find_neighbours<Real>(p, fr.w.h);
  std::vector<Real> rho(at(n)), err(at(n)), scaled(at(n));  // scaled: P/ρ²
  sph::densities(p, nb, fr, desc.planes, rho, err);
  FluidReport report;
  report.iterations = 1;
  sph::summarise(err, report);
  if (pressure) pressure->assign(at(n), 0.0);
  for (std::int64_t i = 0; i < n; ++i) {
    // No tension: a particle short of neighbours (the free surface) has no pressure.
    const double ratio = double(rho[at(i)]) / f.rest_density;
    const double pi = std::max(0.0, stiffness * (std::pow(ratio, kTaitExponent) - 1.0));
    scaled[at(i)] = Real(pi / (double(rho[at(i)]) * double(rho[at(i)])));
    if (pressure) (*pressure)[at(i)] = pi;
  }
  const Real dt2 = Real(dt * dt);
  const V3<Real> gravity(Real(desc.gravity[0]), Real(desc.gravity[1]), Real(desc.gravity[2]));
#pragma omp parallel for schedule(static) if (n >= kFluidParallelFrom)
  for (std::int64_t i = 0; i < n; ++i) {
    V3<Real> a = V3<Real>::Zero();
    for (std::int64_t k = nb.offsets[at(i)]; k < nb.offsets[at(i) + 1]; ++k) {
      const std::int32_t j = nb.index[at(k)];
      a -= (scaled[at(i)] + scaled[at(j)]) * fr.w.gradient(p[at(i)] - p[at(j)]);
    }
    a *= fr.mass;
    // The nearest plane as boundary particles that mirror the particle's pressure: their
    // Σ ρ0 V_b ∇W_ib is ρ0 ∇share = −ρ0 slope n (plane_boundary.hpp).
    const sph::WallShare<Real> solid = sph::nearest_wall(p[at(i)], desc.planes, fr.wall);
    a += Real(2) * scaled[at(i)] * fr.rho0 * solid.slope * solid.normal;
    if (f.hydrostatic_walls) a += solid.hydrostatic(gravity);  // P_b − P_i = ρ0 g·(x_b − x_i)
    if (state[at(first + i)][3] == Real(0)) continue;  // pinned
    p[at(i)] += dt2 * a;
    push_out_of_colliders<Real>(p[at(i)], radius[at(first + i)], desc.planes, desc.spheres, desc.boxes);
  }
  sph::finish_step(state, desc.capacity, f, p, start, nb, fr, rho, dt);
  return report;
}

template FluidReport wcsph_step<float>(std::vector<Vec4Of<float>>&, const SystemDesc&, const std::vector<float>&, double,
                                       std::vector<double>*);
template FluidReport wcsph_step<double>(std::vector<Vec4Of<double>>&, const SystemDesc&, const std::vector<double>&,
                                        double, std::vector<double>*);

}  // namespace drape::reference
