/* Triangle-mesh queries for the mesh colliders (docs/meshes.md), the device twins of
 * cpu_reference/triangle_distance.cpp and triangle_bvh.cpp, in dr_real: the closest point
 * on a triangle, the sweep of a particle's segment against the triangle inflated by a
 * radius, and the two walks of a mesh's bounding-volume hierarchy (nearest triangle within
 * a radius, first contact along a segment), both with ties to the lowest input index.
 *
 * Storage, per mesh m (the host flattens the cpu tree, device_meshes.cpp):
 *   mesh_info[4m..4m+3]: node offset, triangle offset, node count, triangle count;
 *   nodes[2k], nodes[2k+1]: the box of node k (lo.xyz, -), (hi.xyz, -);
 *   links[2k], links[2k+1]: node_first, node_count as in TriangleBvh (relative to the
 *     mesh: a child node index, or a leaf's first triangle in leaf order);
 *   corners[3t..3t+2]: the corners of triangle t in leaf order; tri_id[t]: its input index.
 * The walk keeps a short explicit stack (DR_BVH_STACK entries: the host refuses deeper
 * trees; median splits give ~log2(triangles / 4) levels). */
#ifndef DR_MESH_H
#define DR_MESH_H

#define DR_BVH_STACK 64
#define DR_NO_CONTACT DR_R(2.0)

DR_INLINE dr_vec3 dr_closest_on_segment(dr_vec3 p, dr_vec3 a, dr_vec3 b) {
  const dr_vec3 ab = dr_sub(b, a);
  const dr_real length2 = dr_dot3(ab, ab);
  if (!(length2 > DR_R(0.0))) return a;
  const dr_real t = dr_min_r(DR_R(1.0), dr_max_r(DR_R(0.0), dr_dot3(dr_sub(p, a), ab) / length2));
  return dr_add_scaled(a, t, ab);
}

/* The unit normal of a triangle that is not a sliver (height above 1e-10 of its longest
 * edge), or 0: a sliver is handled as its three edges. */
DR_INLINE int dr_face_normal(dr_vec3 a, dr_vec3 b, dr_vec3 c, dr_vec3* normal) {
  const dr_vec3 ab = dr_sub(b, a), bc = dr_sub(c, b), ca = dr_sub(a, c);
  const dr_vec3 n = dr_cross(ab, dr_sub(c, a));
  const dr_real longest2 = dr_max_r(dr_max_r(dr_dot3(ab, ab), dr_dot3(bc, bc)), dr_dot3(ca, ca));
  const dr_real length = dr_norm3(n);
  if (!(length > DR_R(1e-10) * longest2)) return 0;
  *normal = dr_div(n, length);
  return 1;
}

DR_INLINE int dr_projects_inside(dr_vec3 p, dr_vec3 a, dr_vec3 b, dr_vec3 c, dr_vec3 n) {
  return dr_dot3(dr_cross(dr_sub(b, a), dr_sub(p, a)), n) >= DR_R(0.0) &&
         dr_dot3(dr_cross(dr_sub(c, b), dr_sub(p, b)), n) >= DR_R(0.0) &&
         dr_dot3(dr_cross(dr_sub(a, c), dr_sub(p, c)), n) >= DR_R(0.0);
}

/* The edges always, the face's projection only when p projects inside: a point on an
 * edge or a corner gets distance 0 exactly (as the cpu's closest_point_on_triangle). */
DR_INLINE dr_vec3 dr_closest_on_triangle(dr_vec3 p, dr_vec3 a, dr_vec3 b, dr_vec3 c) {
  dr_vec3 best = dr_closest_on_segment(p, a, b);
  dr_vec3 q = dr_closest_on_segment(p, b, c);
  if (dr_dot3(dr_sub(q, p), dr_sub(q, p)) < dr_dot3(dr_sub(best, p), dr_sub(best, p))) best = q;
  q = dr_closest_on_segment(p, c, a);
  if (dr_dot3(dr_sub(q, p), dr_sub(q, p)) < dr_dot3(dr_sub(best, p), dr_sub(best, p))) best = q;
  dr_vec3 n;
  if (dr_face_normal(a, b, c, &n) && dr_projects_inside(p, a, b, c, n)) {
    q = dr_sub(p, dr_scale(dr_dot3(dr_sub(p, a), n), n));
    if (dr_dot3(dr_sub(q, p), dr_sub(q, p)) < dr_dot3(dr_sub(best, p), dr_sub(best, p))) best = q;
  }
  return best;
}

