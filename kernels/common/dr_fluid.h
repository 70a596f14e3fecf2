/* SPH fluids on the device (Backend::solve_fluid in host/src/backends/backend.hpp,
 * docs/fluids.md): PBF (Macklin & Mueller 2013), WCSPH (Tait, Becker & Teschner 2007) and
 * DFSPH (Bender & Koschier 2015, 2017) over the fluid slots [b, b + m), written from that
 * contract, not from the cpu code.
 * Indices i, j below are fluid indices (slot b + i).
 *
 * Neighbours: the fluid's own hashed grid of cell size h (dr_grid_keys / the key sort /
 * dr_grid_cells of dr_contacts.h over the fluid range) gives, once a step, a row per
 * particle of its neighbours (|p_i - p_j| < h, j != i) in ascending j, column-major
 * (entry t of row i at nbr[t * m + i], so neighbouring items read neighbouring words on
 * a GPU), at most `cap` of them; count[i] holds the true number, so the host sees an
 * overflow and rebuilds with longer rows. Every pass then sums over the row in ascending
 * j: the order the cpu reference sums in, so float64 agrees with it to rounding.
 *
 * Plane walls lend density as layers of boundary particles (Akinci et al. 2012) summed
 * over the plane in closed form: a layer at distance z adds s A(z), A(z) = 2 pi
 * int_z^h W(r) r dr, which for both polynomial kernels is a polynomial in q = z/h
 * (below). Only the nearest plane (the largest share) counts. */
#ifndef DR_FLUID_H
#define DR_FLUID_H

#define DR_PI 3.14159265358979323846
/* The relaxation eps of lambda = -C / (sum |grad C|^2 + eps), as a fraction of 1/h^2
 * (|grad C| is of order 1/h): it only keeps a particle with vanishing gradients finite. */
#define DR_FLUID_RELAXATION 1e-3

/* The kernel of support h: cubic spline (wendland 0) or Wendland C2 (wendland 1), its
 * prefactors computed in the state's precision, and the fluid's rest spacing s. */
typedef struct {
  int wendland;
  dr_real h, s, w_scale, grad_scale;
} dr_sph;

DR_INLINE dr_sph dr_make_sph(int wendland, dr_real h, dr_real s) {
  dr_sph k;
  const dr_real h3 = h * h * h;
  k.wendland = wendland;
  k.h = h;
  k.s = s;
  if (wendland) {
    k.w_scale = DR_R(21.0) / ((dr_real)(2.0 * DR_PI) * h3);
    k.grad_scale = DR_R(210.0) / ((dr_real)DR_PI * h3 * h * h); /* dW/dq = -20 q (1-q)^3 . 21/(2 pi h^3) */
  } else {
    k.w_scale = DR_R(8.0) / ((dr_real)DR_PI * h3);
    k.grad_scale = DR_R(48.0) / ((dr_real)DR_PI * h3 * h);
  }
  return k;
}

DR_INLINE dr_real dr_sph_w(dr_sph k, dr_real r) {
  const dr_real q = r / k.h;
  if (!(q < DR_R(1.0))) return DR_R(0.0);
  const dr_real u = DR_R(1.0) - q;
  if (k.wendland) return k.w_scale * u * u * u * u * (DR_R(1.0) + DR_R(4.0) * q);
  if (q <= DR_R(0.5)) return k.w_scale * (DR_R(6.0) * q * q * q - DR_R(6.0) * q * q + DR_R(1.0));
  return k.w_scale * DR_R(2.0) * u * u * u;
}

/* grad_x W(|x|): along x, zero at the origin and from h on. */
DR_INLINE dr_vec3 dr_sph_grad(dr_sph k, dr_vec3 x) {
  const dr_real r = dr_norm3(x);
  const dr_real q = r / k.h;
  if (!(r > DR_R(0.0)) || q >= DR_R(1.0)) return dr_v3_zero();
  const dr_real u = DR_R(1.0) - q;
  if (k.wendland) return dr_scale(-k.grad_scale * u * u * u, x);
  const dr_real dwdq = q <= DR_R(0.5) ? q * (DR_R(3.0) * q - DR_R(2.0)) : -u * u;
  return dr_scale(k.grad_scale * dwdq / r, x);
}

