/* The kernel entry points of both device APIs, once, in the shared dialect (DR_KERNEL,
 * DR_GLOBAL_ID, DR_LOCAL_ARRAY, ...: kernels/opencl/prelude.cl and kernels/cuda/prelude.cuh):
 * thin wrappers, item index -> the per-slot body of the other kernels/common headers.
 * Arguments are flat (buffers, integers, dr_real and dr_real4 values), so that the host
 * sets them one by one on either API. Every kernel here has one line in dr_kernel_list.h.
 * Element-wise kernels are launched on a size rounded up to DR_ELEMENT_WG, so each checks
 * its index; the DR_REDUCE_KERNELs run in groups of exactly DR_REDUCE_WG items. */

DR_KERNEL dr_combine(dr_long count, DR_GLOBAL dr_real4* out, DR_GLOBAL const dr_real4* base, int nterms,
                     DR_GLOBAL const dr_real4* t0, DR_GLOBAL const dr_real4* t1, DR_GLOBAL const dr_real4* t2,
                     DR_GLOBAL const dr_real4* t3, DR_GLOBAL const dr_real4* t4, DR_GLOBAL const dr_real4* t5,
                     DR_GLOBAL const dr_real4* t6, DR_GLOBAL const dr_real4* t7, dr_real c0, dr_real c1, dr_real c2,
                     dr_real c3, dr_real c4, dr_real c5, dr_real c6, dr_real c7) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= count) return;
  DR_GLOBAL const dr_real4* terms[DR_MAX_COMBINE_TERMS] = {t0, t1, t2, t3, t4, t5, t6, t7};
  const dr_real coef[DR_MAX_COMBINE_TERMS] = {c0, c1, c2, c3, c4, c5, c6, c7};
  out[i] = dr_combine_entry(base[i], coef, terms, nterms, i);
}

DR_REDUCE_KERNEL dr_dot_partial(dr_long count, DR_GLOBAL const dr_real4* a, DR_GLOBAL const dr_real4* b,
                                DR_GLOBAL dr_acc* partial) {
  DR_LOCAL_ARRAY(dr_acc, buf, DR_REDUCE_WG);
  dr_dot_group(a, b, count, DR_GROUP_ID, DR_NUM_GROUPS, DR_LOCAL_ID, buf, partial);
}

DR_REDUCE_KERNEL dr_scaled_error_partial(dr_long count, DR_GLOBAL const dr_real4* e, DR_GLOBAL const dr_real4* y0,
                                         DR_GLOBAL const dr_real4* y1, DR_GLOBAL dr_acc* partial) {
  DR_LOCAL_ARRAY(dr_acc, buf, DR_REDUCE_WG);
  dr_scaled_error_group(e, y0, y1, count, DR_GROUP_ID, DR_NUM_GROUPS, DR_LOCAL_ID, buf, partial);
}

DR_REDUCE_KERNEL dr_unstable_partial(dr_long n, DR_GLOBAL const dr_real4* state, dr_acc cx, dr_acc cy, dr_acc cz,
                                     dr_acc limit, DR_GLOBAL dr_long* partial) {
  DR_LOCAL_ARRAY(dr_long, buf, DR_REDUCE_WG);
  dr_unstable_group(state, n, cx, cy, cz, limit, DR_GROUP_ID, DR_NUM_GROUPS, DR_LOCAL_ID, buf, partial);
}

DR_REDUCE_KERNEL dr_motion_partial(dr_long n, DR_GLOBAL const dr_real4* state, DR_GLOBAL const dr_real4* ref,
                                   DR_GLOBAL dr_acc* partial) {
  DR_LOCAL_ARRAY(dr_acc, buf, 2 * DR_REDUCE_WG);
  dr_motion_group(state, ref, n, DR_GROUP_ID, DR_NUM_GROUPS, DR_LOCAL_ID, buf, partial);
}

DR_KERNEL dr_kick_drift(dr_long n, DR_GLOBAL dr_real4* state, DR_GLOBAL const dr_real4* deriv, dr_real h_kick,
                        dr_real h_drift) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= n) return;
  dr_kick_drift_slot(state, deriv, n, i, h_kick, h_drift);
}

/* The grid as kernel arguments: DR_GRID_ARGS in the signature, DR_GRID to rebuild it. */
#define DR_GRID_ARGS int g_mode, dr_long g_dx, dr_long g_dy, dr_long g_dz, dr_uint g_mask, dr_long g_b, dr_long g_m
#define DR_GRID dr_make_grid(g_mode, g_dx, g_dy, g_dz, g_mask, g_b, g_m)
/* Everything a force evaluation reads beyond the springs: triangles and DEM contacts. */
#define DR_FORCE_ARGS                                                                                               \
  int has_tris, DR_GLOBAL const dr_long *tri_offsets, DR_GLOBAL const int *vertex_tris, DR_GLOBAL const int *tri_v, \
      DR_GLOBAL const dr_real4 *tri_param, int dem, DR_GRID_ARGS, DR_GLOBAL const dr_real *radius,                  \
      DR_GLOBAL const int *cells, DR_GLOBAL const int *cell_start, DR_GLOBAL const int *cell_end,                   \
      DR_GLOBAL const int *nbr, dr_long nbr_cap, dr_real4 contact_param
#define DR_FORCE_PASS                                                                                              \
  has_tris, tri_offsets, vertex_tris, tri_v, tri_param, dem, DR_GRID, radius, cells, cell_start, cell_end, nbr, nbr_cap, \
      contact_param

