/* Cloth vertices against free particles (ContactDesc::cloth_begin / cloth_end; the
 * semantics are stated in host/src/backends/backend.hpp, the oracle is
 * cpu_reference/cloth_contacts.cpp).
 *
 * Two "sides" gather over each other's grid, both in the particle grid's key space (same
 * cell size, origin, hash or dims: dr_grid g):
 *   side 0: cloth vertex a = cb + k gathers over the particles in the particle cells
 *           around its build-time cell ccells[4k] (particles are in sorted order: the
 *           candidate at sorted position p is slot g.b + p);
 *   side 1: particle a = g.b + k gathers over the cloth vertices in the cloth cells around
 *           its build-time cell cells[4k]; cloth vertices are never reordered, so the
 *           cloth grid keeps their sorted vertex indices: candidate p is slot
 *           cb + cindex[p] (cindex from the stable sort: ascending within a cell).
 * With brute force every slot of the other side is a candidate, ascending. Contact
 * radius of a cloth vertex: half its radius (the cloth's thickness). Both sides use the
 * same pair formulas with the roles swapped, which negate exactly in IEEE arithmetic, so
 * each pair's DEM force on the cloth is exactly minus the force on the particle. */
#ifndef DR_CLOTH_CONTACTS_H
#define DR_CLOTH_CONTACTS_H

/* Everything a side reads about the other side and itself. */
typedef struct {
  int side;           /* 0: own = cloth, other = particles; 1: own = particles, other = cloth */
  dr_long ob, om;     /* the other side's slot range [ob, ob + om) */
} dr_xside;

/* cb, cm: the cloth range [cb, cb + cm). */
DR_INLINE dr_xside dr_make_cross(int side, dr_grid g, dr_long cb, dr_long cm) {
  dr_xside x;
  x.side = side;
  x.ob = side == 0 ? g.b : cb;
  x.om = side == 0 ? g.m : cm;
  return x;
}

/* Contact radii: a cloth vertex counts with half its radius (side 0: own; side 1: other). */
DR_INLINE dr_real dr_cross_own_radius(dr_xside x, DR_GLOBAL const dr_real* radius, dr_long a) {
  return x.side == 0 ? DR_R(0.5) * radius[a] : radius[a];
}
DR_INLINE dr_real dr_cross_other_radius(dr_xside x, DR_GLOBAL const dr_real* radius, dr_long j) {
  return x.side == 1 ? DR_R(0.5) * radius[j] : radius[j];
}

/* Own position k's candidates are the runs around its build-time cell (own_cells) on the
 * other side's grid (dr_candidates_around, dr_candidate_run: brute force runs over the
 * other side's range); the other side's slot at sorted position p: */
DR_INLINE dr_long dr_cross_slot(dr_grid g, dr_xside x, DR_GLOBAL const dr_int* oindex, dr_long p) {
  return x.ob + ((x.side == 1 && g.mode != DR_BROAD_BRUTE) ? (dr_long)oindex[p] : p);
}

/* |xa - xb| < ra + rb by squared distance, b live. */
DR_INLINE int dr_cross_touch(DR_GLOBAL const dr_real4* state, dr_long n, dr_long a, dr_real ra, dr_long b, dr_real rb) {
  const dr_real4 p = state[a], q = state[b];
  if (state[n + b].w == DR_R(0.0)) return 0;
  const dr_real dx = q.x - p.x, dy = q.y - p.y, dz = q.z - p.z;
  const dr_real rr = ra + rb;
  return dx * dx + dy * dy + dz * dz < rr * rr;
}

/* The loop over own slot a's contacts with the other side, in the fixed candidate order:
 * the body (the variadic part, so that it may hold commas) sees j (the partner slot)
 * and rj. */
