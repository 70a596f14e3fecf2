// The whole broad phase of a small system in one thread block (m <= kSmallSortPairs), CUDA
// only: it sorts with CUB's block sort (small_sort.cuh), which OpenCL has no counterpart
// of. Keys, the cell ranges cleared, the block sort in place, the ranges, and the reorder
// into the full-size copies (the host swaps them in): one launch where the composition
// makes five, through the same per-entry bodies, so the same bits; at 10^3 spheres a step
// is launches, not bytes. __syncthreads orders each phase's global writes before the next
// phase's reads (they are all this block's). Included by kernels_body.cuh after
// dr_kernels.h (DR_GRID_ARGS); the host launches it as one group of DR_REDUCE_WG threads.
static_assert(::drape::cuda::kSmallSortThreads == DR_REDUCE_WG,
              "the small broad phase runs as one reduction-sized group");

__global__ void __launch_bounds__(::drape::cuda::kSmallSortThreads)
    dr_small_broad_phase(dr_long n, const dr_real4* state, DR_GRID_ARGS, dr_real4 origin, dr_real inv,
                         dr_uint sentinel, dr_uint* keys, dr_int* index, dr_int* cells, dr_int* cell_start,
                         dr_int* cell_end, const dr_real* radius, const dr_long* ids, dr_real4* to_state,
                         dr_real* to_radius, dr_long* to_ids, dr_int* to_cells, int end_bit) {
  __shared__ ::drape::cuda::SmallSort::TempStorage temp;
  const dr_grid g = DR_GRID;
  const dr_long m = g.m, stride = blockDim.x, first = threadIdx.x;
  for (dr_long k = first; k < m; k += stride)
    dr_grid_keys_entry(state, n, g, k, dr_xyz(origin), inv, sentinel, keys, index, cells);
  for (dr_long c = first; c < static_cast<dr_long>(sentinel); c += stride) {
    cell_start[c] = 0;
    cell_end[c] = 0;
  }
  __syncthreads();
  ::drape::cuda::block_sort_pairs(temp, keys, index, keys, index, static_cast<int>(m), end_bit);
  __syncthreads();
  for (dr_long k = first; k < m; k += stride) dr_grid_cells_entry(keys, m, k, sentinel, cell_start, cell_end);
  for (dr_long t = first; t < n; t += stride)
    dr_reorder_swap_slot(state, n, g, t, index, radius, ids, cells, to_state, to_radius, to_ids, to_cells);
}