DR_KERNEL dr_derivative(dr_long n, DR_GLOBAL const dr_real4* state, DR_GLOBAL dr_real4* deriv, dr_real4 gravity,
                        dr_real drag, DR_GLOBAL const dr_long* link_offsets, DR_GLOBAL const int* link_other,
                        DR_GLOBAL const dr_real4* link_param, DR_FORCE_ARGS) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= n) return;
  dr_derivative_slot(state, deriv, n, i, dr_xyz(gravity), drag, link_offsets, link_other, link_param, DR_FORCE_PASS);
}

/* n_planes = n_spheres = n_boxes = 0: without the colliders (dr_step.h). */
DR_STEP_KERNEL dr_symplectic_euler(dr_long n, DR_GLOBAL const dr_real4* state, DR_GLOBAL dr_real4* out, dr_real h,
                                   dr_real4 gravity, dr_real drag, DR_GLOBAL const dr_long* link_offsets,
                                   DR_GLOBAL const int* link_other, DR_GLOBAL const dr_real4* link_param, DR_FORCE_ARGS,
                                   DR_GLOBAL const dr_real4* planes, int n_planes, DR_GLOBAL const dr_real4* spheres,
                                   int n_spheres, DR_GLOBAL const dr_real4* boxes, int n_boxes) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= n) return;
  dr_symplectic_euler_slot(state, out, n, i, h, dr_xyz(gravity), drag, link_offsets, link_other, link_param,
                           DR_FORCE_PASS, planes, n_planes, spheres, n_spheres, boxes, n_boxes);
}

/* dr_symplectic_euler in the reduction partition (groups of DR_REDUCE_WG, each over the
 * slots g WG + t, + groups WG, ...), measuring what it writes for the pipeline's two
 * per-step reductions: the instability check's codes (dr_unstable_group's partials) and,
 * with has_ref, the motion from ref (dr_motion_group's). Both are order-free (a minimum,
 * maxima), so they equal the separate kernels' results on `out`. */
DR_MEASURED_STEP_KERNEL dr_symplectic_euler_measured(
    dr_long n, DR_GLOBAL const dr_real4* state, DR_GLOBAL dr_real4* out, dr_real h, dr_real4 gravity, dr_real drag,
    DR_GLOBAL const dr_long* link_offsets, DR_GLOBAL const int* link_other, DR_GLOBAL const dr_real4* link_param,
    DR_FORCE_ARGS, DR_GLOBAL const dr_real4* planes, int n_planes, DR_GLOBAL const dr_real4* spheres, int n_spheres,
    DR_GLOBAL const dr_real4* boxes, int n_boxes, DR_GLOBAL const dr_real4* ref, int has_ref, dr_acc cx, dr_acc cy,
    dr_acc cz, dr_acc limit, DR_GLOBAL dr_acc* motion_partial, DR_GLOBAL dr_long* check_partial) {
  DR_LOCAL_ARRAY(dr_acc, buf, 2 * DR_REDUCE_WG);
  DR_LOCAL_ARRAY(dr_long, codes, DR_REDUCE_WG);
  const dr_long g = DR_GROUP_ID, groups = DR_NUM_GROUPS;
  const int t = DR_LOCAL_ID;
  dr_acc d2 = (dr_acc)0, v2 = (dr_acc)0;
  dr_long code = DR_CODE_NONE;
  for (dr_long i = g * DR_REDUCE_WG + t; i < n; i += groups * DR_REDUCE_WG) {
    dr_symplectic_euler_slot(state, out, n, i, h, dr_xyz(gravity), drag, link_offsets, link_other, link_param,
                             DR_FORCE_PASS, planes, n_planes, spheres, n_spheres, boxes, n_boxes);
    const dr_long c = dr_unstable_code(out, n, i, cx, cy, cz, limit);
    if (c < code) code = c;
    if (has_ref) dr_motion_entry(out, ref, n, i, &d2, &v2);
  }
  code = dr_group_min_long(codes, t, code);
  if (t == 0) check_partial[g] = code;
  if (has_ref) dr_motion_store(d2, v2, g, groups, t, buf, motion_partial);
}

DR_KERNEL dr_collide(dr_long n, DR_GLOBAL const dr_real4* before, DR_GLOBAL dr_real4* after,
                     DR_GLOBAL const dr_real* radius, dr_real dt, DR_GLOBAL const dr_real4* planes, int n_planes,
                     DR_GLOBAL const dr_real4* spheres, int n_spheres, DR_GLOBAL const dr_real4* boxes, int n_boxes) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= n) return;
  dr_collide_slot(before, after, n, i, radius, dt, planes, n_planes, spheres, n_spheres, boxes, n_boxes);
}

/* dr_collide with triangle meshes and posed colliders (dr_posed.h). */
DR_KERNEL dr_collide_posed(dr_long n, DR_GLOBAL const dr_real4* before, DR_GLOBAL dr_real4* after,
                           DR_GLOBAL const dr_real* radius, dr_real dt, DR_GLOBAL const dr_real4* planes, int n_planes,
                           DR_GLOBAL const dr_real4* spheres, int n_spheres, DR_GLOBAL const dr_real4* boxes,
                           int n_boxes, DR_MESH_ARGS) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= n) return;
  dr_collide_posed_slot(before, after, n, i, radius, dt, planes, n_planes, spheres, n_spheres, boxes, n_boxes,
                        DR_MESH_PASS);
}

/* Mesh m's BVH walks for the tests and the bench (dr_mesh.h): per point (x, y, z, -) the
 * nearest triangle within `radius` as (input index, distance) in out[k] = (id, value, -, -);
 * per segment (a[2k] -> a[2k + 1]) the first contact at `radius` as (id, s, -, -). */
