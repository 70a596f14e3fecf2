/* Broad phase (uniform grid by sorted cell keys) and sphere-sphere contacts over the
 * "sortable range" of slots [b, n), as cpu_reference/broad_phase.cpp and contacts.cpp
 * (semantics: ContactDesc and the grid/contact ops in host/src/backends/backend.hpp).
 *
 * Per sortable position k in [0, m), m = n - b:
 *   keys[k]   cell key of slot b + k (the sentinel key_count when dead), sorted by the
 *             backend's radix sort together with index[k] (the original position);
 *   cells[4k] its cell coordinates q (x, y, z, unused), permuted with the slots;
 *   start/end per key: the sorted positions [start, end) of that cell.
 * Every contact loop is a per-slot gather over the candidates in ascending slot order
 * (the distinct neighbour keys ascending, each cell's slots ascending): no atomics, the
 * result is independent of thread order and equal to the oracle's sums. */
#ifndef DR_CONTACTS_H
#define DR_CONTACTS_H

typedef struct {
  int mode;             /* DR_BROAD_* */
  dr_long dx, dy, dz;   /* Grid: dims */
  dr_uint mask;         /* HashedGrid: hash_table_size - 1 */
  dr_long b, m;         /* sortable range [b, b + m) */
} dr_grid;

DR_INLINE dr_grid dr_make_grid(int mode, dr_long dx, dr_long dy, dr_long dz, dr_uint mask, dr_long b, dr_long m) {
  dr_grid g;
  g.mode = mode;
  g.dx = dx;
  g.dy = dy;
  g.dz = dz;
  g.mask = mask;
  g.b = b;
  g.m = m;
  return g;
}

/* One cell coordinate: floor((x - origin) * inv) clamped to +-2^30 (non-finite: 0), in
 * the oracle's order (inv = 1 / cell_size computed in the state's precision). */
DR_INLINE dr_int dr_cell_coord(dr_real x, dr_real origin, dr_real inv) {
  dr_real t = (x - origin) * inv;
  if (!dr_isfinite(t)) t = DR_R(0.0);
  const dr_real lim = DR_R(1073741824.0);
  t = dr_floor(t);
  t = (-lim < t) ? t : -lim; /* std::max(-lim, t) */
  t = (t < lim) ? t : lim;   /* std::min(lim, t) */
  return (dr_int)t;
}

DR_INLINE dr_long dr_clamp_dim(dr_int q, dr_long dim) {
  dr_long k = q > 0 ? (dr_long)q : (dr_long)0;
  return k < dim - 1 ? k : dim - 1;
}

/* HashedGrid keys keep neighbouring cells together (ContactDesc in backend.hpp): cells
 * are grouped into blocks of 8 x 8 x 8, the block's coordinates are hashed, and the
 * cell's place in its block is the key's low 9 bits (x fastest). After the sort, the slots
 * of a block are contiguous and in row order, so the 27-cell gathers read a few runs of
 * nearby memory instead of 27 random places. >> is arithmetic and & 7 the two's-complement
 * remainder, so negative coordinates block as floor(q / 8). */
DR_INLINE dr_uint dr_hashed_key(dr_int qx, dr_int qy, dr_int qz, dr_uint mask) {
  const dr_uint h = ((dr_uint)(qx >> 3) * 73856093u) ^ ((dr_uint)(qy >> 3) * 19349663u) ^ ((dr_uint)(qz >> 3) * 83492791u);
  const dr_uint in_block = (dr_uint)(qx & 7) | ((dr_uint)(qy & 7) << 3) | ((dr_uint)(qz & 7) << 6);
  return ((h << 9) | in_block) & mask;
}

DR_INLINE dr_uint dr_cell_key(dr_grid g, dr_int qx, dr_int qy, dr_int qz) {
  if (g.mode == DR_BROAD_GRID)
    return (dr_uint)(dr_clamp_dim(qx, g.dx) + g.dx * (dr_clamp_dim(qy, g.dy) + g.dy * dr_clamp_dim(qz, g.dz)));
  return dr_hashed_key(qx, qy, qz, g.mask);
}