/* A(z) = 2 pi w_scale h^2 int_q^1 f(t) t dt, q = z/h, f the kernel's shape:
 *   cubic, q >= 1/2: int = (1-q)^4 / 2 - 2 (1-q)^5 / 5 (f = 2 (1-t)^3);
 *   cubic, q < 1/2:  that at 1/2 (3/160) plus F(1/2) - F(q), F(t) = 6t^5/5 - 3t^4/2 + t^2/2
 *                    (f = 6t^3 - 6t^2 + 1; F(1/2) = 11/160), so 14/160 - F(q);
 *   Wendland: with u = 1 - q, int = u^5 - 3u^6/2 + 4u^7/7 (f = (1-t)^4 (1+4t)). */
DR_INLINE dr_real dr_sph_plane_area(dr_sph k, dr_real z) {
  dr_real q = z / k.h;
  q = q < DR_R(0.0) ? DR_R(0.0) : q;
  if (q >= DR_R(1.0)) return DR_R(0.0);
  const dr_real u = DR_R(1.0) - q;
  dr_real in;
  if (k.wendland) {
    const dr_real u5 = u * u * u * u * u;
    in = u5 - DR_R(1.5) * u5 * u + (DR_R(4.0) / DR_R(7.0)) * u5 * u * u;
  } else if (q >= DR_R(0.5)) {
    const dr_real u4 = u * u * u * u;
    in = DR_R(0.5) * u4 - DR_R(0.4) * u4 * u;
  } else {
    const dr_real q2 = q * q;
    in = DR_R(14.0) / DR_R(160.0) - (DR_R(1.2) * q2 * q2 * q - DR_R(1.5) * q2 * q2 + DR_R(0.5) * q2);
  }
  return (dr_real)(2.0 * DR_PI) * k.w_scale * k.h * k.h * in;
}

/* What the nearest plane lends particle p: share (of the rest density), slope
 * (-d share / d distance), moment (s sum 2 pi z^2 W(z), the hydrostatic term's) and the
 * plane's normal. planes: 2 entries each (point, normal in xyz). */
typedef struct {
  dr_real share, slope, moment;
  dr_vec3 normal;
} dr_wall;

DR_INLINE dr_wall dr_nearest_wall(dr_sph k, dr_vec3 p, DR_GLOBAL const dr_real4* planes, int n_planes) {
  dr_wall best;
  best.share = best.slope = best.moment = DR_R(0.0);
  best.normal = dr_v3_zero();
  for (int q = 0; q < n_planes; ++q) {
    const dr_real4 o = planes[2 * q], nv = planes[2 * q + 1];
    const dr_real d = (p.x - o.x) * nv.x + (p.y - o.y) * nv.y + (p.z - o.z) * nv.z;
    dr_real share = DR_R(0.0), slope = DR_R(0.0), moment = DR_R(0.0);
    for (dr_real z = (d > DR_R(0.0) ? d : DR_R(0.0)) + DR_R(0.5) * k.s; z < k.h; z += k.s) {
      const dr_real w = dr_sph_w(k, z);
      share += k.s * dr_sph_plane_area(k, z);
      slope += k.s * (dr_real)(2.0 * DR_PI) * z * w;
      moment += k.s * (dr_real)(2.0 * DR_PI) * z * z * w;
    }
    if (share > best.share) {
      best.share = share;
      best.slope = slope;
      best.moment = moment;
      best.normal = dr_xyz(nv);
    }
  }
  return best;
}

/* The walls' depth term (wall_pressure "hydrostatic"): -(moment g_n n + share g_t). */
DR_INLINE dr_vec3 dr_wall_hydrostatic(dr_wall w, dr_vec3 g) {
  const dr_real gn = dr_dot3(g, w.normal);
  const dr_vec3 along = dr_sub(g, dr_scale(gn, w.normal));
  return dr_scale(DR_R(-1.0), dr_add(dr_scale(w.moment * gn, w.normal), dr_scale(w.share, along)));
}

