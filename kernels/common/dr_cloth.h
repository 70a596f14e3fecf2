/* Triangle aerodynamics (feature "triangle_aero"), as cpu_reference/cpu_backend.cpp
 * (triangle_aero_share / aero_force): the force on a triangle is
 *   f = -drag * area * ((v_rel . n) n),  v_rel = mean vertex velocity - wind,
 * a third of it to each vertex. Each vertex gathers the shares of the triangles it belongs
 * to over a CSR (tri_offsets[i] .. tri_offsets[i+1] into vertex_tris), in list order: no
 * atomics, the result does not depend on thread order.
 * Storage: triangle t is tri_v[4t .. 4t+2] (vertex slots, tri_v[4t+3] unused) and
 * tri_param[t] = (wind.xyz, drag). */
#ifndef DR_CLOTH_H
#define DR_CLOTH_H

DR_INLINE dr_vec3 dr_triangle_aero_share(DR_GLOBAL const dr_real4* state, dr_long n, DR_GLOBAL const dr_int* tri_v,
                                         DR_GLOBAL const dr_real4* tri_param, dr_long t) {
  const dr_long a = tri_v[4 * t], b = tri_v[4 * t + 1], c = tri_v[4 * t + 2];
  const dr_vec3 x0 = dr_xyz(state[a]), x1 = dr_xyz(state[b]), x2 = dr_xyz(state[c]);
  const dr_vec3 cross = dr_cross(dr_sub(x1, x0), dr_sub(x2, x0));
  const dr_real twice_area = dr_norm3(cross);
  if (!(twice_area > DR_R(0.0))) return dr_v3_zero();
  const dr_vec3 normal = dr_div(cross, twice_area);
  const dr_real4 p = tri_param[t];
  const dr_vec3 vsum = dr_add(dr_add(dr_xyz(state[n + a]), dr_xyz(state[n + b])), dr_xyz(state[n + c]));
  const dr_vec3 v_rel = dr_sub(dr_div(vsum, DR_R(3.0)), dr_xyz(p));
  /* drag * (twice_area / 2) / 3 per vertex, in the oracle's order */
  const dr_real s = (((-p.w) * twice_area) / DR_R(6.0)) * dr_dot3(v_rel, normal);
  return dr_scale(s, normal);
}

/* Sum of the shares on slot i (zero when the system has no triangles). */
DR_INLINE dr_vec3 dr_aero_force_sum(DR_GLOBAL const dr_real4* state, dr_long n, dr_long i, int has_triangles,
                                    DR_GLOBAL const dr_long* tri_offsets, DR_GLOBAL const dr_int* vertex_tris,
                                    DR_GLOBAL const dr_int* tri_v, DR_GLOBAL const dr_real4* tri_param) {
  dr_vec3 f = dr_v3_zero();
  if (!has_triangles) return f;
  for (dr_long k = tri_offsets[i]; k < tri_offsets[i + 1]; ++k)
    f = dr_add(f, dr_triangle_aero_share(state, n, tri_v, tri_param, vertex_tris[k]));
  return f;
}

#endif