/* The distinct keys of the 27 cells around q, ascending; returns how many. */
DR_INLINE int dr_neighbour_keys(dr_grid g, dr_int qx, dr_int qy, dr_int qz, dr_uint* out) {
  int n = 0;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const dr_uint k = dr_cell_key(g, qx + dx, qy + dy, qz + dz);
        int p = n;
        while (p > 0 && out[p - 1] > k) --p;
        if (p > 0 && out[p - 1] == k) continue;
        for (int r = n; r > p; --r) out[r] = out[r - 1];
        out[p] = k;
        ++n;
      }
  return n;
}

/* grid_keys for sortable position k. */
DR_INLINE void dr_grid_keys_entry(DR_GLOBAL const dr_real4* state, dr_long n, dr_grid g, dr_long k, dr_vec3 origin,
                                  dr_real inv, dr_uint sentinel, DR_GLOBAL dr_uint* keys, DR_GLOBAL dr_int* index,
                                  DR_GLOBAL dr_int* cells) {
  const dr_long slot = g.b + k;
  const dr_real4 x = state[slot];
  const int live = state[n + slot].w != DR_R(0.0);
  const dr_int qx = dr_cell_coord(x.x, origin.x, inv);
  const dr_int qy = dr_cell_coord(x.y, origin.y, inv);
  const dr_int qz = dr_cell_coord(x.z, origin.z, inv);
  cells[4 * k] = qx;
  cells[4 * k + 1] = qy;
  cells[4 * k + 2] = qz;
  cells[4 * k + 3] = 0;
  keys[k] = live ? dr_cell_key(g, qx, qy, qz) : sentinel;
  index[k] = (dr_int)k;
}

/* grid_cells for sorted position k (start/end were zeroed before). */
DR_INLINE void dr_grid_cells_entry(DR_GLOBAL const dr_uint* keys, dr_long m, dr_long k, dr_uint sentinel,
                                   DR_GLOBAL dr_int* start, DR_GLOBAL dr_int* end) {
  const dr_uint key = keys[k];
  if (key == sentinel) return;
  if (k == 0 || keys[k - 1] != key) start[key] = (dr_int)k;
  if (k + 1 == m || keys[k + 1] != key) end[key] = (dr_int)(k + 1);
}

/* grid_reorder into second, full-size copies (to_*), slot t < n: slots below b are
 * copied as they are, sortable position k = t - b receives slot b + index[k]; index
 * becomes the identity (the slots are then in sorted order). One pass over each array,
 * where a gather into sortable-range scratch and a scatter back would make two. */
DR_INLINE void dr_reorder_swap_slot(DR_GLOBAL const dr_real4* state, dr_long n, dr_grid g, dr_long t,
                                    DR_GLOBAL dr_int* index, DR_GLOBAL const dr_real* radius,
                                    DR_GLOBAL const dr_long* ids, DR_GLOBAL const dr_int* cells,
                                    DR_GLOBAL dr_real4* to_state, DR_GLOBAL dr_real* to_radius,
                                    DR_GLOBAL dr_long* to_ids, DR_GLOBAL dr_int* to_cells) {
  dr_long from = t;
  if (t >= g.b) {
    const dr_long k = t - g.b, src = index[k];
    from = g.b + src;
    dr_copy_int4(to_cells + 4 * k, cells + 4 * src);
    index[k] = (dr_int)k;
  }
  to_state[t] = state[from];
  to_state[n + t] = state[n + from];
  to_radius[t] = radius[from];
  to_ids[t] = ids[from];
}

/* The candidates of sortable slot i, as runs of sorted positions visited in ascending
 * order (so every gather below sums in the oracle's order):
 *   bounded grid: the up to 9 rows of the 3 x 3 x 3 cell box (clamped to the grid). The
 *     three cells of a row have consecutive keys, so their slots are one contiguous run:
 *     one loop instead of three, and no key array to sort;
 *   hashed grid: the distinct neighbour keys, ascending, one run each;
 *   brute force: one run over the whole sortable range. */