/* Entry of x0 + s d into the ball of `radius` around `centre` (x0 outside it). */
DR_INLINE dr_real dr_ball_entry(dr_vec3 centre, dr_vec3 x0, dr_vec3 d, dr_real radius) {
  const dr_vec3 m = dr_sub(x0, centre);
  const dr_real f0 = dr_dot3(m, m) - radius * radius;
  const dr_real a = dr_dot3(d, d), b = dr_dot3(m, d);
  if (!(f0 > DR_R(0.0)) || !(a > DR_R(0.0)) || b >= DR_R(0.0)) return DR_NO_CONTACT;
  const dr_real disc = b * b - a * f0;
  if (disc < DR_R(0.0)) return DR_NO_CONTACT;
  return f0 / (-b + dr_sqrt(disc));
}

/* Entry into the side of the capsule around edge pq (between its end planes). */
DR_INLINE dr_real dr_cylinder_entry(dr_vec3 p, dr_vec3 q, dr_vec3 x0, dr_vec3 d, dr_real radius) {
  const dr_vec3 u = dr_sub(q, p);
  const dr_real length2 = dr_dot3(u, u);
  if (!(length2 > DR_R(0.0))) return DR_NO_CONTACT;
  const dr_vec3 m = dr_sub(x0, p);
  const dr_vec3 m_perp = dr_sub(m, dr_scale(dr_dot3(m, u) / length2, u));
  const dr_vec3 d_perp = dr_sub(d, dr_scale(dr_dot3(d, u) / length2, u));
  const dr_real f0 = dr_dot3(m_perp, m_perp) - radius * radius;
  const dr_real a = dr_dot3(d_perp, d_perp), b = dr_dot3(m_perp, d_perp);
  if (!(f0 > DR_R(0.0)) || !(a > DR_R(0.0)) || b >= DR_R(0.0)) return DR_NO_CONTACT;
  const dr_real disc = b * b - a * f0;
  if (disc < DR_R(0.0)) return DR_NO_CONTACT;
  const dr_real s = f0 / (-b + dr_sqrt(disc));
  const dr_real t = dr_dot3(dr_add_scaled(m, s, d), u) / length2;
  return t >= DR_R(0.0) && t <= DR_R(1.0) ? s : DR_NO_CONTACT;
}

/* Entry through one of the faces offset by +-radius along the normal (x0 outside the slab). */
DR_INLINE dr_real dr_face_entry(dr_vec3 a, dr_vec3 b, dr_vec3 c, dr_vec3 n, dr_vec3 x0, dr_vec3 d, dr_real radius) {
  const dr_real h0 = dr_dot3(dr_sub(x0, a), n), hd = dr_dot3(d, n);
  const dr_real side = h0 > DR_R(0.0) ? DR_R(1.0) : DR_R(-1.0);
  if (!(dr_fabs(h0) > radius) || !(hd * side < DR_R(0.0))) return DR_NO_CONTACT;
  const dr_real s = (side * radius - h0) / hd;
  return dr_projects_inside(dr_add_scaled(x0, s, d), a, b, c, n) ? s : DR_NO_CONTACT;
}

/* The first s in [0, 1] at which x0 + s (x1 - x0) is within `radius` of triangle abc; a
 * start already within reach counts (s = 0) only when the segment moves closer (by more
 * than a 1e-9 cosine), else DR_NO_CONTACT. = sweep_triangle. */
