// implicit_rows8_avx2 (implicit_lanes.hpp): the float32 implicit Euler product 8 rows at a
// time. Built for every x86-64 target with a function-level target("avx2") (as
// spring_gather_avx2.cpp) and called only where the CPU has AVX2; bit for bit
// implicit_row_lanes ("avx2" does not include FMA: nothing is contracted).
#include "cpu_reference/implicit_lanes.hpp"

#include <algorithm>
#include <stdexcept>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define DRAPE_HAVE_AVX2_IMPLICIT 1
#endif

namespace drape::reference {

#if DRAPE_HAVE_AVX2_IMPLICIT

namespace {

typedef float V8 __attribute__((vector_size(32)));

// Eight 16-byte records → the vectors of their 4 components (a 4×4 transpose within each
// 128-bit half: lanes 0–3 from r[0..3], 4–7 from r[4..7]).
__attribute__((target("avx2"), always_inline)) inline void load_transposed4_8(const float* const r[8], V8& x, V8& y,
                                                                              V8& z, V8& w) {
  const __m256 a = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(r[0])), _mm_loadu_ps(r[4]), 1);
  const __m256 b = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(r[1])), _mm_loadu_ps(r[5]), 1);
  const __m256 c = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(r[2])), _mm_loadu_ps(r[6]), 1);
  const __m256 d = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(r[3])), _mm_loadu_ps(r[7]), 1);
  const __m256 ab01 = _mm256_unpacklo_ps(a, b), cd01 = _mm256_unpacklo_ps(c, d);
  const __m256 ab23 = _mm256_unpackhi_ps(a, b), cd23 = _mm256_unpackhi_ps(c, d);
  x = _mm256_shuffle_ps(ab01, cd01, _MM_SHUFFLE(1, 0, 1, 0));
  y = _mm256_shuffle_ps(ab01, cd01, _MM_SHUFFLE(3, 2, 3, 2));
  z = _mm256_shuffle_ps(ab23, cd23, _MM_SHUFFLE(1, 0, 1, 0));
  w = _mm256_shuffle_ps(ab23, cd23, _MM_SHUFFLE(3, 2, 3, 2));
}

__attribute__((target("avx2"), always_inline)) inline V8 load8(const float* a) {
  return reinterpret_cast<V8>(_mm256_loadu_ps(a));
}

__attribute__((target("avx2"), always_inline)) inline V8 select8(V8 mask, V8 if_set, V8 otherwise) {
  return reinterpret_cast<V8>(_mm256_blendv_ps(reinterpret_cast<__m256>(otherwise), reinterpret_cast<__m256>(if_set),
                                               reinterpret_cast<__m256>(mask)));
}

__attribute__((target("avx2"), always_inline)) inline V8 greater8(V8 a, V8 b) {
  return reinterpret_cast<V8>(_mm256_cmp_ps(reinterpret_cast<__m256>(a), reinterpret_cast<__m256>(b), _CMP_GT_OQ));
}

__attribute__((target("avx2"), always_inline)) inline V8 less8(V8 a, V8 b) {
  return reinterpret_cast<V8>(_mm256_cmp_ps(reinterpret_cast<__m256>(a), reinterpret_cast<__m256>(b), _CMP_LT_OQ));
}

__attribute__((target("avx2"), always_inline)) inline V8 not_equal8(V8 a, V8 b) {
  return reinterpret_cast<V8>(_mm256_cmp_ps(reinterpret_cast<__m256>(a), reinterpret_cast<__m256>(b), _CMP_NEQ_UQ));
}

__attribute__((target("avx2"), always_inline)) inline V8 and8(V8 a, V8 b) {
  return reinterpret_cast<V8>(_mm256_and_ps(reinterpret_cast<__m256>(a), reinterpret_cast<__m256>(b)));
}

__attribute__((target("avx2"), always_inline)) inline V8 andnot8(V8 a, V8 b) {  // (not a) and b
  return reinterpret_cast<V8>(_mm256_andnot_ps(reinterpret_cast<__m256>(a), reinterpret_cast<__m256>(b)));
}

__attribute__((target("avx2"), always_inline)) inline V8 max8(V8 a, V8 b) {  // a > b ? a : b (NaN → b)
  return reinterpret_cast<V8>(_mm256_max_ps(reinterpret_cast<__m256>(a), reinterpret_cast<__m256>(b)));
}

