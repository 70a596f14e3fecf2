// The CUDA kernels and their launchers, for one precision: included by kernels_f32.cu and
// kernels_f64.cu inside their own namespace (DR_REAL_IS_DOUBLE set or not), so the common
// bodies compile twice without templates in the shared dialect. The kernels are thin
// wrappers: thread index -> the per-slot body of kernels/common.
#include "kernels/cuda/prelude.cuh"
// Dependency order, the same as the OpenCL embedding (CMakeLists.txt).
#include "kernels/common/dr_rng.h"
#include "kernels/common/dr_vec.h"
#include "kernels/common/dr_cloth.h"
#include "kernels/common/dr_contacts.h"
#include "kernels/common/dr_self_collision.h"
#include "kernels/common/dr_cloth_contacts.h"
#include "kernels/common/dr_springs.h"
#include "kernels/common/dr_particles.h"
#include "kernels/common/dr_colliders.h"
#include "kernels/common/dr_step.h"
#include "kernels/common/dr_reduce.h"
#include "kernels/common/dr_cg.h"

// Typed view of SystemArgs, passed to kernels by value.
struct DevSystem {
  dr_long n;
  const dr_long* link_offsets;
  const dr_int* link_other;
  const dr_real4* link_param;
  const dr_real4* planes;
  int n_planes;
  const dr_real4* spheres;
  int n_spheres;
  dr_real* radius;
  const dr_real4* emitters;
  const dr_ulong* seeds;
  dr_real drag;
  dr_vec3 gravity;
  const dr_real4* boxes;
  int n_boxes;
  dr_long* ids;
  int has_tris;
  const dr_long* tri_offsets;
  const dr_int* vertex_tris;
  const dr_int* tri_v;
  const dr_real4* tri_param;
  int dem;
  dr_grid grid;
  dr_uint sentinel;
  dr_vec3 origin;
  dr_real inv_cell;
  dr_real4 contact_param;
  dr_int* cells;
  dr_int* cell_start;
  dr_int* cell_end;
  dr_long cb, cm;
  dr_int* cloth_cells;
  dr_int* cloth_start;
  dr_int* cloth_end;
  const dr_int* cloth_index;
};

struct CombineTerms {
  const dr_real4* terms[DR_MAX_COMBINE_TERMS];
  dr_real coef[DR_MAX_COMBINE_TERMS];
};

static DevSystem dev_system(const SystemArgs& s) {
  DevSystem d;
  d.n = s.n;
  d.link_offsets = reinterpret_cast<const dr_long*>(s.link_offsets);
  d.link_other = reinterpret_cast<const dr_int*>(s.link_other);
  d.link_param = static_cast<const dr_real4*>(s.link_param);
  d.planes = static_cast<const dr_real4*>(s.planes);
  d.n_planes = s.n_planes;
  d.spheres = static_cast<const dr_real4*>(s.spheres);
  d.n_spheres = s.n_spheres;
  d.radius = static_cast<dr_real*>(s.radius);
  d.emitters = static_cast<const dr_real4*>(s.emitters);
  d.seeds = reinterpret_cast<const dr_ulong*>(s.seeds);
  d.drag = static_cast<dr_real>(s.drag);
  d.gravity.x = static_cast<dr_real>(s.gravity[0]);
  d.gravity.y = static_cast<dr_real>(s.gravity[1]);
  d.gravity.z = static_cast<dr_real>(s.gravity[2]);
  d.boxes = static_cast<const dr_real4*>(s.boxes);
  d.n_boxes = s.n_boxes;
  d.ids = reinterpret_cast<dr_long*>(s.ids);
  d.has_tris = s.has_triangles;
  d.tri_offsets = reinterpret_cast<const dr_long*>(s.tri_offsets);
  d.vertex_tris = reinterpret_cast<const dr_int*>(s.vertex_tris);
  d.tri_v = reinterpret_cast<const dr_int*>(s.tri_v);
  d.tri_param = static_cast<const dr_real4*>(s.tri_param);
  d.dem = s.dem;
  d.grid.mode = s.mode;
  d.grid.dx = s.dims[0];
  d.grid.dy = s.dims[1];
  d.grid.dz = s.dims[2];
  d.grid.mask = s.mask;
  d.grid.b = s.b;
  d.grid.m = s.m;
  d.sentinel = s.sentinel;
  d.origin.x = static_cast<dr_real>(s.origin[0]);
  d.origin.y = static_cast<dr_real>(s.origin[1]);
  d.origin.z = static_cast<dr_real>(s.origin[2]);
  d.inv_cell = static_cast<dr_real>(s.inv_cell);
  d.contact_param =
      dr_make_real4(static_cast<dr_real>(s.contact_param[0]), static_cast<dr_real>(s.contact_param[1]),
                    static_cast<dr_real>(s.contact_param[2]), static_cast<dr_real>(s.contact_param[3]));
  d.cells = reinterpret_cast<dr_int*>(s.cells);
  d.cell_start = reinterpret_cast<dr_int*>(s.cell_start);
  d.cell_end = reinterpret_cast<dr_int*>(s.cell_end);
  d.cb = s.cb;
  d.cm = s.cm;
  d.cloth_cells = reinterpret_cast<dr_int*>(s.cloth_cells);
  d.cloth_start = reinterpret_cast<dr_int*>(s.cloth_start);
  d.cloth_end = reinterpret_cast<dr_int*>(s.cloth_end);
  d.cloth_index = reinterpret_cast<const dr_int*>(s.cloth_index);
  return d;
}

// The force arguments beyond the springs (DR_FORCE_PASS in kernels.cl).
#define DR_FORCE_PASS(s)                                                                                        \
  (s).has_tris, (s).tri_offsets, (s).vertex_tris, (s).tri_v, (s).tri_param, (s).dem, (s).grid, (s).radius,      \
      (s).cells, (s).cell_start, (s).cell_end, (s).contact_param