DR_KERNEL dr_mesh_nearest_query(dr_long count, DR_GLOBAL const dr_real4* points, DR_GLOBAL dr_real4* out,
                                dr_real radius, int m, DR_GLOBAL const dr_int* mesh_info,
                                DR_GLOBAL const dr_real4* mesh_nodes, DR_GLOBAL const dr_int* mesh_links,
                                DR_GLOBAL const dr_real4* mesh_corners, DR_GLOBAL const dr_int* mesh_tri_id) {
  const dr_long k = DR_GLOBAL_ID;
  if (k >= count) return;
  const dr_mesh_query q =
      dr_mesh_nearest(mesh_info, m, mesh_nodes, mesh_links, mesh_corners, mesh_tri_id, dr_xyz(points[k]), radius);
  out[k] = dr_make_real4((dr_real)q.triangle, q.value, DR_R(0.0), DR_R(0.0));
}

DR_KERNEL dr_mesh_contact_query(dr_long count, DR_GLOBAL const dr_real4* segments, DR_GLOBAL dr_real4* out,
                                dr_real radius, int m, DR_GLOBAL const dr_int* mesh_info,
                                DR_GLOBAL const dr_real4* mesh_nodes, DR_GLOBAL const dr_int* mesh_links,
                                DR_GLOBAL const dr_real4* mesh_corners, DR_GLOBAL const dr_int* mesh_tri_id) {
  const dr_long k = DR_GLOBAL_ID;
  if (k >= count) return;
  dr_int leaf;
  const dr_mesh_query q = dr_mesh_first_contact(mesh_info, m, mesh_nodes, mesh_links, mesh_corners, mesh_tri_id,
                                                dr_xyz(segments[2 * k]), dr_xyz(segments[2 * k + 1]), radius, &leaf);
  out[k] = dr_make_real4((dr_real)q.triangle, q.value, DR_R(0.0), DR_R(0.0));
}

/* records: (slot | emitter << 32, index, id) triples, slots distinct */
DR_KERNEL dr_spawn(dr_long count, DR_GLOBAL const dr_ulong* records, dr_long n, DR_GLOBAL dr_real4* state,
                   DR_GLOBAL dr_real* radius, DR_GLOBAL dr_long* ids, DR_GLOBAL const dr_real4* emitters,
                   DR_GLOBAL const dr_ulong* seeds) {
  const dr_long r = DR_GLOBAL_ID;
  if (r >= count) return;
  const dr_ulong key = records[3 * r];
  dr_spawn_one(state, radius, ids, n, (dr_long)(key & 0xFFFFFFFFu), (dr_uint)(key >> 32), records[3 * r + 1],
               (dr_long)records[3 * r + 2], emitters, seeds);
}

DR_KERNEL dr_kill(dr_long count, DR_GLOBAL const int* slots, dr_long n, DR_GLOBAL dr_real4* state,
                  DR_GLOBAL dr_long* ids) {
  const dr_long r = DR_GLOBAL_ID;
  if (r >= count) return;
  dr_kill_one(state, ids, n, slots[r]);
}

DR_KERNEL dr_kill_ids(dr_long n, DR_GLOBAL dr_real4* state, DR_GLOBAL dr_long* ids, DR_GLOBAL const dr_long* sorted_ids,
                      dr_long count) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= n) return;
  dr_kill_ids_slot(state, n, i, ids, sorted_ids, count);
}

DR_KERNEL dr_implicit_matvec(dr_long n, DR_GLOBAL const dr_real4* state, dr_real h, dr_real drag,
                             DR_GLOBAL const dr_real4* in, DR_GLOBAL dr_real4* out,
                             DR_GLOBAL const dr_long* link_offsets, DR_GLOBAL const int* link_other,
                             DR_GLOBAL const dr_real4* link_param) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= n) return;
  out[i] = dr_implicit_matvec_slot(state, n, i, h, drag, in, link_offsets, link_other, link_param);
}

DR_KERNEL dr_implicit_rhs(dr_long n, DR_GLOBAL const dr_real4* state, dr_real h, dr_real4 gravity, dr_real drag,
                          DR_GLOBAL dr_real4* rhs, DR_GLOBAL const dr_long* link_offsets,
                          DR_GLOBAL const int* link_other, DR_GLOBAL const dr_real4* link_param, DR_FORCE_ARGS) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= n) return;
  rhs[i] =
      dr_implicit_rhs_slot(state, n, i, h, dr_xyz(gravity), drag, link_offsets, link_other, link_param, DR_FORCE_PASS);
}

DR_KERNEL dr_implicit_diagonal(dr_long n, DR_GLOBAL const dr_real4* state, dr_real h, dr_real drag,
                               DR_GLOBAL const dr_long* link_offsets, DR_GLOBAL const int* link_other,
                               DR_GLOBAL const dr_real4* link_param, DR_GLOBAL dr_real4* blocks) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= n) return;
  dr_implicit_diagonal_slot(state, n, i, h, drag, link_offsets, link_other, link_param, blocks);
}

DR_KERNEL dr_implicit_precondition_apply(dr_long n, DR_GLOBAL const dr_real4* blocks, DR_GLOBAL const dr_real4* in,
                                         DR_GLOBAL dr_real4* out) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= n) return;
  out[i] = dr_implicit_precondition_kept(blocks, i, in[i]);
}

