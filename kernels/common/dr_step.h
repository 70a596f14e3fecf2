/* Whole-step passes over one slot: what the composition of the single-stage kernels does
 * (derivative, kick_drift, collide), in registers, with the same arithmetic in the same
 * order, so the same bits, without the intermediate arrays written and read back. */
#ifndef DR_STEP_H
#define DR_STEP_H

/* Symplectic Euler for slot i in one pass, from `state` into `out` (distinct arrays: the
 * neighbours are read from `state`): v += h a, then x += h v (the new v); fixed slots are
 * copied. With colliders (n_planes + n_spheres + n_boxes > 0) the stepped particle is then
 * resolved against them over the step, as dr_collide_slot does with `state` as the
 * before-state. = dr_derivative_slot, dr_kick_drift_slot, then dr_collide_slot. */
DR_INLINE void dr_symplectic_euler_slot(DR_GLOBAL const dr_real4* state, DR_GLOBAL dr_real4* out, dr_long n,
                                        dr_long i, dr_real h, dr_vec3 g, dr_real drag,
                                        DR_GLOBAL const dr_long* link_offsets, DR_GLOBAL const dr_int* link_other,
                                        DR_GLOBAL const dr_real4* link_param, int has_triangles,
                                        DR_GLOBAL const dr_long* tri_offsets, DR_GLOBAL const dr_int* vertex_tris,
                                        DR_GLOBAL const dr_int* tri_v, DR_GLOBAL const dr_real4* tri_param, int dem,
                                        dr_grid grid, DR_GLOBAL const dr_real* radius,
                                        DR_GLOBAL const dr_int* cells, DR_GLOBAL const dr_int* start,
                                        DR_GLOBAL const dr_int* end, DR_GLOBAL const dr_int* nbr, dr_long nbr_cap, dr_real4 contact_param,
                                        DR_GLOBAL const dr_real4* planes, int n_planes,
                                        DR_GLOBAL const dr_real4* spheres, int n_spheres,
                                        DR_GLOBAL const dr_real4* boxes, int n_boxes) {
  const dr_real4 x0 = state[i], v0 = state[n + i];
  dr_real4 x = x0, v = v0;
  dr_vec3 a;
  if (dr_acceleration_slot(state, n, i, g, drag, link_offsets, link_other, link_param, has_triangles, tri_offsets,
                           vertex_tris, tri_v, tri_param, dem, grid, radius, cells, start, end, nbr, nbr_cap, contact_param, &a)) {
    v = dr_add_scaled4(v, h, a);
    x = dr_add_scaled4(x, h, dr_xyz(v));
    if (n_planes + n_spheres + n_boxes > 0) {
      dr_vec3 x1 = dr_xyz(x), v1 = dr_xyz(v);
      dr_resolve_colliders(dr_xyz(x0), dr_xyz(v0), &x1, &v1, radius[i], h, planes, n_planes, spheres, n_spheres,
                           boxes, n_boxes);
      x = dr_with_w(x1, x.w);
      v = dr_with_w(v1, v.w);
    }
  }
  out[i] = x;
  out[n + i] = v;
}

#endif