typedef struct {
  int runs, ny;           /* bounded grid: ny (1..3) rows a layer */
  dr_long x0, x1, y0, z0; /* bounded grid: the clamped box (x0..x1 a row) */
  dr_uint keys[27];       /* hashed grid */
} dr_candidates;

/* The runs around the cell cells[4k..4k+2] of position k of a grid (the sphere grid, or
 * the cloth's and the self-collision grids on their own cells); brute force reads no
 * cells (they may not exist). */
DR_INLINE void dr_candidates_around(dr_grid g, DR_GLOBAL const dr_int* cells, dr_long k, dr_candidates* c) {
  if (g.mode == DR_BROAD_BRUTE) {
    c->runs = 1;
    return;
  }
  const dr_int qx = cells[4 * k], qy = cells[4 * k + 1], qz = cells[4 * k + 2];
  if (g.mode == DR_BROAD_GRID) {
    /* clamping is monotone, so {clamp(q - 1), clamp(q), clamp(q + 1)} = [clamp(q - 1), clamp(q + 1)] */
    c->x0 = dr_clamp_dim(qx - 1, g.dx);
    c->x1 = dr_clamp_dim(qx + 1, g.dx);
    c->y0 = dr_clamp_dim(qy - 1, g.dy);
    c->ny = (int)(dr_clamp_dim(qy + 1, g.dy) - c->y0 + 1);
    c->z0 = dr_clamp_dim(qz - 1, g.dz);
    c->runs = c->ny * (int)(dr_clamp_dim(qz + 1, g.dz) - c->z0 + 1);
  } else {
    c->runs = dr_neighbour_keys(g, qx, qy, qz, c->keys);
  }
}

/* The sorted positions [*s, *e) of run r in the grid whose cells have these start/end
 * (brute force: [0, brute_end)). An empty cell has start = end = 0 and a non-empty one
 * ends at 1 or later, so a row's run starts at its first non-empty cell and ends where
 * its last one ends. */
DR_INLINE void dr_candidate_run(dr_grid g, const dr_candidates* c, int r, DR_GLOBAL const dr_int* start,
                                DR_GLOBAL const dr_int* end, dr_long brute_end, dr_long* s, dr_long* e) {
  if (g.mode == DR_BROAD_BRUTE) {
    *s = 0;
    *e = brute_end;
  } else if (g.mode == DR_BROAD_GRID) {
    const dr_long y = c->y0 + r % c->ny, z = c->z0 + r / c->ny; /* 32-bit % and / (64-bit ones are slow on GPUs) */
    const dr_long row = g.dx * (y + g.dy * z);
    dr_long first = -1, last = 0;
    for (dr_long key = row + c->x0; key <= row + c->x1; ++key) {
      const dr_long ce = end[key];
      if (ce == 0) continue;
      if (first < 0) first = start[key];
      last = ce;
    }
    *s = first < 0 ? 0 : first;
    *e = last;
  } else {
    *s = start[c->keys[r]];
    *e = end[c->keys[r]];
  }
}

/* |xi - xj| < ri + rj for a live j, by squared distance summed left to right (as the
 * oracle's in_contact). */
DR_INLINE int dr_in_contact(DR_GLOBAL const dr_real4* state, dr_long n, DR_GLOBAL const dr_real* radius, dr_long i,
                            dr_long j) {
  /* every load first, then the tests: one memory round trip per candidate, not two */
  const dr_real4 a = state[i], c = state[j];
  const dr_real wj = state[n + j].w, ri = radius[i], rj = radius[j];
  if (wj == DR_R(0.0)) return 0;
  const dr_real dx = c.x - a.x, dy = c.y - a.y, dz = c.z - a.z;
  const dr_real rr = ri + rj;
  return dx * dx + dy * dy + dz * dz < rr * rr;
}

