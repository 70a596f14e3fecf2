/* OpenCL kernels: thin wrappers, global index -> the common per-slot body in
 * kernels/common/. Element-wise kernels are launched on a global size rounded up to
 * the work-group size, so each checks its index. */

__kernel void dr_combine(long count, __global dr_real4* out, __global const dr_real4* base, int nterms,
                         __global const dr_real4* t0, __global const dr_real4* t1, __global const dr_real4* t2,
                         __global const dr_real4* t3, __global const dr_real4* t4, __global const dr_real4* t5,
                         __global const dr_real4* t6, __global const dr_real4* t7, dr_real c0, dr_real c1,
                         dr_real c2, dr_real c3, dr_real c4, dr_real c5, dr_real c6, dr_real c7) {
  const long i = get_global_id(0);
  if (i >= count) return;
  __global const dr_real4* terms[DR_MAX_COMBINE_TERMS] = {t0, t1, t2, t3, t4, t5, t6, t7};
  const dr_real coef[DR_MAX_COMBINE_TERMS] = {c0, c1, c2, c3, c4, c5, c6, c7};
  out[i] = dr_combine_entry(base[i], coef, terms, nterms, i);
}

__kernel __attribute__((reqd_work_group_size(DR_REDUCE_WG, 1, 1))) void dr_dot_partial(
    long count, __global const dr_real4* a, __global const dr_real4* b, __global dr_acc* partial) {
  __local dr_acc buf[DR_REDUCE_WG];
  dr_dot_group(a, b, count, get_group_id(0), get_num_groups(0), get_local_id(0), buf, partial);
}

__kernel __attribute__((reqd_work_group_size(DR_REDUCE_WG, 1, 1))) void dr_scaled_error_partial(
    long count, __global const dr_real4* e, __global const dr_real4* y0, __global const dr_real4* y1,
    __global dr_acc* partial) {
  __local dr_acc buf[DR_REDUCE_WG];
  dr_scaled_error_group(e, y0, y1, count, get_group_id(0), get_num_groups(0), get_local_id(0), buf, partial);
}

__kernel __attribute__((reqd_work_group_size(DR_REDUCE_WG, 1, 1))) void dr_unstable_partial(
    long n, __global const dr_real4* state, dr_acc cx, dr_acc cy, dr_acc cz, dr_acc limit,
    __global long* partial) {
  __local long buf[DR_REDUCE_WG];
  dr_unstable_group(state, n, cx, cy, cz, limit, get_group_id(0), get_num_groups(0), get_local_id(0), buf, partial);
}

__kernel __attribute__((reqd_work_group_size(DR_REDUCE_WG, 1, 1))) void dr_motion_partial(
    long n, __global const dr_real4* state, __global const dr_real4* ref, __global dr_acc* partial) {
  __local dr_acc buf[2 * DR_REDUCE_WG];
  dr_motion_group(state, ref, n, get_group_id(0), get_num_groups(0), get_local_id(0), buf, partial);
}

__kernel void dr_kick_drift(long n, __global dr_real4* state, __global const dr_real4* deriv, dr_real h_kick,
                            dr_real h_drift) {
  const long i = get_global_id(0);
  if (i >= n) return;
  dr_kick_drift_slot(state, deriv, n, i, h_kick, h_drift);
}

/* The grid as kernel arguments: DR_GRID_ARGS in the signature, DR_GRID to rebuild it. */
#define DR_GRID_ARGS int g_mode, long g_dx, long g_dy, long g_dz, uint g_mask, long g_b, long g_m
#define DR_GRID dr_make_grid(g_mode, g_dx, g_dy, g_dz, g_mask, g_b, g_m)
/* Everything a force evaluation reads beyond the springs: triangles and DEM contacts. */
#define DR_FORCE_ARGS                                                                                             \
  int has_tris, __global const long *tri_offsets, __global const int *vertex_tris, __global const int *tri_v,     \
      __global const dr_real4 *tri_param, int dem, DR_GRID_ARGS, __global const dr_real *radius,                 \
      __global const int *cells, __global const int *cell_start, __global const int *cell_end, dr_real4 contact_param
#define DR_FORCE_PASS \
  has_tris, tri_offsets, vertex_tris, tri_v, tri_param, dem, DR_GRID, radius, cells, cell_start, cell_end, contact_param

