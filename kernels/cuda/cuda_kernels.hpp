// The interface between the CUDA host side (host/src/backends/cuda) and the kernels
// (kernels/cuda/*.cu): one table of launchers per precision. Device arrays travel as
// untyped pointers and scalars as double; each table casts them to its dr_real. All
// launches go to the legacy default stream, so they run in order; each launcher returns
// cudaGetLastError() after its launch.
#pragma once

#include <cuda_runtime_api.h>

#include <cstdint>

namespace drape::cuda {

inline constexpr int kElementBlock = 128;  // threads per block of the element-wise kernels

// Device pointers to the static arrays, in the layout of kernels/common/dr_pack.hpp.
struct SystemArgs {
  std::int64_t n = 0;  // capacity
  const std::int64_t* link_offsets = nullptr;
  const std::int32_t* link_other = nullptr;
  const void* link_param = nullptr;
  const void* planes = nullptr;
  int n_planes = 0;
  const void* spheres = nullptr;
  int n_spheres = 0;
  void* radius = nullptr;
  const void* emitters = nullptr;
  const std::uint64_t* seeds = nullptr;
  double gravity[3] = {0, 0, 0};
  double drag = 0.0;
};

struct Kernels {
  std::size_t real_size;  // sizeof(dr_real)
  cudaError_t (*combine)(std::int64_t count, void* out, const void* base, int nterms, const void* const* terms,
                         const double* coef);
  // Reductions: `groups` blocks of DR_REDUCE_WG threads, one partial per block.
  cudaError_t (*dot_partial)(std::int64_t count, const void* a, const void* b, std::int64_t groups, double* partial);
  cudaError_t (*scaled_error_partial)(std::int64_t count, const void* e, const void* y0, const void* y1,
                                      std::int64_t groups, double* partial);
  cudaError_t (*unstable_partial)(const SystemArgs& s, const void* state, const double center[3], double limit,
                                  std::int64_t groups, long long* partial);
  cudaError_t (*kick_drift)(const SystemArgs& s, void* state, const void* deriv, double h_kick, double h_drift);
  cudaError_t (*derivative)(const SystemArgs& s, const void* state, void* deriv);
  cudaError_t (*collide)(const SystemArgs& s, const void* before, void* after, double dt);
  cudaError_t (*spawn)(const SystemArgs& s, std::int64_t count, const std::uint64_t* records, void* state);
  cudaError_t (*kill)(const SystemArgs& s, std::int64_t count, const std::int32_t* slots, void* state);
  cudaError_t (*implicit_matvec)(const SystemArgs& s, const void* state, double h, const void* in, void* out);
  cudaError_t (*implicit_rhs)(const SystemArgs& s, const void* state, double h, void* rhs);
  cudaError_t (*implicit_precondition)(const SystemArgs& s, const void* state, double h, const void* in, void* out);
  cudaError_t (*implicit_update)(const SystemArgs& s, void* state, const void* dv, double h);
};

const Kernels& kernels_f32();
const Kernels& kernels_f64();

}  // namespace drape::cuda