/* Contacts of live sortable slot i: with every candidate (all = 1) or only with j > i. */
DR_INLINE dr_int dr_contact_count_slot(DR_GLOBAL const dr_real4* state, dr_long n, DR_GLOBAL const dr_real* radius,
                                  DR_GLOBAL const dr_int* cells, DR_GLOBAL const dr_int* start,
                                  DR_GLOBAL const dr_int* end, dr_grid g, dr_long i, int all) {
  if (state[n + i].w == DR_R(0.0)) return 0;
  dr_candidates cand;
  dr_candidates_around(g, cells, i - g.b, &cand);
  dr_int c = 0;
  for (int r = 0; r < cand.runs; ++r) {
    dr_long s, e;
    dr_candidate_run(g, &cand, r, start, end, g.m, &s, &e);
    for (dr_long p = s; p < e; ++p) {
      const dr_long j = g.b + p;
      if (j == i || (!all && j < i)) continue;
      if (dr_in_contact(state, n, radius, i, j)) ++c;
    }
  }
  return c;
}

/* The pairs (i, j > i) of live sortable slot i, written from out[2 * offset]. */
DR_INLINE void dr_contact_pairs_slot(DR_GLOBAL const dr_real4* state, dr_long n, DR_GLOBAL const dr_real* radius,
                                DR_GLOBAL const dr_int* cells, DR_GLOBAL const dr_int* start,
                                DR_GLOBAL const dr_int* end, dr_grid g, dr_long i, dr_long offset,
                                DR_GLOBAL dr_int* out) {
  if (state[n + i].w == DR_R(0.0)) return;
  dr_candidates cand;
  dr_candidates_around(g, cells, i - g.b, &cand);
  dr_long w = offset;
  for (int r = 0; r < cand.runs; ++r) {
    dr_long s, e;
    dr_candidate_run(g, &cand, r, start, end, g.m, &s, &e);
    for (dr_long p = s; p < e; ++p) {
      const dr_long j = g.b + p;
      if (j <= i) continue;
      if (dr_in_contact(state, n, radius, i, j)) {
        out[2 * w] = (dr_int)i;
        out[2 * w + 1] = (dr_int)j;
        ++w;
      }
    }
  }
}

/* Whether contact (i, j) approaches: <vi - vj, n> > 0, n from i to j (coincident: +-x by
 * slot order), computed exactly as the sweep computes un. */
DR_INLINE int dr_approaching_pair(DR_GLOBAL const dr_real4* state, dr_long n, dr_long i, dr_long j) {
  const dr_real4 a = state[i], c = state[j];
  const dr_vec3 d = dr_v3(c.x - a.x, c.y - a.y, c.z - a.z);
  const dr_real dist = dr_norm3(d);
  const dr_vec3 nrm =
      dist > DR_R(0.0) ? dr_div(d, dist) : dr_v3(j > i ? DR_R(1.0) : DR_R(-1.0), DR_R(0.0), DR_R(0.0));
  const dr_real4 va = state[n + i], vb = state[n + j];
  const dr_vec3 u = dr_v3(va.x - vb.x, va.y - vb.y, va.z - vb.z);
  return dr_dot3(u, nrm) > DR_R(0.0);
}

/* The impulse sweep's counts of sortable slot i at the sweep start: all its contacts
 * (*c) and the approaching ones (*a); zero for a dead slot. */
DR_INLINE void dr_impulse_counts_slot(DR_GLOBAL const dr_real4* state, dr_long n, DR_GLOBAL const dr_real* radius,
                                      DR_GLOBAL const dr_int* cells, DR_GLOBAL const dr_int* start,
                                      DR_GLOBAL const dr_int* end, dr_grid g, dr_long i, dr_int* c, dr_int* a) {
  *c = 0;
  *a = 0;
  if (state[n + i].w == DR_R(0.0)) return;
  dr_candidates cand;
  dr_candidates_around(g, cells, i - g.b, &cand);
  for (int r = 0; r < cand.runs; ++r) {
    dr_long s, e;
    dr_candidate_run(g, &cand, r, start, end, g.m, &s, &e);
    for (dr_long p = s; p < e; ++p) {
      const dr_long j = g.b + p;
      if (j == i || !dr_in_contact(state, n, radius, i, j)) continue;
      ++*c;
      if (dr_approaching_pair(state, n, i, j)) ++*a;
    }
  }
}