static __device__ __forceinline__ dr_long thread_index() {
  return static_cast<dr_long>(blockIdx.x) * blockDim.x + threadIdx.x;
}

// ---- kernels -------------------------------------------------------------------------

// __grid_constant__: the body indexes the terms through a pointer; without it nvcc copies
// the whole parameter struct to per-thread local memory first.
__global__ void k_combine(dr_long count, dr_real4* out, const dr_real4* base, int nterms,
                          const __grid_constant__ CombineTerms t) {
  const dr_long i = thread_index();
  if (i < count) out[i] = dr_combine_entry(base[i], t.coef, t.terms, nterms, i);
}

__global__ void __launch_bounds__(DR_REDUCE_WG) k_dot_partial(dr_long count, const dr_real4* a, const dr_real4* b,
                                                              dr_acc* partial) {
  __shared__ dr_acc buf[DR_REDUCE_WG];
  dr_dot_group(a, b, count, blockIdx.x, gridDim.x, threadIdx.x, buf, partial);
}

__global__ void __launch_bounds__(DR_REDUCE_WG) k_scaled_error_partial(dr_long count, const dr_real4* e,
                                                                       const dr_real4* y0, const dr_real4* y1,
                                                                       dr_acc* partial) {
  __shared__ dr_acc buf[DR_REDUCE_WG];
  dr_scaled_error_group(e, y0, y1, count, blockIdx.x, gridDim.x, threadIdx.x, buf, partial);
}

__global__ void __launch_bounds__(DR_REDUCE_WG) k_unstable_partial(dr_long n, const dr_real4* state, dr_acc cx,
                                                                   dr_acc cy, dr_acc cz, dr_acc limit,
                                                                   dr_long* partial) {
  __shared__ dr_long buf[DR_REDUCE_WG];
  dr_unstable_group(state, n, cx, cy, cz, limit, blockIdx.x, gridDim.x, threadIdx.x, buf, partial);
}

__global__ void __launch_bounds__(DR_REDUCE_WG) k_motion_partial(dr_long n, const dr_real4* state, const dr_real4* ref,
                                                                 dr_acc* partial) {
  __shared__ dr_acc buf[2 * DR_REDUCE_WG];
  dr_motion_group(state, ref, n, blockIdx.x, gridDim.x, threadIdx.x, buf, partial);
}

__global__ void k_kick_drift(DevSystem s, dr_real4* state, const dr_real4* deriv, dr_real hk, dr_real hd) {
  const dr_long i = thread_index();
  if (i < s.n) dr_kick_drift_slot(state, deriv, s.n, i, hk, hd);
}

__global__ void k_derivative(DevSystem s, const dr_real4* state, dr_real4* deriv) {
  const dr_long i = thread_index();
  if (i < s.n)
    dr_derivative_slot(state, deriv, s.n, i, s.gravity, s.drag, s.link_offsets, s.link_other, s.link_param,
                       DR_FORCE_PASS(s));
}

__global__ void k_collide(DevSystem s, const dr_real4* before, dr_real4* after, dr_real dt) {
  const dr_long i = thread_index();
  if (i < s.n)
    dr_collide_slot(before, after, s.n, i, s.radius, dt, s.planes, s.n_planes, s.spheres, s.n_spheres, s.boxes,
                    s.n_boxes);
}

// records: (slot | emitter << 32, index, id) triples, slots distinct
__global__ void k_spawn(DevSystem s, dr_long count, const dr_ulong* records, dr_real4* state) {
  const dr_long r = thread_index();
  if (r >= count) return;
  const dr_ulong key = records[3 * r];
  dr_spawn_one(state, s.radius, s.ids, s.n, static_cast<dr_long>(key & 0xFFFFFFFFu), static_cast<dr_uint>(key >> 32),
               records[3 * r + 1], static_cast<dr_long>(records[3 * r + 2]), s.emitters, s.seeds);
}

__global__ void k_kill(DevSystem s, dr_long count, const dr_int* slots, dr_real4* state) {
  const dr_long r = thread_index();
  if (r < count) dr_kill_one(state, s.ids, s.n, slots[r]);
}

__global__ void k_kill_ids(DevSystem s, dr_real4* state, const dr_long* sorted_ids, dr_long count) {
  const dr_long i = thread_index();
  if (i < s.n) dr_kill_ids_slot(state, s.n, i, s.ids, sorted_ids, count);
}

__global__ void k_grid_keys(DevSystem s, const dr_real4* state, dr_uint* keys, dr_int* index) {
  const dr_long k = thread_index();
  if (k < s.grid.m)
    dr_grid_keys_entry(state, s.n, s.grid, k, s.origin, s.inv_cell, s.sentinel, keys, index, s.cells);
}

__global__ void k_grid_cells(DevSystem s, const dr_uint* keys) {
  const dr_long k = thread_index();
  if (k < s.grid.m) dr_grid_cells_entry(keys, s.grid.m, k, s.sentinel, s.cell_start, s.cell_end);
}