/* Pushes p (a particle of radius r) out of the planes, spheres and axis-aligned boxes
 * (inflated by r) along the surface normal, in that order (Backend::solve_fluid). */
DR_INLINE dr_vec3 dr_fluid_push_out(dr_vec3 p, dr_real r, DR_GLOBAL const dr_real4* planes, int n_planes,
                                    DR_GLOBAL const dr_real4* spheres, int n_spheres, DR_GLOBAL const dr_real4* boxes,
                                    int n_boxes) {
  for (int q = 0; q < n_planes; ++q) {
    const dr_vec3 n = dr_xyz(planes[2 * q + 1]);
    const dr_real depth = dr_dot3(dr_sub(p, dr_xyz(planes[2 * q])), n) - r;
    if (depth < DR_R(0.0)) p = dr_sub(p, dr_scale(depth, n));
  }
  for (int q = 0; q < n_spheres; ++q) {
    const dr_real4 s = spheres[2 * q];
    const dr_vec3 c = dr_xyz(s);
    const dr_real reach = s.w + r;
    const dr_vec3 d = dr_sub(p, c);
    const dr_real dist = dr_norm3(d);
    if (dist >= reach) continue;
    p = dist > DR_R(0.0) ? dr_add(c, dr_scale(reach / dist, d)) : dr_add(c, dr_v3(DR_R(0.0), reach, DR_R(0.0)));
  }
  for (int q = 0; q < n_boxes; ++q) {
    const dr_vec3 c = dr_xyz(boxes[2 * q]), ext = dr_xyz(boxes[2 * q + 1]);
    dr_real least = DR_R(-1.0), off = DR_R(0.0);
    int axis = 0, inside = 1;
    for (int a = 0; a < 3; ++a) {
      const dr_real rel = dr_v3_get(p, a) - dr_v3_get(c, a);
      const dr_real room = dr_v3_get(ext, a) + r - dr_fabs(rel);
      if (room <= DR_R(0.0)) inside = 0;
      if (least < DR_R(0.0) || room < least) {
        least = room;
        axis = a;
        off = rel;
      }
    }
    if (inside) p = dr_v3_set(p, axis, dr_v3_get(p, axis) + (off >= DR_R(0.0) ? least : -least));
  }
  return p;
}

/* ---- neighbours --------------------------------------------------------------------- */

/* Row of fluid particle i from the fluid grid (keys of g over the fluid slots, sorted;
 * index[q]: the fluid particle at sorted position q). Insertion keeps the row ascending. */
DR_INLINE void dr_fluid_neighbours_entry(DR_GLOBAL const dr_real4* state, dr_grid g, DR_GLOBAL const dr_int* cells,
                                         DR_GLOBAL const dr_int* start, DR_GLOBAL const dr_int* end,
                                         DR_GLOBAL const dr_int* index, dr_real h2, dr_long cap, dr_long i,
                                         DR_GLOBAL dr_int* nbr, DR_GLOBAL dr_int* count) {
  const dr_vec3 xi = dr_xyz(state[g.b + i]);
  dr_candidates c;
  dr_candidates_around(g, cells, i, &c);
  dr_long found = 0;
  for (int r = 0; r < c.runs; ++r) {
    dr_long s, e;
    dr_candidate_run(g, &c, r, start, end, g.m, &s, &e);
    for (dr_long q = s; q < e; ++q) {
      const dr_int j = index[q];
      if (j == (dr_int)i) continue;
      const dr_vec3 d = dr_sub(dr_xyz(state[g.b + j]), xi);
      if (!(dr_dot3(d, d) < h2)) continue;
      if (found < cap) {
        dr_long t = found;
        while (t > 0 && nbr[(t - 1) * g.m + i] > j) {
          nbr[t * g.m + i] = nbr[(t - 1) * g.m + i];
          --t;
        }
        nbr[t * g.m + i] = j;
      }
      ++found;
    }
  }
  count[i] = (dr_int)found;
}

DR_INLINE dr_long dr_fluid_row_length(DR_GLOBAL const dr_int* count, dr_long cap, dr_long i) {
  const dr_long c = count[i];
  return c < cap ? c : cap;
}

