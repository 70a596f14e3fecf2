// One thread block's stable (key, value) radix sort in shared memory, for the broad phase
// of small systems (kernels_sort.cu's k_small_sort, and the whole small broad phase of
// small_broad_phase.cuh). cub::BlockRadixSort over a blocked arrangement (thread t holds entries
// t·items ..) is stable, so the order is DeviceRadixSort's: equal keys keep ascending
// index. Included outside the per-precision namespaces (it names no dr_real).
#pragma once

#include <cub/block/block_radix_sort.cuh>

#include <cstdint>

#include "kernels/cuda/cuda_kernels.hpp"  // kSmallSortThreads, kSmallSortItems

namespace drape::cuda {

using SmallSort = cub::BlockRadixSort<std::uint32_t, kSmallSortThreads, kSmallSortItems, std::int32_t>;

// Sorts the first m (≤ kSmallSortPairs) pairs of keys_in/values_in by bits [0, end_bit)
// into keys_out/values_out (which may be the inputs: each thread reads and writes only its
// own entries), called by all kSmallSortThreads threads of the block. The padding keys
// have every bit set, so they tie at most with the largest real key and, coming after
// every real entry, sort behind it.
__device__ __forceinline__ void block_sort_pairs(SmallSort::TempStorage& temp, const std::uint32_t* keys_in,
                                                 const std::int32_t* values_in, std::uint32_t* keys_out,
                                                 std::int32_t* values_out, int m, int end_bit) {
  std::uint32_t k[kSmallSortItems];
  std::int32_t v[kSmallSortItems];
  const int first = static_cast<int>(threadIdx.x) * kSmallSortItems;
  for (int j = 0; j < kSmallSortItems; ++j) {
    const int i = first + j;
    k[j] = i < m ? keys_in[i] : 0xFFFFFFFFu;
    v[j] = i < m ? values_in[i] : 0;
  }
  SmallSort(temp).Sort(k, v, 0, end_bit);
  for (int j = 0; j < kSmallSortItems; ++j) {
    const int i = first + j;
    if (i < m) {
      keys_out[i] = k[j];
      values_out[i] = v[j];
    }
  }
}

}  // namespace drape::cuda