// The reorder into a second, full-size copy of the state, radii, ids and cells (slots
// [0, b) as they are, the sortable range gathered into sorted order), which the host then
// swaps with the originals: one pass over each array, not the gather + copy back of the
// shared dr_reorder_gather_entry / dr_reorder_scatter_entry (OpenCL), whose scratch is
// sortable-range sized. Measured 1.9x faster at 10^6 spheres (kernels/cuda/PERFORMANCE.md).
// Slot t of k_reorder_swap (t < n).
static __device__ __forceinline__ void reorder_swap_slot(const DevSystem& s, const dr_real4* state, dr_int* index,
                                                         dr_real4* to_state, dr_real* to_radius, dr_long* to_ids,
                                                         int4* to_cells, dr_long t) {
  const dr_long n = s.n, b = s.grid.b;
  dr_long from = t;
  if (t >= b) {
    const dr_long k = t - b, src = index[k];
    from = b + src;
    to_cells[k] = reinterpret_cast<const int4*>(s.cells)[src];
    index[k] = static_cast<dr_int>(k);
  }
  to_state[t] = state[from];
  to_state[n + t] = state[n + from];
  to_radius[t] = s.radius[from];
  to_ids[t] = s.ids[from];
}

__global__ void k_reorder_swap(DevSystem s, const dr_real4* state, dr_int* index, dr_real4* to_state,
                               dr_real* to_radius, dr_long* to_ids, int4* to_cells) {
  const dr_long t = thread_index();
  if (t < s.n) reorder_swap_slot(s, state, index, to_state, to_radius, to_ids, to_cells, t);
}

// The whole broad phase of a small system in one thread block (m <= kSmallSortPairs):
// keys, the cell ranges cleared, the block sort (in place: small_sort.cuh), the ranges,
// and the reorder into the scratch copies. Five launches (keys, sort, memset, cells,
// reorder) become one, through the same per-entry bodies, so the same bits; at 10^3
// spheres a step is launches, not bytes. __syncthreads orders each phase's global
// writes before the next phase's reads (they are all this block's).
__global__ void __launch_bounds__(::drape::cuda::kSmallSortThreads)
    k_small_broad_phase(DevSystem s, const dr_real4* state, dr_uint* keys, dr_int* index, dr_real4* to_state,
                        dr_real* to_radius, dr_long* to_ids, int4* to_cells, int end_bit) {
  __shared__ ::drape::cuda::SmallSort::TempStorage temp;
  const dr_long m = s.grid.m, stride = blockDim.x, first = threadIdx.x;
  for (dr_long k = first; k < m; k += stride)
    dr_grid_keys_entry(state, s.n, s.grid, k, s.origin, s.inv_cell, s.sentinel, keys, index, s.cells);
  for (dr_long c = first; c < static_cast<dr_long>(s.sentinel); c += stride) {
    s.cell_start[c] = 0;
    s.cell_end[c] = 0;
  }
  __syncthreads();
  ::drape::cuda::block_sort_pairs(temp, keys, index, keys, index, static_cast<int>(m), end_bit);
  __syncthreads();
  for (dr_long k = first; k < m; k += stride) dr_grid_cells_entry(keys, m, k, s.sentinel, s.cell_start, s.cell_end);
  for (dr_long t = first; t < s.n; t += stride)
    reorder_swap_slot(s, state, index, to_state, to_radius, to_ids, to_cells, t);
}

__global__ void k_contact_count(DevSystem s, const dr_real4* state, int all, dr_int* count) {
  const dr_long k = thread_index();
  if (k < s.grid.m)
    count[k] = dr_contact_count_slot(state, s.n, s.radius, s.cells, s.cell_start, s.cell_end, s.grid, s.grid.b + k, all);
}

__global__ void __launch_bounds__(DR_REDUCE_WG) k_count_sum_partial(dr_long m, const dr_int* count,
                                                                    dr_long* partial) {
  __shared__ dr_long buf[DR_REDUCE_WG];
  dr_count_sum_group(count, m, blockIdx.x, gridDim.x, threadIdx.x, buf, partial);
}

__global__ void k_contact_pairs(DevSystem s, const dr_real4* state, const dr_long* offsets, dr_int* out) {
  const dr_long k = thread_index();
  if (k < s.grid.m)
    dr_contact_pairs_slot(state, s.n, s.radius, s.cells, s.cell_start, s.cell_end, s.grid, s.grid.b + k, offsets[k], out);
}

__global__ void k_impulse_counts(DevSystem s, const dr_real4* state, dr_int* count, dr_int* approach) {
  const dr_long k = thread_index();
  if (k >= s.grid.m) return;
  dr_int c, a;
  dr_impulse_counts_slot(state, s.n, s.radius, s.cells, s.cell_start, s.cell_end, s.grid, s.grid.b + k, &c, &a);
  count[k] = c;
  approach[k] = a;
}

__global__ void k_impulse_sweep(DevSystem s, const dr_real4* old, dr_real4* state, const dr_int* count,
                                const dr_int* approach) {
  const dr_long k = thread_index();
  if (k < s.grid.m)
    dr_impulse_slot(old, state, s.n, s.radius, s.cells, s.cell_start, s.cell_end, count, approach, s.grid,
                    s.contact_param, s.grid.b + k);
}

__global__ void k_implicit_matvec(DevSystem s, const dr_real4* state, dr_real h, const dr_real4* in, dr_real4* out) {
  const dr_long i = thread_index();
  if (i < s.n)
    out[i] = dr_implicit_matvec_slot(state, s.n, i, h, s.drag, in, s.link_offsets, s.link_other, s.link_param);
}

__global__ void k_implicit_rhs(DevSystem s, const dr_real4* state, dr_real h, dr_real4* rhs) {
  const dr_long i = thread_index();
  if (i < s.n)
    rhs[i] = dr_implicit_rhs_slot(state, s.n, i, h, s.gravity, s.drag, s.link_offsets, s.link_other, s.link_param,
                                  DR_FORCE_PASS(s));
}

__global__ void k_implicit_diagonal(DevSystem s, const dr_real4* state, dr_real h, dr_real4* blocks) {
  const dr_long i = thread_index();
  if (i < s.n)
    dr_implicit_diagonal_slot(state, s.n, i, h, s.drag, s.link_offsets, s.link_other, s.link_param, blocks);
}

