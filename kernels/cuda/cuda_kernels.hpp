// The interface between the CUDA host side (host/src/backends/cuda) and the kernels
// (kernels/cuda/*.cu): one table of launchers per precision. Device arrays travel as
// untyped pointers and scalars as double; each table casts them to its dr_real. All
// launches go to the backend's stream (SystemArgs::stream, or the `stream` argument), so
// they run in order; it is a blocking stream, so the host side's synchronous cudaMemcpy
// calls (legacy default stream) are ordered with it too, and the step's kernels can be
// captured into a CUDA graph from it. Each launcher returns cudaGetLastError() after its
// launch.
#pragma once

#include <cuda_runtime_api.h>

#include <cstdint>

namespace drape::cuda {

inline constexpr int kElementBlock = 128;  // threads per block of the element-wise kernels
// One thread block's sort (small_sort.cuh): up to kSmallSortPairs (key, index) pairs, which
// is also the largest sortable range of the one-block broad phase (small_broad_phase).
inline constexpr int kSmallSortThreads = 256, kSmallSortItems = 8;
inline constexpr std::int64_t kSmallSortPairs = kSmallSortThreads * kSmallSortItems;

// Device pointers to the static arrays, in the layout of kernels/common/dr_pack.hpp.
struct SystemArgs {
  cudaStream_t stream = nullptr;  // every launch of the step goes here
  std::int64_t n = 0;  // capacity
  const std::int64_t* link_offsets = nullptr;
  const std::int32_t* link_other = nullptr;
  const void* link_param = nullptr;
  const void* planes = nullptr;
  int n_planes = 0;
  const void* spheres = nullptr;
  int n_spheres = 0;
  void* radius = nullptr;
  const void* emitters = nullptr;
  const std::uint64_t* seeds = nullptr;
  double gravity[3] = {0, 0, 0};
  double drag = 0.0;
  const void* boxes = nullptr;  // feature "boxes"
  int n_boxes = 0;
  std::int64_t* ids = nullptr;  // per-slot particle ids
  // Feature "triangle_aero" (dr_cloth.h).
  int has_triangles = 0;
  const std::int64_t* tri_offsets = nullptr;
  const std::int32_t* vertex_tris = nullptr;
  const std::int32_t* tri_v = nullptr;
  const void* tri_param = nullptr;
  // Broad phase and contacts (dr_contacts.h; values from devpack::PackedContacts).
  int dem = 0;   // DEM forces inside derivative / implicit_rhs
  int mode = 2;  // DR_BROAD_*
  std::int64_t dims[3] = {1, 1, 1};
  std::uint32_t mask = 0;
  std::int64_t b = 0, m = 0;  // sortable range
  std::uint32_t sentinel = 0;  // key_count
  double origin[3] = {0, 0, 0};
  double inv_cell = 1.0;               // 1 / cell_size in the state's precision
  double contact_param[4] = {0, 0, 0, 0};
  std::int32_t* cells = nullptr;       // 4 per sortable position
  std::int32_t* cell_start = nullptr;  // per key
  std::int32_t* cell_end = nullptr;
  // Cloth against free particles (dr_cloth_contacts.h): cloth range [cb, cb + cm) (cm = 0:
  // none), its build-time cells, cell ranges per key and current sorted vertex indices.
  std::int64_t cb = 0, cm = 0;
  std::int32_t* cloth_cells = nullptr;
  std::int32_t* cloth_start = nullptr;
  std::int32_t* cloth_end = nullptr;
  const std::int32_t* cloth_index = nullptr;
};

// Where grid_reorder writes the reordered arrays: full size (2n state entries, n radii
// and ids, 4m cell coordinates); the caller swaps them with the originals.
struct ReorderScratch {
  void* state = nullptr;  // 2 m real4
  void* radius = nullptr;
  std::int64_t* ids = nullptr;
  std::int32_t* cells = nullptr;
};

// Cloth self-collision (dr_self_collision.h; values from devpack::PackedSelfCollision):
// per self-colliding vertex k its slot, radius and exclusions, the compact sweep state
// (2 m real4), the grid's cells (4 per vertex), start/end (per key) and the counts.
struct SelfArgs {
  std::int64_t m = 0;
  std::uint32_t mask = 0;  // hash table size - 1
  double inv_cell = 1.0;   // 1 / cell size in the state's precision
  const std::int32_t* slots = nullptr;
  const void* radius = nullptr;
  const std::int64_t* exclusion_offsets = nullptr;
  const std::int32_t* exclusions = nullptr;
  void* old = nullptr;
  std::int32_t* cells = nullptr;
  std::int32_t* cell_start = nullptr;
  std::int32_t* cell_end = nullptr;
  std::int32_t* count = nullptr;
  std::int32_t* approach = nullptr;
};

struct Kernels {
  std::size_t real_size;  // sizeof(dr_real)
  cudaError_t (*combine)(cudaStream_t stream, std::int64_t count, void* out, const void* base, int nterms, const void* const* terms,
                         const double* coef);
  // Reductions: `groups` blocks of DR_REDUCE_WG threads, one partial per block.
  cudaError_t (*dot_partial)(cudaStream_t stream, std::int64_t count, const void* a, const void* b, std::int64_t groups, double* partial);
  cudaError_t (*scaled_error_partial)(cudaStream_t stream, std::int64_t count, const void* e, const void* y0, const void* y1,
                                      std::int64_t groups, double* partial);
  cudaError_t (*unstable_partial)(const SystemArgs& s, const void* state, const double center[3], double limit,
                                  std::int64_t groups, long long* partial);
  cudaError_t (*kick_drift)(const SystemArgs& s, void* state, const void* deriv, double h_kick, double h_drift);
  cudaError_t (*derivative)(const SystemArgs& s, const void* state, void* deriv);
  cudaError_t (*collide)(const SystemArgs& s, const void* before, void* after, double dt);
  cudaError_t (*spawn)(const SystemArgs& s, std::int64_t count, const std::uint64_t* records, void* state);
  cudaError_t (*kill)(const SystemArgs& s, std::int64_t count, const std::int32_t* slots, void* state);
  cudaError_t (*implicit_matvec)(const SystemArgs& s, const void* state, double h, const void* in, void* out);
  cudaError_t (*implicit_rhs)(const SystemArgs& s, const void* state, double h, void* rhs);
  cudaError_t (*implicit_update)(const SystemArgs& s, void* state, const void* dv, double h);
  // ---- ids, broad phase, contacts
  cudaError_t (*kill_ids)(const SystemArgs& s, void* state, const std::int64_t* sorted_ids, std::int64_t count);
  cudaError_t (*grid_keys)(const SystemArgs& s, const void* state, std::uint32_t* keys, std::int32_t* index);
  // start/end must be zero (cudaMemsetAsync) before.
  cudaError_t (*grid_cells)(const SystemArgs& s, const std::uint32_t* keys);
  cudaError_t (*grid_reorder)(const SystemArgs& s, void* state, std::int32_t* index, const ReorderScratch& tmp);
  cudaError_t (*contact_count)(const SystemArgs& s, const void* state, int all, std::int32_t* count);
  cudaError_t (*count_sum_partial)(cudaStream_t stream, std::int64_t m, const std::int32_t* count, std::int64_t groups,
                                   long long* partial);
  cudaError_t (*contact_pairs)(const SystemArgs& s, const void* state, const std::int64_t* offsets,
                               std::int32_t* out);
  cudaError_t (*impulse_counts)(const SystemArgs& s, const void* state, std::int32_t* count, std::int32_t* approach);
  cudaError_t (*impulse_sweep)(const SystemArgs& s, const void* old, void* state, const std::int32_t* count,
                               const std::int32_t* approach);
  // ---- cloth self-collision, one sweep: keys (and the compact start state), then after
  // the sort of (keys, index): cell ranges (start/end zeroed before), counts, corrections
  // (order: the sorted index).
  cudaError_t (*self_keys)(const SystemArgs& s, const SelfArgs& a, const void* state, std::uint32_t* keys,
                           std::int32_t* index);
  cudaError_t (*self_cells)(const SystemArgs& s, const SelfArgs& a, const std::uint32_t* keys);
  cudaError_t (*self_counts)(const SystemArgs& s, const SelfArgs& a, const std::int32_t* order);
  cudaError_t (*self_sweep)(const SystemArgs& s, const SelfArgs& a, const std::int32_t* order, void* state);
  // ---- cloth against free particles; side 0: cloth vertices gather over particles, 1:
  // the reverse (dr_cloth_contacts.h). The cloth grid's keys/cells (start/end zeroed before).
  cudaError_t (*cloth_grid_keys)(const SystemArgs& s, const void* state, std::uint32_t* keys, std::int32_t* index);
  cudaError_t (*cloth_grid_cells)(const SystemArgs& s, const std::uint32_t* keys);
  cudaError_t (*cross_counts)(const SystemArgs& s, const void* state, int side, int accumulate, std::int32_t* count,
                              std::int32_t* approach);
  cudaError_t (*cross_pairs)(const SystemArgs& s, const void* state, const std::int64_t* offsets, std::int32_t* out);
  cudaError_t (*cross_dem_add)(const SystemArgs& s, const void* state, void* out, std::int64_t off, int times_w,
                               double h);
  cudaError_t (*cross_impulse)(const SystemArgs& s, const void* old, void* state, int side, const std::int32_t* count,
                               const std::int32_t* approach, const std::int32_t* other_count,
                               const std::int32_t* other_approach);
  // ---- fused steps (Backend::symplectic_euler_step, implicit_matvec_dot,
  // implicit_cg_advance) and the kept preconditioner blocks (dr_springs.h, dr_cg.h);
  // the reductions write `groups` partials (cg_advance: 2 × groups).
  // with_colliders: resolve each stepped particle against the planes, spheres and boxes.
  cudaError_t (*symplectic_euler)(const SystemArgs& s, const void* state, void* out, double h, bool with_colliders);
  cudaError_t (*implicit_diagonal)(const SystemArgs& s, const void* state, double h, void* blocks);
  cudaError_t (*implicit_precondition_kept)(const SystemArgs& s, const void* blocks, const void* in, void* out);
  cudaError_t (*matvec_dot_partial)(const SystemArgs& s, const void* state, double h, const void* p, void* out,
                                    std::int64_t groups, double* partial);
  cudaError_t (*cg_advance_partial)(const SystemArgs& s, const void* blocks, double alpha, void* x, void* r, void* z,
                                    const void* p, const void* ap, std::int64_t groups, double* partial);
  // Backend::max_motion: per block the largest squared displacement (partial[g]) and
  // squared speed (partial[groups + g]) of the live slots of a state of n slots.
  cudaError_t (*motion_partial)(cudaStream_t stream, std::int64_t n, const void* state, const void* ref,
                                std::int64_t groups, double* partial);
  // Backend::broad_phase of a small system in one launch (s.m <= kSmallSortPairs; no cloth
  // grid): grid_keys into keys/index, start/end cleared, the stable sort in place over bits
  // [0, end_bit), grid_cells, and grid_reorder into tmp (the caller swaps). The same
  // results as the five separate operations.
  cudaError_t (*small_broad_phase)(const SystemArgs& s, const void* state, std::uint32_t* keys, std::int32_t* index,
                                   const ReorderScratch& tmp, int end_bit);
  // One iteration of the CG loop with its scalars on the device (Backend::cg_iterate,
  // dr_cg.h): matvec_dot, curvature, cg_advance, residual and direction, each doing
  // nothing once cg (DR_CG_SCALARS doubles) says the loop has stopped; `partial` holds
  // 2 × groups.
  cudaError_t (*cg_loop_iteration)(const SystemArgs& s, const void* state, double h, const void* blocks, void* x,
                                   void* r, void* z, void* p, void* ap, double* cg, std::int64_t groups,
                                   double* partial);
};

const Kernels& kernels_f32();
const Kernels& kernels_f64();

// The stable (key, value) radix sort of the broad phase (kernels_sort.cu, CUB
// DeviceRadixSort::SortPairs over bits [0, end_bit)), on `stream`.
// keys[2] / values[2] are ping-pong buffers of m entries; *current (0 or 1) names the
// input on entry and the sorted output on return (decided on the host: no sync).
// temp_bytes: the scratch size for m entries, queried once (sort_pairs_temp_bytes).
cudaError_t sort_pairs_temp_bytes(std::int64_t m, int end_bit, std::size_t* temp_bytes);
cudaError_t sort_pairs(cudaStream_t stream, void* temp, std::size_t temp_bytes, std::uint32_t* keys[2], std::int32_t* values[2],
                       int* current, std::int64_t m, int end_bit);

}  // namespace drape::cuda
