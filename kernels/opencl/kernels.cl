/* OpenCL kernels: thin wrappers, global index -> the common per-slot body in
 * kernels/common/. Element-wise kernels are launched on a global size rounded up to
 * the work-group size, so each checks its index. */

__kernel void dr_combine(long count, __global dr_real4* out, __global const dr_real4* base, int nterms,
                         __global const dr_real4* t0, __global const dr_real4* t1, __global const dr_real4* t2,
                         __global const dr_real4* t3, __global const dr_real4* t4, __global const dr_real4* t5,
                         __global const dr_real4* t6, __global const dr_real4* t7, dr_real c0, dr_real c1,
                         dr_real c2, dr_real c3, dr_real c4, dr_real c5, dr_real c6, dr_real c7) {
  const long i = get_global_id(0);
  if (i >= count) return;
  __global const dr_real4* terms[DR_MAX_COMBINE_TERMS] = {t0, t1, t2, t3, t4, t5, t6, t7};
  const dr_real coef[DR_MAX_COMBINE_TERMS] = {c0, c1, c2, c3, c4, c5, c6, c7};
  out[i] = dr_combine_entry(base[i], coef, terms, nterms, i);
}

__kernel __attribute__((reqd_work_group_size(DR_REDUCE_WG, 1, 1))) void dr_dot_partial(
    long count, __global const dr_real4* a, __global const dr_real4* b, __global dr_acc* partial) {
  __local dr_acc buf[DR_REDUCE_WG];
  dr_dot_group(a, b, count, get_group_id(0), get_num_groups(0), get_local_id(0), buf, partial);
}

__kernel __attribute__((reqd_work_group_size(DR_REDUCE_WG, 1, 1))) void dr_scaled_error_partial(
    long count, __global const dr_real4* e, __global const dr_real4* y0, __global const dr_real4* y1,
    __global dr_acc* partial) {
  __local dr_acc buf[DR_REDUCE_WG];
  dr_scaled_error_group(e, y0, y1, count, get_group_id(0), get_num_groups(0), get_local_id(0), buf, partial);
}

__kernel __attribute__((reqd_work_group_size(DR_REDUCE_WG, 1, 1))) void dr_unstable_partial(
    long n, __global const dr_real4* state, dr_acc cx, dr_acc cy, dr_acc cz, dr_acc limit,
    __global long* partial) {
  __local long buf[DR_REDUCE_WG];
  dr_unstable_group(state, n, cx, cy, cz, limit, get_group_id(0), get_num_groups(0), get_local_id(0), buf, partial);
}

__kernel void dr_kick_drift(long n, __global dr_real4* state, __global const dr_real4* deriv, dr_real h_kick,
                            dr_real h_drift) {
  const long i = get_global_id(0);
  if (i >= n) return;
  dr_kick_drift_slot(state, deriv, n, i, h_kick, h_drift);
}

__kernel void dr_derivative(long n, __global const dr_real4* state, __global dr_real4* deriv, dr_real4 gravity,
                            dr_real drag, __global const long* link_offsets, __global const int* link_other,
                            __global const dr_real4* link_param) {
  const long i = get_global_id(0);
  if (i >= n) return;
  dr_derivative_slot(state, deriv, n, i, dr_xyz(gravity), drag, link_offsets, link_other, link_param);
}

__kernel void dr_collide(long n, __global const dr_real4* before, __global dr_real4* after,
                         __global const dr_real* radius, dr_real dt, __global const dr_real4* planes, int n_planes,
                         __global const dr_real4* spheres, int n_spheres) {
  const long i = get_global_id(0);
  if (i >= n) return;
  dr_collide_slot(before, after, n, i, radius, dt, planes, n_planes, spheres, n_spheres);
}

/* records: (slot | emitter << 32, index) pairs, slots distinct */
__kernel void dr_spawn(long count, __global const ulong* records, long n, __global dr_real4* state,
                       __global dr_real* radius, __global const dr_real4* emitters, __global const ulong* seeds) {
  const long r = get_global_id(0);
  if (r >= count) return;
  const ulong key = records[2 * r];
  dr_spawn_one(state, radius, n, (long)(key & 0xFFFFFFFFu), (uint)(key >> 32), records[2 * r + 1], emitters, seeds);
}

__kernel void dr_kill(long count, __global const int* slots, long n, __global dr_real4* state) {
  const long r = get_global_id(0);
  if (r >= count) return;
  dr_kill_one(state, n, slots[r]);
}

__kernel void dr_implicit_matvec(long n, __global const dr_real4* state, dr_real h, dr_real drag,
                                 __global const dr_real4* in, __global dr_real4* out,
                                 __global const long* link_offsets, __global const int* link_other,
                                 __global const dr_real4* link_param) {
  const long i = get_global_id(0);
  if (i >= n) return;
  out[i] = dr_implicit_matvec_slot(state, n, i, h, drag, in, link_offsets, link_other, link_param);
}

__kernel void dr_implicit_rhs(long n, __global const dr_real4* state, dr_real h, dr_real4 gravity, dr_real drag,
                              __global dr_real4* rhs, __global const long* link_offsets,
                              __global const int* link_other, __global const dr_real4* link_param) {
  const long i = get_global_id(0);
  if (i >= n) return;
  rhs[i] = dr_implicit_rhs_slot(state, n, i, h, dr_xyz(gravity), drag, link_offsets, link_other, link_param);
}

__kernel void dr_implicit_precondition(long n, __global const dr_real4* state, dr_real h, dr_real drag,
                                       __global const dr_real4* in, __global dr_real4* out,
                                       __global const long* link_offsets, __global const int* link_other,
                                       __global const dr_real4* link_param) {
  const long i = get_global_id(0);
  if (i >= n) return;
  out[i] = dr_implicit_precondition_slot(state, n, i, h, drag, in, link_offsets, link_other, link_param);
}

__kernel void dr_implicit_update(long n, __global dr_real4* state, __global const dr_real4* dv, dr_real h) {
  const long i = get_global_id(0);
  if (i >= n) return;
  dr_implicit_update_slot(state, dv, n, i, h);
}
