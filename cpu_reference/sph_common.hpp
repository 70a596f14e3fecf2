// What the cpu reference's fluid models (pbf_projection.cpp, wcsph_step.cpp,
// dfsph_step.cpp) share: the fluid slots' positions, the density with the nearest plane's
// share, the constraint gradients and the symmetric pressure shift (PBF's and DFSPH's),
// and the velocity update with XSPH at the end of a step (Backend::solve_fluid,
// backends/backend.hpp).
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "backends/backend.hpp"
#include "cpu_reference/cpu_vector.hpp"
#include "cpu_reference/fluid_neighbours.hpp"
#include "cpu_reference/plane_boundary.hpp"
#include "cpu_reference/sph_kernel.hpp"

namespace drape::reference::sph {

template <typename Real>
using V3 = Eigen::Matrix<Real, 3, 1>;

inline std::size_t at(std::int64_t i) { return static_cast<std::size_t>(i); }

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
  Real share = Real(0), slope = Real(0), moment = Real(0);
  V3<Real> normal = V3<Real>::Zero();
  // The acceleration the wall's boundary particles add by the depth their pressure has
  // beyond the particle's own, P_b − P_i = ρ0 g·(x_b − x_i) (Adami et al. 2012): summed
  // over the layers in closed form it is −(moment g_n n + share g_t), g_n and g_t
  // gravity's parts along the normal and along the plane. It carries the part of the
  // hydrostatic gradient that the fluid neighbours the wall replaces would have carried.
  V3<Real> hydrostatic(const V3<Real>& g) const {
    const Real gn = g.dot(normal);
    return -(moment * gn * normal + share * (g - gn * normal));
  }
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
      best.moment = wall.moment(d);
      best.normal = V3<Real>(Real(plane.normal[0]), Real(plane.normal[1]), Real(plane.normal[2]));
    }
  }
  return best;
}

// The kernel, its constants and the neighbour lists of one fluid step.
template <typename Real>
struct FluidFrame {
  SmoothingKernel<Real> w;
  Real mass, rho0;
  PlaneBoundary<Real> wall;
  explicit FluidFrame(const FluidDesc& f)
      : w(f.kernel, Real(f.support_radius)),
        mass(Real(f.particle_mass)),
        rho0(Real(f.rest_density)),
        wall(w, f.spacing > 0.0 ? f.spacing : 0.5 * f.support_radius) {}
};

// The constraint's relaxation ε in λ = −C / (Σ|∇C|² + ε) (PBF) and in DFSPH's factors:
// |∇C| is of order 1/h, so a thousandth of 1/h² only keeps a particle with vanishing
// gradients finite.
inline constexpr double kRelaxation = 1e-3;

template <typename Real>
std::vector<V3<Real>> fluid_positions(const std::vector<Vec4Of<Real>>& state, const FluidDesc& f) {
  std::vector<V3<Real>> p(at(f.count()));
  for (std::int64_t i = 0; i < f.count(); ++i) {
    const auto& x = state[at(f.begin + i)];
    p[at(i)] = V3<Real>(x[0], x[1], x[2]);
  }
  return p;
}

template <typename Real>
std::vector<V3<Real>> fluid_velocities(const std::vector<Vec4Of<Real>>& state, std::int64_t capacity, const FluidDesc& f) {
  std::vector<V3<Real>> v(at(f.count()));
  for (std::int64_t i = 0; i < f.count(); ++i) {
    const auto& u = state[at(capacity + f.begin + i)];
    v[at(i)] = V3<Real>(u[0], u[1], u[2]);
  }
  return v;
}

// Densities from the current positions (the planes' share included: plane_boundary.hpp),
// and the errors max(ρ/ρ0 − 1, 0).
template <typename Real>
void densities(const std::vector<V3<Real>>& p, const NeighbourLists& nb, const FluidFrame<Real>& fr,
               const std::vector<Plane>& planes, std::vector<Real>& rho, std::vector<Real>& err) {
  const auto n = static_cast<std::int64_t>(p.size());
#pragma omp parallel for schedule(static) if (n >= kFluidParallelFrom)
  for (std::int64_t i = 0; i < n; ++i) {
    Real sum = fr.w.value(Real(0));
    for (std::int64_t k = nb.offsets[at(i)]; k < nb.offsets[at(i) + 1]; ++k)
      sum += fr.w.value((p[at(i)] - p[at(nb.index[at(k)])]).norm());
    const Real solid = nearest_wall(p[at(i)], planes, fr.wall).share;
    const Real density = fr.mass * sum + fr.rho0 * solid;
    rho[at(i)] = density;
    err[at(i)] = std::max(Real(0), density / fr.rho0 - Real(1));
  }
}

// The average and largest error, summed in a fixed order so the report is reproducible.
template <typename Real>
void summarise(const std::vector<Real>& err, FluidReport& report) {
  double sum = 0.0, worst = 0.0;
  for (Real e : err) {
    sum += double(e);
    worst = std::max(worst, double(e));
  }
  report.average_error = err.empty() ? 0.0 : sum / double(err.size());
  report.max_error = worst;
}

