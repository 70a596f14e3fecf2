// Sphere–sphere contacts on the cpu reference: pair counting, the DEM force and the
// impulse model's Jacobi sweeps, each a per-slot gather over the broad phase's
// candidates (no atomics; sums in ascending slot order, so results do not depend on the
// number of threads). The formulas are the ones stated in backends/backend.hpp.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "backends/backend.hpp"
#include "cpu_reference/broad_phase.hpp"
#include "cpu_reference/cpu_vector.hpp"
#include "cpu_reference/dem_list.hpp"
#include "cpu_reference/dem_pair.hpp"

namespace drape::reference {

// Everything a contact kernel reads: the state (positions [0, n), velocities [n, 2n)),
// per-slot radii, the grid and the contact parameters, and for DEM the neighbour list.
template <typename Real>
struct ContactView {
  const Vec4Of<Real>* s = nullptr;
  std::int64_t n = 0;
  const Real* radius = nullptr;
  const CpuGrid* grid = nullptr;
  const ContactDesc* desc = nullptr;
  const NeighbourList* list = nullptr;
  // neighbour_list_holds for this state, where the caller already knows it: -1 unknown.
  int list_holds = -1;
};

// The DEM force of one contact (i, j) added to f: dx = xj − xi, rr = ri + rj,
// d2 = |dx|² with 0 < d2 < rr².
template <typename Real>
inline void dem_pair_force(Eigen::Matrix<Real, 3, 1>& f, const Eigen::Matrix<Real, 3, 1>& dx, Real rr, Real d2,
                           const Vec4Of<Real>& vi, const Vec4Of<Real>& vj, Real k, Real damp, Real mu) {
  using V3 = Eigen::Matrix<Real, 3, 1>;
  const Real d = std::sqrt(d2);
  const V3 nrm = dx / d;
  const V3 u(vj[0] - vi[0], vj[1] - vi[1], vj[2] - vi[2]);
  const Real un = u.dot(nrm);
  const Real fn = std::max(Real(0), k * (rr - d) - damp * un);
  f -= fn * nrm;
  const V3 ut = u - un * nrm;
  const Real utn = ut.norm();
  if (utn > Real(0)) f += (std::min(damp * utn, mu * fn) / utn) * ut;
}

// The unit normal of contact (i, j), n = (xj − xi)/|xj − xi| (coincident centres: ±x, from
// the lower slot to the higher: j_higher), and the distance.
template <typename Real>
inline Eigen::Matrix<Real, 3, 1> contact_normal(const Vec4Of<Real>& xi, const Vec4Of<Real>& xj, bool j_higher,
                                                Real& dist) {
  using V3 = Eigen::Matrix<Real, 3, 1>;
  const V3 d(xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]);
  dist = d.norm();
  return dist > Real(0) ? V3(d / dist) : V3(j_higher ? Real(1) : Real(-1), 0, 0);
}

// Whether contact (i, j) approaches: <vi − vj, n> > 0, as the impulse sweep computes un.
template <typename Real>
inline bool contact_approaches(const Vec4Of<Real>& xi, const Vec4Of<Real>& vi, const Vec4Of<Real>& xj,
                               const Vec4Of<Real>& vj, bool j_higher) {
  using V3 = Eigen::Matrix<Real, 3, 1>;
  Real dist;
  const V3 nrm = contact_normal<Real>(xi, xj, j_higher, dist);
  const V3 u(vi[0] - vj[0], vi[1] - vj[1], vi[2] - vj[2]);
  return u.dot(nrm) > Real(0);
}

// The impulse sweep's correction of slot i from its contact with j, added to dv and dx
// (backend.hpp, resolve_contacts): states at the sweep start, rr = ri + rj, ai / ci the
// approaching / all contacts of i, aj / cj those of j, e restitution, mu friction.
template <typename Real>
inline void impulse_pair(const Vec4Of<Real>& xi, const Vec4Of<Real>& vi, std::int32_t ai, std::int32_t ci,
                         const Vec4Of<Real>& xj, const Vec4Of<Real>& vj, std::int32_t aj, std::int32_t cj,
                         bool j_higher, Real rr, Real e, Real mu, Eigen::Matrix<Real, 3, 1>& dv,
                         Eigen::Matrix<Real, 3, 1>& dx) {
  using V3 = Eigen::Matrix<Real, 3, 1>;
  const Real wi = xi[3];
  const Real wsum = wi + xj[3];
  Real dist;
  const V3 nrm = contact_normal<Real>(xi, xj, j_higher, dist);
  const V3 u(vi[0] - vj[0], vi[1] - vj[1], vi[2] - vj[2]);
  const Real un = u.dot(nrm);
  if (un > Real(0)) {
    const Real s = Real(1) / Real(std::max(ai, aj));
    const Real jn = (Real(1) + e) * un / wsum;
    V3 imp = jn * nrm;
    const V3 ut = u - un * nrm;
    const Real utn = ut.norm();
    if (utn > Real(0)) imp += (std::min(mu * jn, utn / wsum) / utn) * ut;
    dv -= (s * wi) * imp;
  }
  const Real s = Real(1) / Real(std::max(ci, cj));
  const Real p = rr - dist;
  dx -= (s * p * wi / wsum) * nrm;
}

