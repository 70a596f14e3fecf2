/* Mass-spring terms, seen from one end i of a spring (the per-vertex CSR gather: each
 * work-item sums over its own links, so there are no atomics and the result does not
 * depend on thread order). Same formulas as cpu_reference/spring_terms.hpp:
 *   d = xi - xj, l = |d|, n = d / l
 *   f_i       = k (L0 - l) n - c ((vi - vj).n) n
 *   -df_i/dxi = k [ n n^T + max(0, 1 - L0/l) (I - n n^T) ]   (filtered: SPD)
 *   A block   = h c n n^T + h^2 (-df_i/dxi)
 * A link is stored as `other` (its other end) and a dr_real4 (rest length, stiffness,
 * damping, unused). */
#ifndef DR_SPRINGS_H
#define DR_SPRINGS_H

/* Where the two ends coincide the direction is undefined: the spring does nothing. */
DR_INLINE int dr_spring_direction(dr_vec3 xi, dr_vec3 xj, dr_vec3* n, dr_real* l) {
  const dr_vec3 d = dr_sub(xi, xj);
  *l = dr_norm3(d);
  if (!(*l > DR_R(0.0))) return 0;
  *n = dr_div(d, *l);
  return 1;
}

DR_INLINE dr_vec3 dr_spring_force(dr_vec3 xi, dr_vec3 vi, dr_vec3 xj, dr_vec3 vj, dr_real4 link) {
  dr_vec3 n;
  dr_real l;
  if (!dr_spring_direction(xi, xj, &n, &l)) return dr_v3_zero();
  const dr_real elastic = link.y * (link.x - l);
  const dr_real damping = link.z * dr_dot3(dr_sub(vi, vj), n);
  return dr_scale(elastic - damping, n);
}

/* -df_i/dxi with the indefinite lateral part dropped for compressed springs. */
DR_INLINE dr_mat3 dr_spring_stiffness_block(dr_vec3 xi, dr_vec3 xj, dr_real4 link) {
  dr_vec3 n;
  dr_real l;
  if (!dr_spring_direction(xi, xj, &n, &l)) return dr_mat3_zero();
  dr_real lateral = DR_R(1.0) - link.x / l;
  if (lateral < DR_R(0.0)) lateral = DR_R(0.0);
  const dr_real k = link.y;
  const dr_real nv[3] = {n.x, n.y, n.z};
  dr_real m[9];
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      const dr_real nn = nv[a] * nv[b];
      const dr_real id = a == b ? DR_R(1.0) : DR_R(0.0);
      m[3 * a + b] = k * (nn + lateral * (id - nn));
    }
  dr_mat3 r;
  r.r0 = dr_v3(m[0], m[1], m[2]);
  r.r1 = dr_v3(m[3], m[4], m[5]);
  r.r2 = dr_v3(m[6], m[7], m[8]);
  return r;
}

/* The spring's part of the diagonal block of A = M - h df/dv - h^2 df/dx (and minus its
 * off-diagonal block i, j). The damping term is (h c n_a) n_b: Eigen rewrites
 * s * (n n^T) as (s n) n^T, and the oracle is compiled with Eigen. */
DR_INLINE dr_mat3 dr_spring_system_block(dr_vec3 xi, dr_vec3 xj, dr_real4 link, dr_real h) {
  dr_vec3 n;
  dr_real l;
  if (!dr_spring_direction(xi, xj, &n, &l)) return dr_mat3_zero();
  const dr_mat3 k = dr_spring_stiffness_block(xi, xj, link);
  const dr_real hc = h * link.z, hh = h * h;
  const dr_vec3 sn = dr_scale(hc, n);
  dr_mat3 r;
  r.r0 = dr_v3(sn.x * n.x + hh * k.r0.x, sn.x * n.y + hh * k.r0.y, sn.x * n.z + hh * k.r0.z);
  r.r1 = dr_v3(sn.y * n.x + hh * k.r1.x, sn.y * n.y + hh * k.r1.y, sn.y * n.z + hh * k.r1.z);
  r.r2 = dr_v3(sn.z * n.x + hh * k.r2.x, sn.z * n.y + hh * k.r2.y, sn.z * n.z + hh * k.r2.z);
  return r;
}

/* Spring links of slot i: link k (link_offsets[i] <= k < link_offsets[i + 1]) joins it to
 * slot link_other[2k] with the parameters link_param[link_other[2k + 1]] (rest length,
 * stiffness, damping, 0): 8 bytes a link plus a small table of distinct parameter rows
 * (a grid cloth has a handful), where a real4 a link made the gather read 20 (float32)
 * or 36 bytes a link. */