__attribute__((target("avx2"), always_inline)) inline V8 sqrt8(V8 a) {
  return reinterpret_cast<V8>(_mm256_sqrt_ps(reinterpret_cast<__m256>(a)));
}

// Eight 4-wide records at r[0] .. r[7] (consecutive) from the vectors of their components.
__attribute__((target("avx2"), always_inline)) inline void store_transposed4_8(float* r, V8 x, V8 y, V8 z, V8 w) {
  const __m256 t0 = _mm256_unpacklo_ps(reinterpret_cast<__m256>(x), reinterpret_cast<__m256>(y));
  const __m256 t1 = _mm256_unpackhi_ps(reinterpret_cast<__m256>(x), reinterpret_cast<__m256>(y));
  const __m256 t2 = _mm256_unpacklo_ps(reinterpret_cast<__m256>(z), reinterpret_cast<__m256>(w));
  const __m256 t3 = _mm256_unpackhi_ps(reinterpret_cast<__m256>(z), reinterpret_cast<__m256>(w));
  const __m256 r0 = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(1, 0, 1, 0));  // records 0 | 4
  const __m256 r1 = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(3, 2, 3, 2));  // 1 | 5
  const __m256 r2 = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(1, 0, 1, 0));  // 2 | 6
  const __m256 r3 = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(3, 2, 3, 2));  // 3 | 7
  _mm_storeu_ps(r + 0, _mm256_castps256_ps128(r0));
  _mm_storeu_ps(r + 4, _mm256_castps256_ps128(r1));
  _mm_storeu_ps(r + 8, _mm256_castps256_ps128(r2));
  _mm_storeu_ps(r + 12, _mm256_castps256_ps128(r3));
  _mm_storeu_ps(r + 16, _mm256_extractf128_ps(r0, 1));
  _mm_storeu_ps(r + 20, _mm256_extractf128_ps(r1, 1));
  _mm_storeu_ps(r + 24, _mm256_extractf128_ps(r2, 1));
  _mm_storeu_ps(r + 28, _mm256_extractf128_ps(r3, 1));
}

// Σ over the 3 components of double(a_c) · double(b_c), per lane, as (a0 b0 + a1 b1) + a2 b2.
__attribute__((target("avx2"), always_inline)) inline void dot3_double(V8 a0, V8 a1, V8 a2, V8 b0, V8 b1, V8 b2,
                                                                       double out[8]) {
  const __m256 A[3] = {reinterpret_cast<__m256>(a0), reinterpret_cast<__m256>(a1), reinterpret_cast<__m256>(a2)};
  const __m256 B[3] = {reinterpret_cast<__m256>(b0), reinterpret_cast<__m256>(b1), reinterpret_cast<__m256>(b2)};
  for (int half = 0; half < 2; ++half) {
    __m256d s = _mm256_setzero_pd();
    for (int c = 0; c < 3; ++c) {
      const __m128 a4 = half ? _mm256_extractf128_ps(A[c], 1) : _mm256_castps256_ps128(A[c]);
      const __m128 b4 = half ? _mm256_extractf128_ps(B[c], 1) : _mm256_castps256_ps128(B[c]);
      const __m256d t = _mm256_mul_pd(_mm256_cvtps_pd(a4), _mm256_cvtps_pd(b4));
      s = c == 0 ? t : _mm256_add_pd(s, t);
    }
    _mm256_storeu_pd(out + 4 * half, s);
  }
}

}  // namespace

