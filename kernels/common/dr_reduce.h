/* Deterministic reductions (dot, scaled max error, first unstable slot, motion since the
 * last broad phase).
 * The partition depends on n only: group g of `groups` (each DR_REDUCE_WG work-items)
 * has its item t sum entries g*WG + t, then every groups*WG further, in index order; the
 * group then folds its items by a fixed binary tree in local memory and writes one
 * partial. The host folds the partials in group order. No float atomics anywhere, so the
 * result is the same bit for bit run to run (and the same on every device with the same
 * WG and rounding). The accumulator dr_acc is double wherever the device has it. */
#ifndef DR_REDUCE_H
#define DR_REDUCE_H

/* a.xyz . b.xyz in the accumulator precision: products of widened values, x + y + z. */
DR_INLINE dr_acc dr_dot_entry(dr_real4 a, dr_real4 b) {
  return (dr_acc)a.x * (dr_acc)b.x + (dr_acc)a.y * (dr_acc)b.y + (dr_acc)a.z * (dr_acc)b.z;
}

/* max over xyz of |e| / (1 + max(|y0|, |y1|)); NaN counts as +infinity. */
DR_INLINE dr_acc dr_scaled_error_entry(dr_acc m, dr_real4 e, dr_real4 a, dr_real4 b) {
  const dr_acc ev[3] = {(dr_acc)e.x, (dr_acc)e.y, (dr_acc)e.z};
  const dr_acc av[3] = {(dr_acc)a.x, (dr_acc)a.y, (dr_acc)a.z};
  const dr_acc bv[3] = {(dr_acc)b.x, (dr_acc)b.y, (dr_acc)b.z};
  for (int d = 0; d < 3; ++d) {
    const dr_acc fa = dr_fabs_acc(av[d]), fb = dr_fabs_acc(bv[d]);
    const dr_acc scale = (dr_acc)1 + ((fa < fb) ? fb : fa);
    const dr_acc r = dr_fabs_acc(ev[d]) / scale;
    m = dr_isnan(r) ? DR_ACC_INF : ((m < r) ? r : m);
  }
  return m;
}

/* Fixed-tree folds of one group's values in local memory (all items call them). */
DR_INLINE dr_acc dr_group_sum(DR_LOCAL dr_acc* buf, int t, dr_acc v) {
  buf[t] = v;
  DR_LOCAL_BARRIER();
  for (int s = DR_REDUCE_WG / 2; s > 0; s >>= 1) {
    if (t < s) buf[t] = buf[t] + buf[t + s];
    DR_LOCAL_BARRIER();
  }
  return buf[0];
}
DR_INLINE dr_acc dr_group_max(DR_LOCAL dr_acc* buf, int t, dr_acc v) {
  buf[t] = v;
  DR_LOCAL_BARRIER();
  for (int s = DR_REDUCE_WG / 2; s > 0; s >>= 1) {
    if (t < s && buf[t] < buf[t + s]) buf[t] = buf[t + s];
    DR_LOCAL_BARRIER();
  }
  return buf[0];
}
DR_INLINE dr_long dr_group_min_long(DR_LOCAL dr_long* buf, int t, dr_long v) {
  buf[t] = v;
  DR_LOCAL_BARRIER();
  for (int s = DR_REDUCE_WG / 2; s > 0; s >>= 1) {
    if (t < s && buf[t + s] < buf[t]) buf[t] = buf[t + s];
    DR_LOCAL_BARRIER();
  }
  return buf[0];
}

DR_INLINE dr_long dr_group_sum_long(DR_LOCAL dr_long* buf, int t, dr_long v) {
  buf[t] = v;
  DR_LOCAL_BARRIER();
  for (int s = DR_REDUCE_WG / 2; s > 0; s >>= 1) {
    if (t < s) buf[t] = buf[t] + buf[t + s];
    DR_LOCAL_BARRIER();
  }
  return buf[0];
}

/* Group bodies: each writes partial[g]. */
DR_INLINE void dr_dot_group(DR_GLOBAL const dr_real4* a, DR_GLOBAL const dr_real4* b, dr_long n, dr_long g,
                            dr_long groups, int t, DR_LOCAL dr_acc* buf, DR_GLOBAL dr_acc* partial) {
  dr_acc s = (dr_acc)0;
  for (dr_long i = g * DR_REDUCE_WG + t; i < n; i += groups * DR_REDUCE_WG) s += dr_dot_entry(a[i], b[i]);
  s = dr_group_sum(buf, t, s);
  if (t == 0) partial[g] = s;
}

