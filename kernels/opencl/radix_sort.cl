/* LSD radix sort of (key, value) pairs for the broad phase (grid_sort), OpenCL only: the
 * CUDA side sorts with CUB, which OpenCL has no counterpart of. 4-bit digits; one pass per
 * digit over only the bits the keys need. Each pass is three kernels:
 *   dr_rs_histogram: group g counts the digits of its block of DR_RS_BLOCK entries into
 *                    hist[d * groups + g] (digit-major, so that an exclusive scan of the
 *                    flat array gives every (digit, group) its first output position);
 *   dr_rs_scan:      one group scans hist in place (exclusive);
 *   dr_rs_scatter:   group g ranks its block again and writes every entry to
 *                    hist[d * groups + g] + (entries of digit d before it in the block).
 * Within a block, item t owns the DR_RS_IPT consecutive entries from t * DR_RS_IPT, so
 * "before it" is "at a lower index": the sort is stable, and it is deterministic (integer
 * counts only, no atomics). */

/* DR_RS_BITS, DR_RS_BUCKETS, DR_RS_WG, DR_RS_IPT, DR_RS_BLOCK: radix_sort.h. */

__kernel __attribute__((reqd_work_group_size(DR_RS_WG, 1, 1))) void dr_rs_histogram(long m, int shift,
                                                                                     __global const uint* keys,
                                                                                     __global uint* hist, long groups) {
  __local uint cnt[DR_RS_BUCKETS * DR_RS_WG];
  const int t = get_local_id(0);
  const long g = get_group_id(0);
  uint c[DR_RS_BUCKETS];
  for (int d = 0; d < DR_RS_BUCKETS; ++d) c[d] = 0;
  const long first = g * DR_RS_BLOCK + (long)t * DR_RS_IPT;
  for (int q = 0; q < DR_RS_IPT; ++q) {
    const long k = first + q;
    if (k < m) ++c[(keys[k] >> shift) & (DR_RS_BUCKETS - 1)];
  }
  for (int d = 0; d < DR_RS_BUCKETS; ++d) cnt[d * DR_RS_WG + t] = c[d];
  barrier(CLK_LOCAL_MEM_FENCE);
  if (t < DR_RS_BUCKETS) {
    uint s = 0;
    for (int u = 0; u < DR_RS_WG; ++u) s += cnt[t * DR_RS_WG + u];
    hist[t * groups + g] = s;
  }
}

/* Exclusive scan of hist[0, count) by one group. */
__kernel __attribute__((reqd_work_group_size(DR_RS_WG, 1, 1))) void dr_rs_scan(__global uint* hist, long count) {
  __local uint part[DR_RS_WG];
  const int t = get_local_id(0);
  const long chunk = (count + DR_RS_WG - 1) / DR_RS_WG;
  const long lo = t * chunk, hi = min(count, lo + chunk);
  uint s = 0;
  for (long k = lo; k < hi; ++k) s += hist[k];
  part[t] = s;
  barrier(CLK_LOCAL_MEM_FENCE);
  if (t == 0) {
    uint run = 0;
    for (int u = 0; u < DR_RS_WG; ++u) {
      const uint v = part[u];
      part[u] = run;
      run += v;
    }
  }
  barrier(CLK_LOCAL_MEM_FENCE);
  uint run = part[t];
  for (long k = lo; k < hi; ++k) {
    const uint v = hist[k];
    hist[k] = run;
    run += v;
  }
}

__kernel __attribute__((reqd_work_group_size(DR_RS_WG, 1, 1))) void dr_rs_scatter(
    long m, int shift, __global const uint* keys_in, __global const int* vals_in, __global uint* keys_out,
    __global int* vals_out, __global const uint* hist, long groups) {
  __local uint off[DR_RS_BUCKETS * DR_RS_WG];
  const int t = get_local_id(0);
  const long g = get_group_id(0);
  uint c[DR_RS_BUCKETS];
  for (int d = 0; d < DR_RS_BUCKETS; ++d) c[d] = 0;
  const long first = g * DR_RS_BLOCK + (long)t * DR_RS_IPT;
  for (int q = 0; q < DR_RS_IPT; ++q) {
    const long k = first + q;
    if (k < m) ++c[(keys_in[k] >> shift) & (DR_RS_BUCKETS - 1)];
  }
  for (int d = 0; d < DR_RS_BUCKETS; ++d) off[d * DR_RS_WG + t] = c[d];
  barrier(CLK_LOCAL_MEM_FENCE);
  if (t < DR_RS_BUCKETS) { /* per digit: exclusive scan over the items, from the global base */
    uint run = hist[t * groups + g];
    for (int u = 0; u < DR_RS_WG; ++u) {
      const uint v = off[t * DR_RS_WG + u];
      off[t * DR_RS_WG + u] = run;
      run += v;
    }
  }
  barrier(CLK_LOCAL_MEM_FENCE);
  for (int d = 0; d < DR_RS_BUCKETS; ++d) c[d] = off[d * DR_RS_WG + t];
  for (int q = 0; q < DR_RS_IPT; ++q) {
    const long k = first + q;
    if (k < m) {
      const uint key = keys_in[k];
      const uint dst = c[(key >> shift) & (DR_RS_BUCKETS - 1)]++;
      keys_out[dst] = key;
      vals_out[dst] = vals_in[k];
    }
  }
}