/* Adds to f the DEM force on sphere i from its contact with j: a spring-dashpot normal
 * force that never pulls, and tangential damping capped by Coulomb friction (the classic
 * GPU particles model). dx = xj - xi with d = |dx| > 0, u = vj - vi, rr = ri + rj; k, damp,
 * mu the contact's stiffness, damping and friction. The one formula of the sphere-sphere
 * gather below and the cloth-sphere gather (dr_cloth_contacts.h). */
DR_INLINE dr_vec3 dr_dem_pair_add(dr_vec3 f, dr_vec3 dx, dr_real d, dr_real rr, dr_vec3 u, dr_real k, dr_real damp,
                                  dr_real mu) {
  const dr_vec3 nrm = dr_div(dx, d);
  const dr_real un = dr_dot3(u, nrm);
  const dr_real fn = dr_max_r(DR_R(0.0), k * (rr - d) - damp * un);
  f = dr_sub(f, dr_scale(fn, nrm));
  const dr_vec3 ut = dr_sub(u, dr_scale(un, nrm));
  const dr_real utn = dr_norm3(ut);
  if (utn > DR_R(0.0)) f = dr_add_scaled(f, dr_min_r(damp * utn, mu * fn) / utn, ut);
  return f;
}

/* The DEM force on i from candidate j (j != i) added to f: nothing when j is dead or
 * not touching. The one candidate body of the cell scan and the neighbour list below, so
 * both add the same contacts in the same order. */
DR_INLINE dr_vec3 dr_dem_candidate_add(dr_vec3 f, DR_GLOBAL const dr_real4* state, dr_long n,
                                       DR_GLOBAL const dr_real* radius, dr_real4 xi, dr_real4 vi, dr_real ri,
                                       dr_long j, dr_real k, dr_real damp, dr_real mu) {
  /* every load first, then the tests: one memory round trip per candidate */
  const dr_real4 vj = state[n + j], xj = state[j];
  const dr_real rj = radius[j];
  if (vj.w == DR_R(0.0)) return f;
  const dr_vec3 dx = dr_v3(xj.x - xi.x, xj.y - xi.y, xj.z - xi.z);
  const dr_real rr = ri + rj;
  const dr_real d2 = dr_dot3(dx, dx);
  if (!(d2 < rr * rr) || d2 == DR_R(0.0)) return f;
  const dr_vec3 u = dr_v3(vj.x - vi.x, vj.y - vi.y, vj.z - vi.z);
  return dr_dem_pair_add(f, dx, dr_sqrt(d2), rr, u, k, damp, mu);
}

/* The DEM neighbour list (Verlet list), built at the broad phase from the same 27-cell
 * candidates: for sortable position k, the positions p of the live candidates closer than
 * `cut` at the build, in the scan's order. Column-major over positions (a warp's
 * neighbouring slots read neighbouring words): nbr[k] is the count, nbr[(1 + t) m + k]
 * the t-th partner, t < cap. A count above cap means the row overflowed and that slot
 * scans the cells instead. While every sphere stays within (cut - ri - rj) / 2 of where
 * it was built (the host's test, Backend's skin contract), a pair that is not listed
 * cannot touch, so the listed loop adds exactly the scan's contacts. */
DR_INLINE void dr_neighbour_list_entry(DR_GLOBAL const dr_real4* state, dr_long n, DR_GLOBAL const dr_int* cells, DR_GLOBAL const dr_int* start,
                                       DR_GLOBAL const dr_int* end, dr_grid g, dr_real cut, dr_long cap, dr_long k,
                                       DR_GLOBAL dr_int* nbr) {
  const dr_long i = g.b + k;
  dr_int count = 0;
  if (state[n + i].w != DR_R(0.0)) {
    const dr_real4 xi = state[i];
    const dr_real cut2 = cut * cut;
    dr_candidates cand;
    dr_candidates_around(g, cells, k, &cand);
    for (int r = 0; r < cand.runs; ++r) {
      dr_long s, e;
      dr_candidate_run(g, &cand, r, start, end, g.m, &s, &e);
      for (dr_long p = s; p < e; ++p) {
        const dr_long j = g.b + p;
        if (j == i) continue;
        const dr_real4 xj = state[j];
        if (state[n + j].w == DR_R(0.0)) continue;
        const dr_real dx = xj.x - xi.x, dy = xj.y - xi.y, dz = xj.z - xi.z;
        if (!(dx * dx + dy * dy + dz * dz < cut2)) continue;
        if (count < cap) nbr[(1 + count) * g.m + k] = (dr_int)p;
        ++count;
      }
    }
  }
  nbr[k] = count;
}