// Σ_k |∇_k C_i|² for C_i = ρ_i/ρ0 − 1 (the nearest plane's share included in ∇_i C_i;
// the wall does not move, so it has no gradient of its own). PBF's λ and DFSPH's κ both
// divide by it: it is the Jacobi diagonal of the symmetric pressure shift below.
template <typename Real>
Real constraint_gradient_sq(const std::vector<V3<Real>>& p, const NeighbourLists& nb, const FluidFrame<Real>& fr,
                            const std::vector<Plane>& planes, std::int64_t i) {
  const Real m_over_rho0 = fr.mass / fr.rho0;
  V3<Real> grad_i = V3<Real>::Zero();
  Real grad_sq = Real(0);
  for (std::int64_t k = nb.offsets[at(i)]; k < nb.offsets[at(i) + 1]; ++k) {
    const V3<Real> g = m_over_rho0 * fr.w.gradient(p[at(i)] - p[at(nb.index[at(k)])]);
    grad_i += g;
    grad_sq += g.squaredNorm();
  }
  const WallShare<Real> solid = nearest_wall(p[at(i)], planes, fr.wall);
  grad_i -= solid.slope * solid.normal;  // the wall's share (the wall does not move)
  return grad_sq + grad_i.squaredNorm();
}

// The symmetric shift (m/ρ0) Σ_j (λ_i + λ_j) ∇W_ij − λ_i slope n of particle i (the
// solid's push, λ_i ∇_i C_i of its term: the walls carry no multiplier of their own). For
// PBF a displacement; for DFSPH, with λ = −dt ρ0 κ/ρ, a velocity change.
template <typename Real>
V3<Real> pressure_shift(const std::vector<V3<Real>>& p, const NeighbourLists& nb, const FluidFrame<Real>& fr,
                        const std::vector<Plane>& planes, const std::vector<Real>& lambda, std::int64_t i) {
  V3<Real> d = V3<Real>::Zero();
  const Real li = lambda[at(i)];
  for (std::int64_t k = nb.offsets[at(i)]; k < nb.offsets[at(i) + 1]; ++k) {
    const std::int32_t j = nb.index[at(k)];
    d += (li + lambda[at(j)]) * fr.w.gradient(p[at(i)] - p[at(j)]);
  }
  V3<Real> delta = (fr.mass / fr.rho0) * d;
  const WallShare<Real> solid = nearest_wall(p[at(i)], planes, fr.wall);
  delta -= li * solid.slope * solid.normal;
  return delta;
}

// XSPH over the velocities v as they are (Jacobi): v_i + c_i Σ_j (m/ρ_j) W_ij (v_j − v_i).
template <typename Real>
std::vector<V3<Real>> xsph(const FluidDesc& f, const std::vector<V3<Real>>& p, const std::vector<V3<Real>>& v,
                           const NeighbourLists& nb, const FluidFrame<Real>& fr, const std::vector<Real>& rho) {
  const std::int64_t n = f.count();
  std::vector<V3<Real>> out(at(n));
#pragma omp parallel for schedule(static) if (n >= kFluidParallelFrom)
  for (std::int64_t i = 0; i < n; ++i) {
    const Real c = Real(f.viscosity[at(i)]);
    V3<Real> blend = V3<Real>::Zero();
    for (std::int64_t k = nb.offsets[at(i)]; k < nb.offsets[at(i) + 1]; ++k) {
      const std::int32_t j = nb.index[at(k)];
      blend += (fr.mass / rho[at(j)]) * fr.w.value((p[at(i)] - p[at(j)]).norm()) * (v[at(j)] - v[at(i)]);
    }
    out[at(i)] = v[at(i)] + c * blend;
  }
  return out;
}

// Positions and velocities written back into the fluid slots (pinned slots never move).
template <typename Real>
void write_back(std::vector<Vec4Of<Real>>& state, std::int64_t capacity, const FluidDesc& f,
                const std::vector<V3<Real>>& p, const std::vector<V3<Real>>& v) {
  for (std::int64_t i = 0; i < f.count(); ++i) {
    auto& x = state[at(f.begin + i)];
    auto& u = state[at(capacity + f.begin + i)];
    if (x[3] == Real(0)) continue;  // pinned: never moves
    for (int a = 0; a < 3; ++a) {
      x[static_cast<std::size_t>(a)] = p[at(i)][a];
      u[static_cast<std::size_t>(a)] = v[at(i)][a];
    }
  }
}

// Velocities from the step's motion p − start, then XSPH over the velocities as they are;
// positions and velocities written back (pinned slots never move).
template <typename Real>
void finish_step(std::vector<Vec4Of<Real>>& state, std::int64_t capacity, const FluidDesc& f,
                 const std::vector<V3<Real>>& p, const std::vector<V3<Real>>& start, const NeighbourLists& nb,
                 const FluidFrame<Real>& fr, const std::vector<Real>& rho, double dt) {
  const Real inv_dt = Real(1.0 / dt);
  std::vector<V3<Real>> v = fluid_velocities(state, capacity, f);
  for (std::int64_t i = 0; i < f.count(); ++i) v[at(i)] += inv_dt * (p[at(i)] - start[at(i)]);
  write_back(state, capacity, f, p, xsph(f, p, v, nb, fr, rho));
}

}  // namespace drape::reference::sph