__global__ void k_implicit_precondition_kept(dr_long n, const dr_real4* blocks, const dr_real4* in, dr_real4* out) {
  const dr_long i = thread_index();
  if (i < n) out[i] = dr_implicit_precondition_kept(blocks, i, in[i]);
}

// float32: at most 56 registers (9 blocks of kElementBlock = 128 per SM, 36 resident
// warps, as the pass had before the colliders joined it): uncapped, the colliders' code
// lifts it to 68 registers (28 warps), and the DEM gather is latency bound. ptxas (CUDA
// 13, sm_90) then spills 40 bytes a thread (the start-of-step x, v kept across the
// gather), which stay in L1. float64 is left uncapped (122 registers; a cap at 56 spills
// 1.4 kB a thread).
#ifdef DR_REAL_IS_DOUBLE
#define DR_SYMPLECTIC_MIN_BLOCKS 1
#else
#define DR_SYMPLECTIC_MIN_BLOCKS 9
#endif
__global__ void __launch_bounds__(kElementBlock, DR_SYMPLECTIC_MIN_BLOCKS)
    k_symplectic_euler(DevSystem s, const dr_real4* state, dr_real4* out, dr_real h, int with_colliders) {
  const dr_long i = thread_index();
  if (i < s.n)
    dr_symplectic_euler_slot(state, out, s.n, i, h, s.gravity, s.drag, s.link_offsets, s.link_other, s.link_param,
                             DR_FORCE_PASS(s), s.planes, with_colliders ? s.n_planes : 0, s.spheres,
                             with_colliders ? s.n_spheres : 0, s.boxes, with_colliders ? s.n_boxes : 0);
}

__global__ void __launch_bounds__(DR_REDUCE_WG) k_matvec_dot_partial(DevSystem s, const dr_real4* state, dr_real h,
                                                                     const dr_real4* p, dr_real4* out,
                                                                     dr_acc* partial) {
  __shared__ dr_acc buf[DR_REDUCE_WG];
  dr_matvec_dot_group(state, s.n, h, s.drag, p, out, s.link_offsets, s.link_other, s.link_param, blockIdx.x,
                      gridDim.x, threadIdx.x, buf, partial);
}

__global__ void __launch_bounds__(DR_REDUCE_WG) k_cg_advance_partial(dr_long n, const dr_real4* blocks, dr_real alpha,
                                                                     dr_real nalpha, dr_real4* x, dr_real4* r,
                                                                     dr_real4* z, const dr_real4* p,
                                                                     const dr_real4* ap, dr_acc* partial) {
  __shared__ dr_acc buf[2 * DR_REDUCE_WG];
  dr_cg_advance_group(blocks, n, alpha, nalpha, x, r, z, p, ap, blockIdx.x, gridDim.x, threadIdx.x, buf, partial);
}

// ---- the CG loop with its scalars on the device (dr_cg.h): every pass returns at once
// when the loop has stopped (a uniform branch: cg is the same for every thread).
__global__ void __launch_bounds__(DR_REDUCE_WG) k_cg_loop_matvec_dot(DevSystem s, const dr_real4* state, dr_real h,
                                                                     const dr_real4* p, dr_real4* out,
                                                                     const dr_acc* cg, dr_acc* partial) {
  __shared__ dr_acc buf[DR_REDUCE_WG];
  if (!dr_cg_running(cg)) return;
  dr_matvec_dot_group(state, s.n, h, s.drag, p, out, s.link_offsets, s.link_other, s.link_param, blockIdx.x,
                      gridDim.x, threadIdx.x, buf, partial);
}

__global__ void k_cg_loop_curvature(dr_acc* cg, const dr_acc* partial, dr_long groups) {
  dr_cg_curvature(cg, partial, groups);
}

__global__ void __launch_bounds__(DR_REDUCE_WG) k_cg_loop_advance(dr_long n, const dr_real4* blocks, const dr_acc* cg,
                                                                  dr_real4* x, dr_real4* r, dr_real4* z,
                                                                  const dr_real4* p, const dr_real4* ap,
                                                                  dr_acc* partial) {
  __shared__ dr_acc buf[2 * DR_REDUCE_WG];
  if (!dr_cg_running(cg)) return;
  const dr_acc alpha = cg[DR_CG_ALPHA];  // cast as implicit_cg_advance's launcher casts its alpha
  dr_cg_advance_group(blocks, n, (dr_real)alpha, (dr_real)(-alpha), x, r, z, p, ap, blockIdx.x, gridDim.x,
                      threadIdx.x, buf, partial);
}

__global__ void k_cg_loop_residual(dr_acc* cg, const dr_acc* partial, dr_long groups) {
  dr_cg_residual(cg, partial, groups);
}

__global__ void k_cg_loop_direction(dr_long n, const dr_acc* cg, const dr_real4* z, dr_real4* p) {
  const dr_long i = thread_index();
  if (i < n && dr_cg_running(cg)) dr_cg_direction_entry(cg, z, p, i);
}

__global__ void k_implicit_update(DevSystem s, dr_real4* state, const dr_real4* dv, dr_real h) {
  const dr_long i = thread_index();
  if (i < s.n) dr_implicit_update_slot(state, dv, s.n, i, h);
}

// ---- cloth against free particles (dr_cloth_contacts.h) ------------------------------

// The cloth grid: the particle grid's keys over the cloth range.
__global__ void k_cloth_grid_keys(DevSystem s, const dr_real4* state, dr_uint* keys, dr_int* index) {
  const dr_long k = thread_index();
  dr_grid g = s.grid;
  g.b = s.cb;
  g.m = s.cm;
  if (k < s.cm) dr_grid_keys_entry(state, s.n, g, k, s.origin, s.inv_cell, s.sentinel, keys, index, s.cloth_cells);
}

