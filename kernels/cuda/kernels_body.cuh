// The CUDA kernels and their launchers, for one precision: included by kernels_f32.cu and
// kernels_f64.cu inside their own namespace (DR_REAL_IS_DOUBLE set or not), so the common
// bodies compile twice without templates in the shared dialect. The kernels are thin
// wrappers: thread index -> the per-slot body of kernels/common.
#include "kernels/cuda/prelude.cuh"
// Dependency order, the same as the OpenCL embedding (CMakeLists.txt).
#include "kernels/common/dr_rng.h"
#include "kernels/common/dr_vec.h"
#include "kernels/common/dr_springs.h"
#include "kernels/common/dr_particles.h"
#include "kernels/common/dr_colliders.h"
#include "kernels/common/dr_reduce.h"

// Typed view of SystemArgs, passed to kernels by value.
struct DevSystem {
  dr_long n;
  const dr_long* link_offsets;
  const dr_int* link_other;
  const dr_real4* link_param;
  const dr_real4* planes;
  int n_planes;
  const dr_real4* spheres;
  int n_spheres;
  dr_real* radius;
  const dr_real4* emitters;
  const dr_ulong* seeds;
  dr_real drag;
  dr_vec3 gravity;
};

struct CombineTerms {
  const dr_real4* terms[DR_MAX_COMBINE_TERMS];
  dr_real coef[DR_MAX_COMBINE_TERMS];
};

static DevSystem dev_system(const SystemArgs& s) {
  DevSystem d;
  d.n = s.n;
  d.link_offsets = reinterpret_cast<const dr_long*>(s.link_offsets);
  d.link_other = reinterpret_cast<const dr_int*>(s.link_other);
  d.link_param = static_cast<const dr_real4*>(s.link_param);
  d.planes = static_cast<const dr_real4*>(s.planes);
  d.n_planes = s.n_planes;
  d.spheres = static_cast<const dr_real4*>(s.spheres);
  d.n_spheres = s.n_spheres;
  d.radius = static_cast<dr_real*>(s.radius);
  d.emitters = static_cast<const dr_real4*>(s.emitters);
  d.seeds = reinterpret_cast<const dr_ulong*>(s.seeds);
  d.drag = static_cast<dr_real>(s.drag);
  d.gravity.x = static_cast<dr_real>(s.gravity[0]);
  d.gravity.y = static_cast<dr_real>(s.gravity[1]);
  d.gravity.z = static_cast<dr_real>(s.gravity[2]);
  return d;
}

static __device__ __forceinline__ dr_long thread_index() {
  return static_cast<dr_long>(blockIdx.x) * blockDim.x + threadIdx.x;
}

// ---- kernels -------------------------------------------------------------------------

// __grid_constant__: the body indexes the terms through a pointer; without it nvcc copies
// the whole parameter struct to per-thread local memory first.
__global__ void k_combine(dr_long count, dr_real4* out, const dr_real4* base, int nterms,
                          const __grid_constant__ CombineTerms t) {
  const dr_long i = thread_index();
  if (i < count) out[i] = dr_combine_entry(base[i], t.coef, t.terms, nterms, i);
}

__global__ void __launch_bounds__(DR_REDUCE_WG) k_dot_partial(dr_long count, const dr_real4* a, const dr_real4* b,
                                                              dr_acc* partial) {
  __shared__ dr_acc buf[DR_REDUCE_WG];
  dr_dot_group(a, b, count, blockIdx.x, gridDim.x, threadIdx.x, buf, partial);
}

__global__ void __launch_bounds__(DR_REDUCE_WG) k_scaled_error_partial(dr_long count, const dr_real4* e,
                                                                       const dr_real4* y0, const dr_real4* y1,
                                                                       dr_acc* partial) {
  __shared__ dr_acc buf[DR_REDUCE_WG];
  dr_scaled_error_group(e, y0, y1, count, blockIdx.x, gridDim.x, threadIdx.x, buf, partial);
}

__global__ void __launch_bounds__(DR_REDUCE_WG) k_unstable_partial(dr_long n, const dr_real4* state, dr_acc cx,
                                                                   dr_acc cy, dr_acc cz, dr_acc limit,
                                                                   dr_long* partial) {
  __shared__ dr_long buf[DR_REDUCE_WG];
  dr_unstable_group(state, n, cx, cy, cz, limit, blockIdx.x, gridDim.x, threadIdx.x, buf, partial);
}

