// The broad phase's key sort on CUDA: CUB's stable LSD radix sort of (key, index) pairs
// over only the bits the keys need. CUDA only: OpenCL has no CUB, and sorts with
// kernels/opencl/radix_sort.cl. The host side sees the plain functions of
// cuda_kernels.hpp. The DoubleBuffer form sorts in place between
// the two given buffers (no third copy); which one holds the result is known on the host
// from the number of passes, so nothing here waits for the device: the sequence can be
// captured in a CUDA graph.
//
// Up to kSmallSortPairs pairs (10^3 spheres), one thread block sorts them in shared memory
// (small_sort.cuh: the same order as DeviceRadixSort's): one launch where DeviceRadixSort
// makes several (histogram, scan, a pass per 8 bits), and at that size a step is
// launches, not bytes. (A small broad phase does keys to reorder in one block:
// small_broad_phase.cuh.)
#include <cub/device/device_radix_sort.cuh>

#include "kernels/cuda/cuda_kernels.hpp"
#include "kernels/cuda/small_sort.cuh"

namespace drape::cuda {
namespace {

__global__ void __launch_bounds__(kSmallSortThreads)
    k_small_sort(const std::uint32_t* keys_in, const std::int32_t* values_in, std::uint32_t* keys_out,
                 std::int32_t* values_out, int m, int end_bit) {
  __shared__ SmallSort::TempStorage temp;
  block_sort_pairs(temp, keys_in, values_in, keys_out, values_out, m, end_bit);
}

}  // namespace

cudaError_t sort_pairs_temp_bytes(std::int64_t m, int end_bit, std::size_t* temp_bytes) {
  cub::DoubleBuffer<std::uint32_t> keys(nullptr, nullptr);
  cub::DoubleBuffer<std::int32_t> values(nullptr, nullptr);
  *temp_bytes = 0;
  return cub::DeviceRadixSort::SortPairs(nullptr, *temp_bytes, keys, values, static_cast<int>(m), 0, end_bit,
                                         cudaStream_t(0));
}

cudaError_t sort_pairs(cudaStream_t stream, void* temp, std::size_t temp_bytes, std::uint32_t* keys[2], std::int32_t* values[2],
                       int* current, std::int64_t m, int end_bit) {
  if (m <= 0 || end_bit <= 0) return cudaSuccess;
  if (m <= kSmallSortPairs) {
    k_small_sort<<<1, kSmallSortThreads, 0, stream>>>(keys[*current], values[*current], keys[1 - *current],
                                                      values[1 - *current], static_cast<int>(m), end_bit);
    *current = 1 - *current;
    return cudaGetLastError();
  }
  cub::DoubleBuffer<std::uint32_t> k(keys[*current], keys[1 - *current]);
  cub::DoubleBuffer<std::int32_t> v(values[*current], values[1 - *current]);
  const cudaError_t e =
      cub::DeviceRadixSort::SortPairs(temp, temp_bytes, k, v, static_cast<int>(m), 0, end_bit, stream);
  if (e != cudaSuccess) return e;
  // k.selector: 0 -> the result is in the buffer that was current, 1 -> in the other one.
  if (k.selector != 0) *current = 1 - *current;
  return cudaGetLastError();
}

}  // namespace drape::cuda