DR_INLINE void dr_scaled_error_group(DR_GLOBAL const dr_real4* e, DR_GLOBAL const dr_real4* y0,
                                     DR_GLOBAL const dr_real4* y1, dr_long n, dr_long g, dr_long groups, int t,
                                     DR_LOCAL dr_acc* buf, DR_GLOBAL dr_acc* partial) {
  dr_acc m = (dr_acc)0;
  for (dr_long i = g * DR_REDUCE_WG + t; i < n; i += groups * DR_REDUCE_WG)
    m = dr_scaled_error_entry(m, e[i], y0[i], y1[i]);
  m = dr_group_max(buf, t, m);
  if (t == 0) partial[g] = m;
}

DR_INLINE void dr_unstable_group(DR_GLOBAL const dr_real4* state, dr_long n, dr_acc cx, dr_acc cy, dr_acc cz,
                                 dr_acc limit, dr_long g, dr_long groups, int t, DR_LOCAL dr_long* buf,
                                 DR_GLOBAL dr_long* partial) {
  dr_long code = DR_CODE_NONE;
  for (dr_long i = g * DR_REDUCE_WG + t; i < n; i += groups * DR_REDUCE_WG) {
    const dr_long c = dr_unstable_code(state, n, i, cx, cy, cz, limit);
    if (c < code) code = c;
  }
  code = dr_group_min_long(buf, t, code);
  if (t == 0) partial[g] = code;
}

/* The broad phase's rebuild test (Backend::max_motion): over the live slots i (velocity
 * w != 0) of a state of n slots, the largest squared displacement |x_i - ref_i|^2 from a
 * reference state in the same slot order into partial[g], and the largest squared speed
 * |v_i|^2 into partial[groups + g]. NaN counts as +infinity (a rebuild, then the check
 * stops the run). buf: 2 * DR_REDUCE_WG accumulators (the two maxima fold in separate
 * halves). */
DR_INLINE dr_acc dr_max_nan_inf(dr_acc m, dr_acc e) { return dr_isnan(e) ? DR_ACC_INF : ((m < e) ? e : m); }

/* Slot i's share of both maxima, folded into *d2 and *v2 (nothing for a dead slot). */
DR_INLINE void dr_motion_entry(DR_GLOBAL const dr_real4* state, DR_GLOBAL const dr_real4* ref, dr_long n, dr_long i,
                               dr_acc* d2, dr_acc* v2) {
  const dr_real4 v = state[n + i];
  if (v.w == (dr_real)0) return; /* dead slot */
  const dr_real4 x = state[i], x0 = ref[i];
  const dr_acc dx = (dr_acc)x.x - (dr_acc)x0.x, dy = (dr_acc)x.y - (dr_acc)x0.y, dz = (dr_acc)x.z - (dr_acc)x0.z;
  *d2 = dr_max_nan_inf(*d2, dx * dx + dy * dy + dz * dz);
  *v2 = dr_max_nan_inf(*v2, dr_dot_entry(v, v));
}

/* The group's two maxima into partial[g] and partial[groups + g]. */
DR_INLINE void dr_motion_store(dr_acc d2, dr_acc v2, dr_long g, dr_long groups, int t, DR_LOCAL dr_acc* buf,
                               DR_GLOBAL dr_acc* partial) {
  d2 = dr_group_max(buf, t, d2);
  v2 = dr_group_max(buf + DR_REDUCE_WG, t, v2);
  if (t == 0) {
    partial[g] = d2;
    partial[groups + g] = v2;
  }
}

DR_INLINE void dr_motion_group(DR_GLOBAL const dr_real4* state, DR_GLOBAL const dr_real4* ref, dr_long n, dr_long g,
                               dr_long groups, int t, DR_LOCAL dr_acc* buf, DR_GLOBAL dr_acc* partial) {
  dr_acc d2 = (dr_acc)0, v2 = (dr_acc)0;
  for (dr_long i = g * DR_REDUCE_WG + t; i < n; i += groups * DR_REDUCE_WG) dr_motion_entry(state, ref, n, i, &d2, &v2);
  dr_motion_store(d2, v2, g, groups, t, buf, partial);
}

/* Sum of per-slot integer counts (contact counting): exact, so any order would do. */
DR_INLINE void dr_count_sum_group(DR_GLOBAL const dr_int* counts, dr_long n, dr_long g, dr_long groups, int t,
                                  DR_LOCAL dr_long* buf, DR_GLOBAL dr_long* partial) {
  dr_long s = 0;
  for (dr_long i = g * DR_REDUCE_WG + t; i < n; i += groups * DR_REDUCE_WG) s += counts[i];
  s = dr_group_sum_long(buf, t, s);
  if (t == 0) partial[g] = s;
}

#endif
