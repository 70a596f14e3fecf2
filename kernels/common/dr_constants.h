/* Constants that the kernels and the host must agree on: plain C preprocessor numbers,
 * included by every kernel build (OpenCL C, CUDA) and by the host's device layer, so
 * that each is written once. */
#ifndef DR_CONSTANTS_H
#define DR_CONSTANTS_H

/* Work-group size of the reductions (a power of two). OpenCL may build with a smaller
 * one (-DDR_REDUCE_WG) on a device that allows no groups this large. */
#ifndef DR_REDUCE_WG
#define DR_REDUCE_WG 256
#endif
/* The most groups a reduction uses, whatever its length (the partials buffer's size). */
#define DR_REDUCE_MAX_GROUPS 1024

/* Work-group size of the element-wise kernels (one item an entry). */
#define DR_ELEMENT_WG 128

/* combine(): the most terms one call adds. */
#define DR_MAX_COMBINE_TERMS 8

/* Broad-phase modes (ContactDesc::broad_phase). */
#define DR_BROAD_HASHED 0
#define DR_BROAD_GRID 1
#define DR_BROAD_BRUTE 2

/* The CG loop's scalars on the device (dr_cg.h): indices into one array of DR_CG_SCALARS
 * accumulators, and the stop codes (Backend's CgStop has the same values). */
#define DR_CG_RZ 0     /* r . z of the current direction */
#define DR_CG_B_NORM 1 /* |b| */
#define DR_CG_TOL 2    /* the relative tolerance */
#define DR_CG_MAX 3    /* max_iterations */
#define DR_CG_ITER 4   /* iterations done */
#define DR_CG_STOP 5   /* one of the stop codes below */
#define DR_CG_ALPHA 6  /* rz / p.Ap of this iteration */
#define DR_CG_R_NORM 7 /* |r| after the last iteration (|b| before the first) */
#define DR_CG_BETA 8   /* rz' / rz of this iteration */
#define DR_CG_PAP 9    /* p . Ap of this iteration */
#define DR_CG_SCALARS 10
#define DR_CG_RUNNING 0
#define DR_CG_CONVERGED 1
#define DR_CG_MAX_ITERATIONS 2
#define DR_CG_NON_POSITIVE_CURVATURE 3
#define DR_CG_NON_FINITE_CURVATURE 4
#define DR_CG_NON_FINITE_RESIDUAL 5

#endif
