/* Cloth self-collision (feature "cloth_self_collision"), as cpu_reference/
 * cloth_self_collision.cpp (semantics: Backend::resolve_self_collisions in
 * host/src/backends/backend.hpp). Over the m self-colliding cloth vertices k (slot
 * slots[k], ascending), one Jacobi sweep is
 *   dr_self_keys_entry:   a compact copy of the sweep's start state, old[k] / old[m + k] =
 *                         position / velocity of slot slots[k] (the sweep reads only it),
 *                         cells[4k] the vertex's cell (origin 0, inv = 1 / cell size in the
 *                         state's precision), keys[k] its hashed key, index[k] = k;
 *   the backend's stable radix sort of (keys, index) and dr_grid_cells_entry (the sorted
 *   positions [start, end) of each key; order[p] = the vertex at sorted position p);
 *   dr_self_counts_entry: contacts and approaching contacts of vertex k at the start;
 *   dr_self_sweep_entry:  vertex k's corrections, written to its slot of the state.
 * The grid is dr_contacts.h's hashed grid (same cell coordinates, hash and distinct
 * ascending 27-key neighbourhood) with b = 0 over the vertex indices; cloth vertices never
 * change slots, so it is not the sphere broad phase's (that one reorders its range).
 * Candidates are visited in the oracle's order (keys ascending, each cell's vertices in
 * ascending k) and every vertex gathers its own corrections: no atomics, the result is
 * independent of thread order and equal to the oracle's sums. The device backends run
 * every sweep (the oracle stops after one that finds no contact: such a sweep changes
 * nothing, so the results are the same, and the device needs no read-back). Radii are
 * per vertex (radius[k] = the slot's thickness); exclusions per vertex as ascending slots
 * (CSR). */
#ifndef DR_SELF_COLLISION_H
#define DR_SELF_COLLISION_H

DR_INLINE dr_grid dr_self_grid(dr_uint mask, dr_long m) { return dr_make_grid(DR_BROAD_HASHED, 1, 1, 1, mask, 0, m); }

/* Sweep start for vertex k: compact state copy, cell, key, identity index. */
DR_INLINE void dr_self_keys_entry(DR_GLOBAL const dr_real4* state, dr_long n, DR_GLOBAL const dr_int* slots, dr_grid g,
                                  dr_long k, dr_real inv, DR_GLOBAL dr_real4* old, DR_GLOBAL dr_uint* keys,
                                  DR_GLOBAL dr_int* index, DR_GLOBAL dr_int* cells) {
  const dr_long slot = slots[k];
  const dr_real4 x = state[slot];
  old[k] = x;
  old[g.m + k] = state[n + slot];
  const dr_int qx = dr_cell_coord(x.x, DR_R(0.0), inv);
  const dr_int qy = dr_cell_coord(x.y, DR_R(0.0), inv);
  const dr_int qz = dr_cell_coord(x.z, DR_R(0.0), inv);
  cells[4 * k] = qx;
  cells[4 * k + 1] = qy;
  cells[4 * k + 2] = qz;
  cells[4 * k + 3] = 0;
  keys[k] = dr_cell_key(g, qx, qy, qz);
  index[k] = (dr_int)k;
}

/* Whether vertex k must not repel slot j (binary search of its ascending exclusions). */
DR_INLINE int dr_self_excluded(DR_GLOBAL const dr_long* excl_offsets, DR_GLOBAL const dr_int* excl, dr_long k,
                               dr_int j) {
  dr_long lo = excl_offsets[k], hi = excl_offsets[k + 1]; /* first entry >= j */
  while (lo < hi) {
    const dr_long mid = lo + (hi - lo) / 2;
    if (excl[mid] < j) lo = mid + 1;
    else hi = mid;
  }
  return lo < excl_offsets[k + 1] && excl[lo] == j;
}

/* A touching pair (k, k2) seen from k: normal towards k2, overlap, approaching normal
 * speed (> 0: approaching), inverse masses. */
typedef struct {
  dr_vec3 nrm;
  dr_real overlap, un, wi, wj;
} dr_self_pair;

/* Whether vertices k != k2 touch at the sweep start (old): k2 live, not both pinned,
 * |xk2 - xk| < (rk + rk2) / 2 (squared, strict), k2 not excluded by k. Fills *pv then,
 * in the oracle's order of operations (coincident: n = +-x from the lower slot). */
DR_INLINE int dr_self_view(DR_GLOBAL const dr_real4* old, dr_long m, DR_GLOBAL const dr_int* slots,
                           DR_GLOBAL const dr_real* radius, DR_GLOBAL const dr_long* excl_offsets,
                           DR_GLOBAL const dr_int* excl, dr_long k, dr_long k2, dr_self_pair* pv) {
  const dr_real4 vj = old[m + k2];
  if (vj.w == DR_R(0.0)) return 0;
  const dr_real4 xi = old[k], xj = old[k2];
  const dr_real wi = xi.w, wj = xj.w;
  if (wi + wj == DR_R(0.0)) return 0;
  const dr_vec3 dx = dr_v3(xj.x - xi.x, xj.y - xi.y, xj.z - xi.z);
  const dr_real d = (radius[k] + radius[k2]) / DR_R(2.0);
  const dr_real d2 = dr_dot3(dx, dx);
  if (!(d2 < d * d)) return 0;
  const dr_int i = slots[k], j = slots[k2];
  if (dr_self_excluded(excl_offsets, excl, k, j)) return 0;
  dr_real dist = DR_R(0.0);
  if (d2 > DR_R(0.0)) {
    dist = dr_sqrt(d2);
    pv->nrm = dr_div(dx, dist);
  } else {
    pv->nrm = dr_v3(i < j ? DR_R(1.0) : DR_R(-1.0), DR_R(0.0), DR_R(0.0));
  }
  pv->overlap = d - dist;
  const dr_real4 vi = old[m + k];
  const dr_vec3 u = dr_v3(vi.x - vj.x, vi.y - vj.y, vi.z - vj.z);
  pv->un = dr_dot3(u, pv->nrm);
  pv->wi = wi;
  pv->wj = wj;
  return 1;
}

