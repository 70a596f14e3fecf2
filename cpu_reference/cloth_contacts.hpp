// Cloth vertices against free particles on the cpu reference (ContactDesc::cloth_begin /
// cloth_end; formulas and candidate order in backends/backend.hpp). The oracle of
// kernels/common/dr_cloth_contacts.h, written independently of it.
//
// The cloth grid is a CpuGrid over the cloth vertices in the particle grid's key space
// (same cell size, origin and keys), built by the same counting sort; its slots are never
// reordered, so its `index` keeps the sorted vertex indices and `cells` stays per vertex.
// Every pass is a per-slot gather from one side over the other (cloth vertices over
// particles, particles over cloth vertices): no atomics, a fixed order.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "backends/backend.hpp"
#include "cpu_reference/broad_phase.hpp"
#include "cpu_reference/cpu_vector.hpp"

namespace drape::reference {

// Everything a cross pass reads: state (positions [0, n), velocities [n, 2n)), per-slot
// radii, both grids and the contact parameters.
template <typename Real>
struct CrossView {
  const Vec4Of<Real>* s = nullptr;
  std::int64_t n = 0;
  const Real* radius = nullptr;
  const CpuGrid* particles = nullptr;  // the sortable range's grid
  const CpuGrid* cloth = nullptr;      // the cloth vertices' grid
  const ContactDesc* desc = nullptr;
};

// Which side gathers: the cloth vertices over the particles, or the particles over the
// cloth vertices.
enum class CrossSide { Cloth, Particles };

// grid_keys / grid_sort / grid_cells for the cloth grid (no-ops with brute force).
template <typename Real>
void cloth_grid_keys(CpuGrid& cloth, const ContactDesc& c, const std::vector<Vec4Of<Real>>& state, std::int64_t n);
void cloth_grid_sort(CpuGrid& cloth, const ContactDesc& c);
void cloth_grid_cells(CpuGrid& cloth, const ContactDesc& c);

// Adds the cloth–particle DEM force of every live unpinned slot of both sides:
// out[off + a] += s F_a with s = w_a (times_w: an acceleration, derivative()) or h.
template <typename Real>
void cross_dem_add(const CrossView<Real>& v, std::vector<Vec4Of<Real>>& out, std::int64_t off, bool times_w, Real h);

// The number of cloth–particle contacts; with id_pairs, appends them as {lower id,
// higher id} (unsorted).
template <typename Real>
std::int64_t cross_count(const CrossView<Real>& v, const std::vector<std::int64_t>& ids,
                         std::vector<std::array<std::int64_t, 2>>* id_pairs);

// The impulse sweep's cross parts. cross_impulse_counts: cloth_count/cloth_approach[k]
// (cloth vertex k) are set, particle_count/particle_approach[k] (sortable position k)
// get the cloth contacts added; returns whether there is any. cross_impulse_sweep: adds
// both sides' corrections, read from v.s (the sweep's start state), to `state`.
template <typename Real>
bool cross_impulse_counts(const CrossView<Real>& v, std::vector<std::int32_t>& cloth_count,
                          std::vector<std::int32_t>& cloth_approach, std::vector<std::int32_t>& particle_count,
                          std::vector<std::int32_t>& particle_approach);
template <typename Real>
void cross_impulse_sweep(const CrossView<Real>& v, std::vector<Vec4Of<Real>>& state,
                         const std::vector<std::int32_t>& cloth_count, const std::vector<std::int32_t>& cloth_approach,
                         const std::vector<std::int32_t>& particle_count,
                         const std::vector<std::int32_t>& particle_approach);

}  // namespace drape::reference
