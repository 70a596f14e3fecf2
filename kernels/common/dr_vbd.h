/* Vertex block descent (Chen, Liu, Yang & Yuksel, "Vertex Block Descent", SIGGRAPH 2024)
 * on the spring links. A step minimises the incremental potential of implicit Euler,
 *   E(x) = sum_i m_i/(2h^2) |x_i - y_i|^2 + sum_springs k/2 (|x_i - x_j| - L0)^2,
 * y the inertial prediction (dr_xpbd_predict_slot: gravity and drag), by Gauss-Seidel over
 * the vertices: each takes one Newton step of its own 3x3 block with the others held.
 * Same formulas, in the same order, as cpu_reference/vbd_solve.hpp. With n = (xi - xj)/l:
 *   g = m/h^2 (xi - yi) + sum [ k (l - L0) n + (c/h) (n.du) n ],  du = (xi - xi0) - (xj - xj0)
 *   H = m/h^2 I + sum [ k (n n^T + max(0, 1 - L0/l)(I - n n^T)) + (c/h) n n^T ]
 *   xi += a d,  d = -H^-1 g,  a the first of 1, 1/2, ... (8 tries) not raising E_i.
 * The clamp keeps H positive definite (a compressed spring's lateral term is dropped); the
 * damping is the implicit spring damping as a quadratic about the start of the update
 * (direction n0 from the position the vertex had then), so g and H are its exact
 * derivatives there and the line search checks the same function. The line search makes
 * every vertex update lower E (or keep the vertex where it was), so an iteration can not
 * raise the step's energy. Slots of one colour share no spring, so each launch of a colour
 * updates them in parallel with no race; pinned and dead slots do not move. */
#ifndef DR_VBD_H
#define DR_VBD_H

/* E restricted to slot i at position x (its neighbours held), damping directions from x_at. */
DR_INLINE dr_real dr_vbd_local_energy(dr_vec3 x, dr_vec3 x_at, dr_vec3 yi, dr_vec3 x0i, dr_real mh2, dr_real h,
                                      DR_GLOBAL const dr_real4* start, DR_GLOBAL const dr_real4* state, dr_long lo,
                                      dr_long hi, DR_GLOBAL const dr_int* link_other,
                                      DR_GLOBAL const dr_real4* link_param) {
  const dr_vec3 dy = dr_sub(x, yi);
  dr_real e = DR_R(0.5) * mh2 * dr_dot3(dy, dy);
  for (dr_long k = lo; k < hi; ++k) {
    const dr_real4 p = DR_LINK_PARAM(link_other, link_param, k);
    const dr_long j = DR_LINK_OTHER(link_other, k);
    const dr_vec3 xj = dr_xyz(state[j]);
    const dr_real s = dr_norm3(dr_sub(x, xj)) - p.x;
    e += DR_R(0.5) * p.y * (s * s);
    dr_vec3 n0;
    dr_real l0;
    if (p.z > DR_R(0.0) && dr_spring_direction(x_at, xj, &n0, &l0)) {
      const dr_vec3 du = dr_sub(dr_sub(x, x0i), dr_sub(xj, dr_xyz(start[j])));
      const dr_real r = dr_dot3(n0, du);
      e += DR_R(0.5) * (p.z / h) * (r * r);
    }
  }
  return e;
}

DR_INLINE void dr_vbd_vertex_slot(DR_GLOBAL const dr_real4* start, DR_GLOBAL const dr_real4* target,
                                  DR_GLOBAL dr_real4* state, dr_long n, dr_long i, dr_real h,
                                  DR_GLOBAL const dr_long* link_offsets, DR_GLOBAL const dr_int* link_other,
                                  DR_GLOBAL const dr_real4* link_param) {
  if (!dr_slot_free(state, n, i)) return;
  const dr_real4 xi4 = state[i];
  const dr_vec3 xi = dr_xyz(xi4), yi = dr_xyz(target[i]), x0i = dr_xyz(start[i]);
  const dr_real mh2 = DR_R(1.0) / (xi4.w * (h * h));
  const dr_long lo = link_offsets[i], hi = link_offsets[i + 1];
  dr_vec3 g = dr_scale(mh2, dr_sub(xi, yi));
  dr_mat3 H = dr_mat3_zero();
  H.r0.x = mh2;
  H.r1.y = mh2;
  H.r2.z = mh2;
  for (dr_long k = lo; k < hi; ++k) {
    const dr_real4 p = DR_LINK_PARAM(link_other, link_param, k);
    const dr_long j = DR_LINK_OTHER(link_other, k);
    const dr_vec3 xj = dr_xyz(state[j]);
    dr_vec3 nrm;
    dr_real l;
    if (!dr_spring_direction(xi, xj, &nrm, &l)) continue;
    const dr_vec3 du = dr_sub(dr_sub(xi, x0i), dr_sub(xj, dr_xyz(start[j])));
    const dr_real c = p.z / h;
    g = dr_add(g, dr_scale(p.y * (l - p.x) + c * dr_dot3(nrm, du), nrm));
    H = dr_mat3_add(H, dr_spring_stiffness_block(xi, xj, p));
    const dr_vec3 cn = dr_scale(c, nrm);
    H.r0 = dr_add(H.r0, dr_scale(nrm.x, cn));
    H.r1 = dr_add(H.r1, dr_scale(nrm.y, cn));
    H.r2 = dr_add(H.r2, dr_scale(nrm.z, cn));
  }
  const dr_vec3 d = dr_scale(DR_R(-1.0), dr_mat3_solve(H, g));
  const dr_real e0 =
      dr_vbd_local_energy(xi, xi, yi, x0i, mh2, h, start, state, lo, hi, link_other, link_param);
  dr_real a = DR_R(1.0);
  for (int t = 0; t < 8; ++t) {
    const dr_vec3 x = dr_add(xi, dr_scale(a, d));
    if (dr_vbd_local_energy(x, xi, yi, x0i, mh2, h, start, state, lo, hi, link_other, link_param) <= e0) {
      state[i] = dr_with_w(x, xi4.w);
      return;
    }
    a *= DR_R(0.5);
  }
}

#endif