/* ---- the passes ---------------------------------------------------------------------- */

/* The step's working positions and velocities: the predicted ones; with hydro (PBF and
 * DFSPH with wall_pressure "hydrostatic") the walls' depth term a moves the position by
 * dt^2 a and the velocity by dt a (the velocity only matters to DFSPH; pinned stay). */
DR_INLINE void dr_fluid_begin_entry(DR_GLOBAL const dr_real4* state, dr_long n, dr_long b, dr_long i, dr_sph k,
                                    int hydro, dr_real dt, dr_real dt2, dr_vec3 g, DR_GLOBAL const dr_real4* planes,
                                    int n_planes, DR_GLOBAL dr_real4* pos, DR_GLOBAL dr_real4* vel) {
  dr_real4 x = state[b + i], v = state[n + b + i];
  if (hydro && x.w != DR_R(0.0)) {
    const dr_vec3 a = dr_wall_hydrostatic(dr_nearest_wall(k, dr_xyz(x), planes, n_planes), g);
    v = dr_add_scaled4(v, dt, a);
    x = dr_add_scaled4(x, dt2, a);
  }
  pos[i] = x;
  vel[i] = v;
}

/* rho_i = m sum_j W_ij (self included) + rho0 share, err_i = max(rho_i/rho0 - 1, 0), and
 * per mode: 1 (PBF) lambda_i = -err_i / D_i; 2 (WCSPH) aux_i = P_i / rho_i^2 with Tait's
 * P_i = max(stiff ((rho_i/rho0)^7 - 1), 0); 3 (DFSPH) aux_i = D_i; 0 nothing.
 * D_i = sum_k |grad_k C_i|^2 + eps, the wall's share in grad_i C_i. */
DR_INLINE void dr_fluid_density_entry(dr_long m, DR_GLOBAL const dr_real4* pos, DR_GLOBAL const dr_int* nbr,
                                      DR_GLOBAL const dr_int* count, dr_long cap, dr_long i, dr_sph k, dr_real mass,
                                      dr_real rho0, dr_real stiff, int mode,
                                      DR_GLOBAL const dr_real4* planes, int n_planes, DR_GLOBAL dr_real* rho,
                                      DR_GLOBAL dr_real* err, DR_GLOBAL dr_real* aux) {
  const dr_vec3 pi = dr_xyz(pos[i]);
  const dr_long len = dr_fluid_row_length(count, cap, i);
  const dr_real m_over_rho0 = mass / rho0, eps = (dr_real)DR_FLUID_RELAXATION / (k.h * k.h);
  dr_real sum = dr_sph_w(k, DR_R(0.0)), grad_sq = DR_R(0.0);
  dr_vec3 grad_i = dr_v3_zero();
  for (dr_long t = 0; t < len; ++t) {
    const dr_vec3 x = dr_sub(pi, dr_xyz(pos[nbr[t * m + i]]));
    sum += dr_sph_w(k, dr_norm3(x));
    if (mode == 1 || mode == 3) {
      const dr_vec3 gk = dr_scale(m_over_rho0, dr_sph_grad(k, x));
      grad_i = dr_add(grad_i, gk);
      grad_sq += dr_dot3(gk, gk);
    }
  }
  const dr_wall w = dr_nearest_wall(k, pi, planes, n_planes);
  const dr_real density = mass * sum + rho0 * w.share;
  const dr_real e = dr_max_r(DR_R(0.0), density / rho0 - DR_R(1.0));
  rho[i] = density;
  err[i] = e;
  if (mode == 1 || mode == 3) {
    grad_i = dr_sub(grad_i, dr_scale(w.slope, w.normal)); /* the wall's share (the wall does not move) */
    const dr_real diag = grad_sq + dr_dot3(grad_i, grad_i) + eps;
    aux[i] = mode == 3 ? diag : (e == DR_R(0.0) ? DR_R(0.0) : -e / diag);
  } else if (mode == 2) {
    const dr_real ratio = density / rho0, r2 = ratio * ratio;
    const dr_real p = dr_max_r(DR_R(0.0), stiff * (r2 * r2 * r2 * ratio - DR_R(1.0)));
    aux[i] = p / (density * density);
  }
}