__kernel void dr_derivative(long n, __global const dr_real4* state, __global dr_real4* deriv, dr_real4 gravity,
                            dr_real drag, __global const long* link_offsets, __global const int* link_other,
                            __global const dr_real4* link_param, DR_FORCE_ARGS) {
  const long i = get_global_id(0);
  if (i >= n) return;
  dr_derivative_slot(state, deriv, n, i, dr_xyz(gravity), drag, link_offsets, link_other, link_param, DR_FORCE_PASS);
}

/* n_planes = n_spheres = n_boxes = 0: without the colliders (dr_step.h). */
__kernel void dr_symplectic_euler(long n, __global const dr_real4* state, __global dr_real4* out, dr_real h,
                                  dr_real4 gravity, dr_real drag, __global const long* link_offsets,
                                  __global const int* link_other, __global const dr_real4* link_param,
                                  DR_FORCE_ARGS, __global const dr_real4* planes, int n_planes,
                                  __global const dr_real4* spheres, int n_spheres, __global const dr_real4* boxes,
                                  int n_boxes) {
  const long i = get_global_id(0);
  if (i >= n) return;
  dr_symplectic_euler_slot(state, out, n, i, h, dr_xyz(gravity), drag, link_offsets, link_other, link_param,
                           DR_FORCE_PASS, planes, n_planes, spheres, n_spheres, boxes, n_boxes);
}

__kernel void dr_collide(long n, __global const dr_real4* before, __global dr_real4* after,
                         __global const dr_real* radius, dr_real dt, __global const dr_real4* planes, int n_planes,
                         __global const dr_real4* spheres, int n_spheres, __global const dr_real4* boxes,
                         int n_boxes) {
  const long i = get_global_id(0);
  if (i >= n) return;
  dr_collide_slot(before, after, n, i, radius, dt, planes, n_planes, spheres, n_spheres, boxes, n_boxes);
}

/* records: (slot | emitter << 32, index, id) triples, slots distinct */
__kernel void dr_spawn(long count, __global const ulong* records, long n, __global dr_real4* state,
                       __global dr_real* radius, __global long* ids, __global const dr_real4* emitters,
                       __global const ulong* seeds) {
  const long r = get_global_id(0);
  if (r >= count) return;
  const ulong key = records[3 * r];
  dr_spawn_one(state, radius, ids, n, (long)(key & 0xFFFFFFFFu), (uint)(key >> 32), records[3 * r + 1],
               (long)records[3 * r + 2], emitters, seeds);
}

__kernel void dr_kill(long count, __global const int* slots, long n, __global dr_real4* state, __global long* ids) {
  const long r = get_global_id(0);
  if (r >= count) return;
  dr_kill_one(state, ids, n, slots[r]);
}

__kernel void dr_kill_ids(long n, __global dr_real4* state, __global long* ids, __global const long* sorted_ids,
                          long count) {
  const long i = get_global_id(0);
  if (i >= n) return;
  dr_kill_ids_slot(state, n, i, ids, sorted_ids, count);
}

__kernel void dr_implicit_matvec(long n, __global const dr_real4* state, dr_real h, dr_real drag,
                                 __global const dr_real4* in, __global dr_real4* out,
                                 __global const long* link_offsets, __global const int* link_other,
                                 __global const dr_real4* link_param) {
  const long i = get_global_id(0);
  if (i >= n) return;
  out[i] = dr_implicit_matvec_slot(state, n, i, h, drag, in, link_offsets, link_other, link_param);
}

__kernel void dr_implicit_rhs(long n, __global const dr_real4* state, dr_real h, dr_real4 gravity, dr_real drag,
                              __global dr_real4* rhs, __global const long* link_offsets,
                              __global const int* link_other, __global const dr_real4* link_param, DR_FORCE_ARGS) {
  const long i = get_global_id(0);
  if (i >= n) return;
  rhs[i] = dr_implicit_rhs_slot(state, n, i, h, dr_xyz(gravity), drag, link_offsets, link_other, link_param,
                                DR_FORCE_PASS);
}