DR_INLINE dr_real dr_sweep_triangle(dr_vec3 a, dr_vec3 b, dr_vec3 c, dr_vec3 x0, dr_vec3 x1, dr_real radius) {
  const dr_vec3 d = dr_sub(x1, x0);
  const dr_vec3 m = dr_sub(x0, dr_closest_on_triangle(x0, a, b, c));
  const dr_real distance2 = dr_dot3(m, m);
  if (distance2 <= radius * radius) {
    if (distance2 > DR_R(0.0))
      return dr_dot3(d, m) < -DR_R(1e-9) * dr_norm3(d) * dr_sqrt(distance2) ? DR_R(0.0) : DR_NO_CONTACT;
    return dr_dot3(d, d) > DR_R(0.0) ? DR_R(0.0) : DR_NO_CONTACT;
  }
  dr_real s = DR_NO_CONTACT;
  dr_vec3 n;
  if (dr_face_normal(a, b, c, &n)) s = dr_face_entry(a, b, c, n, x0, d, radius);
  s = dr_min_r(s, dr_cylinder_entry(a, b, x0, d, radius));
  s = dr_min_r(s, dr_cylinder_entry(b, c, x0, d, radius));
  s = dr_min_r(s, dr_cylinder_entry(c, a, x0, d, radius));
  s = dr_min_r(s, dr_ball_entry(a, x0, d, radius));
  s = dr_min_r(s, dr_ball_entry(b, x0, d, radius));
  s = dr_min_r(s, dr_ball_entry(c, x0, d, radius));
  return s <= DR_R(1.0) ? dr_max_r(s, DR_R(0.0)) : DR_NO_CONTACT;
}

DR_INLINE dr_real dr_node_distance2(DR_GLOBAL const dr_real4* nodes, dr_int k, dr_vec3 p) {
  const dr_real4 lo = nodes[2 * k], hi = nodes[2 * k + 1];
  const dr_real gx = dr_max_r(dr_max_r(lo.x - p.x, DR_R(0.0)), p.x - hi.x);
  const dr_real gy = dr_max_r(dr_max_r(lo.y - p.y, DR_R(0.0)), p.y - hi.y);
  const dr_real gz = dr_max_r(dr_max_r(lo.z - p.z, DR_R(0.0)), p.z - hi.z);
  return gx * gx + gy * gy + gz * gz;
}

/* Whether x0 + s d meets node k's box inflated by `radius` for some s in [0, s_max]. */
DR_INLINE int dr_segment_meets_node(DR_GLOBAL const dr_real4* nodes, dr_int k, dr_vec3 x0, dr_vec3 d, dr_real radius,
                                    dr_real s_max) {
  const dr_vec3 lo = dr_xyz(nodes[2 * k]), hi = dr_xyz(nodes[2 * k + 1]);
  dr_real enter = DR_R(0.0), exit_s = s_max;
  for (int a = 0; a < 3; ++a) {
    const dr_real l = dr_v3_get(lo, a) - radius, h = dr_v3_get(hi, a) + radius;
    const dr_real da = dr_v3_get(d, a), xa = dr_v3_get(x0, a);
    if (da == DR_R(0.0)) {
      if (xa < l || xa > h) return 0;
      continue;
    }
    dr_real t0 = (l - xa) / da, t1 = (h - xa) / da;
    if (t0 > t1) {
      const dr_real t = t0;
      t0 = t1;
      t1 = t;
    }
    enter = dr_max_r(enter, t0);
    exit_s = dr_min_r(exit_s, t1);
    if (enter > exit_s) return 0;
  }
  return 1;
}

DR_INLINE int dr_better(dr_real value, dr_int id, dr_real best, dr_int best_id) {
  return value < best || (value == best && id < best_id);
}

/* The result of a walk: the triangle's input index (-1: none), its value (distance for
 * the nearest walk, s for the first contact) and, for the nearest walk, its closest point. */
typedef struct {
  dr_int triangle;
  dr_real value;
  dr_vec3 point;
} dr_mesh_query;

DR_INLINE dr_vec3 dr_mesh_corner(DR_GLOBAL const dr_real4* corners, dr_int t, int k) {
  return dr_xyz(corners[3 * t + k]);
}

/* Nearest triangle of mesh m within `radius` of p (distance <= radius), ties to the
 * lowest input index. = nearest_triangle. */