__global__ void k_kick_drift(DevSystem s, dr_real4* state, const dr_real4* deriv, dr_real hk, dr_real hd) {
  const dr_long i = thread_index();
  if (i < s.n) dr_kick_drift_slot(state, deriv, s.n, i, hk, hd);
}

__global__ void k_derivative(DevSystem s, const dr_real4* state, dr_real4* deriv) {
  const dr_long i = thread_index();
  if (i < s.n) dr_derivative_slot(state, deriv, s.n, i, s.gravity, s.drag, s.link_offsets, s.link_other, s.link_param);
}

__global__ void k_collide(DevSystem s, const dr_real4* before, dr_real4* after, dr_real dt) {
  const dr_long i = thread_index();
  if (i < s.n) dr_collide_slot(before, after, s.n, i, s.radius, dt, s.planes, s.n_planes, s.spheres, s.n_spheres);
}

__global__ void k_spawn(DevSystem s, dr_long count, const dr_ulong* records, dr_real4* state) {
  const dr_long r = thread_index();
  if (r >= count) return;
  const dr_ulong key = records[2 * r];
  dr_spawn_one(state, s.radius, s.n, static_cast<dr_long>(key & 0xFFFFFFFFu), static_cast<dr_uint>(key >> 32),
               records[2 * r + 1], s.emitters, s.seeds);
}

__global__ void k_kill(DevSystem s, dr_long count, const dr_int* slots, dr_real4* state) {
  const dr_long r = thread_index();
  if (r < count) dr_kill_one(state, s.n, slots[r]);
}

__global__ void k_implicit_matvec(DevSystem s, const dr_real4* state, dr_real h, const dr_real4* in, dr_real4* out) {
  const dr_long i = thread_index();
  if (i < s.n)
    out[i] = dr_implicit_matvec_slot(state, s.n, i, h, s.drag, in, s.link_offsets, s.link_other, s.link_param);
}

__global__ void k_implicit_rhs(DevSystem s, const dr_real4* state, dr_real h, dr_real4* rhs) {
  const dr_long i = thread_index();
  if (i < s.n)
    rhs[i] = dr_implicit_rhs_slot(state, s.n, i, h, s.gravity, s.drag, s.link_offsets, s.link_other, s.link_param);
}

__global__ void k_implicit_precondition(DevSystem s, const dr_real4* state, dr_real h, const dr_real4* in,
                                        dr_real4* out) {
  const dr_long i = thread_index();
  if (i < s.n)
    out[i] = dr_implicit_precondition_slot(state, s.n, i, h, s.drag, in, s.link_offsets, s.link_other, s.link_param);
}

__global__ void k_implicit_update(DevSystem s, dr_real4* state, const dr_real4* dv, dr_real h) {
  const dr_long i = thread_index();
  if (i < s.n) dr_implicit_update_slot(state, dv, s.n, i, h);
}

// ---- launchers -----------------------------------------------------------------------

static unsigned blocks_for(dr_long items) {
  return static_cast<unsigned>((items + kElementBlock - 1) / kElementBlock);
}

static cudaError_t combine(std::int64_t count, void* out, const void* base, int nterms, const void* const* terms,
                           const double* coef) {
  CombineTerms t;
  for (int k = 0; k < DR_MAX_COMBINE_TERMS; ++k) {
    const bool used = k < nterms;
    t.terms[k] = static_cast<const dr_real4*>(used ? terms[k] : base);
    t.coef[k] = static_cast<dr_real>(used ? coef[k] : 0.0);
  }
  k_combine<<<blocks_for(count), kElementBlock>>>(count, static_cast<dr_real4*>(out),
                                                  static_cast<const dr_real4*>(base), nterms, t);
  return cudaGetLastError();
}

static cudaError_t dot_partial(std::int64_t count, const void* a, const void* b, std::int64_t groups,
                               double* partial) {
  k_dot_partial<<<static_cast<unsigned>(groups), DR_REDUCE_WG>>>(count, static_cast<const dr_real4*>(a),
                                                                 static_cast<const dr_real4*>(b), partial);
  return cudaGetLastError();
}