__global__ void k_cloth_grid_cells(DevSystem s, const dr_uint* keys) {
  const dr_long k = thread_index();
  if (k < s.cm) dr_grid_cells_entry(keys, s.cm, k, s.sentinel, s.cloth_start, s.cloth_end);
}

// What a side reads: side 0 = cloth vertices over the particle grid, 1 = the reverse.
struct DevCross {
  dr_xside x;
  dr_long own_b, own_m;
  const dr_int* own_cells;
  const dr_int* ostart;
  const dr_int* oend;
  const dr_int* oindex;
};
static __device__ __forceinline__ DevCross dev_cross(const DevSystem& s, int side) {
  DevCross c;
  c.x = dr_make_cross(side, s.grid, s.cb, s.cm);
  c.own_b = side == 0 ? s.cb : s.grid.b;
  c.own_m = side == 0 ? s.cm : s.grid.m;
  c.own_cells = side == 0 ? s.cloth_cells : s.cells;
  c.ostart = side == 0 ? s.cell_start : s.cloth_start;
  c.oend = side == 0 ? s.cell_end : s.cloth_end;
  c.oindex = s.cloth_index;
  return c;
}

__global__ void k_cross_counts(DevSystem s, const dr_real4* state, int side, int accumulate, dr_int* count,
                               dr_int* approach) {
  const DevCross c = dev_cross(s, side);
  const dr_long k = thread_index();
  if (k >= c.own_m) return;
  dr_int n_c, n_a;
  dr_cross_counts_entry(state, s.n, s.radius, s.grid, c.x, c.own_cells, c.own_b, k, c.ostart, c.oend, c.oindex, &n_c,
                        &n_a);
  count[k] = accumulate ? count[k] + n_c : n_c;
  approach[k] = accumulate ? approach[k] + n_a : n_a;
}

__global__ void k_cross_pairs(DevSystem s, const dr_real4* state, const dr_long* offsets, dr_int* out) {
  const DevCross c = dev_cross(s, 0);
  const dr_long k = thread_index();
  if (k < c.own_m)
    dr_cross_pairs_entry(state, s.n, s.radius, s.grid, c.x, c.own_cells, c.own_b, k, c.ostart, c.oend, c.oindex,
                         offsets[k], out);
}

__global__ void k_cross_dem_add(DevSystem s, const dr_real4* state, dr_real4* out, dr_long off, int times_w, dr_real h,
                                int side) {
  const DevCross c = dev_cross(s, side);
  const dr_long k = thread_index();
  if (k < c.own_m)
    dr_cross_dem_add_entry(state, s.n, out, off, times_w, h, s.radius, s.grid, c.x, c.own_cells, c.own_b, k, c.ostart,
                           c.oend, c.oindex, s.contact_param);
}

__global__ void k_cross_impulse(DevSystem s, const dr_real4* old, dr_real4* state, int side, const dr_int* count,
                                const dr_int* approach, const dr_int* other_count, const dr_int* other_approach) {
  const DevCross c = dev_cross(s, side);
  const dr_long k = thread_index();
  if (k < c.own_m)
    dr_cross_impulse_entry(old, state, s.n, s.radius, s.grid, c.x, c.own_cells, c.own_b, k, c.ostart, c.oend,
                           c.oindex, count, approach, other_count, other_approach, s.contact_param);
}

// ---- launchers -----------------------------------------------------------------------

static unsigned blocks_for(dr_long items) {
  return static_cast<unsigned>((items + kElementBlock - 1) / kElementBlock);
}

static cudaError_t combine(cudaStream_t stream, std::int64_t count, void* out, const void* base, int nterms, const void* const* terms,
                           const double* coef) {
  CombineTerms t;
  for (int k = 0; k < DR_MAX_COMBINE_TERMS; ++k) {
    const bool used = k < nterms;
    t.terms[k] = static_cast<const dr_real4*>(used ? terms[k] : base);
    t.coef[k] = static_cast<dr_real>(used ? coef[k] : 0.0);
  }
  k_combine<<<blocks_for(count), kElementBlock, 0, stream>>>(count, static_cast<dr_real4*>(out),
                                                  static_cast<const dr_real4*>(base), nterms, t);
  return cudaGetLastError();
}

static cudaError_t dot_partial(cudaStream_t stream, std::int64_t count, const void* a, const void* b, std::int64_t groups,
                               double* partial) {
  k_dot_partial<<<static_cast<unsigned>(groups), DR_REDUCE_WG, 0, stream>>>(count, static_cast<const dr_real4*>(a),
                                                                 static_cast<const dr_real4*>(b), partial);
  return cudaGetLastError();
}

static cudaError_t scaled_error_partial(cudaStream_t stream, std::int64_t count, const void* e, const void* y0, const void* y1,
                                        std::int64_t groups, double* partial) {
  k_scaled_error_partial<<<static_cast<unsigned>(groups), DR_REDUCE_WG, 0, stream>>>(
      count, static_cast<const dr_real4*>(e), static_cast<const dr_real4*>(y0), static_cast<const dr_real4*>(y1),
      partial);
  return cudaGetLastError();
}

static cudaError_t motion_partial(cudaStream_t stream, std::int64_t n, const void* state, const void* ref,
                                  std::int64_t groups, double* partial) {
  k_motion_partial<<<static_cast<unsigned>(groups), DR_REDUCE_WG, 0, stream>>>(
      n, static_cast<const dr_real4*>(state), static_cast<const dr_real4*>(ref), partial);
  return cudaGetLastError();
}