__attribute__((target("avx2"))) void implicit_advance8_avx2(Vec4Of<float>* x, Vec4Of<float>* r, Vec4Of<float>* z,
                                                            const Vec4Of<float>* p, const Vec4Of<float>* ap,
                                                            const ImplicitBlocks<float>::Sym3* inverse, float a,
                                                            float minus_a, std::int64_t b, double rr[8],
                                                            double rz[8]) {
  constexpr int W = 8;
  const std::int64_t i0 = W * b;
  const float* xr[W];
  const float* rr_[W];
  const float* pr[W];
  const float* ar[W];
  const float* d0[W];
  const float* d1[W];
  for (int l = 0; l < W; ++l) {
    xr[l] = x[i0 + l].data();
    rr_[l] = r[i0 + l].data();
    pr[l] = p[i0 + l].data();
    ar[l] = ap[i0 + l].data();
    d0[l] = inverse[i0 + l].data();
    d1[l] = inverse[i0 + l].data() + 4;
  }
  V8 xx, xy, xz, xw, rx, ry, rz_, rw, px, py, pz, pw, qx, qy, qz, qw, s0, s1, s2, s3, s4, s5, e0, e1;
  load_transposed4_8(xr, xx, xy, xz, xw);
  load_transposed4_8(rr_, rx, ry, rz_, rw);
  load_transposed4_8(pr, px, py, pz, pw);
  load_transposed4_8(ar, qx, qy, qz, qw);
  load_transposed4_8(d0, s0, s1, s2, s3);
  load_transposed4_8(d1, s4, s5, e0, e1);
  const V8 av = {a, a, a, a, a, a, a, a}, mv = {minus_a, minus_a, minus_a, minus_a, minus_a, minus_a, minus_a, minus_a};
  xx = xx + av * px;
  xy = xy + av * py;
  xz = xz + av * pz;
  rx = rx + mv * qx;
  ry = ry + mv * qy;
  rz_ = rz_ + mv * qz;
  const V8 z0 = s0 * rx + s3 * ry + s4 * rz_;
  const V8 z1 = s3 * rx + s1 * ry + s5 * rz_;
  const V8 z2 = s4 * rx + s5 * ry + s2 * rz_;
  const V8 zero = {0, 0, 0, 0, 0, 0, 0, 0};
  store_transposed4_8(x[i0].data(), xx, xy, xz, xw);
  store_transposed4_8(r[i0].data(), rx, ry, rz_, rw);
  store_transposed4_8(z[i0].data(), z0, z1, z2, zero);
  dot3_double(rx, ry, rz_, rx, ry, rz_, rr);
  dot3_double(rx, ry, rz_, z0, z1, z2, rz);
}

