/* The collide loop with triangle meshes and posed (moving or turned) colliders, the
 * device twin of cpu_reference/collide.cpp's resolve_collider_impacts (docs/meshes.md):
 * the static planes, spheres and axis-aligned boxes of dr_colliders.h, then the static
 * meshes (thin shells, swept by dr_mesh_first_contact), then each posed collider in its
 * body frame, with the meshes' resting rule, the last-replay stop against meshes and the
 * final projection out of posed spheres and boxes. Systems with neither meshes nor posed
 * colliders keep dr_resolve_colliders (and its bits).
 *
 * A posed collider is DR_POSED_STRIDE dr_real4 (host: device_meshes.cpp), written for
 * each step [t0, t0 + dt]:
 *   0: (shape: 0 sphere, 1 box, 2 mesh; restitution; friction; mesh index)
 *   1: (sphere radius, or the box's half extents; -)
 *   2, 3..5: centre and rotation rows of the frame at t0; 6, 7: its velocity and
 *            angular velocity (world frame, rad/s)
 *   8, 9..11: centre and rotation rows at t0 + dt; 12, 13: its velocity and angular velocity
 * The frame at a time within the step is the start frame carried on at its own velocity
 * and angular velocity (exact within a pair of keys, where both are constant); its ends
 * are the host's poses. Meshes carry (restitution, friction, thickness, -) in mesh_coef. */
#ifndef DR_POSED_H
#define DR_POSED_H

#define DR_POSED_STRIDE 14

/* The collider arguments beyond the static ones, as the kernels pass them on. */
#define DR_MESH_ARGS                                                                                               \
  DR_GLOBAL const dr_real4 *posed, int n_posed, DR_GLOBAL const dr_int *mesh_info, int n_static_meshes,           \
      DR_GLOBAL const dr_real4 *mesh_coef, DR_GLOBAL const dr_real4 *mesh_nodes, DR_GLOBAL const dr_int *mesh_links, \
      DR_GLOBAL const dr_real4 *mesh_corners, DR_GLOBAL const dr_int *mesh_tri_id
#define DR_MESH_PASS \
  posed, n_posed, mesh_info, n_static_meshes, mesh_coef, mesh_nodes, mesh_links, mesh_corners, mesh_tri_id

typedef struct {
  dr_vec3 c, r0, r1, r2; /* x_world = c + R x_body, R by rows */
  dr_vec3 v, w;
} dr_frame;

DR_INLINE dr_vec3 dr_frame_rotate(const dr_frame* f, dr_vec3 y) {
  return dr_v3(dr_dot3(f->r0, y), dr_dot3(f->r1, y), dr_dot3(f->r2, y));
}
DR_INLINE dr_vec3 dr_frame_to_world(const dr_frame* f, dr_vec3 y) { return dr_add(f->c, dr_frame_rotate(f, y)); }
DR_INLINE dr_vec3 dr_frame_to_body(const dr_frame* f, dr_vec3 x) {
  const dr_vec3 u = dr_sub(x, f->c);
  return dr_add(dr_add(dr_scale(u.x, f->r0), dr_scale(u.y, f->r1)), dr_scale(u.z, f->r2));
}
DR_INLINE dr_vec3 dr_frame_velocity(const dr_frame* f, dr_vec3 p) {
  return dr_add(f->v, dr_cross(f->w, dr_sub(p, f->c)));
}

DR_INLINE dr_frame dr_frame_stored(DR_GLOBAL const dr_real4* rec, int at) {
  dr_frame f;
  f.c = dr_xyz(rec[at]);
  f.r0 = dr_xyz(rec[at + 1]);
  f.r1 = dr_xyz(rec[at + 2]);
  f.r2 = dr_xyz(rec[at + 3]);
  f.v = dr_xyz(rec[at + 4]);
  f.w = dr_xyz(rec[at + 5]);
  return f;
}