__kernel void dr_implicit_diagonal(long n, __global const dr_real4* state, dr_real h, dr_real drag,
                                   __global const long* link_offsets, __global const int* link_other,
                                   __global const dr_real4* link_param, __global dr_real4* blocks) {
  const long i = get_global_id(0);
  if (i >= n) return;
  dr_implicit_diagonal_slot(state, n, i, h, drag, link_offsets, link_other, link_param, blocks);
}

__kernel void dr_implicit_precondition_apply(long n, __global const dr_real4* blocks, __global const dr_real4* in,
                                            __global dr_real4* out) {
  const long i = get_global_id(0);
  if (i >= n) return;
  out[i] = dr_implicit_precondition_kept(blocks, i, in[i]);
}

__kernel __attribute__((reqd_work_group_size(DR_REDUCE_WG, 1, 1))) void dr_matvec_dot_partial(
    long n, __global const dr_real4* state, dr_real h, dr_real drag, __global const dr_real4* p,
    __global dr_real4* out, __global const long* link_offsets, __global const int* link_other,
    __global const dr_real4* link_param, __global dr_acc* partial) {
  __local dr_acc buf[DR_REDUCE_WG];
  dr_matvec_dot_group(state, n, h, drag, p, out, link_offsets, link_other, link_param, get_group_id(0),
                      get_num_groups(0), get_local_id(0), buf, partial);
}

__kernel __attribute__((reqd_work_group_size(DR_REDUCE_WG, 1, 1))) void dr_cg_advance_partial(
    long n, __global const dr_real4* blocks, dr_real alpha, dr_real nalpha, __global dr_real4* x,
    __global dr_real4* r, __global dr_real4* z, __global const dr_real4* p, __global const dr_real4* ap,
    __global dr_acc* partial) {
  __local dr_acc buf[2 * DR_REDUCE_WG];
  dr_cg_advance_group(blocks, n, alpha, nalpha, x, r, z, p, ap, get_group_id(0), get_num_groups(0),
                      get_local_id(0), buf, partial);
}

/* ---- the CG loop with its scalars on the device (dr_cg.h): every pass returns at once
 * when the loop has stopped (uniformly: cg is the same for every work-item). */
__kernel __attribute__((reqd_work_group_size(DR_REDUCE_WG, 1, 1))) void dr_cg_loop_matvec_dot(
    long n, __global const dr_real4* state, dr_real h, dr_real drag, __global const dr_real4* p,
    __global dr_real4* out, __global const long* link_offsets, __global const int* link_other,
    __global const dr_real4* link_param, __global const dr_acc* cg, __global dr_acc* partial) {
  __local dr_acc buf[DR_REDUCE_WG];
  if (!dr_cg_running(cg)) return;
  dr_matvec_dot_group(state, n, h, drag, p, out, link_offsets, link_other, link_param, get_group_id(0),
                      get_num_groups(0), get_local_id(0), buf, partial);
}

__kernel void dr_cg_loop_curvature(__global dr_acc* cg, __global const dr_acc* partial, long groups) {
  if (get_global_id(0) == 0) dr_cg_curvature(cg, partial, groups);
}

__kernel __attribute__((reqd_work_group_size(DR_REDUCE_WG, 1, 1))) void dr_cg_loop_advance(
    long n, __global const dr_real4* blocks, __global const dr_acc* cg, __global dr_real4* x, __global dr_real4* r,
    __global dr_real4* z, __global const dr_real4* p, __global const dr_real4* ap, __global dr_acc* partial) {
  __local dr_acc buf[2 * DR_REDUCE_WG];
  if (!dr_cg_running(cg)) return;
  const dr_acc alpha = cg[DR_CG_ALPHA]; /* cast as implicit_cg_advance's host casts its alpha */
  dr_cg_advance_group(blocks, n, (dr_real)alpha, (dr_real)(-alpha), x, r, z, p, ap, get_group_id(0),
                      get_num_groups(0), get_local_id(0), buf, partial);
}

__kernel void dr_cg_loop_residual(__global dr_acc* cg, __global const dr_acc* partial, long groups) {
  if (get_global_id(0) == 0) dr_cg_residual(cg, partial, groups);
}

