/* Per-slot particle operations: derivative, linear combination, spawn, kill, the
 * instability test and the implicit Euler update. Same formulas and evaluation order as
 * cpu_reference/cpu_backend.cpp. A state holds 2n entries: positions [0, n) with
 * w = inverse mass (0: pinned), velocities [n, 2n) with w = 1 live, 0 dead. */
#ifndef DR_PARTICLES_H
#define DR_PARTICLES_H

/* out_i = base_i + sum_k coef[k] terms[k]_i on xyz (summed in k order), w of base. The
 * caller has read nothing of out_i before, so out may alias base or any term. The loop's
 * fixed bound lets a compiler unroll it, so that the terms (kernel arguments gathered
 * into a local array) stay in registers. */
DR_INLINE dr_real4 dr_combine_entry(dr_real4 base, const dr_real* coef, DR_GLOBAL const dr_real4* const* terms,
                                    int nterms, dr_long i) {
  dr_real4 r = base;
  for (int k = 0; k < DR_MAX_COMBINE_TERMS; ++k) {
    if (k >= nterms) break;
    const dr_real4 t = terms[k][i];
    r.x += coef[k] * t.x;
    r.y += coef[k] * t.y;
    r.z += coef[k] * t.z;
  }
  return r;
}

/* The acceleration of slot i: a = g - drag v + w * (springs + triangle aerodynamics +
 * DEM contacts), summed in that order as the oracle. Returns 0 (and leaves *a) where the
 * slot is fixed (pinned or dead). */
DR_INLINE int dr_acceleration_slot(DR_GLOBAL const dr_real4* state, dr_long n, dr_long i, dr_vec3 g, dr_real drag,
                                   DR_GLOBAL const dr_long* link_offsets, DR_GLOBAL const dr_int* link_other,
                                   DR_GLOBAL const dr_real4* link_param, int has_triangles,
                                   DR_GLOBAL const dr_long* tri_offsets, DR_GLOBAL const dr_int* vertex_tris,
                                   DR_GLOBAL const dr_int* tri_v, DR_GLOBAL const dr_real4* tri_param, int dem,
                                   dr_grid grid, DR_GLOBAL const dr_real* radius, DR_GLOBAL const dr_int* cells,
                                   DR_GLOBAL const dr_int* start, DR_GLOBAL const dr_int* end,
                                   DR_GLOBAL const dr_int* nbr, dr_long nbr_cap, dr_real4 contact_param, dr_vec3* a) {
  const dr_real4 xi = state[i], vi = state[n + i];
  if (xi.w == DR_R(0.0) || vi.w == DR_R(0.0)) return 0;
  const dr_vec3 v = dr_xyz(vi);
  dr_vec3 force = dr_spring_force_sum(state, n, i, link_offsets, link_other, link_param);
  force = dr_add(force, dr_aero_force_sum(state, n, i, has_triangles, tri_offsets, vertex_tris, tri_v, tri_param));
  if (dem && i >= grid.b)
    force = dr_add(force, dr_dem_force(state, n, radius, cells, start, end, grid, nbr, nbr_cap, contact_param, i));
  *a = dr_add(dr_sub(g, dr_scale(drag, v)), dr_scale(xi.w, force));
  return 1;
}

/* d(state)/dt for slot i: (v, a); zero when fixed. */
DR_INLINE void dr_derivative_slot(DR_GLOBAL const dr_real4* state, DR_GLOBAL dr_real4* deriv, dr_long n, dr_long i,
                                  dr_vec3 g, dr_real drag, DR_GLOBAL const dr_long* link_offsets,
                                  DR_GLOBAL const dr_int* link_other, DR_GLOBAL const dr_real4* link_param,
                                  int has_triangles, DR_GLOBAL const dr_long* tri_offsets,
                                  DR_GLOBAL const dr_int* vertex_tris, DR_GLOBAL const dr_int* tri_v,
                                  DR_GLOBAL const dr_real4* tri_param, int dem, dr_grid grid,
                                  DR_GLOBAL const dr_real* radius, DR_GLOBAL const dr_int* cells,
                                  DR_GLOBAL const dr_int* start, DR_GLOBAL const dr_int* end,
                                  DR_GLOBAL const dr_int* nbr, dr_long nbr_cap, dr_real4 contact_param) {
  const dr_real4 zero = dr_make_real4(DR_R(0.0), DR_R(0.0), DR_R(0.0), DR_R(0.0));
  dr_vec3 a;
  if (!dr_acceleration_slot(state, n, i, g, drag, link_offsets, link_other, link_param, has_triangles, tri_offsets,
                            vertex_tris, tri_v, tri_param, dem, grid, radius, cells, start, end, nbr, nbr_cap, contact_param, &a)) {
    deriv[i] = zero;
    deriv[n + i] = zero;
    return;
  }
  const dr_real4 vi = state[n + i];
  deriv[i] = dr_make_real4(vi.x, vi.y, vi.z, DR_R(0.0));
  deriv[n + i] = dr_with_w(a, DR_R(0.0));
}

/* An emitter is stored as three dr_real4: (position, mass), (direction, speed),
 * (spread_deg, radius, -, -); its seed separately. */
#define DR_EMITTER_STRIDE 3

/* Initialises `slot` from emission `index` of emitter `e` (stream = emitter number):
 * a uniform direction on the spherical cap of half-angle spread around the axis. */