/* sum_j (a_i + a_j) grad W_ij over i's row. */
DR_INLINE dr_vec3 dr_fluid_pair_sum(dr_long m, DR_GLOBAL const dr_real4* pos, DR_GLOBAL const dr_int* nbr,
                                    DR_GLOBAL const dr_int* count, dr_long cap, dr_long i, dr_sph k,
                                    DR_GLOBAL const dr_real* a) {
  const dr_vec3 pi = dr_xyz(pos[i]);
  const dr_long len = dr_fluid_row_length(count, cap, i);
  const dr_real ai = a[i];
  dr_vec3 d = dr_v3_zero();
  for (dr_long t = 0; t < len; ++t) {
    const dr_int j = nbr[t * m + i];
    d = dr_add(d, dr_scale(ai + a[j], dr_sph_grad(k, dr_sub(pi, dr_xyz(pos[j])))));
  }
  return d;
}

/* The move of one iteration (PBF) or of the pressure pass (WCSPH), then the colliders'
 * push; out is the next positions (Jacobi: every particle reads pos as it was). */
DR_INLINE void dr_fluid_move_entry(DR_GLOBAL const dr_real* radius, dr_long b, dr_long m,
                                   DR_GLOBAL const dr_real4* pos, DR_GLOBAL const dr_int* nbr,
                                   DR_GLOBAL const dr_int* count, dr_long cap, dr_long i, dr_sph k, dr_real mass,
                                   dr_real rho0, int wcsph, dr_real dt2, int hydro, dr_vec3 g,
                                   DR_GLOBAL const dr_real* aux, DR_GLOBAL const dr_real4* planes, int n_planes,
                                   DR_GLOBAL const dr_real4* spheres, int n_spheres,
                                   DR_GLOBAL const dr_real4* boxes, int n_boxes, DR_GLOBAL dr_real4* out) {
  const dr_real4 x = pos[i];
  if (x.w == DR_R(0.0)) { /* pinned */
    out[i] = x;
    return;
  }
  const dr_vec3 pi = dr_xyz(x);
  const dr_vec3 sum = dr_fluid_pair_sum(m, pos, nbr, count, cap, i, k, aux);
  const dr_wall w = dr_nearest_wall(k, pi, planes, n_planes);
  dr_vec3 move;
  if (wcsph) {
    /* a = -m sum (P_i/rho_i^2 + P_j/rho_j^2) grad W + the wall's mirrored pressure */
    dr_vec3 a = dr_scale(mass, dr_scale(DR_R(-1.0), sum));
    a = dr_add(a, dr_scale(DR_R(2.0) * aux[i] * rho0 * w.slope, w.normal));
    if (hydro) a = dr_add(a, dr_wall_hydrostatic(w, g));
    move = dr_scale(dt2, a);
  } else {
    /* (m/rho0) sum (lambda_i + lambda_j) grad W - lambda_i slope n */
    move = dr_sub(dr_scale(mass / rho0, sum), dr_scale(aux[i] * w.slope, w.normal));
  }
  const dr_vec3 p = dr_fluid_push_out(dr_add(pi, move), radius[b + i], planes, n_planes, spheres, n_spheres, boxes,
                                      n_boxes);
  out[i] = dr_with_w(p, x.w);
}

/* The velocities the step's motion implies: v_i + (p_i - x_i) / dt (x: the state's
 * positions, the step's start). */
DR_INLINE void dr_fluid_velocity_entry(DR_GLOBAL const dr_real4* state, dr_long n, dr_long b, dr_long i,
                                       DR_GLOBAL const dr_real4* pos, dr_real inv_dt, DR_GLOBAL dr_real4* vel) {
  const dr_real4 v = state[n + b + i];
  vel[i] = dr_with_w(dr_add(dr_xyz(v), dr_scale(inv_dt, dr_sub(dr_xyz(pos[i]), dr_xyz(state[b + i])))), v.w);
}

