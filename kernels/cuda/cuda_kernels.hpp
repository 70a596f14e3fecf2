// The interface between the CUDA adapter (host/src/backends/cuda) and the kernels
// (kernels/cuda/*.cu): one launch table per precision, and the broad phase's key sort.
#pragma once

#include <cuda_runtime_api.h>

#include <cstddef>
#include <cstdint>

namespace drape::cuda {

// One thread block's sort (small_sort.cuh): up to kSmallSortPairs (key, index) pairs, which
// is also the largest sortable range of the one-block broad phase (small_broad_phase.cuh).
inline constexpr int kSmallSortThreads = 256, kSmallSortItems = 8;
inline constexpr std::int64_t kSmallSortPairs = kSmallSortThreads * kSmallSortItems;

// The kernels' addresses for cudaLaunchKernel, indexed by the kernel list's order
// (kernels/common/dr_kernel_list.h: DR_KERNELS, then DR_CUDA_ONLY_KERNELS).
const void* const* kernel_table_f32();
const void* const* kernel_table_f64();

// The stable (key, value) radix sort of the broad phase (kernels_sort.cu, CUB
// DeviceRadixSort::SortPairs over bits [0, end_bit)), on `stream`.
// keys[2] / values[2] are ping-pong buffers of m entries; *current (0 or 1) names the
// input on entry and the sorted output on return (decided on the host: no sync).
// temp_bytes: the scratch size for m entries (sort_pairs_temp_bytes).
cudaError_t sort_pairs_temp_bytes(std::int64_t m, int end_bit, std::size_t* temp_bytes);
cudaError_t sort_pairs(cudaStream_t stream, void* temp, std::size_t temp_bytes, std::uint32_t* keys[2],
                       std::int32_t* values[2], int* current, std::int64_t m, int end_bit);

}  // namespace drape::cuda