#define DR_CROSS_FOR_EACH_CONTACT(state, n, radius, g, x, own_cells, k, ostart, oend, oindex, a, ra, ...) \
  do {                                                                                                    \
    dr_candidates cross_c_;                                                                               \
    dr_candidates_around(g, own_cells, k, &cross_c_);                                                     \
    for (int cross_r_ = 0; cross_r_ < cross_c_.runs; ++cross_r_) {                                        \
      dr_long cross_s_, cross_e_;                                                                         \
      dr_candidate_run(g, &cross_c_, cross_r_, ostart, oend, x.om, &cross_s_, &cross_e_);                 \
      for (dr_long cross_p_ = cross_s_; cross_p_ < cross_e_; ++cross_p_) {                                \
        const dr_long j = dr_cross_slot(g, x, oindex, cross_p_);                                          \
        const dr_real rj = dr_cross_other_radius(x, radius, j);                                           \
        if (!dr_cross_touch(state, n, a, ra, j, rj)) continue;                                            \
        __VA_ARGS__                                                                                       \
      }                                                                                                   \
    }                                                                                                     \
  } while (0)

/* Contacts of own position k (and, with approach != 0, the approaching ones, <va - vb, n>
 * > 0 as the sweep computes un). Zero for a dead own slot. */
DR_INLINE void dr_cross_counts_entry(DR_GLOBAL const dr_real4* state, dr_long n, DR_GLOBAL const dr_real* radius,
                                     dr_grid g, dr_xside x, DR_GLOBAL const dr_int* own_cells, dr_long own_b,
                                     dr_long k, DR_GLOBAL const dr_int* ostart, DR_GLOBAL const dr_int* oend,
                                     DR_GLOBAL const dr_int* oindex, dr_int* c, dr_int* ap) {
  const dr_long a = own_b + k;
  *c = 0;
  *ap = 0;
  if (state[n + a].w == DR_R(0.0)) return;
  const dr_real ra = dr_cross_own_radius(x, radius, a);
  DR_CROSS_FOR_EACH_CONTACT(state, n, radius, g, x, own_cells, k, ostart, oend, oindex, a, ra, {
    ++*c;
    if (dr_approaching_pair(state, n, a, j)) ++*ap;
  });
}

/* The pairs (cloth a, particle j) of cloth position k (side 0), from out[2 * offset]. */
DR_INLINE void dr_cross_pairs_entry(DR_GLOBAL const dr_real4* state, dr_long n, DR_GLOBAL const dr_real* radius,
                                    dr_grid g, dr_xside x, DR_GLOBAL const dr_int* own_cells, dr_long own_b, dr_long k,
                                    DR_GLOBAL const dr_int* ostart, DR_GLOBAL const dr_int* oend,
                                    DR_GLOBAL const dr_int* oindex, dr_long offset, DR_GLOBAL dr_int* out) {
  const dr_long a = own_b + k;
  if (state[n + a].w == DR_R(0.0)) return;
  const dr_real ra = dr_cross_own_radius(x, radius, a);
  dr_long w = offset;
  DR_CROSS_FOR_EACH_CONTACT(state, n, radius, g, x, own_cells, k, ostart, oend, oindex, a, ra, {
    out[2 * w] = (dr_int)a;
    out[2 * w + 1] = (dr_int)j;
    ++w;
  });
}

/* The DEM force on own slot a from its contacts with the other side (cp = stiffness,
 * damping, friction, -), by dr_dem_pair_add; coincident centres give none. */
DR_INLINE dr_vec3 dr_cross_dem_force(DR_GLOBAL const dr_real4* state, dr_long n, DR_GLOBAL const dr_real* radius,
                                     dr_grid g, dr_xside x, DR_GLOBAL const dr_int* own_cells, dr_long own_b,
                                     dr_long k, DR_GLOBAL const dr_int* ostart, DR_GLOBAL const dr_int* oend,
                                     DR_GLOBAL const dr_int* oindex, dr_real4 cp) {
  const dr_long a = own_b + k;
  const dr_real4 xa = state[a], va = state[n + a];
  const dr_real ra = dr_cross_own_radius(x, radius, a);
  const dr_real kst = cp.x, damp = cp.y, mu = cp.z;
  dr_vec3 f = dr_v3_zero();
  DR_CROSS_FOR_EACH_CONTACT(state, n, radius, g, x, own_cells, k, ostart, oend, oindex, a, ra, {
    const dr_real4 xj = state[j], vj = state[n + j];
    const dr_vec3 dx = dr_v3(xj.x - xa.x, xj.y - xa.y, xj.z - xa.z);
    const dr_real d2 = dr_dot3(dx, dx);
    if (d2 == DR_R(0.0)) continue;
    const dr_vec3 u = dr_v3(vj.x - va.x, vj.y - va.y, vj.z - va.z);
    f = dr_dem_pair_add(f, dx, dr_sqrt(d2), ra + rj, u, kst, damp, mu);
  });
  return f;
}

