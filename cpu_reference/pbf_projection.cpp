#include "cpu_reference/pbf_projection.hpp"

#include <algorithm>
#include <cmath>

#include "cpu_reference/fluid_boundary.hpp"
#include "cpu_reference/fluid_neighbours.hpp"
#include "cpu_reference/plane_boundary.hpp"
#include "cpu_reference/sph_kernel.hpp"

namespace drape::reference {

namespace {

template <typename Real>
using V3 = Eigen::Matrix<Real, 3, 1>;

// The constraint's relaxation ε in λ = −C / (Σ|∇C|² + ε): |∇C| is of order 1/h, so a
// thousandth of 1/h² only keeps a particle with vanishing gradients finite.
constexpr double kRelaxation = 1e-3;

// Distance of p from a plane's surface (positive on the side its normal points to).
template <typename Real>
Real plane_distance(const V3<Real>& p, const Plane& plane) {
  return (p[0] - Real(plane.point[0])) * Real(plane.normal[0]) + (p[1] - Real(plane.point[1])) * Real(plane.normal[1]) +
         (p[2] - Real(plane.point[2])) * Real(plane.normal[2]);
}

// The wall that lends the most density (the nearest plane): only that one counts, since
// the layers of two walls overlap behind an edge and their sum would count that twice.
template <typename Real>
struct WallShare {
  Real share = Real(0), slope = Real(0);
  V3<Real> normal = V3<Real>::Zero();
};
template <typename Real>
WallShare<Real> nearest_wall(const V3<Real>& p, const std::vector<Plane>& planes, const PlaneBoundary<Real>& wall) {
  WallShare<Real> best;
  for (const Plane& plane : planes) {
    const Real d = plane_distance(p, plane);
    const Real share = wall.share(d);
    if (share > best.share) {
      best.share = share;
      best.slope = wall.slope(d);
      best.normal = V3<Real>(Real(plane.normal[0]), Real(plane.normal[1]), Real(plane.normal[2]));
    }
  }
  return best;
}

// Densities from the current positions (the planes' solid included: plane_boundary.hpp),
// and the errors max(ρ/ρ0 − 1, 0).
template <typename Real>
void densities(const std::vector<V3<Real>>& p, const NeighbourLists& nb, const CubicKernel<Real>& w, Real mass,
               Real rho0, const std::vector<Plane>& planes, const PlaneBoundary<Real>& wall, std::vector<Real>& rho,
               std::vector<Real>& err) {
  const auto n = static_cast<std::int64_t>(p.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < n; ++i) {
    Real sum = w.value(Real(0));
    for (std::int64_t k = nb.offsets[static_cast<std::size_t>(i)]; k < nb.offsets[static_cast<std::size_t>(i) + 1]; ++k)
      sum += w.value((p[static_cast<std::size_t>(i)] - p[static_cast<std::size_t>(nb.index[static_cast<std::size_t>(k)])]).norm());
    const Real solid = nearest_wall(p[static_cast<std::size_t>(i)], planes, wall).share;
    const Real density = mass * sum + rho0 * solid;
    rho[static_cast<std::size_t>(i)] = density;
    err[static_cast<std::size_t>(i)] = std::max(Real(0), density / rho0 - Real(1));
  }
}

}  // namespace

template <typename Real>
FluidReport project_fluid(std::vector<Vec4Of<Real>>& state, const SystemDesc& desc, const std::vector<Real>& radius,
                          double dt) {
  const FluidDesc& f = desc.fluid;
  const std::int64_t n = f.count(), first = f.begin, cap = desc.capacity;
  const CubicKernel<Real> w(Real(f.support_radius));
  const Real mass = Real(f.particle_mass), rho0 = Real(f.rest_density);
  const Real m_over_rho0 = mass / rho0;
  const Real eps = Real(kRelaxation) / (w.h * w.h);
  const PlaneBoundary<Real> wall(w, 0.5 * f.support_radius);

  std::vector<V3<Real>> p(static_cast<std::size_t>(n)), start(static_cast<std::size_t>(n));
  for (std::int64_t i = 0; i < n; ++i) {
    const auto& x = state[static_cast<std::size_t>(first + i)];
    p[static_cast<std::size_t>(i)] = V3<Real>(x[0], x[1], x[2]);
  }
  start = p;
  const NeighbourLists nb = find_neighbours<Real>(p, w.h);
  std::vector<Real> rho(static_cast<std::size_t>(n)), err(static_cast<std::size_t>(n)), lambda(static_cast<std::size_t>(n));
  std::vector<V3<Real>> delta(static_cast<std::size_t>(n));

  FluidReport report;
  for (;;) {
    densities(p, nb, w, mass, rho0, desc.planes, wall, rho, err);
    double sum = 0.0, worst = 0.0;  // in a fixed order: the report is reproducible
    for (std::int64_t i = 0; i < n; ++i) {
      sum += double(err[static_cast<std::size_t>(i)]);
      worst = std::max(worst, double(err[static_cast<std::size_t>(i)]));
    }
    report.average_error = n > 0 ? sum / double(n) : 0.0;
    report.max_error = worst;
    if (report.average_error <= f.max_density_error || report.iterations >= f.max_iterations) break;
    ++report.iterations;
#pragma omp parallel for schedule(static)
    for (std::int64_t i = 0; i < n; ++i) {
      const Real c = err[static_cast<std::size_t>(i)];
      if (c == Real(0)) {
        lambda[static_cast<std::size_t>(i)] = Real(0);
        continue;
      }
      V3<Real> grad_i = V3<Real>::Zero();
      Real grad_sq = Real(0);
      for (std::int64_t k = nb.offsets[static_cast<std::size_t>(i)]; k < nb.offsets[static_cast<std::size_t>(i) + 1]; ++k) {
        const V3<Real> g = m_over_rho0 * w.gradient(p[static_cast<std::size_t>(i)] - p[static_cast<std::size_t>(nb.index[static_cast<std::size_t>(k)])]);
        grad_i += g;
        grad_sq += g.squaredNorm();
      }
      const WallShare<Real> solid = nearest_wall(p[static_cast<std::size_t>(i)], desc.planes, wall);
      grad_i -= solid.slope * solid.normal;  // the wall's share (the wall does not move)
      lambda[static_cast<std::size_t>(i)] = -c / (grad_sq + grad_i.squaredNorm() + eps);
    }
#pragma omp parallel for schedule(static)
    for (std::int64_t i = 0; i < n; ++i) {
      V3<Real> d = V3<Real>::Zero();
      const Real li = lambda[static_cast<std::size_t>(i)];
      for (std::int64_t k = nb.offsets[static_cast<std::size_t>(i)]; k < nb.offsets[static_cast<std::size_t>(i) + 1]; ++k) {
        const std::int32_t j = nb.index[static_cast<std::size_t>(k)];
        d += (li + lambda[static_cast<std::size_t>(j)]) * w.gradient(p[static_cast<std::size_t>(i)] - p[static_cast<std::size_t>(j)]);
      }
      delta[static_cast<std::size_t>(i)] = m_over_rho0 * d;
      // The solid's push, λ_i ∇_i C_i of its term (only the particle moves).
      const WallShare<Real> solid = nearest_wall(p[static_cast<std::size_t>(i)], desc.planes, wall);
      delta[static_cast<std::size_t>(i)] -= li * solid.slope * solid.normal;
    }
#pragma omp parallel for schedule(static)
    for (std::int64_t i = 0; i < n; ++i) {
      if (state[static_cast<std::size_t>(first + i)][3] == Real(0)) continue;  // pinned
      p[static_cast<std::size_t>(i)] += delta[static_cast<std::size_t>(i)];
      push_out_of_colliders<Real>(p[static_cast<std::size_t>(i)], radius[static_cast<std::size_t>(first + i)], desc.planes,
                                  desc.spheres, desc.boxes);
    }
  }

  // Velocities from the projection's motion, then XSPH over the velocities as they are.
  const Real inv_dt = Real(1.0 / dt);
  std::vector<V3<Real>> v(static_cast<std::size_t>(n));
  for (std::int64_t i = 0; i < n; ++i) {
    const auto& u = state[static_cast<std::size_t>(cap + first + i)];
    v[static_cast<std::size_t>(i)] = V3<Real>(u[0], u[1], u[2]) + inv_dt * (p[static_cast<std::size_t>(i)] - start[static_cast<std::size_t>(i)]);
  }
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < n; ++i) {
    const Real c = Real(f.viscosity[static_cast<std::size_t>(i)]);
    V3<Real> blend = V3<Real>::Zero();
    for (std::int64_t k = nb.offsets[static_cast<std::size_t>(i)]; k < nb.offsets[static_cast<std::size_t>(i) + 1]; ++k) {
      const std::int32_t j = nb.index[static_cast<std::size_t>(k)];
      blend += (mass / rho[static_cast<std::size_t>(j)]) * w.value((p[static_cast<std::size_t>(i)] - p[static_cast<std::size_t>(j)]).norm()) *
               (v[static_cast<std::size_t>(j)] - v[static_cast<std::size_t>(i)]);
    }
    auto& x = state[static_cast<std::size_t>(first + i)];
    auto& u = state[static_cast<std::size_t>(cap + first + i)];
    if (x[3] == Real(0)) continue;  // pinned: never moves
    const V3<Real> vi = v[static_cast<std::size_t>(i)] + c * blend;
    for (int a = 0; a < 3; ++a) {
      x[static_cast<std::size_t>(a)] = p[static_cast<std::size_t>(i)][a];
      u[static_cast<std::size_t>(a)] = vi[a];
    }
  }
  return report;
}

template FluidReport project_fluid<float>(std::vector<Vec4Of<float>>&, const SystemDesc&, const std::vector<float>&, double);
template FluidReport project_fluid<double>(std::vector<Vec4Of<double>>&, const SystemDesc&, const std::vector<double>&, double);

}  // namespace drape::reference