static cudaError_t unstable_partial(const SystemArgs& s, const void* state, const double center[3], double limit,
                                    std::int64_t groups, long long* partial) {
  k_unstable_partial<<<static_cast<unsigned>(groups), DR_REDUCE_WG, 0, s.stream>>>(
      s.n, static_cast<const dr_real4*>(state), center[0], center[1], center[2], limit, partial);
  return cudaGetLastError();
}

static cudaError_t kick_drift(const SystemArgs& s, void* state, const void* deriv, double h_kick, double h_drift) {
  k_kick_drift<<<blocks_for(s.n), kElementBlock, 0, s.stream>>>(dev_system(s), static_cast<dr_real4*>(state),
                                                   static_cast<const dr_real4*>(deriv), static_cast<dr_real>(h_kick),
                                                   static_cast<dr_real>(h_drift));
  return cudaGetLastError();
}

static cudaError_t derivative(const SystemArgs& s, const void* state, void* deriv) {
  k_derivative<<<blocks_for(s.n), kElementBlock, 0, s.stream>>>(dev_system(s), static_cast<const dr_real4*>(state),
                                                   static_cast<dr_real4*>(deriv));
  return cudaGetLastError();
}

static cudaError_t collide(const SystemArgs& s, const void* before, void* after, double dt) {
  k_collide<<<blocks_for(s.n), kElementBlock, 0, s.stream>>>(dev_system(s), static_cast<const dr_real4*>(before),
                                                static_cast<dr_real4*>(after), static_cast<dr_real>(dt));
  return cudaGetLastError();
}

static cudaError_t spawn(const SystemArgs& s, std::int64_t count, const std::uint64_t* records, void* state) {
  k_spawn<<<blocks_for(count), kElementBlock, 0, s.stream>>>(dev_system(s), count, reinterpret_cast<const dr_ulong*>(records),
                                                static_cast<dr_real4*>(state));
  return cudaGetLastError();
}

static cudaError_t kill(const SystemArgs& s, std::int64_t count, const std::int32_t* slots, void* state) {
  k_kill<<<blocks_for(count), kElementBlock, 0, s.stream>>>(dev_system(s), count, reinterpret_cast<const dr_int*>(slots),
                                               static_cast<dr_real4*>(state));
  return cudaGetLastError();
}

static cudaError_t implicit_matvec(const SystemArgs& s, const void* state, double h, const void* in, void* out) {
  k_implicit_matvec<<<blocks_for(s.n), kElementBlock, 0, s.stream>>>(dev_system(s), static_cast<const dr_real4*>(state),
                                                        static_cast<dr_real>(h), static_cast<const dr_real4*>(in),
                                                        static_cast<dr_real4*>(out));
  return cudaGetLastError();
}

static cudaError_t implicit_rhs(const SystemArgs& s, const void* state, double h, void* rhs) {
  k_implicit_rhs<<<blocks_for(s.n), kElementBlock, 0, s.stream>>>(dev_system(s), static_cast<const dr_real4*>(state),
                                                     static_cast<dr_real>(h), static_cast<dr_real4*>(rhs));
  return cudaGetLastError();
}

static cudaError_t symplectic_euler(const SystemArgs& s, const void* state, void* out, double h, bool with_colliders) {
  k_symplectic_euler<<<blocks_for(s.n), kElementBlock, 0, s.stream>>>(dev_system(s), static_cast<const dr_real4*>(state),
                                                                      static_cast<dr_real4*>(out),
                                                                      static_cast<dr_real>(h), with_colliders ? 1 : 0);
  return cudaGetLastError();
}

static cudaError_t implicit_diagonal(const SystemArgs& s, const void* state, double h, void* blocks) {
  k_implicit_diagonal<<<blocks_for(s.n), kElementBlock, 0, s.stream>>>(dev_system(s), static_cast<const dr_real4*>(state),
                                                                       static_cast<dr_real>(h),
                                                                       static_cast<dr_real4*>(blocks));
  return cudaGetLastError();
}

static cudaError_t implicit_precondition_kept(const SystemArgs& s, const void* blocks, const void* in, void* out) {
  k_implicit_precondition_kept<<<blocks_for(s.n), kElementBlock, 0, s.stream>>>(
      s.n, static_cast<const dr_real4*>(blocks), static_cast<const dr_real4*>(in), static_cast<dr_real4*>(out));
  return cudaGetLastError();
}

static cudaError_t matvec_dot_partial(const SystemArgs& s, const void* state, double h, const void* p, void* out,
                                      std::int64_t groups, double* partial) {
  k_matvec_dot_partial<<<static_cast<unsigned>(groups), DR_REDUCE_WG, 0, s.stream>>>(
      dev_system(s), static_cast<const dr_real4*>(state), static_cast<dr_real>(h), static_cast<const dr_real4*>(p),
      static_cast<dr_real4*>(out), partial);
  return cudaGetLastError();
}

static cudaError_t cg_advance_partial(const SystemArgs& s, const void* blocks, double alpha, void* x, void* r, void* z,
                                      const void* p, const void* ap, std::int64_t groups, double* partial) {
  k_cg_advance_partial<<<static_cast<unsigned>(groups), DR_REDUCE_WG, 0, s.stream>>>(
      s.n, static_cast<const dr_real4*>(blocks), static_cast<dr_real>(alpha), static_cast<dr_real>(-alpha),
      static_cast<dr_real4*>(x), static_cast<dr_real4*>(r), static_cast<dr_real4*>(z), static_cast<const dr_real4*>(p),
      static_cast<const dr_real4*>(ap), partial);
  return cudaGetLastError();
}