DR_REDUCE_KERNEL dr_matvec_dot_partial(dr_long n, DR_GLOBAL const dr_real4* state, dr_real h, dr_real drag,
                                       DR_GLOBAL const dr_real4* p, DR_GLOBAL dr_real4* out,
                                       DR_GLOBAL const dr_long* link_offsets, DR_GLOBAL const int* link_other,
                                       DR_GLOBAL const dr_real4* link_param, DR_GLOBAL dr_acc* partial) {
  DR_LOCAL_ARRAY(dr_acc, buf, DR_REDUCE_WG);
  dr_matvec_dot_group(state, n, h, drag, p, out, link_offsets, link_other, link_param, DR_GROUP_ID, DR_NUM_GROUPS,
                      DR_LOCAL_ID, buf, partial);
}

DR_REDUCE_KERNEL dr_cg_advance_partial(dr_long n, DR_GLOBAL const dr_real4* blocks, dr_real alpha, dr_real nalpha,
                                       DR_GLOBAL dr_real4* x, DR_GLOBAL dr_real4* r, DR_GLOBAL dr_real4* z,
                                       DR_GLOBAL const dr_real4* p, DR_GLOBAL const dr_real4* ap,
                                       DR_GLOBAL dr_acc* partial) {
  DR_LOCAL_ARRAY(dr_acc, buf, 2 * DR_REDUCE_WG);
  dr_cg_advance_group(blocks, n, alpha, nalpha, x, r, z, p, ap, DR_GROUP_ID, DR_NUM_GROUPS, DR_LOCAL_ID, buf, partial);
}

/* ---- the CG loop with its scalars on the device (dr_cg.h): every pass returns at once
 * when the loop has stopped (uniformly: cg is the same for every work-item). */
DR_REDUCE_KERNEL dr_cg_loop_matvec_dot(dr_long n, DR_GLOBAL const dr_real4* state, dr_real h, dr_real drag,
                                       DR_GLOBAL const dr_real4* p, DR_GLOBAL dr_real4* out,
                                       DR_GLOBAL const dr_long* link_offsets, DR_GLOBAL const int* link_other,
                                       DR_GLOBAL const dr_real4* link_param, DR_GLOBAL const dr_acc* cg,
                                       DR_GLOBAL dr_acc* partial) {
  DR_LOCAL_ARRAY(dr_acc, buf, DR_REDUCE_WG);
  if (!dr_cg_running(cg)) return;
  dr_matvec_dot_group(state, n, h, drag, p, out, link_offsets, link_other, link_param, DR_GROUP_ID, DR_NUM_GROUPS,
                      DR_LOCAL_ID, buf, partial);
}

/* The finishers run as one group of DR_REDUCE_WG (groups <= DR_REDUCE_MAX_GROUPS). */
DR_REDUCE_KERNEL dr_cg_loop_curvature(DR_GLOBAL dr_acc* cg, DR_GLOBAL const dr_acc* partial, dr_long groups) {
  DR_LOCAL_ARRAY(dr_acc, staged, DR_REDUCE_MAX_GROUPS);
  dr_cg_stage_partials(partial, groups, staged, DR_LOCAL_ID);
  if (DR_LOCAL_ID == 0) dr_cg_curvature(cg, staged, groups);
}

DR_REDUCE_KERNEL dr_cg_loop_advance(dr_long n, DR_GLOBAL const dr_real4* blocks, DR_GLOBAL const dr_acc* cg,
                                    DR_GLOBAL dr_real4* x, DR_GLOBAL dr_real4* r, DR_GLOBAL dr_real4* z,
                                    DR_GLOBAL const dr_real4* p, DR_GLOBAL const dr_real4* ap,
                                    DR_GLOBAL dr_acc* partial) {
  DR_LOCAL_ARRAY(dr_acc, buf, 2 * DR_REDUCE_WG);
  if (!dr_cg_running(cg)) return;
  const dr_acc alpha = cg[DR_CG_ALPHA]; /* cast as implicit_cg_advance's host casts its alpha */
  dr_cg_advance_group(blocks, n, (dr_real)alpha, (dr_real)(-alpha), x, r, z, p, ap, DR_GROUP_ID, DR_NUM_GROUPS,
                      DR_LOCAL_ID, buf, partial);
}

DR_REDUCE_KERNEL dr_cg_loop_residual(DR_GLOBAL dr_acc* cg, DR_GLOBAL const dr_acc* partial, dr_long groups) {
  DR_LOCAL_ARRAY(dr_acc, staged, 2 * DR_REDUCE_MAX_GROUPS);
  dr_cg_stage_partials(partial, 2 * groups, staged, DR_LOCAL_ID);
  if (DR_LOCAL_ID == 0) dr_cg_residual(cg, staged, groups);
}

DR_KERNEL dr_cg_loop_direction(dr_long n, DR_GLOBAL const dr_acc* cg, DR_GLOBAL const dr_real4* z,
                               DR_GLOBAL dr_real4* p) {
  const dr_long i = DR_GLOBAL_ID;
  if (i < n && dr_cg_running(cg)) dr_cg_direction_entry(cg, z, p, i);
}

DR_KERNEL dr_implicit_update(dr_long n, DR_GLOBAL dr_real4* state, DR_GLOBAL const dr_real4* dv, dr_real h) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= n) return;
  dr_implicit_update_slot(state, dv, n, i, h);
}

/* ---- XPBD (dr_xpbd.h) ------------------------------------------------------------------ */

DR_KERNEL dr_xpbd_predict(dr_long n, DR_GLOBAL const dr_real4* u0, DR_GLOBAL dr_real4* u1, dr_real h, dr_real4 g,
                          dr_real drag) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= n) return;
  dr_xpbd_predict_slot(u0, u1, n, i, h, dr_xyz(g), drag);
}