/* XSPH over the velocities as they are (Jacobi), v_i + c_i sum_j (m/rho_j) W_ij (v_j - v_i),
 * written back into the state with the positions (pinned slots never move). */
DR_INLINE void dr_fluid_xsph_entry(DR_GLOBAL dr_real4* state, dr_long n, dr_long b, dr_long m, dr_long i,
                                   DR_GLOBAL const dr_real4* pos, DR_GLOBAL const dr_real4* vel,
                                   DR_GLOBAL const dr_real* rho, DR_GLOBAL const dr_real* viscosity,
                                   DR_GLOBAL const dr_int* nbr, DR_GLOBAL const dr_int* count, dr_long cap, dr_sph k,
                                   dr_real mass) {
  if (state[b + i].w == DR_R(0.0)) return;
  const dr_vec3 pi = dr_xyz(pos[i]), vi = dr_xyz(vel[i]);
  const dr_long len = dr_fluid_row_length(count, cap, i);
  dr_vec3 blend = dr_v3_zero();
  for (dr_long t = 0; t < len; ++t) {
    const dr_int j = nbr[t * m + i];
    const dr_real wgt = (mass / rho[j]) * dr_sph_w(k, dr_norm3(dr_sub(pi, dr_xyz(pos[j]))));
    blend = dr_add(blend, dr_scale(wgt, dr_sub(dr_xyz(vel[j]), vi)));
  }
  state[b + i] = dr_with_w(pi, state[b + i].w);
  state[n + b + i] = dr_with_w(dr_add(vi, dr_scale(viscosity[i], blend)), vel[i].w);
}

/* ---- DFSPH (Bender & Koschier 2015, 2017): both solves on velocities ------------------ */

/* (1/rho0) Drho_i/Dt for the velocities u: (m/rho0) sum_j (u_i - u_j).grad W_ij minus the
 * wall's slope n.u_i; the error of solve `divergence` 0 (constant density, on dv):
 * max(rho_i/rho0 - 1 + dt rate, 0); 1 (divergence-free, on v): max(rate, 0) where
 * err_i > 0, else 0. */
DR_INLINE void dr_fluid_rate_error_entry(dr_long m, DR_GLOBAL const dr_real4* pos, DR_GLOBAL const dr_real4* u,
                                         DR_GLOBAL const dr_int* nbr, DR_GLOBAL const dr_int* count, dr_long cap,
                                         dr_long i, dr_sph k, dr_real mass, dr_real rho0, dr_real dt, int divergence,
                                         DR_GLOBAL const dr_real4* planes, int n_planes, DR_GLOBAL const dr_real* rho,
                                         DR_GLOBAL const dr_real* err, DR_GLOBAL dr_real* out) {
  if (divergence && !(err[i] > DR_R(0.0))) {
    out[i] = DR_R(0.0);
    return;
  }
  const dr_vec3 pi = dr_xyz(pos[i]), ui = dr_xyz(u[i]);
  const dr_long len = dr_fluid_row_length(count, cap, i);
  dr_real sum = DR_R(0.0);
  for (dr_long t = 0; t < len; ++t) {
    const dr_int j = nbr[t * m + i];
    sum += dr_dot3(dr_sub(ui, dr_xyz(u[j])), dr_sph_grad(k, dr_sub(pi, dr_xyz(pos[j]))));
  }
  const dr_wall w = dr_nearest_wall(k, pi, planes, n_planes);
  const dr_real rate = (mass / rho0) * sum - w.slope * dr_dot3(w.normal, ui);
  out[i] = divergence ? dr_max_r(DR_R(0.0), rate) : dr_max_r(DR_R(0.0), rho[i] / rho0 - DR_R(1.0) + dt * rate);
}

/* lambda_i = -error_i / (scale D_i) (scale dt: constant density; 1: divergence), summed
 * into total_i. */
DR_INLINE void dr_fluid_multiplier_entry(dr_long i, DR_GLOBAL const dr_real* error, DR_GLOBAL const dr_real* diag,
                                         dr_real scale, DR_GLOBAL dr_real* lambda, DR_GLOBAL dr_real* total) {
  const dr_real l = -error[i] / (scale * diag[i]);
  lambda[i] = l;
  total[i] += l;
}