/* Posed collider q's frame at tau in [0, dt] after the step's start. */
DR_INLINE dr_frame dr_posed_frame(DR_GLOBAL const dr_real4* posed, int q, dr_real tau, dr_real dt) {
  DR_GLOBAL const dr_real4* rec = posed + DR_POSED_STRIDE * q;
  if (tau <= DR_R(0.0)) return dr_frame_stored(rec, 2);
  if (tau >= dt) return dr_frame_stored(rec, 8);
  dr_frame f = dr_frame_stored(rec, 2);
  f.c = dr_add_scaled(f.c, tau, f.v);
  const dr_real speed = dr_norm3(f.w);
  const dr_real angle = speed * tau;
  if (angle > DR_R(0.0)) {
    /* R(tau) = Q R0 with Q the turn by `angle` about w (Rodrigues): row i of Q R0 is
     * sum_j Q_ij row_j(R0). */
    const dr_vec3 a = dr_div(f.w, speed);
    const dr_real cs = dr_cos(angle), sn = dr_sin(angle), k = DR_R(1.0) - cs;
    const dr_vec3 q0 = dr_v3(cs + k * a.x * a.x, k * a.x * a.y - sn * a.z, k * a.x * a.z + sn * a.y);
    const dr_vec3 q1 = dr_v3(k * a.y * a.x + sn * a.z, cs + k * a.y * a.y, k * a.y * a.z - sn * a.x);
    const dr_vec3 q2 = dr_v3(k * a.z * a.x - sn * a.y, k * a.z * a.y + sn * a.x, cs + k * a.z * a.z);
    const dr_vec3 r0 = f.r0, r1 = f.r1, r2 = f.r2;
    f.r0 = dr_add(dr_add(dr_scale(q0.x, r0), dr_scale(q0.y, r1)), dr_scale(q0.z, r2));
    f.r1 = dr_add(dr_add(dr_scale(q1.x, r0), dr_scale(q1.y, r1)), dr_scale(q1.z, r2));
    f.r2 = dr_add(dr_add(dr_scale(q2.x, r0), dr_scale(q2.y, r1)), dr_scale(q2.z, r2));
  }
  return f;
}

/* The collide loop's contact: dr_impact plus what meshes and posed colliders add. */
typedef struct {
  dr_impact base;
  int mesh;  /* a static mesh's contact (the resting rule applies) */
  int posed; /* a posed collider's index, or -1 */
  dr_vec3 surface_velocity;
  dr_real time; /* tau of the contact */
  dr_vec3 body_point, body_normal;
} dr_contact;

DR_INLINE void dr_contact_clear(dr_contact* h) {
  dr_impact_clear(&h->base);
  h->mesh = 0;
  h->posed = -1;
  h->surface_velocity = dr_v3_zero();
  h->time = DR_R(0.0);
  h->body_point = dr_v3_zero();
  h->body_normal = dr_v3(DR_R(0.0), DR_R(1.0), DR_R(0.0));
}

/* Mesh m's first contact with the segment (= first_mesh_contact for one mesh): the centre
 * at contact pushed to exactly r + thickness / 2 along the normal from the triangle's
 * nearest point (on the triangle itself: the face's normal against the motion). Kept when
 * strictly earlier than best->s. */
DR_INLINE void dr_mesh_impact(DR_MESH_ARGS, int m, dr_vec3 x0, dr_vec3 x1, dr_real r, dr_impact* best) {
  const dr_real4 coef = mesh_coef[m];
  const dr_real reach = r + DR_R(0.5) * coef.z;
  dr_int t;
  const dr_mesh_query hit =
      dr_mesh_first_contact(mesh_info, m, mesh_nodes, mesh_links, mesh_corners, mesh_tri_id, x0, x1, reach, &t);
  if (hit.triangle < 0 || !(hit.value < best->s)) return;
  const dr_vec3 a = dr_mesh_corner(mesh_corners, t, 0), b = dr_mesh_corner(mesh_corners, t, 1),
                c = dr_mesh_corner(mesh_corners, t, 2);
  const dr_vec3 d = dr_sub(x1, x0);
  const dr_vec3 at = dr_add_scaled(x0, hit.value, d);
  const dr_vec3 q = dr_closest_on_triangle(at, a, b, c);
  const dr_real distance = dr_norm3(dr_sub(at, q));
  dr_vec3 n;
  if (distance > DR_R(0.0)) {
    n = dr_div(dr_sub(at, q), distance);
  } else {
    n = dr_cross(dr_sub(b, a), dr_sub(c, a));
    if (dr_dot3(n, n) > DR_R(0.0)) {
      if (dr_dot3(n, d) > DR_R(0.0)) n = dr_scale(DR_R(-1.0), n);
      n = dr_div(n, dr_norm3(n));
    } else {
      n = dr_dot3(d, d) > DR_R(0.0) ? dr_div(d, -dr_norm3(d)) : dr_v3(DR_R(0.0), DR_R(1.0), DR_R(0.0));
    }
  }
  best->s = hit.value;
  best->normal = n;
  best->point = dr_add_scaled(q, reach, n);
  best->restitution = coef.x;
  best->friction = coef.y;
}