DR_INLINE void dr_spawn_one(DR_GLOBAL dr_real4* state, DR_GLOBAL dr_real* radius, DR_GLOBAL dr_long* ids, dr_long n,
                            dr_long slot, dr_uint e, dr_ulong index, dr_long id, DR_GLOBAL const dr_real4* emitters,
                            DR_GLOBAL const dr_ulong* seeds) {
  const dr_real4 e0 = emitters[DR_EMITTER_STRIDE * e + 0];
  const dr_real4 e1 = emitters[DR_EMITTER_STRIDE * e + 1];
  const dr_real4 e2 = emitters[DR_EMITTER_STRIDE * e + 2];
  const dr_real4 u = dr_random_uniform4(seeds[e], e, index, DR_RNG_PURPOSE_EMIT);
  const dr_real pi = DR_R(3.14159265358979323846);
  const dr_real cos_spread = dr_cos(e2.x * pi / DR_R(180.0));
  const dr_real cos_a = DR_R(1.0) - u.x * (DR_R(1.0) - cos_spread);
  const dr_real sin_a = dr_sqrt(dr_max_r(DR_R(0.0), DR_R(1.0) - cos_a * cos_a));
  const dr_real phi = DR_R(2.0) * pi * u.y;
  const dr_vec3 axis = dr_xyz(e1);
  const dr_vec3 helper = dr_fabs(axis.x) < DR_R(0.9) ? dr_v3(DR_R(1.0), DR_R(0.0), DR_R(0.0))
                                                      : dr_v3(DR_R(0.0), DR_R(1.0), DR_R(0.0));
  dr_vec3 t = dr_cross(axis, helper);
  const dr_real t2 = dr_dot3(t, t);
  if (t2 > DR_R(0.0)) t = dr_div(t, dr_sqrt(t2)); /* Eigen's normalized() */
  const dr_vec3 bt = dr_cross(axis, t);
  const dr_real cp = dr_cos(phi), sp = dr_sin(phi);
  const dr_vec3 ring = dr_v3(cp * t.x + sp * bt.x, cp * t.y + sp * bt.y, cp * t.z + sp * bt.z);
  const dr_vec3 dir = dr_add(dr_scale(cos_a, axis), dr_scale(sin_a, ring));
  const dr_vec3 v = dr_scale(e1.w, dir);
  state[slot] = dr_make_real4(e0.x, e0.y, e0.z, DR_R(1.0) / e0.w);
  state[n + slot] = dr_with_w(v, DR_R(1.0));
  radius[slot] = e2.y;
  ids[slot] = id;
}

DR_INLINE void dr_kill_one(DR_GLOBAL dr_real4* state, DR_GLOBAL dr_long* ids, dr_long n, dr_long slot) {
  state[n + slot] = dr_make_real4(DR_R(0.0), DR_R(0.0), DR_R(0.0), DR_R(0.0));
  ids[slot] = -1;
}

/* Instability code of slot i: 2i + 1 non-finite, 2i too far from center, else "none"
 * (DR_CODE_NONE). The minimum code over all slots names the first offending slot, so the
 * scan is an order-independent integer minimum. The distance is taken in the
 * accumulator precision (double where the device has it), as the oracle does. */
#define DR_CODE_NONE ((dr_long)0x7FFFFFFFFFFFFFFF)
DR_INLINE dr_long dr_unstable_code(DR_GLOBAL const dr_real4* state, dr_long n, dr_long i, dr_acc cx, dr_acc cy,
                                   dr_acc cz, dr_acc limit) {
  const dr_real4 x = state[i], v = state[n + i];
  if (v.w == DR_R(0.0)) return DR_CODE_NONE;
  if (!(dr_isfinite(x.x) && dr_isfinite(x.y) && dr_isfinite(x.z) && dr_isfinite(v.x) && dr_isfinite(v.y) &&
        dr_isfinite(v.z)))
    return 2 * i + 1;
  const dr_acc dx = (dr_acc)x.x - cx, dy = (dr_acc)x.y - cy, dz = (dr_acc)x.z - cz;
  if (dx * dx + dy * dy + dz * dz > limit * limit) return 2 * i;
  return DR_CODE_NONE;
}

/* Symplectic step on a free slot: v += h_kick a (a: velocities part of a derivative),
 * then x += h_drift v (the new v). */
DR_INLINE void dr_kick_drift_slot(DR_GLOBAL dr_real4* state, DR_GLOBAL const dr_real4* deriv, dr_long n, dr_long i,
                                  dr_real h_kick, dr_real h_drift) {
  dr_real4 x = state[i], v = state[n + i];
  if (x.w == DR_R(0.0) || v.w == DR_R(0.0)) return;
  v = dr_add_scaled4(v, h_kick, dr_xyz(deriv[n + i]));
  x = dr_add_scaled4(x, h_drift, dr_xyz(v));
  state[i] = x;
  state[n + i] = v;
}

/* Implicit Euler: v += dv; x += h v (the new v), for free slots. */
DR_INLINE void dr_implicit_update_slot(DR_GLOBAL dr_real4* state, DR_GLOBAL const dr_real4* dv, dr_long n, dr_long i,
                                       dr_real h) {
  dr_real4 x = state[i], v = state[n + i];
  if (x.w == DR_R(0.0) || v.w == DR_R(0.0)) return;
  const dr_real4 d = dv[i];
  v.x += d.x;
  v.y += d.y;
  v.z += d.z;
  x = dr_add_scaled4(x, h, dr_xyz(v));
  state[i] = x;
  state[n + i] = v;
}

#endif