static cudaError_t scaled_error_partial(std::int64_t count, const void* e, const void* y0, const void* y1,
                                        std::int64_t groups, double* partial) {
  k_scaled_error_partial<<<static_cast<unsigned>(groups), DR_REDUCE_WG>>>(
      count, static_cast<const dr_real4*>(e), static_cast<const dr_real4*>(y0), static_cast<const dr_real4*>(y1),
      partial);
  return cudaGetLastError();
}

static cudaError_t unstable_partial(const SystemArgs& s, const void* state, const double center[3], double limit,
                                    std::int64_t groups, long long* partial) {
  k_unstable_partial<<<static_cast<unsigned>(groups), DR_REDUCE_WG>>>(
      s.n, static_cast<const dr_real4*>(state), center[0], center[1], center[2], limit, partial);
  return cudaGetLastError();
}

static cudaError_t kick_drift(const SystemArgs& s, void* state, const void* deriv, double h_kick, double h_drift) {
  k_kick_drift<<<blocks_for(s.n), kElementBlock>>>(dev_system(s), static_cast<dr_real4*>(state),
                                                   static_cast<const dr_real4*>(deriv), static_cast<dr_real>(h_kick),
                                                   static_cast<dr_real>(h_drift));
  return cudaGetLastError();
}

static cudaError_t derivative(const SystemArgs& s, const void* state, void* deriv) {
  k_derivative<<<blocks_for(s.n), kElementBlock>>>(dev_system(s), static_cast<const dr_real4*>(state),
                                                   static_cast<dr_real4*>(deriv));
  return cudaGetLastError();
}

static cudaError_t collide(const SystemArgs& s, const void* before, void* after, double dt) {
  k_collide<<<blocks_for(s.n), kElementBlock>>>(dev_system(s), static_cast<const dr_real4*>(before),
                                                static_cast<dr_real4*>(after), static_cast<dr_real>(dt));
  return cudaGetLastError();
}

static cudaError_t spawn(const SystemArgs& s, std::int64_t count, const std::uint64_t* records, void* state) {
  k_spawn<<<blocks_for(count), kElementBlock>>>(dev_system(s), count, reinterpret_cast<const dr_ulong*>(records),
                                                static_cast<dr_real4*>(state));
  return cudaGetLastError();
}

static cudaError_t kill(const SystemArgs& s, std::int64_t count, const std::int32_t* slots, void* state) {
  k_kill<<<blocks_for(count), kElementBlock>>>(dev_system(s), count, reinterpret_cast<const dr_int*>(slots),
                                               static_cast<dr_real4*>(state));
  return cudaGetLastError();
}

static cudaError_t implicit_matvec(const SystemArgs& s, const void* state, double h, const void* in, void* out) {
  k_implicit_matvec<<<blocks_for(s.n), kElementBlock>>>(dev_system(s), static_cast<const dr_real4*>(state),
                                                        static_cast<dr_real>(h), static_cast<const dr_real4*>(in),
                                                        static_cast<dr_real4*>(out));
  return cudaGetLastError();
}

static cudaError_t implicit_rhs(const SystemArgs& s, const void* state, double h, void* rhs) {
  k_implicit_rhs<<<blocks_for(s.n), kElementBlock>>>(dev_system(s), static_cast<const dr_real4*>(state),
                                                     static_cast<dr_real>(h), static_cast<dr_real4*>(rhs));
  return cudaGetLastError();
}

static cudaError_t implicit_precondition(const SystemArgs& s, const void* state, double h, const void* in,
                                         void* out) {
  k_implicit_precondition<<<blocks_for(s.n), kElementBlock>>>(dev_system(s), static_cast<const dr_real4*>(state),
                                                              static_cast<dr_real>(h),
                                                              static_cast<const dr_real4*>(in),
                                                              static_cast<dr_real4*>(out));
  return cudaGetLastError();
}

static cudaError_t implicit_update(const SystemArgs& s, void* state, const void* dv, double h) {
  k_implicit_update<<<blocks_for(s.n), kElementBlock>>>(dev_system(s), static_cast<dr_real4*>(state),
                                                        static_cast<const dr_real4*>(dv), static_cast<dr_real>(h));
  return cudaGetLastError();
}

static const Kernels& table() {
  static const Kernels k = {sizeof(dr_real), &combine, &dot_partial, &scaled_error_partial, &unstable_partial,
                            &kick_drift, &derivative, &collide, &spawn, &kill, &implicit_matvec, &implicit_rhs,
                            &implicit_precondition, &implicit_update};
  return k;
}