/* Everything the pair loops read (one struct, so the two loops below stay short). */
typedef struct {
  DR_GLOBAL const dr_real4* old;
  DR_GLOBAL const dr_int* slots;
  DR_GLOBAL const dr_real* radius;
  DR_GLOBAL const dr_long* excl_offsets;
  DR_GLOBAL const dr_int* excl;
  DR_GLOBAL const dr_int* cells;
  DR_GLOBAL const dr_int* start;
  DR_GLOBAL const dr_int* end;
  DR_GLOBAL const dr_int* order;
  dr_grid g;
} dr_self_view_args;

/* The one gather over the touching partners k2 of vertex k (keys ascending, each cell's
 * vertices in ascending k). Without counts (count == 0): counts them, *c all and *a the
 * approaching ones. With the counts of every vertex: sums vertex k's corrections
 *   approaching: *dv -= 1/max(ak, ak2) · wk un/(wk + wk2) n   (inelastic, no friction);
 *   always:      *dx -= 1/max(ck, ck2) · overlap wk/(wk + wk2) n. */
DR_INLINE void dr_self_gather(dr_self_view_args s, dr_long k, DR_GLOBAL const dr_int* count,
                              DR_GLOBAL const dr_int* approach, dr_int* c, dr_int* a, dr_vec3* dx, dr_vec3* dv) {
  const int corrections = count != 0;
  const dr_int ck = corrections ? count[k] : 0, ak = corrections ? approach[k] : 0;
  dr_candidates cand;
  dr_candidates_around(s.g, s.cells, k, &cand);
  for (int r = 0; r < cand.runs; ++r) {
    dr_long b, e;
    dr_candidate_run(s.g, &cand, r, s.start, s.end, s.g.m, &b, &e);
    for (dr_long p = b; p < e; ++p) {
      const dr_long k2 = s.order[p];
      dr_self_pair pv;
      if (k2 == k || !dr_self_view(s.old, s.g.m, s.slots, s.radius, s.excl_offsets, s.excl, k, k2, &pv)) continue;
      if (!corrections) {
        ++*c;
        if (pv.un > DR_R(0.0)) ++*a;
        continue;
      }
      const dr_real wsum = pv.wi + pv.wj;
      if (pv.un > DR_R(0.0)) {
        const dr_int ak2 = approach[k2];
        const dr_real sv = DR_R(1.0) / (dr_real)(ak < ak2 ? ak2 : ak);
        *dv = dr_sub(*dv, dr_scale(sv * pv.wi * pv.un / wsum, pv.nrm));
      }
      const dr_int ck2 = count[k2];
      const dr_real sp = DR_R(1.0) / (dr_real)(ck < ck2 ? ck2 : ck);
      *dx = dr_sub(*dx, dr_scale(sp * pv.overlap * pv.wi / wsum, pv.nrm));
    }
  }
}

/* Contacts (*c) and approaching contacts (*a) of vertex k at the sweep start (0 if dead). */
DR_INLINE void dr_self_counts_entry(dr_self_view_args s, dr_long k, dr_int* c, dr_int* a) {
  *c = 0;
  *a = 0;
  if (s.old[s.g.m + k].w == DR_R(0.0)) return;
  dr_vec3 unused = dr_v3_zero();
  dr_self_gather(s, k, 0, 0, c, a, &unused, &unused);
}

/* One Jacobi sweep for vertex k (live, unpinned, touching something): its corrections,
 * written into its slot of `state` (n = capacity). */
DR_INLINE void dr_self_sweep_entry(dr_self_view_args s, DR_GLOBAL const dr_int* count,
                                   DR_GLOBAL const dr_int* approach, dr_long k, DR_GLOBAL dr_real4* state,
                                   dr_long n) {
  const dr_real4 xi = s.old[k], vi = s.old[s.g.m + k];
  if (xi.w == DR_R(0.0) || vi.w == DR_R(0.0) || count[k] == 0) return; /* the slot keeps its start state */
  dr_vec3 dxs = dr_v3_zero(), dvs = dr_v3_zero();
  dr_int unused = 0;
  dr_self_gather(s, k, count, approach, &unused, &unused, &dxs, &dvs);
  const dr_long slot = s.slots[k];
  state[slot] = dr_make_real4(xi.x + dxs.x, xi.y + dxs.y, xi.z + dxs.z, xi.w);
  state[n + slot] = dr_make_real4(vi.x + dvs.x, vi.y + dvs.y, vi.z + dvs.z, vi.w);
}

#endif