DR_KERNEL dr_xpbd_sweep(dr_long n, DR_GLOBAL const dr_real4* prev, DR_GLOBAL const dr_real4* from,
                        DR_GLOBAL dr_real4* to, DR_GLOBAL dr_real4* lambda, dr_real h, int first,
                        DR_GLOBAL const dr_long* link_offsets, DR_GLOBAL const dr_int* link_other,
                        DR_GLOBAL const dr_real4* link_param) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= n) return;
  dr_xpbd_sweep_slot(prev, from, to, lambda, n, i, h, first, link_offsets, link_other, link_param);
}

DR_KERNEL dr_xpbd_velocity(dr_long n, DR_GLOBAL const dr_real4* prev, DR_GLOBAL dr_real4* state, dr_real h) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= n) return;
  dr_xpbd_velocity_slot(prev, state, n, i, h);
}

/* ---- VBD (dr_vbd.h): one launch a colour, over that colour's slots ------------------ */

DR_KERNEL dr_vbd_sweep(dr_long count, DR_GLOBAL const dr_int* slots, dr_long first, dr_long n,
                       DR_GLOBAL const dr_real4* start, DR_GLOBAL const dr_real4* target, DR_GLOBAL dr_real4* state,
                       dr_real h, DR_GLOBAL const dr_long* link_offsets, DR_GLOBAL const dr_int* link_other,
                       DR_GLOBAL const dr_real4* link_param) {
  const dr_long t = DR_GLOBAL_ID;
  if (t >= count) return;
  dr_vbd_vertex_slot(start, target, state, n, (dr_long)slots[first + t], h, link_offsets, link_other, link_param);
}

/* ---- broad phase and contacts (dr_contacts.h; the key sort is the backend's) ---------- */

DR_KERNEL dr_grid_keys(dr_long n, DR_GLOBAL const dr_real4* state, DR_GRID_ARGS, dr_real4 origin, dr_real inv,
                       dr_uint sentinel, DR_GLOBAL dr_uint* keys, DR_GLOBAL int* index, DR_GLOBAL int* cells) {
  const dr_long k = DR_GLOBAL_ID;
  if (k >= g_m) return;
  dr_grid_keys_entry(state, n, DR_GRID, k, dr_xyz(origin), inv, sentinel, keys, index, cells);
}

DR_KERNEL dr_grid_cells(dr_long m, DR_GLOBAL const dr_uint* keys, dr_uint sentinel, DR_GLOBAL int* cell_start,
                        DR_GLOBAL int* cell_end) {
  const dr_long k = DR_GLOBAL_ID;
  if (k >= m) return;
  dr_grid_cells_entry(keys, m, k, sentinel, cell_start, cell_end);
}

/* grid_reorder into second, full-size copies of the state, radii, ids and cells, which
 * the host then takes in place of the originals: one pass over each array. */
DR_KERNEL dr_reorder_swap(dr_long n, DR_GLOBAL const dr_real4* state, DR_GRID_ARGS, DR_GLOBAL int* index,
                          DR_GLOBAL const dr_real* radius, DR_GLOBAL const dr_long* ids, DR_GLOBAL const int* cells,
                          DR_GLOBAL dr_real4* to_state, DR_GLOBAL dr_real* to_radius, DR_GLOBAL dr_long* to_ids,
                          DR_GLOBAL int* to_cells) {
  const dr_long t = DR_GLOBAL_ID;
  if (t >= n) return;
  dr_reorder_swap_slot(state, n, DR_GRID, t, index, radius, ids, cells, to_state, to_radius, to_ids, to_cells);
}

/* The DEM neighbour list of every sortable position (dr_neighbour_list_entry). */
DR_KERNEL dr_neighbour_list(dr_long n, DR_GLOBAL const dr_real4* state, DR_GLOBAL const int* cells,
                            DR_GLOBAL const int* cell_start, DR_GLOBAL const int* cell_end, DR_GRID_ARGS, dr_real cut,
                            dr_long cap, DR_GLOBAL int* nbr) {
  const dr_long k = DR_GLOBAL_ID;
  if (k >= g_m) return;
  dr_neighbour_list_entry(state, n, cells, cell_start, cell_end, DR_GRID, cut, cap, k, nbr);
}

/* count[k] = contacts of slot b + k (all != 0: with every candidate; else only j > i). */
DR_KERNEL dr_contact_count(dr_long n, DR_GLOBAL const dr_real4* state, DR_GLOBAL const dr_real* radius,
                           DR_GLOBAL const int* cells, DR_GLOBAL const int* cell_start, DR_GLOBAL const int* cell_end,
                           DR_GRID_ARGS, int all, DR_GLOBAL int* count) {
  const dr_long k = DR_GLOBAL_ID;
  if (k >= g_m) return;
  count[k] = dr_contact_count_slot(state, n, radius, cells, cell_start, cell_end, DR_GRID, g_b + k, all);
}

DR_REDUCE_KERNEL dr_count_sum_partial(dr_long m, DR_GLOBAL const int* count, DR_GLOBAL dr_long* partial) {
  DR_LOCAL_ARRAY(dr_long, buf, DR_REDUCE_WG);
  dr_count_sum_group(count, m, DR_GROUP_ID, DR_NUM_GROUPS, DR_LOCAL_ID, buf, partial);
}