#define DR_LINK_OTHER(link_other, k) ((dr_long)(link_other)[2 * (k)])
#define DR_LINK_PARAM(link_other, link_param, k) ((link_param)[(link_other)[2 * (k) + 1]])

/* Sum of the spring forces on slot i (state: 2n entries, positions then velocities). */
DR_INLINE dr_vec3 dr_spring_force_sum(DR_GLOBAL const dr_real4* state, dr_long n, dr_long i,
                                      DR_GLOBAL const dr_long* link_offsets, DR_GLOBAL const dr_int* link_other,
                                      DR_GLOBAL const dr_real4* link_param) {
  const dr_vec3 xi = dr_xyz(state[i]), vi = dr_xyz(state[n + i]);
  dr_vec3 f = dr_v3_zero();
  for (dr_long k = link_offsets[i]; k < link_offsets[i + 1]; ++k) {
    const dr_long j = DR_LINK_OTHER(link_other, k);
    f = dr_add(f, dr_spring_force(xi, vi, dr_xyz(state[j]), dr_xyz(state[n + j]), DR_LINK_PARAM(link_other, link_param, k)));
  }
  return f;
}

/* Pinned (x.w = 0) and dead (v.w = 0) slots are not unknowns of the implicit system. */
DR_INLINE int dr_slot_free(DR_GLOBAL const dr_real4* state, dr_long n, dr_long i) {
  return state[i].w != DR_R(0.0) && state[n + i].w != DR_R(0.0);
}

/* out_i = (A in)_i; rows of fixed slots act as the identity and fixed neighbours
 * contribute nothing (filtered CG). */
DR_INLINE dr_real4 dr_implicit_matvec_slot(DR_GLOBAL const dr_real4* state, dr_long n, dr_long i, dr_real h,
                                           dr_real drag, DR_GLOBAL const dr_real4* in,
                                           DR_GLOBAL const dr_long* link_offsets, DR_GLOBAL const dr_int* link_other,
                                           DR_GLOBAL const dr_real4* link_param) {
  if (!dr_slot_free(state, n, i)) return in[i];
  const dr_vec3 xi = dr_xyz(state[i]);
  const dr_vec3 pi = dr_xyz(in[i]);
  dr_vec3 r = dr_scale((DR_R(1.0) + h * drag) / state[i].w, pi);
  for (dr_long k = link_offsets[i]; k < link_offsets[i + 1]; ++k) {
    const dr_long j = DR_LINK_OTHER(link_other, k);
    const dr_vec3 pj = dr_slot_free(state, n, j) ? dr_xyz(in[j]) : dr_v3_zero();
    r = dr_add(r, dr_mat3_mul(dr_spring_system_block(xi, dr_xyz(state[j]), DR_LINK_PARAM(link_other, link_param, k), h), dr_sub(pi, pj)));
  }
  return dr_with_w(r, DR_R(0.0));
}

/* rhs_i = h (f_i + h K v): m (g - drag v) + triangle aerodynamics + springs, minus
 * h K (vi - vj) per link, + DEM contacts (dem != 0, sortable slots); aerodynamics and
 * contacts stay explicit (docs/numerics.md, correction 7). */
