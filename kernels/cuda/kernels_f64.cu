// The CUDA kernels in double precision (kernels_body.cuh with dr_real = double).
#include <cuda_runtime.h>
#include <math_constants.h>

#include "kernels/cuda/cuda_kernels.hpp"
#include "kernels/cuda/small_sort.cuh"  // CUB's block sort, outside the precision namespace

namespace drape::cuda::f64 {
#define DR_REAL_IS_DOUBLE
#include "kernels/cuda/kernels_body.cuh"
}  // namespace drape::cuda::f64

const void* const* drape::cuda::kernel_table_f64() { return f64::table(); }
