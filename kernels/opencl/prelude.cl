/* OpenCL C prelude of the shared kernel dialect (see DESIGN.md, "Sharing kernel code
 * between CUDA and OpenCL"). The host compiles prelude + the kernels/common headers + kernels.cl
 * as one source with:
 *   -DDR_REAL_IS_DOUBLE   dr_real = double (needs cl_khr_fp64), else float
 *   -DDR_ACC_IS_DOUBLE    reductions accumulate in double (set whenever the device has
 *                         fp64, also for float32 states: matches the oracle, which
 *                         reduces in double)
 *   -DDR_REDUCE_WG=<n>    work-group size of the reduction kernels (power of two) */
#if defined(DR_REAL_IS_DOUBLE) || defined(DR_ACC_IS_DOUBLE)
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#endif
/* No contraction into fused multiply-add: the oracle (plain x86-64 C++) has none, and
 * float64 results should agree with it to a few ulp. */
#pragma OPENCL FP_CONTRACT OFF

#define DR_GLOBAL __global
#define DR_LOCAL __local
#define DR_INLINE static inline
#define DR_LOCAL_BARRIER() barrier(CLK_LOCAL_MEM_FENCE)

typedef int dr_int;
typedef uint dr_uint;
typedef long dr_long;
typedef ulong dr_ulong;

#ifdef DR_REAL_IS_DOUBLE
typedef double dr_real;
typedef double4 dr_real4;
#define DR_R(x) (x)
#else
typedef float dr_real;
typedef float4 dr_real4;
#define DR_R(x) (x##f)
#endif

#ifdef DR_ACC_IS_DOUBLE
typedef double dr_acc;
#else
typedef float dr_acc;
#endif
#define DR_ACC_INF ((dr_acc)INFINITY)

#define dr_make_real4(a, b, c, d) ((dr_real4)((a), (b), (c), (d)))
#define dr_sqrt(x) sqrt(x)
#define dr_cos(x) cos(x)
#define dr_sin(x) sin(x)
#define dr_fabs(x) fabs(x)
#define dr_floor(x) floor(x)
#define dr_fabs_acc(x) fabs(x)
#define dr_sqrt_acc(x) sqrt(x)
#define dr_isfinite(x) isfinite(x)
#define dr_isnan(x) isnan(x)
#define dr_mulhi_u32(a, b) mul_hi((uint)(a), (uint)(b))