__attribute__((target("avx2"))) void implicit_assemble8_avx2(const Vec4Of<float>* s, std::int64_t n,
                                                             const LaneLinks& L, const LinkParams<float>* params,
                                                             float h, float h2, std::int64_t b, float D[12][8],
                                                             float f[3][8], std::array<float, 4>* rec) {
  constexpr int W = LaneLinks::kLanes;
  const Vec4Of<float>* v = s + n;
  const float* xr[W];
  const float* vr[W];
  const float* qr[W];
  for (int l = 0; l < W; ++l) {
    const std::int64_t i = std::min<std::int64_t>(W * b + l, n - 1);
    xr[l] = s[i].data();
    vr[l] = v[i].data();
  }
  V8 xix, xiy, xiz, xiw, vix, viy, viz, viw;
  load_transposed4_8(xr, xix, xiy, xiz, xiw);
  load_transposed4_8(vr, vix, viy, viz, viw);
  const V8 zero = {0, 0, 0, 0, 0, 0, 0, 0};
  const V8 one = zero + 1.0f, hv = zero + h, h2v = zero + h2;
  const V8 free_i = and8(not_equal8(xiw, zero), not_equal8(viw, zero));
  V8 D0 = load8(D[0]), D1 = load8(D[1]), D2 = load8(D[2]), D3 = load8(D[3]), D4 = load8(D[4]), D5 = load8(D[5]);
  V8 M0 = load8(D[6]), M1 = load8(D[7]), M2 = load8(D[8]), M3 = load8(D[9]), M4 = load8(D[10]), M5 = load8(D[11]);
  V8 f0 = load8(f[0]), f1 = load8(f[1]), f2 = load8(f[2]);
  const std::int64_t first = L.first[static_cast<std::size_t>(b)];
  const std::int32_t most = L.most[static_cast<std::size_t>(b)];
  for (std::int32_t k = 0; k < most; ++k) {
    const std::int64_t e = first + static_cast<std::int64_t>(k) * W;
    const PackedLink* links = L.links.data() + e;
    for (int l = 0; l < W; ++l) {
      xr[l] = s[links[l].other].data();
      vr[l] = v[links[l].other].data();
      qr[l] = &params[links[l].param].rest_length;
    }
    V8 xjx, xjy, xjz, xjw, vjx, vjy, vjz, vjw, rest, stiff, damp, unused;
    load_transposed4_8(xr, xjx, xjy, xjz, xjw);
    load_transposed4_8(vr, vjx, vjy, vjz, vjw);
    load_transposed4_8(qr, rest, stiff, damp, unused);
    // From here on as implicit_link_share, 8 lanes wide (float: sum3(a, b, c) = a + (b + c)).
    const V8 d0 = xix - xjx, d1 = xiy - xjy, d2 = xiz - xjz;
    const V8 l = sqrt8(d0 * d0 + (d1 * d1 + d2 * d2));
    const V8 valid = and8(greater8(l, zero), free_i);
    const V8 n0 = d0 / l, n1 = d1 / l, n2 = d2 / l;
    const V8 dv0 = vix - vjx, dv1 = viy - vjy, dv2 = viz - vjz;
    const V8 fs = stiff * (rest - l) - damp * (dv0 * n0 + (dv1 * n1 + dv2 * n2));
    f0 = select8(valid, f0 + fs * n0, f0);
    f1 = select8(valid, f1 + fs * n1, f1);
    f2 = select8(valid, f2 + fs * n2, f2);
    V8 lat = one - rest / l;
    lat = select8(less8(lat, zero), zero, lat);
    const V8 nn00 = n0 * n0, nn11 = n1 * n1, nn22 = n2 * n2, nn01 = n0 * n1, nn02 = n0 * n2, nn12 = n1 * n2;
    const V8 k00 = stiff * (nn00 + lat * (one - nn00)), k11 = stiff * (nn11 + lat * (one - nn11)),
             k22 = stiff * (nn22 + lat * (one - nn22)), k01 = stiff * (nn01 + lat * (zero - nn01)),
             k02 = stiff * (nn02 + lat * (zero - nn02)), k12 = stiff * (nn12 + lat * (zero - nn12));
    f0 = select8(valid, f0 - ((hv * k00) * dv0 + ((hv * k01) * dv1 + (hv * k02) * dv2)), f0);
    f1 = select8(valid, f1 - ((hv * k01) * dv0 + ((hv * k11) * dv1 + (hv * k12) * dv2)), f1);
    f2 = select8(valid, f2 - ((hv * k02) * dv0 + ((hv * k12) * dv1 + (hv * k22) * dv2)), f2);
    const V8 hk = h2v * stiff;
    const V8 alpha = hv * damp + hk * (one - lat);
    const V8 beta = hk * lat;
    const V8 an0 = alpha * n0, an1 = alpha * n1, an2 = alpha * n2;
    D0 = select8(valid, D0 + (an0 * n0 + beta), D0);
    D1 = select8(valid, D1 + (an1 * n1 + beta), D1);
    D2 = select8(valid, D2 + (an2 * n2 + beta), D2);
    D3 = select8(valid, D3 + an0 * n1, D3);
    D4 = select8(valid, D4 + an0 * n2, D4);
    D5 = select8(valid, D5 + an1 * n2, D5);
    const V8 j_free = and8(not_equal8(xjw, zero), not_equal8(vjw, zero));
    const V8 keep = and8(valid, j_free);
    const V8 fixed = andnot8(j_free, valid);  // valid and j not free
    M0 = select8(fixed, M0 + (an0 * n0 + beta), M0);
    M1 = select8(fixed, M1 + (an1 * n1 + beta), M1);
    M2 = select8(fixed, M2 + (an2 * n2 + beta), M2);
    M3 = select8(fixed, M3 + an0 * n1, M3);
    M4 = select8(fixed, M4 + an0 * n2, M4);
    M5 = select8(fixed, M5 + an1 * n2, M5);
    const V8 root = sqrt8(max8(alpha, zero));
    float* g = rec[e].data();
    _mm256_storeu_ps(g, reinterpret_cast<__m256>(select8(keep, root * n0, zero)));
    _mm256_storeu_ps(g + W, reinterpret_cast<__m256>(select8(keep, root * n1, zero)));
    _mm256_storeu_ps(g + 2 * W, reinterpret_cast<__m256>(select8(keep, root * n2, zero)));
    _mm256_storeu_ps(g + 3 * W, reinterpret_cast<__m256>(select8(keep, beta, zero)));
  }
  _mm256_storeu_ps(D[0], reinterpret_cast<__m256>(D0));
  _mm256_storeu_ps(D[1], reinterpret_cast<__m256>(D1));
  _mm256_storeu_ps(D[2], reinterpret_cast<__m256>(D2));
  _mm256_storeu_ps(D[3], reinterpret_cast<__m256>(D3));
  _mm256_storeu_ps(D[4], reinterpret_cast<__m256>(D4));
  _mm256_storeu_ps(D[5], reinterpret_cast<__m256>(D5));
  _mm256_storeu_ps(D[6], reinterpret_cast<__m256>(M0));
  _mm256_storeu_ps(D[7], reinterpret_cast<__m256>(M1));
  _mm256_storeu_ps(D[8], reinterpret_cast<__m256>(M2));
  _mm256_storeu_ps(D[9], reinterpret_cast<__m256>(M3));
  _mm256_storeu_ps(D[10], reinterpret_cast<__m256>(M4));
  _mm256_storeu_ps(D[11], reinterpret_cast<__m256>(M5));
  _mm256_storeu_ps(f[0], reinterpret_cast<__m256>(f0));
  _mm256_storeu_ps(f[1], reinterpret_cast<__m256>(f1));
  _mm256_storeu_ps(f[2], reinterpret_cast<__m256>(f2));
}