static cudaError_t cg_loop_iteration(const SystemArgs& s, const void* state, double h, const void* blocks, void* x,
                                     void* r, void* z, void* p, void* ap, double* cg, std::int64_t groups,
                                     double* partial) {
  const auto g = static_cast<unsigned>(groups);
  k_cg_loop_matvec_dot<<<g, DR_REDUCE_WG, 0, s.stream>>>(dev_system(s), static_cast<const dr_real4*>(state),
                                                         static_cast<dr_real>(h), static_cast<const dr_real4*>(p),
                                                         static_cast<dr_real4*>(ap), cg, partial);
  k_cg_loop_curvature<<<1, 1, 0, s.stream>>>(cg, partial, groups);
  k_cg_loop_advance<<<g, DR_REDUCE_WG, 0, s.stream>>>(
      s.n, static_cast<const dr_real4*>(blocks), cg, static_cast<dr_real4*>(x), static_cast<dr_real4*>(r),
      static_cast<dr_real4*>(z), static_cast<const dr_real4*>(p), static_cast<const dr_real4*>(ap), partial);
  k_cg_loop_residual<<<1, 1, 0, s.stream>>>(cg, partial, groups);
  k_cg_loop_direction<<<blocks_for(s.n), kElementBlock, 0, s.stream>>>(s.n, cg, static_cast<const dr_real4*>(z),
                                                                      static_cast<dr_real4*>(p));
  return cudaGetLastError();
}

static cudaError_t implicit_update(const SystemArgs& s, void* state, const void* dv, double h) {
  k_implicit_update<<<blocks_for(s.n), kElementBlock, 0, s.stream>>>(dev_system(s), static_cast<dr_real4*>(state),
                                                        static_cast<const dr_real4*>(dv), static_cast<dr_real>(h));
  return cudaGetLastError();
}

static cudaError_t kill_ids(const SystemArgs& s, void* state, const std::int64_t* sorted_ids, std::int64_t count) {
  k_kill_ids<<<blocks_for(s.n), kElementBlock, 0, s.stream>>>(dev_system(s), static_cast<dr_real4*>(state),
                                                 reinterpret_cast<const dr_long*>(sorted_ids), count);
  return cudaGetLastError();
}

static cudaError_t grid_keys(const SystemArgs& s, const void* state, std::uint32_t* keys, std::int32_t* index) {
  if (s.m <= 0) return cudaSuccess;
  k_grid_keys<<<blocks_for(s.m), kElementBlock, 0, s.stream>>>(dev_system(s), static_cast<const dr_real4*>(state),
                                                  reinterpret_cast<dr_uint*>(keys), reinterpret_cast<dr_int*>(index));
  return cudaGetLastError();
}

static cudaError_t grid_cells(const SystemArgs& s, const std::uint32_t* keys) {
  if (s.m <= 0) return cudaSuccess;
  k_grid_cells<<<blocks_for(s.m), kElementBlock, 0, s.stream>>>(dev_system(s), reinterpret_cast<const dr_uint*>(keys));
  return cudaGetLastError();
}

static cudaError_t grid_reorder(const SystemArgs& s, void* state, std::int32_t* index, const ReorderScratch& tmp) {
  if (s.m <= 0) return cudaSuccess;
  k_reorder_swap<<<blocks_for(s.n), kElementBlock, 0, s.stream>>>(
      dev_system(s), static_cast<const dr_real4*>(state), reinterpret_cast<dr_int*>(index),
      static_cast<dr_real4*>(tmp.state), static_cast<dr_real*>(tmp.radius), reinterpret_cast<dr_long*>(tmp.ids),
      reinterpret_cast<int4*>(tmp.cells));
  return cudaGetLastError();
}

static cudaError_t small_broad_phase(const SystemArgs& s, const void* state, std::uint32_t* keys, std::int32_t* index,
                                     const ReorderScratch& tmp, int end_bit) {
  if (s.m <= 0) return cudaSuccess;
  if (s.m > kSmallSortPairs) return cudaErrorInvalidValue;
  k_small_broad_phase<<<1, kSmallSortThreads, 0, s.stream>>>(
      dev_system(s), static_cast<const dr_real4*>(state), reinterpret_cast<dr_uint*>(keys),
      reinterpret_cast<dr_int*>(index), static_cast<dr_real4*>(tmp.state), static_cast<dr_real*>(tmp.radius),
      reinterpret_cast<dr_long*>(tmp.ids), reinterpret_cast<int4*>(tmp.cells), end_bit);
  return cudaGetLastError();
}

static cudaError_t contact_count(const SystemArgs& s, const void* state, int all, std::int32_t* count) {
  if (s.m <= 0) return cudaSuccess;
  k_contact_count<<<blocks_for(s.m), kElementBlock, 0, s.stream>>>(dev_system(s), static_cast<const dr_real4*>(state), all,
                                                      reinterpret_cast<dr_int*>(count));
  return cudaGetLastError();
}

static cudaError_t count_sum_partial(cudaStream_t stream, std::int64_t m, const std::int32_t* count, std::int64_t groups,
                                     long long* partial) {
  k_count_sum_partial<<<static_cast<unsigned>(groups), DR_REDUCE_WG, 0, stream>>>(m, reinterpret_cast<const dr_int*>(count),
                                                                       reinterpret_cast<dr_long*>(partial));
  return cudaGetLastError();
}

static cudaError_t contact_pairs(const SystemArgs& s, const void* state, const std::int64_t* offsets,
                                 std::int32_t* out) {
  if (s.m <= 0) return cudaSuccess;
  k_contact_pairs<<<blocks_for(s.m), kElementBlock, 0, s.stream>>>(dev_system(s), static_cast<const dr_real4*>(state),
                                                      reinterpret_cast<const dr_long*>(offsets),
                                                      reinterpret_cast<dr_int*>(out));
  return cudaGetLastError();
}

