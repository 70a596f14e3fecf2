/* Particle-collider response by backtracking to the time of impact, as
 * cpu_reference/collide.cpp: the straight segment of the step is intersected with every
 * collider, the velocity at the earliest impact is reflected (normal part scaled by
 * -restitution, tangential part shortened by Coulomb friction), and the rest of the step
 * is replayed from the impact point with the step's mean acceleration; up to
 * DR_MAX_IMPACTS impacts per step, then a final projection out of every collider.
 *
 * Storage: a plane is two dr_real4, (point, restitution) and (unit normal, friction); a
 * sphere is (center, radius) and (restitution, friction, -, -); an axis-aligned box
 * (feature "boxes") is (center, restitution) and (half extents, friction). */
#ifndef DR_COLLIDERS_H
#define DR_COLLIDERS_H

#define DR_MAX_IMPACTS 4

typedef struct {
  dr_real s;        /* fraction of the segment; > 1: none */
  dr_vec3 point;    /* centre of the particle at contact (on the inflated surface) */
  dr_vec3 normal;   /* outward unit normal there */
  dr_real restitution, friction;
} dr_impact;

/* No impact yet: every test below only replaces a hit at a smaller s. */
DR_INLINE void dr_impact_clear(dr_impact* h) {
  h->s = DR_R(2.0);
  h->point = dr_v3_zero();
  h->normal = dr_v3_zero();
  h->restitution = DR_R(0.0);
  h->friction = DR_R(0.0);
}

DR_INLINE void dr_plane_impact(dr_real4 p0, dr_real4 p1, dr_vec3 x0, dr_vec3 x1, dr_real r, dr_impact* best) {
  const dr_vec3 p = dr_xyz(p0), n = dr_xyz(p1);
  const dr_real d0 = dr_dot3(dr_sub(x0, p), n) - r;
  const dr_real d1 = dr_dot3(dr_sub(x1, p), n) - r;
  if (d1 >= DR_R(0.0)) return; /* ends outside: a straight segment cannot dip in and out */
  /* started inside (overlap, or rounding after a previous impact): contact at s = 0 */
  const dr_real s = d0 > DR_R(0.0) ? d0 / (d0 - d1) : DR_R(0.0);
  if (s >= best->s) return;
  dr_vec3 at = dr_add_scaled(x0, s, dr_sub(x1, x0));
  at = dr_sub(at, dr_scale(dr_dot3(dr_sub(at, p), n) - r, n)); /* exactly on the surface */
  best->s = s;
  best->point = at;
  best->normal = n;
  best->restitution = p0.w;
  best->friction = p1.w;
}

DR_INLINE void dr_sphere_impact(dr_real4 s0, dr_real4 s1, dr_vec3 x0, dr_vec3 x1, dr_real r, dr_impact* best) {
  const dr_vec3 c = dr_xyz(s0);
  const dr_real big_r = s0.w + r;
  const dr_vec3 d = dr_sub(x1, x0), m = dr_sub(x0, c);
  const dr_real f0 = dr_dot3(m, m) - big_r * big_r;
  dr_real s;
  if (f0 <= DR_R(0.0)) {
    const dr_vec3 e = dr_sub(x1, c);
    if (dr_dot3(e, e) >= big_r * big_r && f0 == DR_R(0.0)) return; /* touching, leaving */
    s = DR_R(0.0);                                                  /* started inside */
  } else {
    /* |m + s d|^2 = R^2  ->  a s^2 + 2 b s + f0 = 0, entering root */
    const dr_real a = dr_dot3(d, d);
    const dr_real b = dr_dot3(m, d);
    if (a <= DR_R(0.0) || b >= DR_R(0.0)) return; /* not moving, or moving away */
    const dr_real disc = b * b - a * f0;
    if (disc < DR_R(0.0)) return;
    s = f0 / (-b + dr_sqrt(disc)); /* the smaller root, without cancellation */
    if (s > DR_R(1.0)) return;
  }
  if (s >= best->s) return;
  const dr_vec3 at = dr_add_scaled(x0, s, d);
  dr_vec3 n = dr_sub(at, c);
  const dr_real len = dr_norm3(n);
  n = len > DR_R(0.0) ? dr_div(n, len) : dr_v3(DR_R(0.0), DR_R(1.0), DR_R(0.0));
  best->s = s;
  best->point = dr_add_scaled(c, big_r, n);
  best->normal = n;
  best->restitution = s1.x;
  best->friction = s1.y;
}

/* The box inflated by r: [lo, hi] per axis, as (c - h) - r and (c + h) + r. */
DR_INLINE void dr_inflated_box(dr_real4 b0, dr_real4 b1, dr_real r, dr_vec3* lo, dr_vec3* hi) {
  *lo = dr_v3(b0.x - b1.x - r, b0.y - b1.y - r, b0.z - b1.z - r);
  *hi = dr_v3(b0.x + b1.x + r, b0.y + b1.y + r, b0.z + b1.z + r);
}

DR_INLINE int dr_strictly_inside(dr_vec3 x, dr_vec3 lo, dr_vec3 hi) {
  return x.x > lo.x && x.x < hi.x && x.y > lo.y && x.y < hi.y && x.z > lo.z && x.z < hi.z;
}