__attribute__((target("avx2"))) void implicit_rows8_avx2(const Vec4Of<float>* p, std::int64_t n, const LaneLinks& L,
                                                         const std::int32_t* other,
                                                         const ImplicitBlocks<float>::Sym3* diag,
                                                         const std::array<float, 4>* rec, std::int64_t b,
                                                         float out[3][8]) {
  constexpr int W = LaneLinks::kLanes;
  const float* pr[W];
  const float* d0r[W];
  const float* d1r[W];
  for (int l = 0; l < W; ++l) {
    const std::int64_t i = std::min<std::int64_t>(W * b + l, n - 1);
    pr[l] = p[i].data();
    d0r[l] = diag[i].data();
    d1r[l] = diag[i].data() + 4;  // xz, yz and two reals of the next entry
  }
  V8 px, py, pz, pw, d0, d1, d2, d3, d4, d5, e0, e1;
  load_transposed4_8(pr, px, py, pz, pw);
  load_transposed4_8(d0r, d0, d1, d2, d3);
  load_transposed4_8(d1r, d4, d5, e0, e1);
  V8 r0 = d0 * px + d3 * py + d4 * pz;
  V8 r1 = d3 * px + d1 * py + d5 * pz;
  V8 r2 = d4 * px + d5 * py + d2 * pz;
  const std::int64_t first = L.first[static_cast<std::size_t>(b)];
  const std::int32_t most = L.most[static_cast<std::size_t>(b)];
  for (std::int32_t k = 0; k < most; ++k) {
    const std::int64_t e = first + static_cast<std::int64_t>(k) * W;
    const std::int32_t* o = other + e;
    for (int l = 0; l < W; ++l) pr[l] = p[o[l]].data();
    V8 qx, qy, qz, qw;
    load_transposed4_8(pr, qx, qy, qz, qw);
    const float* g = rec[e].data();
    const V8 ux = load8(g), uy = load8(g + W), uz = load8(g + 2 * W), be = load8(g + 3 * W);
    const V8 dx = px - qx, dy = py - qy, dz = pz - qz;
    const V8 s = ux * dx + uy * dy + uz * dz;
    r0 = r0 + (be * dx + ux * s);
    r1 = r1 + (be * dy + uy * s);
    r2 = r2 + (be * dz + uz * s);
  }
  for (int l = 0; l < W; ++l) {
    out[0][l] = r0[l];
    out[1][l] = r1[l];
    out[2][l] = r2[l];
  }
}

#else

void implicit_assemble8_avx2(const Vec4Of<float>*, std::int64_t, const LaneLinks&, const LinkParams<float>*, float,
                             float, std::int64_t, float (*)[8], float (*)[8], std::array<float, 4>*) {
  throw std::logic_error("implicit_assemble8_avx2: not built for this target");
}

void implicit_advance8_avx2(Vec4Of<float>*, Vec4Of<float>*, Vec4Of<float>*, const Vec4Of<float>*,
                            const Vec4Of<float>*, const ImplicitBlocks<float>::Sym3*, float, float, std::int64_t,
                            double*, double*) {
  throw std::logic_error("implicit_advance8_avx2: not built for this target");
}

void implicit_rows8_avx2(const Vec4Of<float>*, std::int64_t, const LaneLinks&, const std::int32_t*,
                         const ImplicitBlocks<float>::Sym3*,
                         const std::array<float, 4>*, std::int64_t, float (*)[8]) {
  throw std::logic_error("implicit_rows8_avx2: not built for this target");
}

#endif

}  // namespace drape::reference
