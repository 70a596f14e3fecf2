/* Conjugate gradients' fused passes (implicit Euler, host/src/integrators/
 * conjugate_gradient.cpp): each does in one pass over memory what two or four single
 * operations do, with the reductions' deterministic partition of dr_reduce.h, so the
 * results are the same bits as the operations they replace (Backend's defaults):
 *   matvec_dot:  out = A p (dr_implicit_matvec_slot) and partial[g] of p . out;
 *   cg_advance:  x += alpha p; r += nalpha ap (combine's arithmetic, nalpha = -alpha);
 *                z = P^-1 r from the kept diagonal blocks; partial[g] of r . r and
 *                partial[groups + g] of r . z.
 * A work-item owns the entries of its place in the reduction (dr_dot_group's stride). */
#ifndef DR_CG_H
#define DR_CG_H

DR_INLINE void dr_matvec_dot_group(DR_GLOBAL const dr_real4* state, dr_long n, dr_real h, dr_real drag,
                                   DR_GLOBAL const dr_real4* p, DR_GLOBAL dr_real4* out,
                                   DR_GLOBAL const dr_long* link_offsets, DR_GLOBAL const dr_int* link_other,
                                   DR_GLOBAL const dr_real4* link_param, dr_long g, dr_long groups, int t,
                                   DR_LOCAL dr_acc* buf, DR_GLOBAL dr_acc* partial) {
  dr_acc s = (dr_acc)0;
  for (dr_long i = g * DR_REDUCE_WG + t; i < n; i += groups * DR_REDUCE_WG) {
    const dr_real4 o = dr_implicit_matvec_slot(state, n, i, h, drag, p, link_offsets, link_other, link_param);
    out[i] = o;
    s += dr_dot_entry(p[i], o);
  }
  s = dr_group_sum(buf, t, s);
  if (t == 0) partial[g] = s;
}

/* buf: 2 * DR_REDUCE_WG accumulators (the two sums fold in separate halves). */
DR_INLINE void dr_cg_advance_group(DR_GLOBAL const dr_real4* blocks, dr_long n, dr_real alpha, dr_real nalpha,
                                   DR_GLOBAL dr_real4* x, DR_GLOBAL dr_real4* r, DR_GLOBAL dr_real4* z,
                                   DR_GLOBAL const dr_real4* p, DR_GLOBAL const dr_real4* ap, dr_long g,
                                   dr_long groups, int t, DR_LOCAL dr_acc* buf, DR_GLOBAL dr_acc* partial) {
  dr_acc rr = (dr_acc)0, rz = (dr_acc)0;
  for (dr_long i = g * DR_REDUCE_WG + t; i < n; i += groups * DR_REDUCE_WG) {
    const dr_real4 ri = dr_add_scaled4(r[i], nalpha, dr_xyz(ap[i]));
    x[i] = dr_add_scaled4(x[i], alpha, dr_xyz(p[i]));
    r[i] = ri;
    const dr_real4 zi = dr_implicit_precondition_kept(blocks, i, ri);
    z[i] = zi;
    rr += dr_dot_entry(ri, ri);
    rz += dr_dot_entry(ri, zi);
  }
  rr = dr_group_sum(buf, t, rr);
  rz = dr_group_sum(buf + DR_REDUCE_WG, t, rz);
  if (t == 0) {
    partial[g] = rr;
    partial[groups + g] = rz;
  }
}

#endif