__kernel void dr_cg_loop_direction(long n, __global const dr_acc* cg, __global const dr_real4* z,
                                   __global dr_real4* p) {
  const long i = get_global_id(0);
  if (i < n && dr_cg_running(cg)) dr_cg_direction_entry(cg, z, p, i);
}

__kernel void dr_implicit_update(long n, __global dr_real4* state, __global const dr_real4* dv, dr_real h) {
  const long i = get_global_id(0);
  if (i >= n) return;
  dr_implicit_update_slot(state, dv, n, i, h);
}

/* ---- broad phase and contacts (kernels/common/dr_contacts.h; the sort: radix_sort.cl) -- */

__kernel void dr_grid_keys(long n, __global const dr_real4* state, DR_GRID_ARGS, dr_real4 origin, dr_real inv,
                           uint sentinel, __global uint* keys, __global int* index, __global int* cells) {
  const long k = get_global_id(0);
  if (k >= g_m) return;
  dr_grid_keys_entry(state, n, DR_GRID, k, dr_xyz(origin), inv, sentinel, keys, index, cells);
}

__kernel void dr_grid_cells(long m, __global const uint* keys, uint sentinel, __global int* cell_start,
                            __global int* cell_end) {
  const long k = get_global_id(0);
  if (k >= m) return;
  dr_grid_cells_entry(keys, m, k, sentinel, cell_start, cell_end);
}

__kernel void dr_reorder_gather(long n, __global const dr_real4* state, DR_GRID_ARGS, __global int* index,
                                __global const dr_real* radius, __global const long* ids, __global const int* cells,
                                __global dr_real4* tmp_state, __global dr_real* tmp_radius, __global long* tmp_ids,
                                __global int* tmp_cells) {
  const long k = get_global_id(0);
  if (k >= g_m) return;
  dr_reorder_gather_entry(state, n, DR_GRID, k, index, radius, ids, cells, tmp_state, tmp_radius, tmp_ids, tmp_cells);
}

__kernel void dr_reorder_scatter(long n, __global dr_real4* state, DR_GRID_ARGS, __global dr_real* radius,
                                 __global long* ids, __global int* cells, __global const dr_real4* tmp_state,
                                 __global const dr_real* tmp_radius, __global const long* tmp_ids,
                                 __global const int* tmp_cells) {
  const long k = get_global_id(0);
  if (k >= g_m) return;
  dr_reorder_scatter_entry(state, n, DR_GRID, k, radius, ids, cells, tmp_state, tmp_radius, tmp_ids, tmp_cells);
}

/* count[k] = contacts of slot b + k (all != 0: with every candidate; else only j > i). */
__kernel void dr_contact_count(long n, __global const dr_real4* state, __global const dr_real* radius,
                               __global const int* cells, __global const int* cell_start,
                               __global const int* cell_end, DR_GRID_ARGS, int all, __global int* count) {
  const long k = get_global_id(0);
  if (k >= g_m) return;
  count[k] = dr_contact_count_slot(state, n, radius, cells, cell_start, cell_end, DR_GRID, g_b + k, all);
}

__kernel __attribute__((reqd_work_group_size(DR_REDUCE_WG, 1, 1))) void dr_count_sum_partial(
    long m, __global const int* count, __global long* partial) {
  __local long buf[DR_REDUCE_WG];
  dr_count_sum_group(count, m, get_group_id(0), get_num_groups(0), get_local_id(0), buf, partial);
}

__kernel void dr_contact_pairs(long n, __global const dr_real4* state, __global const dr_real* radius,
                               __global const int* cells, __global const int* cell_start,
                               __global const int* cell_end, DR_GRID_ARGS, __global const long* offsets,
                               __global int* out) {
  const long k = get_global_id(0);
  if (k >= g_m) return;
  dr_contact_pairs_slot(state, n, radius, cells, cell_start, cell_end, DR_GRID, g_b + k, offsets[k], out);
}

/* The impulse sweep's counts at the sweep start: contacts and approaching contacts. */
__kernel void dr_impulse_counts(long n, __global const dr_real4* state, __global const dr_real* radius,
                                __global const int* cells, __global const int* cell_start,
                                __global const int* cell_end, DR_GRID_ARGS, __global int* count,
                                __global int* approach) {
  const long k = get_global_id(0);
  if (k >= g_m) return;
  int c, a;
  dr_impulse_counts_slot(state, n, radius, cells, cell_start, cell_end, DR_GRID, g_b + k, &c, &a);
  count[k] = c;
  approach[k] = a;
}

