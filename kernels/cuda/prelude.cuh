// CUDA prelude of the kernel dialect that kernels/common is written in (the OpenCL side is
// kernels/opencl/prelude.cl). Included by kernels_body.cuh inside a per-precision namespace, after
// <cuda_runtime.h>, <math_constants.h> and kernels/common/dr_constants.h: it includes
// nothing itself.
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

// Kernel entry points (kernels/common/dr_kernels.h): element-wise, the reductions (blocks
// of exactly DR_REDUCE_WG threads), and the one-pass step. The step is capped at 56
// registers in float32 (9 blocks of DR_ELEMENT_WG per SM): uncapped, the colliders' code
// lifts it to 68 registers, and the DEM gather is latency bound; float64 stays uncapped
// (a cap at 56 spills 1.4 kB a thread). The measured step (the step in reduction groups
// of DR_REDUCE_WG) is capped at 64 registers in float32: 4 blocks of 256 per SM.
#define DR_KERNEL __global__ void
#define DR_REDUCE_KERNEL __global__ void __launch_bounds__(DR_REDUCE_WG)
#ifdef DR_REAL_IS_DOUBLE
#define DR_STEP_KERNEL __global__ void __launch_bounds__(DR_ELEMENT_WG, 1)
#define DR_MEASURED_STEP_KERNEL __global__ void __launch_bounds__(DR_REDUCE_WG, 1)
#else
#define DR_STEP_KERNEL __global__ void __launch_bounds__(DR_ELEMENT_WG, 9)
#define DR_MEASURED_STEP_KERNEL __global__ void __launch_bounds__(DR_REDUCE_WG, 4)
#endif
#define DR_GLOBAL_ID (static_cast<dr_long>(blockIdx.x) * blockDim.x + threadIdx.x)
#define DR_GROUP_ID (static_cast<dr_long>(blockIdx.x))
#define DR_NUM_GROUPS (static_cast<dr_long>(gridDim.x))
#define DR_LOCAL_ID (static_cast<int>(threadIdx.x))
#define DR_LOCAL_ARRAY(type, name, size) __shared__ type name[size]
// Four ints at once (cell coordinates: 16-byte aligned).
#define dr_copy_int4(to, from) (*reinterpret_cast<int4*>(to) = *reinterpret_cast<const int4*>(from))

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
