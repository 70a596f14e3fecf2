// CUDA prelude of the shared kernel dialect (see DESIGN.md, "Sharing kernel code between
// CUDA and OpenCL"). Included by kernels_body.cuh inside a per-precision namespace, after
// <cuda_runtime.h> and <math_constants.h>: it includes nothing itself.
//   DR_REAL_IS_DOUBLE defined: dr_real = double, else float.
// Reductions always accumulate in double (every CUDA device has fp64), as the oracle does.
// The CUDA sources are built with --fmad=false (CMakeLists.txt): no contraction into
// fused multiply-add, so results agree with the oracle (which has none) to the ulp.
#ifndef __CUDACC__
#error "kernels/cuda/prelude.cuh is for nvcc only"
#endif

#define DR_GLOBAL
#define DR_LOCAL
#define DR_INLINE static __device__ __forceinline__
#define DR_LOCAL_BARRIER() __syncthreads()

typedef int dr_int;
typedef unsigned int dr_uint;
typedef long long dr_long;
typedef unsigned long long dr_ulong;

#ifdef DR_REAL_IS_DOUBLE
typedef double dr_real;
// CUDA 13 deprecates double4 for explicitly aligned variants; 32-byte alignment matches
// the host layout (4 doubles per entry) and allows the widest loads.
#if CUDART_VERSION >= 13000
typedef double4_32a dr_real4;
#define dr_make_real4(a, b, c, d) make_double4_32a((a), (b), (c), (d))
#else
typedef double4 dr_real4;
#define dr_make_real4(a, b, c, d) make_double4((a), (b), (c), (d))
#endif
#define DR_R(x) (x)
#define dr_sqrt(x) sqrt(x)
#define dr_cos(x) cos(x)
#define dr_sin(x) sin(x)
#define dr_fabs(x) fabs(x)
#define dr_floor(x) floor(x)
#else
typedef float dr_real;
typedef float4 dr_real4;
#define dr_make_real4(a, b, c, d) make_float4((a), (b), (c), (d))
#define DR_R(x) (x##f)
#define dr_sqrt(x) sqrtf(x)
#define dr_cos(x) cosf(x)
#define dr_sin(x) sinf(x)
#define dr_fabs(x) fabsf(x)
#define dr_floor(x) floorf(x)
#endif

#define DR_ACC_IS_DOUBLE 1
typedef double dr_acc;
#define DR_ACC_INF CUDART_INF
#define dr_fabs_acc(x) fabs(x)
#define dr_sqrt_acc(x) sqrt(x)
#define dr_isfinite(x) isfinite(x)
#define dr_isnan(x) isnan(x)
#define dr_mulhi_u32(a, b) __umulhi((a), (b))
