// The DEM force of one sphere-sphere contact (the formula of Backend's "Model dem"), in
// scalars, shared by the brute-force oracle (dem_force, contacts.hpp) and the
// neighbour-list pass (dem_list.cpp) so that the two give the same bits.
#pragma once

#include <cmath>

namespace drape::reference {

// The force on i of the pair (i, j), written to (fx, fy, fz): (dx, dy, dz) = xj − xi,
// rr = ri + rj, d2 = dx·dx + (dy·dy + dz·dz), (ux, uy, uz) = vj − vi; zero unless
// 0 < d2 < rr². Every step is odd under swapping i and j (dx and u change sign, rounding
// is symmetric), so the pair (j, i) gives exactly the negated bits: a pair can be
// evaluated once and the force reused for both spheres. No branch, so that a loop over
// pairs vectorises; the divisions take a safe denominator where their lane is discarded.
// Always inlined: also into functions compiled for another target (dem_list.cpp's AVX2).
template <typename Real>
__attribute__((always_inline)) inline void dem_pair(Real dx, Real dy, Real dz, Real rr, Real d2, Real ux, Real uy, Real uz, Real k, Real damp,
                     Real mu, Real& fx, Real& fy, Real& fz) {
  const bool hit = (d2 < rr * rr) & (d2 != Real(0));
  const Real d = std::sqrt(hit ? d2 : Real(1));
  const Real nx = dx / d, ny = dy / d, nz = dz / d;
  const Real un = ux * nx + (uy * ny + uz * nz);
  const Real push = k * (rr - d) - damp * un;
  const Real fn = push > Real(0) ? push : Real(0);
  const Real tx = ux - un * nx, ty = uy - un * ny, tz = uz - un * nz;
  const Real utn = std::sqrt(tx * tx + (ty * ty + tz * tz));
  const bool slides = utn > Real(0);
  const Real viscous = damp * utn, coulomb = mu * fn;
  const Real ft = (coulomb < viscous ? coulomb : viscous) / (slides ? utn : Real(1));
  const Real ftt = slides ? ft : Real(0);
  // Computed unconditionally, then selected: a select of finished values vectorises
  // where arithmetic inside a condition would not (it might trap).
  const Real gx = ftt * tx - fn * nx, gy = ftt * ty - fn * ny, gz = ftt * tz - fn * nz;
  fx = hit ? gx : Real(0);
  fy = hit ? gy : Real(0);
  fz = hit ? gz : Real(0);
}

}  // namespace drape::reference