/* The face of the inflated box nearest to a point inside it: axis and side (+1 / -1),
 * ties going to the first candidate in the oracle's order (hi before lo, x before y). */
DR_INLINE void dr_nearest_face(dr_vec3 x, dr_vec3 lo, dr_vec3 hi, int* axis, dr_real* side) {
  dr_real best = (dr_real)INFINITY;
  *axis = 1;
  *side = DR_R(1.0);
  for (int k = 0; k < 3; ++k) {
    const dr_real xk = dr_v3_get(x, k), lk = dr_v3_get(lo, k), hk = dr_v3_get(hi, k);
    if (hk - xk < best) {
      best = hk - xk;
      *axis = k;
      *side = DR_R(1.0);
    }
    if (xk - lk < best) {
      best = xk - lk;
      *axis = k;
      *side = DR_R(-1.0);
    }
  }
}

/* Segment against the inflated box by slabs: the entering face is the last slab entered
 * (both ends outside is no proof of a miss). */
DR_INLINE void dr_box_impact(dr_real4 b0, dr_real4 b1, dr_vec3 x0, dr_vec3 x1, dr_real r, dr_impact* best) {
  dr_vec3 lo, hi;
  dr_inflated_box(b0, b1, r, &lo, &hi);
  dr_vec3 n = dr_v3_zero();
  dr_real s;
  dr_vec3 point;
  if (dr_strictly_inside(x0, lo, hi)) { /* started inside: contact at s = 0 on the nearest face */
    int axis;
    dr_real side;
    dr_nearest_face(x0, lo, hi, &axis, &side);
    s = DR_R(0.0);
    point = dr_v3_set(x0, axis, side > DR_R(0.0) ? dr_v3_get(hi, axis) : dr_v3_get(lo, axis));
    n = dr_v3_set(n, axis, side);
  } else {
    const dr_vec3 d = dr_sub(x1, x0);
    dr_real enter = -(dr_real)INFINITY, exit_t = (dr_real)INFINITY;
    int axis = -1;
    for (int k = 0; k < 3; ++k) {
      const dr_real dk = dr_v3_get(d, k), xk = dr_v3_get(x0, k), lk = dr_v3_get(lo, k), hk = dr_v3_get(hi, k);
      if (dk == DR_R(0.0)) {
        if (!(xk > lk && xk < hk)) return; /* parallel to this slab, outside it */
        continue;
      }
      const dr_real t_near = ((dk > DR_R(0.0) ? lk : hk) - xk) / dk;
      const dr_real t_far = ((dk > DR_R(0.0) ? hk : lk) - xk) / dk;
      if (t_near > enter) {
        enter = t_near;
        axis = k;
      }
      exit_t = dr_min_r(exit_t, t_far);
    }
    if (axis < 0 || enter > exit_t || enter > DR_R(1.0) || !(exit_t > DR_R(0.0))) return;
    s = dr_max_r(DR_R(0.0), enter);
    const dr_real da = dr_v3_get(d, axis);
    point = dr_v3_set(dr_add_scaled(x0, s, d), axis, da > DR_R(0.0) ? dr_v3_get(lo, axis) : dr_v3_get(hi, axis));
    n = dr_v3_set(n, axis, da > DR_R(0.0) ? DR_R(-1.0) : DR_R(1.0));
  }
  if (s >= best->s) return;
  best->s = s;
  best->point = point;
  best->normal = n;
  best->restitution = b0.w;
  best->friction = b1.w;
}

/* Velocity after impact: normal part * -e, tangential part shortened by mu times the
 * normal impulse per mass, never reversed. */
DR_INLINE dr_vec3 dr_reflect(dr_vec3 v, const dr_impact* hit) {
  const dr_real vn = dr_dot3(v, hit->normal);
  if (vn >= DR_R(0.0)) return v; /* already separating */
  dr_vec3 vt = dr_sub(v, dr_scale(vn, hit->normal));
  const dr_real vt_len = dr_norm3(vt);
  const dr_real dvn = -(DR_R(1.0) + hit->restitution) * vn;
  if (vt_len > DR_R(0.0)) vt = dr_scale(dr_max_r(DR_R(0.0), DR_R(1.0) - hit->friction * dvn / vt_len), vt);
  return dr_sub(vt, dr_scale(hit->restitution * vn, hit->normal));
}

/* Still inside after the impacts allowed in one step (resting contact, corners):
 * project onto the surface and drop the inward normal velocity. */