/* DEM force on live sortable slot i (cp = stiffness, damping, friction, -):
 *   fn = max(0, k p - c un), ft = min(c |ut|, mu fn) along ut, F_i = -fn n + ft ut/|ut|.
 * Over the neighbour list when nbr_cap > 0 (the host passes it only for a state the list
 * holds for) and i's row did not overflow; otherwise over the 27 cells. */
DR_INLINE dr_vec3 dr_dem_force(DR_GLOBAL const dr_real4* state, dr_long n, DR_GLOBAL const dr_real* radius,
                               DR_GLOBAL const dr_int* cells, DR_GLOBAL const dr_int* start,
                               DR_GLOBAL const dr_int* end, dr_grid g, DR_GLOBAL const dr_int* nbr, dr_long nbr_cap,
                               dr_real4 cp, dr_long i) {
  const dr_real4 xi = state[i], vi = state[n + i];
  const dr_real ri = radius[i];
  const dr_real k = cp.x, damp = cp.y, mu = cp.z;
  dr_vec3 f = dr_v3_zero();
  const dr_long own = i - g.b;
  if (nbr_cap > 0) {
    const dr_int count = nbr[own];
    if (count <= nbr_cap) {
      for (dr_int t = 0; t < count; ++t)
        f = dr_dem_candidate_add(f, state, n, radius, xi, vi, ri, g.b + nbr[(1 + t) * g.m + own], k, damp, mu);
      return f;
    }
  }
  dr_candidates cand;
  dr_candidates_around(g, cells, own, &cand);
  for (int r = 0; r < cand.runs; ++r) {
    dr_long s, e;
    dr_candidate_run(g, &cand, r, start, end, g.m, &s, &e);
    for (dr_long p = s; p < e; ++p) {
      const dr_long j = g.b + p;
      if (j != i) f = dr_dem_candidate_add(f, state, n, radius, xi, vi, ri, j, k, damp, mu);
    }
  }
  return f;
}

/* The impulse sweep's correction of slot i from its contact with j, added to *dv and *dxs:
 * xi, vi, xj, vj at the sweep's start; ai / ci the approaching / all contacts of i, *aj /
 * cj those of j (aj read only when the pair approaches); rr = ri + rj; e = restitution,
 * mu = friction. Impulses are averaged by 1 / max(ai, aj), position pushes by
 * 1 / max(ci, cj). Shared by the particle-particle and the cloth-particle sweeps. */
DR_INLINE void dr_impulse_pair(dr_real4 xi, dr_real4 vi, dr_int ai, dr_int ci, dr_long i, dr_real4 xj, dr_real4 vj,
                               DR_GLOBAL const dr_int* aj, dr_int cj, dr_long j, dr_real rr, dr_real e, dr_real mu,
                               dr_vec3* dv, dr_vec3* dxs) {
  const dr_real wi = xi.w;
  const dr_real wsum = wi + xj.w;
  const dr_vec3 d = dr_v3(xj.x - xi.x, xj.y - xi.y, xj.z - xi.z);
  const dr_real dist = dr_norm3(d);
  const dr_vec3 nrm =
      dist > DR_R(0.0) ? dr_div(d, dist) : dr_v3(j > i ? DR_R(1.0) : DR_R(-1.0), DR_R(0.0), DR_R(0.0));
  const dr_vec3 u = dr_v3(vi.x - vj.x, vi.y - vj.y, vi.z - vj.z);
  const dr_real un = dr_dot3(u, nrm);
  if (un > DR_R(0.0)) {
    const dr_int a_j = *aj;
    const dr_real sv = DR_R(1.0) / (dr_real)(ai < a_j ? a_j : ai);
    const dr_real jn = (DR_R(1.0) + e) * un / wsum;
    dr_vec3 imp = dr_scale(jn, nrm);
    const dr_vec3 ut = dr_sub(u, dr_scale(un, nrm));
    const dr_real utn = dr_norm3(ut);
    if (utn > DR_R(0.0)) imp = dr_add_scaled(imp, dr_min_r(mu * jn, utn / wsum) / utn, ut);
    *dv = dr_sub(*dv, dr_scale(sv * wi, imp));
  }
  const dr_real s = DR_R(1.0) / (dr_real)(ci < cj ? cj : ci);
  const dr_real pen = rr - dist;
  *dxs = dr_sub(*dxs, dr_scale(s * pen * wi / wsum, nrm));
}