DR_KERNEL dr_contact_pairs(dr_long n, DR_GLOBAL const dr_real4* state, DR_GLOBAL const dr_real* radius,
                           DR_GLOBAL const int* cells, DR_GLOBAL const int* cell_start, DR_GLOBAL const int* cell_end,
                           DR_GRID_ARGS, DR_GLOBAL const dr_long* offsets, DR_GLOBAL int* out) {
  const dr_long k = DR_GLOBAL_ID;
  if (k >= g_m) return;
  dr_contact_pairs_slot(state, n, radius, cells, cell_start, cell_end, DR_GRID, g_b + k, offsets[k], out);
}

/* The impulse sweep's counts at the sweep start: contacts and approaching contacts. */
DR_KERNEL dr_impulse_counts(dr_long n, DR_GLOBAL const dr_real4* state, DR_GLOBAL const dr_real* radius,
                            DR_GLOBAL const int* cells, DR_GLOBAL const int* cell_start, DR_GLOBAL const int* cell_end,
                            DR_GRID_ARGS, DR_GLOBAL int* count, DR_GLOBAL int* approach) {
  const dr_long k = DR_GLOBAL_ID;
  if (k >= g_m) return;
  int c, a;
  dr_impulse_counts_slot(state, n, radius, cells, cell_start, cell_end, DR_GRID, g_b + k, &c, &a);
  count[k] = c;
  approach[k] = a;
}

DR_KERNEL dr_impulse_sweep(dr_long n, DR_GLOBAL const dr_real4* old, DR_GLOBAL dr_real4* state,
                           DR_GLOBAL const dr_real* radius, DR_GLOBAL const int* cells, DR_GLOBAL const int* cell_start,
                           DR_GLOBAL const int* cell_end, DR_GLOBAL const int* count, DR_GLOBAL const int* approach,
                           DR_GRID_ARGS, dr_real4 contact_param) {
  const dr_long k = DR_GLOBAL_ID;
  if (k >= g_m) return;
  dr_impulse_slot(old, state, n, radius, cells, cell_start, cell_end, count, approach, DR_GRID, contact_param, g_b + k);
}

/* ---- cloth against free particles (dr_cloth_contacts.h) ----------------------------------
 * The cloth grid reuses dr_grid_keys / dr_grid_cells and the key sort on its own
 * buffers. DR_CROSS_ARGS: which side gathers (0: cloth vertices over particles, 1:
 * particles over cloth vertices), the cloth range, the own side's build-time cells and
 * the other side's cell ranges and (cloth) sorted vertex indices. Own position k runs
 * over the cloth range (side 0) or the sortable range (side 1). */
#define DR_CROSS_ARGS                                                                                           \
  int side, dr_long cloth_b, dr_long cloth_m, DR_GLOBAL const int *own_cells, DR_GLOBAL const int *other_start, \
      DR_GLOBAL const int *other_end, DR_GLOBAL const int *other_index
#define DR_CROSS dr_make_cross(side, DR_GRID, cloth_b, cloth_m)
#define DR_CROSS_OWN_B (side == 0 ? cloth_b : g_b)
#define DR_CROSS_OWN_M (side == 0 ? cloth_m : g_m)

/* count/approach[k] = (accumulate: +=) the cross contacts of own position k. */
DR_KERNEL dr_cross_counts(dr_long n, DR_GLOBAL const dr_real4* state, DR_GLOBAL const dr_real* radius, DR_GRID_ARGS,
                          DR_CROSS_ARGS, int accumulate, DR_GLOBAL int* count, DR_GLOBAL int* approach) {
  const dr_long k = DR_GLOBAL_ID;
  if (k >= DR_CROSS_OWN_M) return;
  int c, a;
  dr_cross_counts_entry(state, n, radius, DR_GRID, DR_CROSS, own_cells, DR_CROSS_OWN_B, k, other_start, other_end,
                        other_index, &c, &a);
  count[k] = accumulate ? count[k] + c : c;
  approach[k] = accumulate ? approach[k] + a : a;
}

DR_KERNEL dr_cross_pairs(dr_long n, DR_GLOBAL const dr_real4* state, DR_GLOBAL const dr_real* radius, DR_GRID_ARGS,
                         DR_CROSS_ARGS, DR_GLOBAL const dr_long* offsets, DR_GLOBAL int* out) {
  const dr_long k = DR_GLOBAL_ID;
  if (k >= DR_CROSS_OWN_M) return;
  dr_cross_pairs_entry(state, n, radius, DR_GRID, DR_CROSS, own_cells, DR_CROSS_OWN_B, k, other_start, other_end,
                       other_index, offsets[k], out);
}

DR_KERNEL dr_cross_dem_add(dr_long n, DR_GLOBAL const dr_real4* state, DR_GLOBAL dr_real4* out, dr_long off,
                           int times_w, dr_real h, DR_GLOBAL const dr_real* radius, DR_GRID_ARGS, DR_CROSS_ARGS,
                           dr_real4 contact_param) {
  const dr_long k = DR_GLOBAL_ID;
  if (k >= DR_CROSS_OWN_M) return;
  dr_cross_dem_add_entry(state, n, out, off, times_w, h, radius, DR_GRID, DR_CROSS, own_cells, DR_CROSS_OWN_B, k,
                         other_start, other_end, other_index, contact_param);
}

DR_KERNEL dr_cross_impulse(dr_long n, DR_GLOBAL const dr_real4* old, DR_GLOBAL dr_real4* state,
                           DR_GLOBAL const dr_real* radius, DR_GRID_ARGS, DR_CROSS_ARGS, DR_GLOBAL const int* count,
                           DR_GLOBAL const int* approach, DR_GLOBAL const int* other_count,
                           DR_GLOBAL const int* other_approach, dr_real4 contact_param) {
  const dr_long k = DR_GLOBAL_ID;
  if (k >= DR_CROSS_OWN_M) return;
  dr_cross_impulse_entry(old, state, n, radius, DR_GRID, DR_CROSS, own_cells, DR_CROSS_OWN_B, k, other_start, other_end,
                         other_index, count, approach, other_count, other_approach, contact_param);
}

