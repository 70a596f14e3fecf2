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

/* ---- the CG loop with its scalars on the device (Backend::cg_start / cg_iterate /
 * cg_outcome): per iteration matvec_dot, dr_cg_curvature, cg_advance, dr_cg_residual and
 * the direction update, queued without a host wait. The scalars live in one array of
 * DR_CG_SCALARS accumulators (indices: dr_constants.h, which the host includes too); the
 * finishers fold the partials in group order and do the host loop's arithmetic in the
 * same order (conjugate_gradient.cpp, Backend's defaults), so the same bits. Once
 * cg[DR_CG_STOP] is not DR_CG_RUNNING every pass of the loop does nothing. */

DR_INLINE int dr_cg_running(DR_GLOBAL const dr_acc* cg) { return cg[DR_CG_STOP] == (dr_acc)DR_CG_RUNNING; }

/* The finishers' partials: the whole group copies them into local memory (coalesced),
 * so the one work-item that then folds them in group order reads each at local-memory
 * latency instead of waiting on a dependent chain of global loads. */
DR_INLINE void dr_cg_stage_partials(DR_GLOBAL const dr_acc* partial, dr_long count, DR_LOCAL dr_acc* staged, int t) {
  for (dr_long k = t; k < count; k += DR_REDUCE_WG) staged[k] = partial[k];
  DR_LOCAL_BARRIER();
}

/* In group order, as the host folds a reduction's partials. */
DR_INLINE dr_acc dr_cg_fold(DR_LOCAL const dr_acc* staged, dr_long groups) {
  dr_acc sum = (dr_acc)0;
  for (dr_long g = 0; g < groups; ++g) sum += staged[g];
  return sum;
}

/* After matvec_dot's `groups` partials (one work-item, the partials staged): p . Ap, a
 * stop on a curvature that is not finite or not positive, else alpha = rz / p.Ap. */
DR_INLINE void dr_cg_curvature(DR_GLOBAL dr_acc* cg, DR_LOCAL const dr_acc* staged, dr_long groups) {
  if (!dr_cg_running(cg)) return;
  const dr_acc pap = dr_cg_fold(staged, groups);
  cg[DR_CG_PAP] = pap;
  if (!dr_isfinite(pap))
    cg[DR_CG_STOP] = (dr_acc)DR_CG_NON_FINITE_CURVATURE;
  else if (!(pap > (dr_acc)0))
    cg[DR_CG_STOP] = (dr_acc)DR_CG_NON_POSITIVE_CURVATURE;
  else
    cg[DR_CG_ALPHA] = cg[DR_CG_RZ] / pap;
}

/* After cg_advance's 2 x `groups` partials (one work-item, the partials staged): |r|, the
 * iteration counted, a stop when |r| is not finite or <= tol |b|; else beta = rz' / rz,
 * rz = rz', and a stop once max_iterations are done (the direction is then not updated). */
DR_INLINE void dr_cg_residual(DR_GLOBAL dr_acc* cg, DR_LOCAL const dr_acc* staged, dr_long groups) {
  if (!dr_cg_running(cg)) return;
  const dr_acc rr = dr_cg_fold(staged, groups), rz = dr_cg_fold(staged + groups, groups);
  const dr_acc r_norm = dr_sqrt_acc(rr);
  cg[DR_CG_ITER] += (dr_acc)1;
  cg[DR_CG_R_NORM] = r_norm;
  if (!dr_isfinite(r_norm)) {
    cg[DR_CG_STOP] = (dr_acc)DR_CG_NON_FINITE_RESIDUAL;
  } else if (r_norm <= cg[DR_CG_TOL] * cg[DR_CG_B_NORM]) {
    cg[DR_CG_STOP] = (dr_acc)DR_CG_CONVERGED;
  } else {
    cg[DR_CG_BETA] = rz / cg[DR_CG_RZ];
    cg[DR_CG_RZ] = rz;
    if (cg[DR_CG_ITER] >= cg[DR_CG_MAX]) cg[DR_CG_STOP] = (dr_acc)DR_CG_MAX_ITERATIONS;
  }
}

/* The direction update p = z + beta p of entry i (combine's arithmetic). */
DR_INLINE void dr_cg_direction_entry(DR_GLOBAL const dr_acc* cg, DR_GLOBAL const dr_real4* z, DR_GLOBAL dr_real4* p,
                                     dr_long i) {
  const dr_real beta = (dr_real)cg[DR_CG_BETA];
  DR_GLOBAL const dr_real4* terms[1];
  terms[0] = p;
  p[i] = dr_combine_entry(z[i], &beta, terms, 1, i);
}

#endif