// DEM force on live sortable slot i from all its contacts, in ascending slot order.
template <typename Real>
Eigen::Matrix<Real, 3, 1> dem_force(const ContactView<Real>& cv, std::int64_t i) {
  using V3 = Eigen::Matrix<Real, 3, 1>;
  const ContactDesc& c = *cv.desc;
  const Vec4Of<Real>& xi = cv.s[i];
  const Vec4Of<Real>& vi = cv.s[cv.n + i];
  const Real ri = cv.radius[i];
  const Real k = Real(c.stiffness), damp = Real(c.damping), mu = Real(c.friction);
  V3 f = V3::Zero();
  for_each_candidate(*cv.grid, c, cv.n, i, [&](std::int64_t j) {
    const Vec4Of<Real>& vj = cv.s[cv.n + j];
    if (vj[3] == Real(0)) return;
    const Vec4Of<Real>& xj = cv.s[j];
    const Real dx = xj[0] - xi[0], dy = xj[1] - xi[1], dz = xj[2] - xi[2];
    const Real rr = ri + cv.radius[j];
    const Real d2 = dx * dx + (dy * dy + dz * dz);
    if (!(d2 < rr * rr) || d2 == Real(0)) return;
    Real fx, fy, fz;
    dem_pair<Real>(dx, dy, dz, rr, d2, vj[0] - vi[0], vj[1] - vi[1], vj[2] - vi[2], k, damp, mu, fx, fy, fz);
    f += V3(fx, fy, fz);
  });
  return f;
}

// The same contacts as dem_force, but each one added to f as the device kernels add it
// (the normal part, then the tangential part: dem_pair_force) rather than as one pair
// force: in float32 the two orders round apart by far more than the device comparisons
// allow where a sphere's forces nearly cancel. dem_forces' cell scan past the margin.
template <typename Real>
Eigen::Matrix<Real, 3, 1> dem_force_gathered(const ContactView<Real>& cv, std::int64_t i) {
  using V3 = Eigen::Matrix<Real, 3, 1>;
  const ContactDesc& c = *cv.desc;
  const Vec4Of<Real>& xi = cv.s[i];
  const Vec4Of<Real>& vi = cv.s[cv.n + i];
  const Real ri = cv.radius[i];
  const Real k = Real(c.stiffness), damp = Real(c.damping), mu = Real(c.friction);
  V3 f = V3::Zero();
  for_each_candidate(*cv.grid, c, cv.n, i, [&](std::int64_t j) {
    const Vec4Of<Real>& vj = cv.s[cv.n + j];
    if (vj[3] == Real(0)) return;
    const Vec4Of<Real>& xj = cv.s[j];
    const V3 dx(xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]);
    const Real rr = ri + cv.radius[j];
    const Real d2 = dx.squaredNorm();
    if (!(d2 < rr * rr) || d2 == Real(0)) return;
    dem_pair_force<Real>(f, dx, rr, d2, vi, vj, k, damp, mu);
  });
  return f;
}

// dem_force of every free (live, unpinned) sortable slot, at once: force[i − b] (other
// entries are left as they are). Brute force: dem_force slot by slot; a grid: over
// cv.list, built at the last broad phase (dem_list.hpp), the same bits, while the list
// holds every contact (neighbour_list_holds), else dem_force_gathered over the cells. Returns
// force.data().
template <typename Real>
const Vec4Of<Real>* dem_forces(const ContactView<Real>& cv, DemScratch<Real>& scratch, std::vector<Vec4Of<Real>>& force);

template <typename Real>
std::int64_t count_contacts(const ContactView<Real>& cv, const std::vector<std::int64_t>& ids,
                            std::vector<std::array<std::int64_t, 2>>* id_pairs);

// One resolve_contacts(): desc.iterations Jacobi sweeps over the state in place. With
// `cloth` (the cloth vertices' grid, cloth_contacts.hpp) each sweep also resolves the
// cloth–particle contacts.
template <typename Real>
void impulse_sweeps(const CpuGrid& grid, const ContactDesc& desc, std::vector<Vec4Of<Real>>& state, std::int64_t n,
                    const std::vector<Real>& radius, const CpuGrid* cloth = nullptr);

}  // namespace drape::reference