/* ---- cloth self-collision (dr_self_collision.h), one work item per self-colliding
 * vertex k in [0, m). The key sort is the backend's and the cell ranges dr_grid_cells,
 * over these vertices' own buffers. */

/* The arguments every pair loop reads: DR_SELF_ARGS in the signature, DR_SELF to gather them. */
#define DR_SELF_ARGS                                                                                                   \
  dr_long m, dr_uint mask, DR_GLOBAL const dr_real4 *old, DR_GLOBAL const int *slots, DR_GLOBAL const dr_real *radius, \
      DR_GLOBAL const dr_long *excl_offsets, DR_GLOBAL const int *excl, DR_GLOBAL const int *cells,                    \
      DR_GLOBAL const int *cell_start, DR_GLOBAL const int *cell_end, DR_GLOBAL const int *order

DR_INLINE dr_self_view_args dr_self_args(dr_long m, dr_uint mask, DR_GLOBAL const dr_real4* old,
                                         DR_GLOBAL const int* slots, DR_GLOBAL const dr_real* radius,
                                         DR_GLOBAL const dr_long* excl_offsets, DR_GLOBAL const int* excl,
                                         DR_GLOBAL const int* cells, DR_GLOBAL const int* cell_start,
                                         DR_GLOBAL const int* cell_end, DR_GLOBAL const int* order) {
  dr_self_view_args s;
  s.old = old;
  s.slots = slots;
  s.radius = radius;
  s.excl_offsets = excl_offsets;
  s.excl = excl;
  s.cells = cells;
  s.start = cell_start;
  s.end = cell_end;
  s.order = order;
  s.g = dr_self_grid(mask, m);
  return s;
}
#define DR_SELF dr_self_args(m, mask, old, slots, radius, excl_offsets, excl, cells, cell_start, cell_end, order)

DR_KERNEL dr_self_keys(dr_long n, DR_GLOBAL const dr_real4* state, dr_long m, dr_uint mask, DR_GLOBAL const int* slots,
                       dr_real inv, DR_GLOBAL dr_real4* old, DR_GLOBAL dr_uint* keys, DR_GLOBAL int* index,
                       DR_GLOBAL int* cells) {
  const dr_long k = DR_GLOBAL_ID;
  if (k >= m) return;
  dr_self_keys_entry(state, n, slots, dr_self_grid(mask, m), k, inv, old, keys, index, cells);
}

DR_KERNEL dr_self_counts(DR_SELF_ARGS, DR_GLOBAL int* count, DR_GLOBAL int* approach) {
  const dr_long k = DR_GLOBAL_ID;
  if (k >= m) return;
  int c, a;
  dr_self_counts_entry(DR_SELF, k, &c, &a);
  count[k] = c;
  approach[k] = a;
}

DR_KERNEL dr_self_sweep(DR_SELF_ARGS, DR_GLOBAL const int* count, DR_GLOBAL const int* approach, dr_long n,
                        DR_GLOBAL dr_real4* state) {
  const dr_long k = DR_GLOBAL_ID;
  if (k >= m) return;
  dr_self_sweep_entry(DR_SELF, count, approach, k, state, n);
}

/* ---- SPH fluids (dr_fluid.h): fluid index i, slot b + i; m fluid particles ------------ */

/* The kernel (cubic 0 / Wendland 1), its support h and the rest spacing s. */
#define DR_SPH_ARGS int sph_wendland, dr_real sph_h, dr_real sph_s
#define DR_SPH dr_make_sph(sph_wendland, sph_h, sph_s)
/* The neighbour rows: nbr (column-major, cap a row) and each row's true length. */
#define DR_ROWS_ARGS DR_GLOBAL const int *nbr, DR_GLOBAL const int *nbr_count, dr_long cap
#define DR_ROWS nbr, nbr_count, cap

/* The fluid grid is dr_grid_keys / dr_grid_cells over g_b = b, g_m = m (hashed). */
DR_KERNEL dr_fluid_neighbours(DR_GLOBAL const dr_real4* state, DR_GRID_ARGS, DR_GLOBAL const int* cells,
                              DR_GLOBAL const int* cell_start, DR_GLOBAL const int* cell_end,
                              DR_GLOBAL const int* index, dr_real h2, dr_long cap, DR_GLOBAL int* nbr,
                              DR_GLOBAL int* nbr_count) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= g_m) return;
  dr_fluid_neighbours_entry(state, DR_GRID, cells, cell_start, cell_end, index, h2, cap, i, nbr, nbr_count);
}

DR_KERNEL dr_fluid_begin(dr_long m, DR_GLOBAL const dr_real4* state, dr_long n, dr_long b, DR_SPH_ARGS, int hydro,
                         dr_real dt, dr_real dt2, dr_real4 gravity, DR_GLOBAL const dr_real4* planes, int n_planes,
                         DR_GLOBAL dr_real4* pos, DR_GLOBAL dr_real4* vel) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= m) return;
  dr_fluid_begin_entry(state, n, b, i, DR_SPH, hydro, dt, dt2, dr_xyz(gravity), planes, n_planes, pos, vel);
}

