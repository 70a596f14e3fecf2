/* Counter-based random numbers for the kernels: Philox4x32-10 (Salmon et al., SC'11).
 * One draw is keyed by (seed) and addressed by a counter (index, stream, purpose), so any
 * thread can produce the numbers of any emission independently and every backend emits
 * the same particles. Written in the shared dialect (see prelude); the CPU reference has
 * its own independent implementation in cpu_reference/rng.hpp, and tests compare them. */
#ifndef DR_RNG_H
#define DR_RNG_H

#define DR_PHILOX_M0 0xD2511F53u
#define DR_PHILOX_M1 0xCD9E8D57u
#define DR_PHILOX_W0 0x9E3779B9u
#define DR_PHILOX_W1 0xBB67AE85u

typedef struct { dr_uint v[4]; } dr_philox_block;

DR_INLINE dr_philox_block dr_philox4x32_10(dr_uint c0, dr_uint c1, dr_uint c2, dr_uint c3,
                                           dr_uint k0, dr_uint k1) {
  dr_philox_block r;
  for (int round = 0; round < 10; ++round) {
    dr_uint hi0 = dr_mulhi_u32(DR_PHILOX_M0, c0);
    dr_uint lo0 = DR_PHILOX_M0 * c0;
    dr_uint hi1 = dr_mulhi_u32(DR_PHILOX_M1, c2);
    dr_uint lo1 = DR_PHILOX_M1 * c2;
    dr_uint n0 = hi1 ^ c1 ^ k0;
    dr_uint n1 = lo1;
    dr_uint n2 = hi0 ^ c3 ^ k1;
    dr_uint n3 = lo0;
    c0 = n0; c1 = n1; c2 = n2; c3 = n3;
    k0 += DR_PHILOX_W0;
    k1 += DR_PHILOX_W1;
  }
  r.v[0] = c0; r.v[1] = c1; r.v[2] = c2; r.v[3] = c3;
  return r;
}

/* A uniform number in (0, 1) with 24 random bits: exactly representable in float and
 * double, so float32 and float64 runs draw the same values. */
DR_INLINE dr_real dr_uniform24(dr_uint bits) {
  return ((dr_real)(bits >> 8) + (dr_real)0.5) * (dr_real)(1.0 / 16777216.0);
}

/* The four uniforms of draw (seed, stream, index, purpose). */
DR_INLINE dr_real4 dr_random_uniform4(dr_ulong seed, dr_uint stream, dr_ulong index, dr_uint purpose) {
  dr_philox_block b = dr_philox4x32_10((dr_uint)(index & 0xFFFFFFFFu), (dr_uint)(index >> 32), stream, purpose,
                                       (dr_uint)(seed & 0xFFFFFFFFu), (dr_uint)(seed >> 32));
  return dr_make_real4(dr_uniform24(b.v[0]), dr_uniform24(b.v[1]), dr_uniform24(b.v[2]), dr_uniform24(b.v[3]));
}

#define DR_RNG_PURPOSE_EMIT 0u
#define DR_RNG_PURPOSE_JITTER 1u
#define DR_RNG_STREAM_LATTICE 0xFFFFFFFFu

#endif
