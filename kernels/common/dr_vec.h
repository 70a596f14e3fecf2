/* Small 3-vector and 3x3 helpers for the shared kernel dialect.
 * OpenCL C has vector operators but CUDA's float4/double4 have none, so the common code
 * works on a plain struct through functions. Every helper evaluates in the same order as
 * the Eigen expression it stands for in cpu_reference/ (no fused multiply-add: the
 * preludes turn contraction off), so that results agree with the oracle to an ulp. */
#ifndef DR_VEC_H
#define DR_VEC_H

/* A sum of three terms in the order the oracle's Eigen reductions (dot, squaredNorm,
 * norm, 3x3 products, sum) use on x86-64/SSE2 with Eigen 3.4: double is vectorised in
 * packets of 2, giving (a + b) + c; float has no 3-wide packet and uses the unrolled
 * tree a + (b + c). Matching it makes float32 agree bit for bit on most entries instead
 * of drifting by an ulp wherever sums cancel (spring forces, contacts). */
/* A 3x3 matrix times a vector: with double, Eigen computes rows 0-1 as one packet
 * (column by column: (a + b) + c) and row 2 as a scalar tail (the tree a + (b + c)). */
#ifdef DR_REAL_IS_DOUBLE
#define DR_SUM3(a, b, c) (((a) + (b)) + (c))
#define DR_SUM3_ROW2(a, b, c) ((a) + ((b) + (c)))
#else
#define DR_SUM3(a, b, c) ((a) + ((b) + (c)))
#define DR_SUM3_ROW2(a, b, c) ((a) + ((b) + (c)))
#endif

typedef struct {
  dr_real x, y, z;
} dr_vec3;

/* Row-major 3x3 block (r0 = first row). */
typedef struct {
  dr_vec3 r0, r1, r2;
} dr_mat3;

DR_INLINE dr_vec3 dr_v3(dr_real x, dr_real y, dr_real z) {
  dr_vec3 r;
  r.x = x;
  r.y = y;
  r.z = z;
  return r;
}
DR_INLINE dr_vec3 dr_v3_zero(void) { return dr_v3(DR_R(0.0), DR_R(0.0), DR_R(0.0)); }
DR_INLINE dr_vec3 dr_xyz(dr_real4 a) { return dr_v3(a.x, a.y, a.z); }
DR_INLINE dr_real4 dr_with_w(dr_vec3 a, dr_real w) { return dr_make_real4(a.x, a.y, a.z, w); }

