/* OpenCL C prelude of the kernel dialect that kernels/common is written in (the CUDA side
 * is kernels/cuda/prelude.cuh). The host compiles this prelude, the kernels/common headers
 * and radix_sort.cl as one source with:
 *   -DDR_REAL_IS_DOUBLE   dr_real = double (needs cl_khr_fp64), else float
 *   -DDR_ACC_IS_DOUBLE    reductions accumulate in double (set whenever the device has
 *                         fp64, also for float32 states: matches the oracle, which
 *                         reduces in double)
 *   -DDR_REDUCE_WG=<n>    work-group size of the reduction kernels (power of two; default:
 *                         dr_constants.h) */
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

/* Kernel entry points (dr_kernels.h): element-wise, the reductions (groups of exactly
 * DR_REDUCE_WG items), and the one-pass step (the CUDA side bounds its registers). */
#define DR_KERNEL __kernel void
#define DR_REDUCE_KERNEL __kernel __attribute__((reqd_work_group_size(DR_REDUCE_WG, 1, 1))) void
#define DR_STEP_KERNEL __kernel void
#define DR_MEASURED_STEP_KERNEL DR_REDUCE_KERNEL
#define DR_GLOBAL_ID ((dr_long)get_global_id(0))
#define DR_GROUP_ID ((dr_long)get_group_id(0))
#define DR_NUM_GROUPS ((dr_long)get_num_groups(0))
#define DR_LOCAL_ID ((int)get_local_id(0))
#define DR_LOCAL_ARRAY(type, name, size) __local type name[size]
/* Four ints at once (cell coordinates: 16-byte aligned). */
#define dr_copy_int4(to, from) vstore4(vload4(0, (from)), 0, (to))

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