DR_INLINE dr_real4 dr_implicit_rhs_slot(DR_GLOBAL const dr_real4* state, dr_long n, dr_long i, dr_real h,
                                        dr_vec3 g, dr_real drag, DR_GLOBAL const dr_long* link_offsets,
                                        DR_GLOBAL const dr_int* link_other, DR_GLOBAL const dr_real4* link_param,
                                        int has_triangles, DR_GLOBAL const dr_long* tri_offsets,
                                        DR_GLOBAL const dr_int* vertex_tris, DR_GLOBAL const dr_int* tri_v,
                                        DR_GLOBAL const dr_real4* tri_param, int dem, dr_grid grid,
                                        DR_GLOBAL const dr_real* radius, DR_GLOBAL const dr_int* cells,
                                        DR_GLOBAL const dr_int* start, DR_GLOBAL const dr_int* end,
                                        DR_GLOBAL const dr_int* nbr, dr_long nbr_cap, dr_real4 contact_param) {
  if (!dr_slot_free(state, n, i)) return dr_make_real4(DR_R(0.0), DR_R(0.0), DR_R(0.0), DR_R(0.0));
  const dr_real m = DR_R(1.0) / state[i].w;
  const dr_vec3 xi = dr_xyz(state[i]), v = dr_xyz(state[n + i]);
  dr_vec3 f = dr_add(dr_scale(m, dr_sub(g, dr_scale(drag, v))),
                     dr_aero_force_sum(state, n, i, has_triangles, tri_offsets, vertex_tris, tri_v, tri_param));
  for (dr_long k = link_offsets[i]; k < link_offsets[i + 1]; ++k) {
    const dr_long j = DR_LINK_OTHER(link_other, k);
    const dr_vec3 xj = dr_xyz(state[j]), vj = dr_xyz(state[n + j]);
    f = dr_add(f, dr_spring_force(xi, v, xj, vj, DR_LINK_PARAM(link_other, link_param, k)));
    f = dr_sub(f, dr_mat3_scaled_mul(h, dr_spring_stiffness_block(xi, xj, DR_LINK_PARAM(link_other, link_param, k)), dr_sub(v, vj)));
  }
  if (dem && i >= grid.b) f = dr_add(f, dr_dem_force(state, n, radius, cells, start, end, grid, nbr, nbr_cap, contact_param, i));
  return dr_with_w(dr_scale(h, f), DR_R(0.0));
}

/* The diagonal 3x3 block of A for free slot i: (1 + h drag) m_i I + the system blocks of
 * its springs. */
DR_INLINE dr_mat3 dr_implicit_diagonal_block(DR_GLOBAL const dr_real4* state, dr_long n, dr_long i, dr_real h,
                                             dr_real drag, DR_GLOBAL const dr_long* link_offsets,
                                             DR_GLOBAL const dr_int* link_other,
                                             DR_GLOBAL const dr_real4* link_param) {
  const dr_vec3 xi = dr_xyz(state[i]);
  const dr_real d = (DR_R(1.0) + h * drag) / state[i].w;
  dr_mat3 block = dr_mat3_zero();
  block.r0.x = d;
  block.r1.y = d;
  block.r2.z = d;
  /* d * I keeps exact zeros off the diagonal (d * 0 = 0), as in the oracle */
  for (dr_long k = link_offsets[i]; k < link_offsets[i + 1]; ++k)
    block = dr_mat3_add(block, dr_spring_system_block(xi, dr_xyz(state[DR_LINK_OTHER(link_other, k)]), DR_LINK_PARAM(link_other, link_param, k), h));
  return block;
}

/* Block-Jacobi, out_i = (diagonal block of A)^-1 in_i (zero on fixed slots), from blocks
 * kept for a whole CG solve (one state, one h) instead of rebuilt from every spring at
 * each application: blocks[3i + r] is row r of slot i's diagonal block, and
 * blocks[3i].w is 1 for a free slot, 0 for a fixed one. */
DR_INLINE void dr_implicit_diagonal_slot(DR_GLOBAL const dr_real4* state, dr_long n, dr_long i, dr_real h,
                                         dr_real drag, DR_GLOBAL const dr_long* link_offsets,
                                         DR_GLOBAL const dr_int* link_other, DR_GLOBAL const dr_real4* link_param,
                                         DR_GLOBAL dr_real4* blocks) {
  dr_mat3 b = dr_mat3_zero();
  const int free_slot = dr_slot_free(state, n, i);
  if (free_slot) b = dr_implicit_diagonal_block(state, n, i, h, drag, link_offsets, link_other, link_param);
  blocks[3 * i] = dr_with_w(b.r0, free_slot ? DR_R(1.0) : DR_R(0.0));
  blocks[3 * i + 1] = dr_with_w(b.r1, DR_R(0.0));
  blocks[3 * i + 2] = dr_with_w(b.r2, DR_R(0.0));
}

/* The preconditioner applied to one entry. */
DR_INLINE dr_real4 dr_implicit_precondition_kept(DR_GLOBAL const dr_real4* blocks, dr_long i, dr_real4 in) {
  const dr_real4 r0 = blocks[3 * i];
  if (r0.w == DR_R(0.0)) return dr_make_real4(DR_R(0.0), DR_R(0.0), DR_R(0.0), DR_R(0.0));
  dr_mat3 b;
  b.r0 = dr_xyz(r0);
  b.r1 = dr_xyz(blocks[3 * i + 1]);
  b.r2 = dr_xyz(blocks[3 * i + 2]);
  return dr_with_w(dr_mat3_solve(b, dr_xyz(in)), DR_R(0.0));
}

#endif
