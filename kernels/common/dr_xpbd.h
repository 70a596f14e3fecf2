/* XPBD (Macklin, Mueller & Chentanais 2016) on the spring links: one distance constraint
 * C = |xi - xj| - L0 per spring, compliance alpha = 1/k, the paper's damping (beta = c).
 * Same formulas, in the same order, as cpu_reference/xpbd_constraints.hpp:
 *   predict:  v += h (g - drag v), x += h v                       (live unpinned slots)
 *   sweep:    per link of slot i, with n = (xi - xj)/l, w = inverse masses (0: fixed),
 *             at = 1/(k h^2), gamma = c/(k h), u = (xi - xi0) - (xj - xj0):
 *             dl = (-C - at lambda - gamma n.u) / ((1 + gamma)(wi + wj) m + at),
 *             m = max(links of i, links of j); lambda += dl; xi += wi dl n
 *   velocity: v = (x - x0) / h
 * The sweep is Jacobi: every slot reads the positions as they were at the sweep's start
 * and gathers over its own links (no atomics, the result independent of thread order,
 * the same on every backend). Both ends of a spring compute the same dl from the same
 * values, so the lambda kept per link end is the spring's. Jacobi converges more slowly
 * than the paper's Gauss-Seidel. m bounds the row sums of the constraints' coupling
 * (Gershgorin), so the Jacobi iteration cannot overshoot; it scales only the mass term,
 * so where compliance dominates (soft springs, small h) a sweep still takes the whole
 * correction. Links of stiffness 0 are no constraint. */
#ifndef DR_XPBD_H
#define DR_XPBD_H

DR_INLINE void dr_xpbd_predict_slot(DR_GLOBAL const dr_real4* u0, DR_GLOBAL dr_real4* u1, dr_long n, dr_long i,
                                    dr_real h, dr_vec3 g, dr_real drag) {
  dr_real4 x = u0[i], v = u0[n + i];
  if (dr_slot_free(u0, n, i)) {
    const dr_vec3 v1 = dr_add(dr_xyz(v), dr_scale(h, dr_sub(g, dr_scale(drag, dr_xyz(v)))));
    v = dr_with_w(v1, v.w);
    x = dr_with_w(dr_add(dr_xyz(x), dr_scale(h, v1)), x.w);
  }
  u1[i] = x;
  u1[n + i] = v;
}

DR_INLINE dr_real dr_xpbd_inverse_mass(DR_GLOBAL const dr_real4* s, dr_long n, dr_long j) {
  return dr_slot_free(s, n, j) ? s[j].w : DR_R(0.0);
}

DR_INLINE void dr_xpbd_sweep_slot(DR_GLOBAL const dr_real4* prev, DR_GLOBAL const dr_real4* from,
                                  DR_GLOBAL dr_real4* to, DR_GLOBAL dr_real4* lambda, dr_long n, dr_long i, dr_real h,
                                  int first, DR_GLOBAL const dr_long* link_offsets,
                                  DR_GLOBAL const dr_int* link_other, DR_GLOBAL const dr_real4* link_param) {
  const dr_real4 xi4 = from[i];
  to[n + i] = from[n + i];
  const dr_real wi = dr_xpbd_inverse_mass(from, n, i);
  if (wi == DR_R(0.0)) {
    to[i] = xi4;
    return;
  }
  const dr_vec3 xi = dr_xyz(xi4), di = dr_sub(xi, dr_xyz(prev[i]));
  const dr_long deg_i = link_offsets[i + 1] - link_offsets[i];
  dr_vec3 dx = dr_v3_zero();
  for (dr_long k = link_offsets[i]; k < link_offsets[i + 1]; ++k) {
    const dr_real4 p = DR_LINK_PARAM(link_other, link_param, k);
    const dr_real lam = first ? DR_R(0.0) : lambda[k].x;
    const dr_long j = DR_LINK_OTHER(link_other, k);
    const dr_vec3 xj = dr_xyz(from[j]);
    dr_vec3 nrm;
    dr_real l;
    if (!(p.y > DR_R(0.0)) || !dr_spring_direction(xi, xj, &nrm, &l)) {
      lambda[k] = dr_make_real4(lam, DR_R(0.0), DR_R(0.0), DR_R(0.0));
      continue;
    }
    const dr_real wj = dr_xpbd_inverse_mass(from, n, j);
    const dr_long deg_j = link_offsets[j + 1] - link_offsets[j];
    const dr_real most = (dr_real)(deg_i > deg_j ? deg_i : deg_j);
    const dr_real at = DR_R(1.0) / (p.y * (h * h));
    const dr_real gamma = p.z / (p.y * h);
    const dr_vec3 u = dr_sub(di, dr_sub(xj, dr_xyz(prev[j])));
    const dr_real num = -(l - p.x) - at * lam - gamma * dr_dot3(nrm, u);
    const dr_real dl = num / ((DR_R(1.0) + gamma) * (wi + wj) * most + at);
    lambda[k] = dr_make_real4(lam + dl, DR_R(0.0), DR_R(0.0), DR_R(0.0));
    dx = dr_add(dx, dr_scale(wi * dl, nrm));
  }
  to[i] = dr_with_w(dr_add(xi, dx), xi4.w);
}

DR_INLINE void dr_xpbd_velocity_slot(DR_GLOBAL const dr_real4* prev, DR_GLOBAL dr_real4* state, dr_long n,
                                     dr_long i, dr_real h) {
  if (!dr_slot_free(state, n, i)) return;
  const dr_vec3 v = dr_scale(DR_R(1.0) / h, dr_sub(dr_xyz(state[i]), dr_xyz(prev[i])));
  state[n + i] = dr_with_w(v, state[n + i].w);
}

#endif
