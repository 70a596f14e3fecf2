// The CUDA kernels in single precision (kernels_body.cuh with dr_real = float).
#include <cuda_runtime.h>
#include <math_constants.h>

#include "kernels/cuda/cuda_kernels.hpp"
#include "kernels/cuda/small_sort.cuh"  // CUB's block sort, outside the precision namespace

namespace drape::cuda::f32 {
#include "kernels/cuda/kernels_body.cuh"
}  // namespace drape::cuda::f32

const void* const* drape::cuda::kernel_table_f32() { return f32::table(); }