/* derivative() / implicit_rhs() add the cross DEM force of live unpinned own slot a:
 * out[off + a].xyz += s F with s = w_a (derivative: off = n, an acceleration) or h
 * (implicit_rhs: off = 0). */
DR_INLINE void dr_cross_dem_add_entry(DR_GLOBAL const dr_real4* state, dr_long n, DR_GLOBAL dr_real4* out, dr_long off,
                                      int times_w, dr_real h, DR_GLOBAL const dr_real* radius, dr_grid g, dr_xside x,
                                      DR_GLOBAL const dr_int* own_cells, dr_long own_b, dr_long k,
                                      DR_GLOBAL const dr_int* ostart, DR_GLOBAL const dr_int* oend,
                                      DR_GLOBAL const dr_int* oindex, dr_real4 cp) {
  const dr_long a = own_b + k;
  const dr_real w = state[a].w;
  if (w == DR_R(0.0) || state[n + a].w == DR_R(0.0)) return;
  const dr_vec3 f = dr_cross_dem_force(state, n, radius, g, x, own_cells, own_b, k, ostart, oend, oindex, cp);
  const dr_real s = times_w ? w : h;
  const dr_real4 o = out[off + a];
  out[off + a] = dr_make_real4(o.x + s * f.x, o.y + s * f.y, o.z + s * f.z, o.w);
}

/* The impulse sweep's cross part for own slot a (after dr_impulse_slot for particles):
 * reads `old`, the own and the other side's counts (all contacts, both kinds, at the
 * sweep start: ocount[j - ob]), adds the sum of dr_impulse_pair over its contacts with the
 * other side to state[a] (cp = restitution, friction, -, -). */
DR_INLINE void dr_cross_impulse_entry(DR_GLOBAL const dr_real4* old, DR_GLOBAL dr_real4* state, dr_long n,
                                      DR_GLOBAL const dr_real* radius, dr_grid g, dr_xside x,
                                      DR_GLOBAL const dr_int* own_cells, dr_long own_b, dr_long k,
                                      DR_GLOBAL const dr_int* ostart, DR_GLOBAL const dr_int* oend,
                                      DR_GLOBAL const dr_int* oindex, DR_GLOBAL const dr_int* count,
                                      DR_GLOBAL const dr_int* approach, DR_GLOBAL const dr_int* ocount,
                                      DR_GLOBAL const dr_int* oapproach, dr_real4 cp) {
  const dr_long a = own_b + k;
  const dr_real4 xa = old[a], va = old[n + a];
  const dr_int ca = count[k], aa = approach[k];
  if (va.w == DR_R(0.0) || xa.w == DR_R(0.0) || ca == 0) return;
  const dr_real ra = dr_cross_own_radius(x, radius, a);
  dr_vec3 dv = dr_v3_zero(), dxs = dr_v3_zero();
  DR_CROSS_FOR_EACH_CONTACT(old, n, radius, g, x, own_cells, k, ostart, oend, oindex, a, ra, {
    dr_impulse_pair(xa, va, aa, ca, a, old[j], old[n + j], oapproach + (j - x.ob), ocount[j - x.ob], j, ra + rj, cp.x,
                    cp.y, &dv, &dxs);
  });
  const dr_real4 xo = state[a], vo = state[n + a];
  state[a] = dr_make_real4(xo.x + dxs.x, xo.y + dxs.y, xo.z + dxs.z, xo.w);
  state[n + a] = dr_make_real4(vo.x + dv.x, vo.y + dv.y, vo.z + dv.z, vo.w);
}

#endif
