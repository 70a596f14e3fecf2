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

}  // namespace

__attribute__((target("avx2"))) void implicit_rows8_avx2(const Vec4Of<float>* p, std::int64_t n, const LaneLinks& L,
                                                         const ImplicitBlocks<float>::Diagonal* diag,
                                                         const std::array<float, 4>* rec, std::int64_t b,
                                                         float out[3][8]) {
  constexpr int W = LaneLinks::kLanes;
  const float* pr[W];
  const float* d0r[W];
  const float* d1r[W];
  for (int l = 0; l < W; ++l) {
    const std::int64_t i = std::min<std::int64_t>(W * b + l, n - 1);
    pr[l] = p[i].data();
    d0r[l] = diag[i].d;
    d1r[l] = diag[i].d + 4;  // xz, yz and the first two entries of the inverse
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
    const PackedLink* links = L.links.data() + e;
    for (int l = 0; l < W; ++l) pr[l] = p[links[l].other].data();
    V8 qx, qy, qz, qw;
    load_transposed4_8(pr, qx, qy, qz, qw);
    const float* g = rec[e].data();
    const V8 ux = load8(g), uy = load8(g + W), uz = load8(g + 2 * W), be = load8(g + 3 * W);
    const V8 s = ux * qx + uy * qy + uz * qz;
    r0 = r0 - (be * qx + ux * s);
    r1 = r1 - (be * qy + uy * s);
    r2 = r2 - (be * qz + uz * s);
  }
  for (int l = 0; l < W; ++l) {
    out[0][l] = r0[l];
    out[1][l] = r1[l];
    out[2][l] = r2[l];
  }
}

#else

void implicit_rows8_avx2(const Vec4Of<float>*, std::int64_t, const LaneLinks&, const ImplicitBlocks<float>::Diagonal*,
                         const std::array<float, 4>*, std::int64_t, float (*)[8]) {
  throw std::logic_error("implicit_rows8_avx2: not built for this target");
}

#endif

}  // namespace drape::reference
