// CUDA-only fast path of the DEM gather (issue 3, kernels/cuda/PERFORMANCE.md): the DEM
// force of every sortable slot into a buffer that derivative / implicit_rhs then add
// (dr_dem_term). Same terms as dr_dem_force (dr_dem_pair_force) summed in the same order,
// ascending candidate slot, so results stay bitwise equal to the cpu reference; but
//  - candidates are tested against a packed {x, y, z, r} copy of the sortable range, r NaN
//    for dead slots (the distance test then fails exactly where dr_dem_force skips them):
//    one 16-byte load per candidate; a velocity is loaded only for an actual contact;
//  - the (start, end) of every neighbour cell are loaded up front, as independent loads;
//    the 27 hashed keys are not sorted (no local-memory insertion sort of 27 keys);
//  - a bounded grid visits 9 row ranges: the cells x-1..x+1 of a row have consecutive
//    keys, so their slots are one contiguous, ascending range;
//  - the few contacts found are sorted by slot, repeats dropped (a hashed key that occurs
//    twice among the 27 visits its cell twice), and only then summed. A slot with more
//    than kDemMaxHits contacts falls back to dr_dem_force.
// Included by kernels_body.cuh after DevSystem, inside the per-precision namespace.

constexpr int kDemMaxHits = 32;

// pack[k] = (x, y, z, live ? radius : NaN) of sortable slot b + k.
__global__ void k_dem_pack(DevSystem s, const dr_real4* state, dr_real4* pack) {
  const dr_long k = thread_index();
  if (k >= s.grid.m) return;
  const dr_long slot = s.grid.b + k;
  const dr_real4 x = state[slot];
  const dr_real r = state[s.n + slot].w != DR_R(0.0) ? s.radius[slot] : static_cast<dr_real>(CUDART_NAN);
  pack[k] = dr_make_real4(x.x, x.y, x.z, r);
}

// Tests the candidates of R ranges [rs, re) (sorted positions) against slot k; appends
// the contacts to hits. Returns false when more than kDemMaxHits were found.
template <int R>
static __device__ __forceinline__ bool dem_scan(const int (&rs)[R], const int (&re)[R], const dr_real4* pack,
                                                dr_long k, dr_real4 xi, dr_real ri, int* hits, int& nh) {
#pragma unroll
  for (int t = 0; t < R; ++t) {
    for (int p = rs[t]; p < re[t]; ++p) {
      const dr_real4 c = pack[p];
      const dr_vec3 d = dr_v3(c.x - xi.x, c.y - xi.y, c.z - xi.z);
      const dr_real rr = ri + c.w;
      const dr_real d2 = dr_dot3(d, d);  // as dr_dem_pair_force, so the same pairs pass
      if (d2 < rr * rr && d2 != DR_R(0.0) && p != k) {
        if (nh == kDemMaxHits) return false;
        hits[nh++] = p;
      }
    }
  }
  return true;
}