/* The segment x0 (at tau_a) -> x1 (the step's end) against posed collider q: both ends in
 * its body frame, swept there against the fixed shape, the contact mapped back with the
 * frame at its own time. */
DR_INLINE void dr_posed_impact(DR_MESH_ARGS, int q, dr_real tau_a, dr_real dt, dr_vec3 x0, dr_vec3 x1, dr_real r,
                               dr_contact* best) {
  DR_GLOBAL const dr_real4* rec = posed + DR_POSED_STRIDE * q;
  const dr_real4 head = rec[0], shape = rec[1];
  const dr_frame fa = dr_posed_frame(posed, q, tau_a, dt);
  const dr_frame f1 = dr_frame_stored(rec, 8);
  const dr_vec3 y0 = dr_frame_to_body(&fa, x0), y1 = dr_frame_to_body(&f1, x1);
  dr_impact body_hit;
  dr_impact_clear(&body_hit);
  const int kind = (int)head.x;
  if (kind == 0) {
    dr_sphere_impact(dr_make_real4(DR_R(0.0), DR_R(0.0), DR_R(0.0), shape.x), head, y0, y1, r, &body_hit);
  } else if (kind == 1) {
    dr_box_impact(dr_make_real4(DR_R(0.0), DR_R(0.0), DR_R(0.0), DR_R(0.0)), shape, y0, y1, r, &body_hit);
  } else {
    dr_mesh_impact(DR_MESH_PASS, (int)head.w, y0, y1, r, &body_hit);
  }
  if (!(body_hit.s <= DR_R(1.0)) || !(body_hit.s < best->base.s)) return;
  const dr_real tc = tau_a + body_hit.s * (dt - tau_a);
  const dr_frame fc = dr_posed_frame(posed, q, tc, dt);
  const dr_vec3 p = dr_frame_to_world(&fc, body_hit.point);
  best->base.s = body_hit.s;
  best->base.point = p;
  best->base.normal = dr_frame_rotate(&fc, body_hit.normal);
  best->base.restitution = head.y;
  best->base.friction = head.z;
  best->mesh = 0;
  best->posed = q;
  best->surface_velocity = dr_frame_velocity(&fc, p);
  best->time = tc;
  best->body_point = body_hit.point;
  best->body_normal = body_hit.normal;
}

/* Removes the inward normal part of v and shortens the tangential part by mu times the
 * impulse per mass that took, never reversing it. */
DR_INLINE dr_vec3 dr_stop_inward(dr_vec3 v, dr_vec3 n, dr_real mu) {
  const dr_real vn = dr_dot3(v, n);
  if (vn >= DR_R(0.0)) return v;
  dr_vec3 vt = dr_sub(v, dr_scale(vn, n));
  const dr_real vt_len = dr_norm3(vt);
  if (vt_len > DR_R(0.0)) vt = dr_scale(dr_max_r(DR_R(0.0), DR_R(1.0) + mu * vn / vt_len), vt);
  return vt;
}

/* Still inside a posed sphere or box at the step's end: onto its surface at the end pose,
 * the inward velocity relative to the surface dropped (meshes: the sweep holds). */
DR_INLINE void dr_project_out_of_posed(DR_GLOBAL const dr_real4* posed, int n_posed, dr_real r, dr_vec3* x1_io,
                                       dr_vec3* v1_io) {
  dr_vec3 x1 = *x1_io, v1 = *v1_io;
  for (int q = 0; q < n_posed; ++q) {
    DR_GLOBAL const dr_real4* rec = posed + DR_POSED_STRIDE * q;
    const int kind = (int)rec[0].x;
    if (kind == 2) continue;
    const dr_frame f1 = dr_frame_stored(rec, 8);
    dr_vec3 y = dr_frame_to_body(&f1, x1);
    dr_vec3 n_body = dr_v3_zero();
    if (kind == 0) {
      const dr_real big_r = rec[1].x + r;
      const dr_real len = dr_norm3(y);
      if (!(len < big_r)) continue;
      n_body = len > DR_R(0.0) ? dr_div(y, len) : dr_v3(DR_R(0.0), DR_R(1.0), DR_R(0.0));
      y = dr_scale(big_r, n_body);
    } else {
      dr_vec3 lo, hi;
      dr_inflated_box(dr_make_real4(DR_R(0.0), DR_R(0.0), DR_R(0.0), DR_R(0.0)), rec[1], r, &lo, &hi);
      if (!dr_strictly_inside(y, lo, hi)) continue;
      int axis;
      dr_real side;
      dr_nearest_face(y, lo, hi, &axis, &side);
      y = dr_v3_set(y, axis, side > DR_R(0.0) ? dr_v3_get(hi, axis) : dr_v3_get(lo, axis));
      n_body = dr_v3_set(n_body, axis, side);
    }
    x1 = dr_frame_to_world(&f1, y);
    const dr_vec3 n = dr_frame_rotate(&f1, n_body);
    const dr_vec3 vs = dr_frame_velocity(&f1, x1);
    const dr_real vn = dr_dot3(dr_sub(v1, vs), n);
    if (vn < DR_R(0.0)) v1 = dr_sub(v1, dr_scale(vn, n));
  }
  *x1_io = x1;
  *v1_io = v1;
}