DR_INLINE dr_mesh_query dr_mesh_nearest(DR_GLOBAL const dr_int* mesh_info, int m, DR_GLOBAL const dr_real4* nodes,
                                        DR_GLOBAL const dr_int* links, DR_GLOBAL const dr_real4* corners,
                                        DR_GLOBAL const dr_int* tri_id, dr_vec3 p, dr_real radius) {
  dr_mesh_query best;
  best.triangle = -1;
  best.value = DR_R(0.0);
  best.point = dr_v3_zero();
  const dr_int node0 = mesh_info[4 * m], tri0 = mesh_info[4 * m + 1];
  if (mesh_info[4 * m + 2] == 0) return best;
  dr_real best_d2 = radius * radius;
  dr_int best_id = 0x7fffffff;
  dr_int stack[DR_BVH_STACK];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const dr_int k = stack[--top];
    if (!(dr_node_distance2(nodes, node0 + k, p) <= best_d2)) continue;
    const dr_int first = links[2 * (node0 + k)], count = links[2 * (node0 + k) + 1];
    if (count > 0) {
      for (dr_int t = tri0 + first; t < tri0 + first + count; ++t) {
        const dr_vec3 q =
            dr_closest_on_triangle(p, dr_mesh_corner(corners, t, 0), dr_mesh_corner(corners, t, 1),
                                   dr_mesh_corner(corners, t, 2));
        const dr_real d2 = dr_dot3(dr_sub(q, p), dr_sub(q, p));
        const dr_int id = tri_id[t];
        if (d2 <= radius * radius && dr_better(d2, id, best_d2, best_id)) {
          best_d2 = d2;
          best_id = id;
          best.triangle = id;
          best.value = dr_sqrt(d2);
          best.point = q;
        }
      }
    } else if (top + 2 <= DR_BVH_STACK) {
      stack[top++] = first; /* right: later */
      stack[top++] = k + 1; /* left: next */
    }
  }
  return best;
}

/* First contact of the segment x0 -> x1 with mesh m at `radius` (s <= 1), ties to the
 * lowest input index; the leaf-order index of the triangle in *leaf (-1: none).
 * = first_contact. */
DR_INLINE dr_mesh_query dr_mesh_first_contact(DR_GLOBAL const dr_int* mesh_info, int m,
                                              DR_GLOBAL const dr_real4* nodes, DR_GLOBAL const dr_int* links,
                                              DR_GLOBAL const dr_real4* corners, DR_GLOBAL const dr_int* tri_id,
                                              dr_vec3 x0, dr_vec3 x1, dr_real radius, dr_int* leaf) {
  dr_mesh_query best;
  best.triangle = -1;
  best.value = DR_NO_CONTACT;
  best.point = dr_v3_zero();
  *leaf = -1;
  const dr_int node0 = mesh_info[4 * m], tri0 = mesh_info[4 * m + 1];
  if (mesh_info[4 * m + 2] == 0) return best;
  const dr_vec3 d = dr_sub(x1, x0);
  dr_int best_id = 0x7fffffff;
  dr_int stack[DR_BVH_STACK];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const dr_int k = stack[--top];
    if (!dr_segment_meets_node(nodes, node0 + k, x0, d, radius, dr_min_r(best.value, DR_R(1.0)))) continue;
    const dr_int first = links[2 * (node0 + k)], count = links[2 * (node0 + k) + 1];
    if (count > 0) {
      for (dr_int t = tri0 + first; t < tri0 + first + count; ++t) {
        const dr_real s = dr_sweep_triangle(dr_mesh_corner(corners, t, 0), dr_mesh_corner(corners, t, 1),
                                            dr_mesh_corner(corners, t, 2), x0, x1, radius);
        const dr_int id = tri_id[t];
        if (s <= DR_R(1.0) && dr_better(s, id, best.value, best_id)) {
          best.triangle = id;
          best.value = s;
          best_id = id;
          *leaf = t;
        }
      }
    } else if (top + 2 <= DR_BVH_STACK) {
      stack[top++] = first;
      stack[top++] = k + 1;
    }
  }
  return best;
}

#endif