// MinBlocks: __launch_bounds__'s blocks per SM, i.e. a register cap (1: none, about 96
// registers; 8: 64 registers, with spills) traded against occupancy for this latency-bound
// gather; chosen by dem_gather_launch below.
template <int MinBlocks>
__global__ void __launch_bounds__(kElementBlock, MinBlocks) k_dem_gather(DevSystem s, const dr_real4* state,
                                                                         const dr_real4* pack, dr_real4* out) {
  const dr_long k = thread_index();
  if (k >= s.grid.m) return;
  const dr_long n = s.n, b = s.grid.b, i = b + k;
  const dr_real4 xi = state[i], vi = state[n + i];
  dr_vec3 f = dr_v3_zero();
  if (xi.w == DR_R(0.0) || vi.w == DR_R(0.0)) {  // fixed or dead: never read, but written
    out[k] = dr_make_real4(DR_R(0.0), DR_R(0.0), DR_R(0.0), DR_R(0.0));
    return;
  }
  const dr_real ri = s.radius[i];
  const int4 q = reinterpret_cast<const int4*>(s.cells)[k];
  int hits[kDemMaxHits];
  int nh = 0;
  bool fits;
  if (s.grid.mode == DR_BROAD_GRID) {
    // Distinct clamped coordinates lo..hi per axis (1 to 3 of them), rows (y, z) ascending.
    const dr_long dx = s.grid.dx, dy = s.grid.dy, dz = s.grid.dz;
    const dr_long xl = dr_clamp_dim(q.x - 1, dx), xh = dr_clamp_dim(q.x + 1, dx);
    const dr_long yl = dr_clamp_dim(q.y - 1, dy), yh = dr_clamp_dim(q.y + 1, dy);
    const dr_long zl = dr_clamp_dim(q.z - 1, dz), zh = dr_clamp_dim(q.z + 1, dz);
    int cs[27], ce[27];
#pragma unroll
    for (int r = 0; r < 9; ++r) {
      const dr_long y = yl + r % 3 < yh ? yl + r % 3 : yh, z = zl + r / 3 < zh ? zl + r / 3 : zh;
      const dr_long base = dx * (y + dy * z);
#pragma unroll
      for (int c = 0; c < 3; ++c) {
        const dr_long key = base + (xl + c < xh ? xl + c : xh);
        cs[3 * r + c] = s.cell_start[key];
        ce[3 * r + c] = s.cell_end[key];
      }
    }
    int rs[9], re[9];
#pragma unroll
    for (int r = 0; r < 9; ++r) {
      // Empty cells have start = end = 0; the nonempty ones of a row are contiguous.
      int lo = 0x7fffffff, hi = 0;
#pragma unroll
      for (int c = 0; c < 3; ++c)
        if (ce[3 * r + c] > cs[3 * r + c]) {
          lo = min(lo, cs[3 * r + c]);
          hi = max(hi, ce[3 * r + c]);
        }
      const bool row = yl + r % 3 <= yh && zl + r / 3 <= zh;  // a repeat of a clamped row: skip
      rs[r] = row && hi > 0 ? lo : 0;
      re[r] = row && hi > 0 ? hi : 0;
    }
    fits = dem_scan<9>(rs, re, pack, k, xi, ri, hits, nh);
  } else {
    dr_uint hx[3], hy[3], hz[3];
#pragma unroll
    for (int a = 0; a < 3; ++a) {  // dr_cell_key's hash, factored per axis
      hx[a] = static_cast<dr_uint>(q.x + a - 1) * 73856093u;
      hy[a] = static_cast<dr_uint>(q.y + a - 1) * 19349663u;
      hz[a] = static_cast<dr_uint>(q.z + a - 1) * 83492791u;
    }
    int rs[27], re[27];
#pragma unroll
    for (int t = 0; t < 27; ++t) {
      const dr_uint key = (hx[t % 3] ^ hy[(t / 3) % 3] ^ hz[t / 9]) & s.grid.mask;
      rs[t] = s.cell_start[key];
      re[t] = s.cell_end[key];
    }
    fits = dem_scan<27>(rs, re, pack, k, xi, ri, hits, nh);
  }
  if (!fits) {
    f = dr_dem_force(state, n, s.radius, s.cells, s.cell_start, s.cell_end, s.grid, s.contact_param, i);
  } else {
    for (int a = 1; a < nh; ++a) {  // insertion sort of the few contacts by slot
      const int v = hits[a];
      int c = a;
      for (; c > 0 && hits[c - 1] > v; --c) hits[c] = hits[c - 1];
      hits[c] = v;
    }
    int last = -1;
    for (int a = 0; a < nh; ++a) {
      const int p = hits[a];
      if (p == last) continue;
      last = p;
      const dr_real4 xj = pack[p], vj = state[n + b + p];
      f = dr_dem_pair_force(f, xi, vi, ri, xj, vj, xj.w, s.contact_param.x, s.contact_param.y, s.contact_param.z);
    }
  }
  out[k] = dr_make_real4(f.x, f.y, f.z, DR_R(0.0));
}

// DRAPE_CUDA_DEM_OCCUPANCY = 1 | 6 | 8 picks MinBlocks (a tuning knob for bench runs on the
// GPU machine; default 1).
static int dem_gather_min_blocks() {
  static const int v = [] {
    const char* e = std::getenv("DRAPE_CUDA_DEM_OCCUPANCY");
    const int x = e ? std::atoi(e) : 1;
    return x == 6 || x == 8 ? x : 1;
  }();
  return v;
}

static void dem_gather_launch(cudaStream_t stream, dr_long m, const DevSystem& d, const dr_real4* state,
                              const dr_real4* pack, dr_real4* out) {
  const unsigned blocks = static_cast<unsigned>((m + kElementBlock - 1) / kElementBlock);
  switch (dem_gather_min_blocks()) {
    case 6: k_dem_gather<6><<<blocks, kElementBlock, 0, stream>>>(d, state, pack, out); break;
    case 8: k_dem_gather<8><<<blocks, kElementBlock, 0, stream>>>(d, state, pack, out); break;
    default: k_dem_gather<1><<<blocks, kElementBlock, 0, stream>>>(d, state, pack, out); break;
  }
}