DR_INLINE void dr_project_out_of_static(dr_vec3* x1_io, dr_vec3* v1_io, dr_real r, DR_GLOBAL const dr_real4* planes,
                                        int n_planes, DR_GLOBAL const dr_real4* spheres, int n_spheres,
                                        DR_GLOBAL const dr_real4* boxes, int n_boxes) {
  dr_vec3 x1 = *x1_io, v1 = *v1_io;
  for (int q = 0; q < n_planes; ++q) {
    const dr_vec3 n = dr_xyz(planes[2 * q + 1]);
    const dr_real d = dr_dot3(dr_sub(x1, dr_xyz(planes[2 * q])), n) - r;
    if (d < DR_R(0.0)) {
      x1 = dr_sub(x1, dr_scale(d, n));
      const dr_real vn = dr_dot3(v1, n);
      if (vn < DR_R(0.0)) v1 = dr_sub(v1, dr_scale(vn, n));
    }
  }
  for (int q = 0; q < n_spheres; ++q) {
    const dr_real4 s0 = spheres[2 * q];
    const dr_vec3 c = dr_xyz(s0);
    const dr_real big_r = s0.w + r;
    dr_vec3 n = dr_sub(x1, c);
    const dr_real len = dr_norm3(n);
    if (len < big_r) {
      n = len > DR_R(0.0) ? dr_div(n, len) : dr_v3(DR_R(0.0), DR_R(1.0), DR_R(0.0));
      x1 = dr_add_scaled(c, big_r, n);
      const dr_real vn = dr_dot3(v1, n);
      if (vn < DR_R(0.0)) v1 = dr_sub(v1, dr_scale(vn, n));
    }
  }
  for (int q = 0; q < n_boxes; ++q) {
    dr_vec3 lo, hi;
    dr_inflated_box(boxes[2 * q], boxes[2 * q + 1], r, &lo, &hi);
    if (!dr_strictly_inside(x1, lo, hi)) continue;
    int axis;
    dr_real side;
    dr_nearest_face(x1, lo, hi, &axis, &side);
    x1 = dr_v3_set(x1, axis, side > DR_R(0.0) ? dr_v3_get(hi, axis) : dr_v3_get(lo, axis));
    if (dr_v3_get(v1, axis) * side < DR_R(0.0)) v1 = dr_v3_set(v1, axis, DR_R(0.0));
  }
  *x1_io = x1;
  *v1_io = v1;
}

/* Resolves the step (x0, v0) -> (*x1, *v1) of length dt for a particle of radius r. */
DR_INLINE void dr_resolve_colliders(dr_vec3 x0, dr_vec3 v0, dr_vec3* x1_io, dr_vec3* v1_io, dr_real r, dr_real dt,
                                    DR_GLOBAL const dr_real4* planes, int n_planes,
                                    DR_GLOBAL const dr_real4* spheres, int n_spheres,
                                    DR_GLOBAL const dr_real4* boxes, int n_boxes) {
  if (n_planes == 0 && n_spheres == 0 && n_boxes == 0) return;
  dr_vec3 x1 = *x1_io, v1 = *v1_io;
  const dr_vec3 accel = dr_div(dr_sub(v1, v0), dt); /* the step's mean acceleration */
  dr_real remaining = dt;
  for (int k = 0; k < DR_MAX_IMPACTS; ++k) {
    dr_impact hit;
    dr_impact_clear(&hit);
    for (int q = 0; q < n_planes; ++q) dr_plane_impact(planes[2 * q], planes[2 * q + 1], x0, x1, r, &hit);
    for (int q = 0; q < n_spheres; ++q) dr_sphere_impact(spheres[2 * q], spheres[2 * q + 1], x0, x1, r, &hit);
    for (int q = 0; q < n_boxes; ++q) dr_box_impact(boxes[2 * q], boxes[2 * q + 1], x0, x1, r, &hit);
    if (hit.s > DR_R(1.0)) break;
    const dr_vec3 v_hit = dr_reflect(dr_add_scaled(v0, hit.s, dr_sub(v1, v0)), &hit);
    remaining *= (DR_R(1.0) - hit.s);
    x0 = hit.point;
    v0 = v_hit;
    const dr_real half_rr = DR_R(0.5) * remaining * remaining;
    x1 = dr_add(dr_add_scaled(x0, remaining, v_hit), dr_scale(half_rr, accel));
    v1 = dr_add_scaled(v_hit, remaining, accel);
  }
  dr_project_out_of_static(&x1, &v1, r, planes, n_planes, spheres, n_spheres, boxes, n_boxes);
  *x1_io = x1;
  *v1_io = v1;
}

/* Slot i of `after` (2n entries), moved from `before` over dt; fixed slots untouched. */
DR_INLINE void dr_collide_slot(DR_GLOBAL const dr_real4* before, DR_GLOBAL dr_real4* after, dr_long n, dr_long i,
                               DR_GLOBAL const dr_real* radius, dr_real dt, DR_GLOBAL const dr_real4* planes,
                               int n_planes, DR_GLOBAL const dr_real4* spheres, int n_spheres,
                               DR_GLOBAL const dr_real4* boxes, int n_boxes) {
  const dr_real4 xa = after[i], va = after[n + i];
  if (xa.w == DR_R(0.0) || va.w == DR_R(0.0)) return; /* pinned or dead */
  dr_vec3 x1 = dr_xyz(xa), v1 = dr_xyz(va);
  dr_resolve_colliders(dr_xyz(before[i]), dr_xyz(before[n + i]), &x1, &v1, radius[i], dt, planes, n_planes, spheres,
                       n_spheres, boxes, n_boxes);
  after[i] = dr_with_w(x1, xa.w);
  after[n + i] = dr_with_w(v1, va.w);
}

#endif