DR_INLINE dr_vec3 dr_add(dr_vec3 a, dr_vec3 b) { return dr_v3(a.x + b.x, a.y + b.y, a.z + b.z); }
DR_INLINE dr_vec3 dr_sub(dr_vec3 a, dr_vec3 b) { return dr_v3(a.x - b.x, a.y - b.y, a.z - b.z); }
/* s * a */
DR_INLINE dr_vec3 dr_scale(dr_real s, dr_vec3 a) { return dr_v3(s * a.x, s * a.y, s * a.z); }
/* a / s, component by component (Eigen divides, it does not multiply by 1/s) */
DR_INLINE dr_vec3 dr_div(dr_vec3 a, dr_real s) { return dr_v3(a.x / s, a.y / s, a.z / s); }
/* a + s * b */
DR_INLINE dr_vec3 dr_add_scaled(dr_vec3 a, dr_real s, dr_vec3 b) {
  return dr_v3(a.x + s * b.x, a.y + s * b.y, a.z + s * b.z);
}
/* a.xyz + s * b, a.w kept: the update of the integrators' and CG's vectors */
DR_INLINE dr_real4 dr_add_scaled4(dr_real4 a, dr_real s, dr_vec3 b) {
  a.x += s * b.x;
  a.y += s * b.y;
  a.z += s * b.z;
  return a;
}
DR_INLINE dr_real dr_dot3(dr_vec3 a, dr_vec3 b) { return DR_SUM3(a.x * b.x, a.y * b.y, a.z * b.z); }
DR_INLINE dr_real dr_norm3(dr_vec3 a) { return dr_sqrt(dr_dot3(a, a)); }
DR_INLINE dr_vec3 dr_cross(dr_vec3 a, dr_vec3 b) {
  return dr_v3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
/* std::max semantics (returns a when either is NaN and a is first), as the oracle uses. */
DR_INLINE dr_real dr_max_r(dr_real a, dr_real b) { return (a < b) ? b : a; }
/* std::min semantics: (b < a) ? b : a. */
DR_INLINE dr_real dr_min_r(dr_real a, dr_real b) { return (b < a) ? b : a; }

/* Component k (0, 1, 2) of a vector, and a copy with component k replaced. */
DR_INLINE dr_real dr_v3_get(dr_vec3 a, int k) { return k == 0 ? a.x : (k == 1 ? a.y : a.z); }
DR_INLINE dr_vec3 dr_v3_set(dr_vec3 a, int k, dr_real v) {
  if (k == 0) a.x = v;
  else if (k == 1) a.y = v;
  else a.z = v;
  return a;
}

DR_INLINE dr_mat3 dr_mat3_zero(void) {
  dr_mat3 m;
  m.r0 = dr_v3_zero();
  m.r1 = dr_v3_zero();
  m.r2 = dr_v3_zero();
  return m;
}
DR_INLINE dr_mat3 dr_mat3_add(dr_mat3 a, dr_mat3 b) {
  dr_mat3 m;
  m.r0 = dr_add(a.r0, b.r0);
  m.r1 = dr_add(a.r1, b.r1);
  m.r2 = dr_add(a.r2, b.r2);
  return m;
}
/* m * v */
DR_INLINE dr_vec3 dr_mat3_mul(dr_mat3 m, dr_vec3 v) {
  return dr_v3(DR_SUM3(m.r0.x * v.x, m.r0.y * v.y, m.r0.z * v.z), DR_SUM3(m.r1.x * v.x, m.r1.y * v.y, m.r1.z * v.z),
               DR_SUM3_ROW2(m.r2.x * v.x, m.r2.y * v.y, m.r2.z * v.z));
}
/* (s * m) * v: the scale is applied to each coefficient first, as Eigen's lazy product does */
DR_INLINE dr_vec3 dr_mat3_scaled_mul(dr_real s, dr_mat3 m, dr_vec3 v) {
  return dr_v3(DR_SUM3((s * m.r0.x) * v.x, (s * m.r0.y) * v.y, (s * m.r0.z) * v.z),
               DR_SUM3((s * m.r1.x) * v.x, (s * m.r1.y) * v.y, (s * m.r1.z) * v.z),
               DR_SUM3_ROW2((s * m.r2.x) * v.x, (s * m.r2.y) * v.y, (s * m.r2.z) * v.z));
}

/* inverse(m) * v by cofactors, in the order of Eigen's 3x3 inverse (det from the first
 * column's cofactors, then every cofactor times 1/det). */
DR_INLINE dr_real dr_cof(dr_real a, dr_real b, dr_real c, dr_real d) { return a * d - b * c; }
DR_INLINE dr_vec3 dr_mat3_solve(dr_mat3 m, dr_vec3 v) {
  /* c_ij: cofactor of entry (i, j) */
  const dr_real c00 = dr_cof(m.r1.y, m.r1.z, m.r2.y, m.r2.z);
  const dr_real c10 = dr_cof(m.r2.y, m.r2.z, m.r0.y, m.r0.z);
  const dr_real c20 = dr_cof(m.r0.y, m.r0.z, m.r1.y, m.r1.z);
  const dr_real det = DR_SUM3(c00 * m.r0.x, c10 * m.r1.x, c20 * m.r2.x);
  const dr_real inv = DR_R(1.0) / det;
  const dr_real c01 = dr_cof(m.r1.z, m.r1.x, m.r2.z, m.r2.x);
  const dr_real c11 = dr_cof(m.r2.z, m.r2.x, m.r0.z, m.r0.x);
  const dr_real c21 = dr_cof(m.r0.z, m.r0.x, m.r1.z, m.r1.x);
  const dr_real c02 = dr_cof(m.r1.x, m.r1.y, m.r2.x, m.r2.y);
  const dr_real c12 = dr_cof(m.r2.x, m.r2.y, m.r0.x, m.r0.y);
  const dr_real c22 = dr_cof(m.r0.x, m.r0.y, m.r1.x, m.r1.y);
  /* inverse(i, j) = c_ji / det */
  dr_mat3 a;
  a.r0 = dr_v3(c00 * inv, c10 * inv, c20 * inv);
  a.r1 = dr_v3(c01 * inv, c11 * inv, c21 * inv);
  a.r2 = dr_v3(c02 * inv, c12 * inv, c22 * inv);
  return dr_mat3_mul(a, v);
}

#endif