/* u_i += (m/rho0) sum_j (lambda_i + lambda_j) grad W_ij - lambda_i slope n (unpinned; the
 * shift reads no u, so in place). */
DR_INLINE void dr_fluid_shift_entry(dr_long m, DR_GLOBAL const dr_real4* pos, DR_GLOBAL const dr_int* nbr,
                                    DR_GLOBAL const dr_int* count, dr_long cap, dr_long i, dr_sph k, dr_real mass,
                                    dr_real rho0, DR_GLOBAL const dr_real* lambda, DR_GLOBAL const dr_real4* planes,
                                    int n_planes, DR_GLOBAL dr_real4* u) {
  if (pos[i].w == DR_R(0.0)) return;
  const dr_vec3 sum = dr_fluid_pair_sum(m, pos, nbr, count, cap, i, k, lambda);
  const dr_wall w = dr_nearest_wall(k, dr_xyz(pos[i]), planes, n_planes);
  const dr_vec3 shift = dr_sub(dr_scale(mass / rho0, sum), dr_scale(lambda[i] * w.slope, w.normal));
  u[i] = dr_with_w(dr_add(dr_xyz(u[i]), shift), u[i].w);
}

/* After the constant-density solve: p += dt dv, pushed out of the colliders, and
 * v += dv + (pushed - moved) / dt (a wall takes the motion into it); dv back to 0. */
DR_INLINE void dr_fluid_dfsph_move_entry(DR_GLOBAL const dr_real* radius, dr_long b, dr_long i, dr_real dt,
                                         DR_GLOBAL dr_real4* pos, DR_GLOBAL dr_real4* vel, DR_GLOBAL dr_real4* dv,
                                         DR_GLOBAL const dr_real4* planes, int n_planes,
                                         DR_GLOBAL const dr_real4* spheres, int n_spheres,
                                         DR_GLOBAL const dr_real4* boxes, int n_boxes) {
  const dr_real4 x = pos[i];
  const dr_vec3 d = dr_xyz(dv[i]);
  dv[i] = dr_with_w(dr_v3_zero(), dv[i].w);
  if (x.w == DR_R(0.0)) return;
  const dr_vec3 moved = dr_add(dr_xyz(x), dr_scale(dt, d));
  const dr_vec3 pushed = dr_fluid_push_out(moved, radius[b + i], planes, n_planes, spheres, n_spheres, boxes, n_boxes);
  vel[i] = dr_with_w(dr_add(dr_xyz(vel[i]), dr_add(d, dr_div(dr_sub(pushed, moved), dt))), vel[i].w);
  pos[i] = dr_with_w(pushed, x.w);
}

/* The errors' sum and largest value, and the longest row asked for (overflow when above
 * cap), into partial[g], partial[groups + g], partial[2 groups + g]. buf: 3 DR_REDUCE_WG. */
DR_INLINE void dr_fluid_error_group(DR_GLOBAL const dr_real* err, DR_GLOBAL const dr_int* count, dr_long m, dr_long g,
                                    dr_long groups, int t, DR_LOCAL dr_acc* buf, DR_GLOBAL dr_acc* partial) {
  dr_acc s = (dr_acc)0, worst = (dr_acc)0, longest = (dr_acc)0;
  for (dr_long i = g * DR_REDUCE_WG + t; i < m; i += groups * DR_REDUCE_WG) {
    const dr_acc e = (dr_acc)err[i];
    s += e;
    worst = dr_max_nan_inf(worst, e);
    const dr_acc c = (dr_acc)count[i];
    longest = longest < c ? c : longest;
  }
  s = dr_group_sum(buf, t, s);
  worst = dr_group_max(buf + DR_REDUCE_WG, t, worst);
  longest = dr_group_max(buf + 2 * DR_REDUCE_WG, t, longest);
  if (t == 0) {
    partial[g] = s;
    partial[groups + g] = worst;
    partial[2 * groups + g] = longest;
  }
}

#endif