static cudaError_t impulse_counts(const SystemArgs& s, const void* state, std::int32_t* count,
                                  std::int32_t* approach) {
  if (s.m <= 0) return cudaSuccess;
  k_impulse_counts<<<blocks_for(s.m), kElementBlock, 0, s.stream>>>(dev_system(s), static_cast<const dr_real4*>(state),
                                                       reinterpret_cast<dr_int*>(count),
                                                       reinterpret_cast<dr_int*>(approach));
  return cudaGetLastError();
}

static cudaError_t impulse_sweep(const SystemArgs& s, const void* old, void* state, const std::int32_t* count,
                                 const std::int32_t* approach) {
  if (s.m <= 0) return cudaSuccess;
  k_impulse_sweep<<<blocks_for(s.m), kElementBlock, 0, s.stream>>>(dev_system(s), static_cast<const dr_real4*>(old),
                                                      static_cast<dr_real4*>(state),
                                                      reinterpret_cast<const dr_int*>(count),
                                                      reinterpret_cast<const dr_int*>(approach));
  return cudaGetLastError();
}

#include "kernels/cuda/kernels_self_collision.cuh"

static cudaError_t cloth_grid_keys(const SystemArgs& s, const void* state, std::uint32_t* keys, std::int32_t* index) {
  if (s.cm <= 0) return cudaSuccess;
  k_cloth_grid_keys<<<blocks_for(s.cm), kElementBlock, 0, s.stream>>>(
      dev_system(s), static_cast<const dr_real4*>(state), reinterpret_cast<dr_uint*>(keys),
      reinterpret_cast<dr_int*>(index));
  return cudaGetLastError();
}

static cudaError_t cloth_grid_cells(const SystemArgs& s, const std::uint32_t* keys) {
  if (s.cm <= 0) return cudaSuccess;
  k_cloth_grid_cells<<<blocks_for(s.cm), kElementBlock, 0, s.stream>>>(dev_system(s),
                                                                       reinterpret_cast<const dr_uint*>(keys));
  return cudaGetLastError();
}

static dr_long cross_items(const SystemArgs& s, int side) { return side == 0 ? s.cm : s.m; }

static cudaError_t cross_counts(const SystemArgs& s, const void* state, int side, int accumulate, std::int32_t* count,
                                std::int32_t* approach) {
  if (s.cm <= 0 || cross_items(s, side) <= 0) return cudaSuccess;
  k_cross_counts<<<blocks_for(cross_items(s, side)), kElementBlock, 0, s.stream>>>(
      dev_system(s), static_cast<const dr_real4*>(state), side, accumulate, reinterpret_cast<dr_int*>(count),
      reinterpret_cast<dr_int*>(approach));
  return cudaGetLastError();
}

static cudaError_t cross_pairs(const SystemArgs& s, const void* state, const std::int64_t* offsets, std::int32_t* out) {
  if (s.cm <= 0) return cudaSuccess;
  k_cross_pairs<<<blocks_for(s.cm), kElementBlock, 0, s.stream>>>(dev_system(s), static_cast<const dr_real4*>(state),
                                                                  reinterpret_cast<const dr_long*>(offsets),
                                                                  reinterpret_cast<dr_int*>(out));
  return cudaGetLastError();
}

// Both sides, each slot adding its own force (disjoint slots: no ordering between them).
static cudaError_t cross_dem_add(const SystemArgs& s, const void* state, void* out, std::int64_t off, int times_w,
                                 double h) {
  if (s.cm <= 0) return cudaSuccess;
  for (int side = 0; side < 2; ++side) {
    if (cross_items(s, side) <= 0) continue;
    k_cross_dem_add<<<blocks_for(cross_items(s, side)), kElementBlock, 0, s.stream>>>(
        dev_system(s), static_cast<const dr_real4*>(state), static_cast<dr_real4*>(out), off, times_w,
        static_cast<dr_real>(h), side);
    const cudaError_t e = cudaGetLastError();
    if (e != cudaSuccess) return e;
  }
  return cudaSuccess;
}

static cudaError_t cross_impulse(const SystemArgs& s, const void* old, void* state, int side, const std::int32_t* count,
                                 const std::int32_t* approach, const std::int32_t* other_count,
                                 const std::int32_t* other_approach) {
  if (s.cm <= 0 || cross_items(s, side) <= 0) return cudaSuccess;
  k_cross_impulse<<<blocks_for(cross_items(s, side)), kElementBlock, 0, s.stream>>>(
      dev_system(s), static_cast<const dr_real4*>(old), static_cast<dr_real4*>(state), side,
      reinterpret_cast<const dr_int*>(count), reinterpret_cast<const dr_int*>(approach),
      reinterpret_cast<const dr_int*>(other_count), reinterpret_cast<const dr_int*>(other_approach));
  return cudaGetLastError();
}

static const Kernels& table() {
  static const Kernels k = {sizeof(dr_real), &combine, &dot_partial, &scaled_error_partial, &unstable_partial,
                            &kick_drift, &derivative, &collide, &spawn, &kill, &implicit_matvec, &implicit_rhs,
                            &implicit_update, &kill_ids, &grid_keys, &grid_cells,
                            &grid_reorder, &contact_count, &count_sum_partial, &contact_pairs, &impulse_counts,
                            &impulse_sweep, &self_keys, &self_cells, &self_counts, &self_sweep,
                            &cloth_grid_keys, &cloth_grid_cells, &cross_counts, &cross_pairs,
                            &cross_dem_add, &cross_impulse, &symplectic_euler, &implicit_diagonal,
                            &implicit_precondition_kept, &matvec_dot_partial, &cg_advance_partial,
                            &motion_partial, &small_broad_phase, &cg_loop_iteration};
  return k;
}
