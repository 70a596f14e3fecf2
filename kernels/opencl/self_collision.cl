/* Cloth self-collision kernels (kernels/common/dr_self_collision.h), one work item per
 * self-colliding vertex k in [0, m). The key sort is radix_sort.cl's and the cell ranges
 * dr_grid_cells (kernels.cl), over these vertices' own buffers. */

/* The arguments every pair loop reads: DR_SELF_ARGS in the signature, DR_SELF to gather them. */
#define DR_SELF_ARGS                                                                                              \
  long m, uint mask, __global const dr_real4 *old, __global const int *slots, __global const dr_real *radius,    \
      __global const long *excl_offsets, __global const int *excl, __global const int *cells,                    \
      __global const int *cell_start, __global const int *cell_end, __global const int *order

DR_INLINE dr_self_view_args dr_self_args(long m, uint mask, __global const dr_real4* old, __global const int* slots,
                                         __global const dr_real* radius, __global const long* excl_offsets,
                                         __global const int* excl, __global const int* cells,
                                         __global const int* cell_start, __global const int* cell_end,
                                         __global const int* order) {
  dr_self_view_args s;
  s.old = old;
  s.slots = slots;
  s.radius = radius;
  s.excl_offsets = excl_offsets;
  s.excl = excl;
  s.cells = cells;
  s.start = cell_start;
  s.end = cell_end;
  s.order = order;
  s.g = dr_self_grid(mask, m);
  return s;
}
#define DR_SELF dr_self_args(m, mask, old, slots, radius, excl_offsets, excl, cells, cell_start, cell_end, order)

__kernel void dr_self_keys(long n, __global const dr_real4* state, long m, uint mask, __global const int* slots,
                           dr_real inv, __global dr_real4* old, __global uint* keys, __global int* index,
                           __global int* cells) {
  const long k = get_global_id(0);
  if (k >= m) return;
  dr_self_keys_entry(state, n, slots, dr_self_grid(mask, m), k, inv, old, keys, index, cells);
}

__kernel void dr_self_counts(DR_SELF_ARGS, __global int* count, __global int* approach) {
  const long k = get_global_id(0);
  if (k >= m) return;
  int c, a;
  dr_self_counts_entry(DR_SELF, k, &c, &a);
  count[k] = c;
  approach[k] = a;
}

__kernel void dr_self_sweep(DR_SELF_ARGS, __global const int* count, __global const int* approach, long n,
                            __global dr_real4* state) {
  const long k = get_global_id(0);
  if (k >= m) return;
  dr_self_sweep_entry(DR_SELF, count, approach, k, state, n);
}