/* One Jacobi sweep of the impulse model for sortable slot i: reads `old` (the state at
 * the sweep's start), count and approach (contacts and approaching contacts per sortable
 * slot at the start), writes slot i of `state` (cp = restitution, friction, -, -): the
 * sum of dr_impulse_pair over its contacts. */
DR_INLINE void dr_impulse_slot(DR_GLOBAL const dr_real4* old, DR_GLOBAL dr_real4* state, dr_long n,
                               DR_GLOBAL const dr_real* radius, DR_GLOBAL const dr_int* cells,
                               DR_GLOBAL const dr_int* start, DR_GLOBAL const dr_int* end,
                               DR_GLOBAL const dr_int* count, DR_GLOBAL const dr_int* approach, dr_grid g,
                               dr_real4 cp, dr_long i) {
  const dr_real4 xi = old[i], vi = old[n + i];
  const dr_int ci = count[i - g.b];
  if (vi.w == DR_R(0.0) || xi.w == DR_R(0.0) || ci == 0) return;
  const dr_int ai = approach[i - g.b];
  dr_vec3 dv = dr_v3_zero(), dxs = dr_v3_zero();
  dr_candidates cand;
  dr_candidates_around(g, cells, i - g.b, &cand);
  for (int r = 0; r < cand.runs; ++r) {
    dr_long s0, e0;
    dr_candidate_run(g, &cand, r, start, end, g.m, &s0, &e0);
    for (dr_long p = s0; p < e0; ++p) {
      const dr_long j = g.b + p;
      if (j == i || !dr_in_contact(old, n, radius, i, j)) continue;
      dr_impulse_pair(xi, vi, ai, ci, i, old[j], old[n + j], approach + (j - g.b), count[j - g.b], j,
                      radius[i] + radius[j], cp.x, cp.y, &dv, &dxs);
    }
  }
  const dr_real4 xo = state[i], vo = state[n + i];
  state[i] = dr_make_real4(xo.x + dxs.x, xo.y + dxs.y, xo.z + dxs.z, xo.w);
  state[n + i] = dr_make_real4(vo.x + dv.x, vo.y + dv.y, vo.z + dv.z, vo.w);
}

/* kill_ids for slot i: a live slot whose id is in sorted_ids[0, count) dies. */
DR_INLINE void dr_kill_ids_slot(DR_GLOBAL dr_real4* state, dr_long n, dr_long i, DR_GLOBAL dr_long* ids,
                                DR_GLOBAL const dr_long* sorted_ids, dr_long count) {
  const dr_long id = ids[i];
  if (id < 0 || state[n + i].w == DR_R(0.0)) return;
  dr_long lo = 0, hi = count; /* first entry >= id */
  while (lo < hi) {
    const dr_long mid = lo + (hi - lo) / 2;
    if (sorted_ids[mid] < id) lo = mid + 1;
    else hi = mid;
  }
  if (lo < count && sorted_ids[lo] == id) {
    state[n + i] = dr_make_real4(DR_R(0.0), DR_R(0.0), DR_R(0.0), DR_R(0.0));
    ids[i] = -1;
  }
}

#endif