DR_KERNEL dr_fluid_density(dr_long m, DR_GLOBAL const dr_real4* pos, DR_ROWS_ARGS, DR_SPH_ARGS, dr_real mass,
                           dr_real rho0, dr_real stiff, int mode, DR_GLOBAL const dr_real4* planes, int n_planes,
                           DR_GLOBAL dr_real* rho, DR_GLOBAL dr_real* err, DR_GLOBAL dr_real* aux) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= m) return;
  dr_fluid_density_entry(m, pos, DR_ROWS, i, DR_SPH, mass, rho0, stiff, mode, planes, n_planes, rho, err, aux);
}

DR_REDUCE_KERNEL dr_fluid_error_partial(dr_long m, DR_GLOBAL const dr_real* err, DR_GLOBAL const int* nbr_count,
                                        DR_GLOBAL dr_acc* partial) {
  DR_LOCAL_ARRAY(dr_acc, buf, 3 * DR_REDUCE_WG);
  dr_fluid_error_group(err, nbr_count, m, DR_GROUP_ID, DR_NUM_GROUPS, DR_LOCAL_ID, buf, partial);
}

DR_KERNEL dr_fluid_move(dr_long m, DR_GLOBAL const dr_real* radius, dr_long b, DR_GLOBAL const dr_real4* pos,
                        DR_ROWS_ARGS, DR_SPH_ARGS, dr_real mass, dr_real rho0, int wcsph, dr_real dt2, int hydro,
                        dr_real4 gravity, DR_GLOBAL const dr_real* aux, DR_GLOBAL const dr_real4* planes, int n_planes,
                        DR_GLOBAL const dr_real4* spheres, int n_spheres, DR_GLOBAL const dr_real4* boxes, int n_boxes,
                        DR_GLOBAL dr_real4* out) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= m) return;
  dr_fluid_move_entry(radius, b, m, pos, DR_ROWS, i, DR_SPH, mass, rho0, wcsph, dt2, hydro, dr_xyz(gravity), aux,
                      planes, n_planes, spheres, n_spheres, boxes, n_boxes, out);
}

DR_KERNEL dr_fluid_velocity(dr_long m, DR_GLOBAL const dr_real4* state, dr_long n, dr_long b,
                            DR_GLOBAL const dr_real4* pos, dr_real inv_dt, DR_GLOBAL dr_real4* vel) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= m) return;
  dr_fluid_velocity_entry(state, n, b, i, pos, inv_dt, vel);
}

DR_KERNEL dr_fluid_xsph(dr_long m, DR_GLOBAL dr_real4* state, dr_long n, dr_long b, DR_GLOBAL const dr_real4* pos,
                        DR_GLOBAL const dr_real4* vel, DR_GLOBAL const dr_real* rho,
                        DR_GLOBAL const dr_real* viscosity, DR_ROWS_ARGS, DR_SPH_ARGS, dr_real mass) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= m) return;
  dr_fluid_xsph_entry(state, n, b, m, i, pos, vel, rho, viscosity, nbr, nbr_count, cap, DR_SPH, mass);
}

/* DFSPH's solves (dr_fluid.h). */
DR_KERNEL dr_fluid_rate_error(dr_long m, DR_GLOBAL const dr_real4* pos, DR_GLOBAL const dr_real4* u, DR_ROWS_ARGS,
                              DR_SPH_ARGS, dr_real mass, dr_real rho0, dr_real dt, int divergence,
                              DR_GLOBAL const dr_real4* planes, int n_planes, DR_GLOBAL const dr_real* rho,
                              DR_GLOBAL const dr_real* err, DR_GLOBAL dr_real* out) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= m) return;
  dr_fluid_rate_error_entry(m, pos, u, DR_ROWS, i, DR_SPH, mass, rho0, dt, divergence, planes, n_planes, rho, err, out);
}

DR_KERNEL dr_fluid_multiplier(dr_long m, DR_GLOBAL const dr_real* error, DR_GLOBAL const dr_real* diag, dr_real scale,
                              DR_GLOBAL dr_real* lambda, DR_GLOBAL dr_real* total) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= m) return;
  dr_fluid_multiplier_entry(i, error, diag, scale, lambda, total);
}

DR_KERNEL dr_fluid_shift(dr_long m, DR_GLOBAL const dr_real4* pos, DR_ROWS_ARGS, DR_SPH_ARGS, dr_real mass,
                         dr_real rho0, DR_GLOBAL const dr_real* lambda, DR_GLOBAL const dr_real4* planes, int n_planes,
                         DR_GLOBAL dr_real4* u) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= m) return;
  dr_fluid_shift_entry(m, pos, DR_ROWS, i, DR_SPH, mass, rho0, lambda, planes, n_planes, u);
}

DR_KERNEL dr_fluid_dfsph_move(dr_long m, DR_GLOBAL const dr_real* radius, dr_long b, dr_real dt,
                              DR_GLOBAL dr_real4* pos, DR_GLOBAL dr_real4* vel, DR_GLOBAL dr_real4* dv,
                              DR_GLOBAL const dr_real4* planes, int n_planes, DR_GLOBAL const dr_real4* spheres,
                              int n_spheres, DR_GLOBAL const dr_real4* boxes, int n_boxes) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= m) return;
  dr_fluid_dfsph_move_entry(radius, b, i, dt, pos, vel, dv, planes, n_planes, spheres, n_spheres, boxes, n_boxes);
}

/* to = factor * from (DFSPH's warm start: half of last step's multipliers). */
DR_KERNEL dr_fluid_scaled(dr_long m, DR_GLOBAL const dr_real* from, dr_real factor, DR_GLOBAL dr_real* to) {
  const dr_long i = DR_GLOBAL_ID;
  if (i >= m) return;
  to[i] = factor * from[i];
}