/* The static meshes' earliest contact (ties: the first mesh), into best when earlier. */
DR_INLINE void dr_static_mesh_impact(DR_MESH_ARGS, dr_vec3 x0, dr_vec3 x1, dr_real r, dr_contact* best) {
  if (n_static_meshes == 0) return;
  dr_impact m;
  dr_impact_clear(&m);
  for (int k = 0; k < n_static_meshes; ++k) dr_mesh_impact(DR_MESH_PASS, k, x0, x1, r, &m);
  if (!(m.s < best->base.s)) return;
  best->base = m;
  best->mesh = 1;
  best->posed = -1;
}

/* = resolve_collider_impacts with meshes and posed colliders. */
DR_INLINE void dr_resolve_colliders_posed(dr_vec3 x0, dr_vec3 v0, dr_vec3* x1_io, dr_vec3* v1_io, dr_real r,
                                          dr_real dt, DR_GLOBAL const dr_real4* planes, int n_planes,
                                          DR_GLOBAL const dr_real4* spheres, int n_spheres,
                                          DR_GLOBAL const dr_real4* boxes, int n_boxes, DR_MESH_ARGS) {
  dr_vec3 x1 = *x1_io, v1 = *v1_io;
  const dr_vec3 accel = dr_div(dr_sub(v1, v0), dt);
  dr_real remaining = dt;
  dr_real ta = DR_R(0.0); /* the time x0 is at, after the step's start */
  int exhausted = 1;
  for (int k = 0; k < DR_MAX_IMPACTS; ++k) {
    dr_contact hit;
    dr_contact_clear(&hit);
    for (int q = 0; q < n_planes; ++q) dr_plane_impact(planes[2 * q], planes[2 * q + 1], x0, x1, r, &hit.base);
    for (int q = 0; q < n_spheres; ++q) dr_sphere_impact(spheres[2 * q], spheres[2 * q + 1], x0, x1, r, &hit.base);
    for (int q = 0; q < n_boxes; ++q) dr_box_impact(boxes[2 * q], boxes[2 * q + 1], x0, x1, r, &hit.base);
    dr_static_mesh_impact(DR_MESH_PASS, x0, x1, r, &hit);
    for (int q = 0; q < n_posed; ++q) dr_posed_impact(DR_MESH_PASS, q, ta, dt, x0, x1, r, &hit);
    if (hit.base.s > DR_R(1.0)) {
      exhausted = 0;
      break;
    }
    const dr_real s = hit.base.s;
    const dr_vec3 v_at = dr_add_scaled(v0, s, dr_sub(v1, v0));
    if (hit.posed >= 0) {
      const dr_vec3 vs = hit.surface_velocity, n = hit.base.normal;
      if (-dr_dot3(dr_sub(v_at, vs), n) <= -dr_dot3(dr_sub(v1, v0), n)) {
        /* Resting: slide along the body's tangent plane in its own frame (carried with the
         * surface); the relative velocity loses its inward part and friction mu that. */
        const dr_frame fa = dr_posed_frame(posed, hit.posed, ta, dt);
        const dr_frame f1 = dr_frame_stored(posed + DR_POSED_STRIDE * hit.posed, 8);
        const dr_vec3 y0 = dr_frame_to_body(&fa, x0), y1 = dr_frame_to_body(&f1, x1);
        dr_vec3 slide = dr_sub(y1, dr_add_scaled(y0, s, dr_sub(y1, y0)));
        slide = dr_sub(slide, dr_scale(dr_dot3(slide, hit.body_normal), hit.body_normal));
        const dr_vec3 end = dr_frame_to_world(&f1, dr_add(hit.body_point, slide));
        const dr_vec3 vs1 = dr_frame_velocity(&f1, end);
        const dr_vec3 n1 = dr_frame_rotate(&f1, hit.body_normal);
        x0 = hit.base.point;
        ta = hit.time;
        x1 = end;
        v1 = dr_add(vs1, dr_stop_inward(dr_sub(v1, vs1), n1, hit.base.friction));
        v0 = v1;
        remaining = DR_R(0.0);
        continue;
      }
      const dr_vec3 v_hit = dr_add(vs, dr_reflect(dr_sub(v_at, vs), &hit.base));
      remaining *= (DR_R(1.0) - s);
      ta = hit.time;
      x0 = hit.base.point;
      v0 = v_hit;
      x1 = dr_add(dr_add_scaled(x0, remaining, v_hit), dr_scale(DR_R(0.5) * remaining * remaining, accel));
      v1 = dr_add_scaled(v_hit, remaining, accel);
      continue;
    }
    if (n_posed > 0) ta += s * (dt - ta);
    if (hit.mesh && -dr_dot3(v_at, hit.base.normal) <= -dr_dot3(dr_sub(v1, v0), hit.base.normal)) {
      /* Resting on a static mesh: the step's inward velocity is the normal impulse, the
       * particle slides along the tangent plane (the next pass checks that slide). */
      const dr_vec3 n = hit.base.normal;
      dr_vec3 slide = dr_sub(x1, dr_add_scaled(x0, s, dr_sub(x1, x0)));
      slide = dr_sub(slide, dr_scale(dr_dot3(slide, n), n));
      x0 = hit.base.point;
      v1 = dr_stop_inward(v1, n, hit.base.friction);
      v0 = v1;
      x1 = dr_add(x0, slide);
      remaining = DR_R(0.0);
      continue;
    }
    const dr_vec3 v_hit = dr_reflect(v_at, &hit.base);
    remaining *= (DR_R(1.0) - s);
    x0 = hit.base.point;
    v0 = v_hit;
    x1 = dr_add(dr_add_scaled(x0, remaining, v_hit), dr_scale(DR_R(0.5) * remaining * remaining, accel));
    v1 = dr_add_scaled(v_hit, remaining, accel);
  }
  /* A thin mesh has no inside to project out of: a last replay that meets one stops at
   * the contact. */
  if (exhausted) {
    dr_contact hit;
    dr_contact_clear(&hit);
    dr_static_mesh_impact(DR_MESH_PASS, x0, x1, r, &hit);
    for (int q = 0; q < n_posed; ++q)
      if ((int)posed[DR_POSED_STRIDE * q].x == 2) dr_posed_impact(DR_MESH_PASS, q, ta, dt, x0, x1, r, &hit);
    if (hit.base.s <= DR_R(1.0) && hit.posed >= 0) {
      x1 = hit.base.point;
      v1 = dr_add(hit.surface_velocity,
                  dr_stop_inward(dr_sub(v1, hit.surface_velocity), hit.base.normal, hit.base.friction));
    } else if (hit.base.s <= DR_R(1.0)) {
      x1 = hit.base.point;
      v1 = dr_stop_inward(v1, hit.base.normal, hit.base.friction);
    }
  }
  /* The static colliders' projection (dr_resolve_colliders' tail), then the posed ones'. */
  dr_project_out_of_static(&x1, &v1, r, planes, n_planes, spheres, n_spheres, boxes, n_boxes);
  dr_project_out_of_posed(posed, n_posed, r, &x1, &v1);
  *x1_io = x1;
  *v1_io = v1;
}

/* Slot i as dr_collide_slot, with meshes and posed colliders. */
DR_INLINE void dr_collide_posed_slot(DR_GLOBAL const dr_real4* before, DR_GLOBAL dr_real4* after, dr_long n,
                                     dr_long i, DR_GLOBAL const dr_real* radius, dr_real dt,
                                     DR_GLOBAL const dr_real4* planes, int n_planes, DR_GLOBAL const dr_real4* spheres,
                                     int n_spheres, DR_GLOBAL const dr_real4* boxes, int n_boxes, DR_MESH_ARGS) {
  const dr_real4 xa = after[i], va = after[n + i];
  if (xa.w == DR_R(0.0) || va.w == DR_R(0.0)) return; /* pinned or dead */
  dr_vec3 x1 = dr_xyz(xa), v1 = dr_xyz(va);
  dr_resolve_colliders_posed(dr_xyz(before[i]), dr_xyz(before[n + i]), &x1, &v1, radius[i], dt, planes, n_planes,
                             spheres, n_spheres, boxes, n_boxes, DR_MESH_PASS);
  after[i] = dr_with_w(x1, xa.w);
  after[n + i] = dr_with_w(v1, va.w);
}

#endif