__kernel void dr_impulse_sweep(long n, __global const dr_real4* old, __global dr_real4* state,
                               __global const dr_real* radius, __global const int* cells,
                               __global const int* cell_start, __global const int* cell_end,
                               __global const int* count, __global const int* approach, DR_GRID_ARGS,
                               dr_real4 contact_param) {
  const long k = get_global_id(0);
  if (k >= g_m) return;
  dr_impulse_slot(old, state, n, radius, cells, cell_start, cell_end, count, approach, DR_GRID, contact_param,
                  g_b + k);
}

/* ---- cloth against free particles (kernels/common/dr_cloth_contacts.h) ----------------
 * The cloth grid reuses dr_grid_keys / dr_grid_cells and the radix sort on its own
 * buffers. DR_CROSS_ARGS: which side gathers (0: cloth vertices over particles, 1:
 * particles over cloth vertices), the cloth range, the own side's build-time cells and
 * the other side's cell ranges and (cloth) sorted vertex indices. Own position k runs
 * over the cloth range (side 0) or the sortable range (side 1). */
#define DR_CROSS_ARGS                                                                                    \
  int side, long cloth_b, long cloth_m, __global const int *own_cells, __global const int *other_start,       \
      __global const int *other_end, __global const int *other_index
#define DR_CROSS dr_make_cross(side, DR_GRID, cloth_b, cloth_m)
#define DR_CROSS_OWN_B (side == 0 ? cloth_b : g_b)
#define DR_CROSS_OWN_M (side == 0 ? cloth_m : g_m)

/* count/approach[k] = (accumulate: +=) the cross contacts of own position k. */
__kernel void dr_cross_counts(long n, __global const dr_real4* state, __global const dr_real* radius, DR_GRID_ARGS,
                              DR_CROSS_ARGS, int accumulate, __global int* count, __global int* approach) {
  const long k = get_global_id(0);
  if (k >= DR_CROSS_OWN_M) return;
  int c, a;
  dr_cross_counts_entry(state, n, radius, DR_GRID, DR_CROSS, own_cells, DR_CROSS_OWN_B, k, other_start, other_end,
                        other_index, &c, &a);
  count[k] = accumulate ? count[k] + c : c;
  approach[k] = accumulate ? approach[k] + a : a;
}

__kernel void dr_cross_pairs(long n, __global const dr_real4* state, __global const dr_real* radius, DR_GRID_ARGS,
                             DR_CROSS_ARGS, __global const long* offsets, __global int* out) {
  const long k = get_global_id(0);
  if (k >= DR_CROSS_OWN_M) return;
  dr_cross_pairs_entry(state, n, radius, DR_GRID, DR_CROSS, own_cells, DR_CROSS_OWN_B, k, other_start, other_end,
                       other_index, offsets[k], out);
}

__kernel void dr_cross_dem_add(long n, __global const dr_real4* state, __global dr_real4* out, long off, int times_w,
                               dr_real h, __global const dr_real* radius, DR_GRID_ARGS, DR_CROSS_ARGS,
                               dr_real4 contact_param) {
  const long k = get_global_id(0);
  if (k >= DR_CROSS_OWN_M) return;
  dr_cross_dem_add_entry(state, n, out, off, times_w, h, radius, DR_GRID, DR_CROSS, own_cells, DR_CROSS_OWN_B, k,
                         other_start, other_end, other_index, contact_param);
}

__kernel void dr_cross_impulse(long n, __global const dr_real4* old, __global dr_real4* state,
                               __global const dr_real* radius, DR_GRID_ARGS, DR_CROSS_ARGS, __global const int* count,
                               __global const int* approach, __global const int* other_count,
                               __global const int* other_approach, dr_real4 contact_param) {
  const long k = get_global_id(0);
  if (k >= DR_CROSS_OWN_M) return;
  dr_cross_impulse_entry(old, state, n, radius, DR_GRID, DR_CROSS, own_cells, DR_CROSS_OWN_B, k, other_start, other_end,
                         other_index, count, approach, other_count, other_approach, contact_param);
}
