// spring_forces8_avx2 (lane_links.hpp): the float32 spring gather 8 slots at a time. Built
// for every x86-64 target with a function-level target("avx2") (no -mavx2 for the rest of
// the library, which must run on any x86-64) and taken only where the CPU has AVX2.
// Bit for bit spring_forces4 (spring_gather.hpp): "avx2" does not include FMA, so no
// multiply-add is contracted.
#include "cpu_reference/lane_links.hpp"

#include <stdexcept>

#include "cpu_reference/spring_gather.hpp"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define DRAPE_HAVE_AVX2_GATHER 1
#endif

namespace drape::reference {

#if DRAPE_HAVE_AVX2_GATHER

bool cpu_has_avx2() {
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
}

namespace {

typedef float V8 __attribute__((vector_size(32)));

// Eight 16-byte records (x, y, z, w) → the vectors of their x, y and z: lanes 0–3 in the
// low 128 bits, 4–7 in the high ones, then a 4×4 transpose within each half.
__attribute__((target("avx2"), always_inline)) inline void load_transposed3_8(const float* const r[8], V8& x, V8& y,
                                                                              V8& z) {
  const __m256 a = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(r[0])), _mm_loadu_ps(r[4]), 1);
  const __m256 b = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(r[1])), _mm_loadu_ps(r[5]), 1);
  const __m256 c = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(r[2])), _mm_loadu_ps(r[6]), 1);
  const __m256 d = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(r[3])), _mm_loadu_ps(r[7]), 1);
  const __m256 ab01 = _mm256_unpacklo_ps(a, b), cd01 = _mm256_unpacklo_ps(c, d);  // a0 b0 a1 b1 | c0 d0 c1 d1
  const __m256 ab23 = _mm256_unpackhi_ps(a, b), cd23 = _mm256_unpackhi_ps(c, d);  // a2 b2 a3 b3 | c2 d2 c3 d3
  x = _mm256_shuffle_ps(ab01, cd01, _MM_SHUFFLE(1, 0, 1, 0));                   // a0 b0 c0 d0
  y = _mm256_shuffle_ps(ab01, cd01, _MM_SHUFFLE(3, 2, 3, 2));                   // a1 b1 c1 d1
  z = _mm256_shuffle_ps(ab23, cd23, _MM_SHUFFLE(1, 0, 1, 0));                   // a2 b2 c2 d2
}

}  // namespace

__attribute__((target("avx2"))) void spring_forces8_avx2(const Vec4Of<float>* s, std::int64_t n, const LaneLinks& L,
                                                         const LinkParams<float>* params, std::int64_t b,
                                                         float force[3][8]) {
  constexpr int W = LaneLinks::kLanes;
  const std::int32_t most = L.most[static_cast<std::size_t>(b)];
  const PackedLink* links = L.links.data() + L.first[static_cast<std::size_t>(b)];
  const Vec4Of<float>* v = s + n;
  const float* xr[W];
  const float* vr[W];
  for (int l = 0; l < W; ++l) {
    const std::int64_t i = std::min<std::int64_t>(W * b + l, n - 1);
    xr[l] = s[i].data();
    vr[l] = v[i].data();
  }
  V8 xix, xiy, xiz, vix, viy, viz;
  load_transposed3_8(xr, xix, xiy, xiz);
  load_transposed3_8(vr, vix, viy, viz);
  const V8 zero = {0, 0, 0, 0, 0, 0, 0, 0};
  V8 fx = zero, fy = zero, fz = zero;
  for (std::int32_t k = 0; k < most; ++k) {
    const PackedLink* p = links + static_cast<std::ptrdiff_t>(k) * W;
    const float* q[W];
    for (int l = 0; l < W; ++l) {
      xr[l] = s[p[l].other].data();
      vr[l] = v[p[l].other].data();
      q[l] = &params[p[l].param].rest_length;
    }
    V8 xjx, xjy, xjz, vjx, vjy, vjz, rest, stiff, damp;
    load_transposed3_8(xr, xjx, xjy, xjz);
    load_transposed3_8(vr, vjx, vjy, vjz);
    load_transposed3_8(q, rest, stiff, damp);
    // From here on as spring_forces4, 8 lanes wide.
    const V8 dx = xix - xjx, dy = xiy - xjy, dz = xiz - xjz;
    V8 len;
    sum3(len, dx * dx, dy * dy, dz * dz);
    len = _mm256_sqrt_ps(len);
    const V8 nx = dx / len, ny = dy / len, nz = dz / len;
    const V8 elastic = stiff * (rest - len);
    const V8 ux = vix - vjx, uy = viy - vjy, uz = viz - vjz;
    V8 along;
    sum3(along, ux * nx, uy * ny, uz * nz);
    const V8 coef = elastic - damp * along;
    const auto take = len > zero;  // padding links have zero length
    fx += take ? coef * nx : zero;
    fy += take ? coef * ny : zero;
    fz += take ? coef * nz : zero;
  }
  for (int l = 0; l < W; ++l) {
    force[0][l] = fx[l];
    force[1][l] = fy[l];
    force[2][l] = fz[l];
  }
}

#else

bool cpu_has_avx2() { return false; }

void spring_forces8_avx2(const Vec4Of<float>*, std::int64_t, const LaneLinks&, const LinkParams<float>*, std::int64_t,
                         float[3][8]) {
  throw std::logic_error("spring_forces8_avx2 called on a build without it");
}

#endif

}  // namespace drape::reference
