// Cloth self-collision kernels and their launchers (kernels/common/dr_self_collision.h),
// one thread per self-colliding vertex; included by kernels_body.cuh (inside its
// per-precision namespace, after thread_index() and blocks_for()). The key sort between
// self_keys and self_cells is the backend's CUB sort (kernels_sort.cu).

// dr_self_grid() on the host side (the dialect's inline functions are device-only).
static dr_grid self_grid(const SelfArgs& a) {
  dr_grid g;
  g.mode = DR_BROAD_HASHED;
  g.dx = g.dy = g.dz = 1;
  g.mask = a.mask;
  g.b = 0;
  g.m = a.m;
  return g;
}

// Typed view of SelfArgs for the pair loops (order: the sorted index).
static dr_self_view_args self_view(const SelfArgs& a, const std::int32_t* order) {
  dr_self_view_args v;
  v.old = static_cast<const dr_real4*>(a.old);
  v.slots = reinterpret_cast<const dr_int*>(a.slots);
  v.radius = static_cast<const dr_real*>(a.radius);
  v.excl_offsets = reinterpret_cast<const dr_long*>(a.exclusion_offsets);
  v.excl = reinterpret_cast<const dr_int*>(a.exclusions);
  v.cells = reinterpret_cast<const dr_int*>(a.cells);
  v.start = reinterpret_cast<const dr_int*>(a.cell_start);
  v.end = reinterpret_cast<const dr_int*>(a.cell_end);
  v.order = reinterpret_cast<const dr_int*>(order);
  v.g = self_grid(a);
  return v;
}

__global__ void k_self_keys(dr_long n, const dr_real4* state, const dr_int* slots, dr_grid g, dr_real inv,
                            dr_real4* old, dr_uint* keys, dr_int* index, dr_int* cells) {
  const dr_long k = thread_index();
  if (k < g.m) dr_self_keys_entry(state, n, slots, g, k, inv, old, keys, index, cells);
}

__global__ void k_self_cells(dr_long m, const dr_uint* keys, dr_uint sentinel, dr_int* start, dr_int* end) {
  const dr_long k = thread_index();
  if (k < m) dr_grid_cells_entry(keys, m, k, sentinel, start, end);
}

__global__ void k_self_counts(const __grid_constant__ dr_self_view_args v, dr_int* count, dr_int* approach) {
  const dr_long k = thread_index();
  if (k >= v.g.m) return;
  dr_int c, a;
  dr_self_counts_entry(v, k, &c, &a);
  count[k] = c;
  approach[k] = a;
}

__global__ void k_self_sweep(const __grid_constant__ dr_self_view_args v, const dr_int* count, const dr_int* approach,
                             dr_long n, dr_real4* state) {
  const dr_long k = thread_index();
  if (k < v.g.m) dr_self_sweep_entry(v, count, approach, k, state, n);
}

static cudaError_t self_keys(const SystemArgs& s, const SelfArgs& a, const void* state, std::uint32_t* keys,
                             std::int32_t* index) {
  if (a.m <= 0) return cudaSuccess;
  k_self_keys<<<blocks_for(a.m), kElementBlock, 0, s.stream>>>(
      s.n, static_cast<const dr_real4*>(state), reinterpret_cast<const dr_int*>(a.slots), self_grid(a),
      static_cast<dr_real>(a.inv_cell), static_cast<dr_real4*>(a.old), reinterpret_cast<dr_uint*>(keys),
      reinterpret_cast<dr_int*>(index), reinterpret_cast<dr_int*>(a.cells));
  return cudaGetLastError();
}

static cudaError_t self_cells(const SystemArgs& s, const SelfArgs& a, const std::uint32_t* keys) {
  if (a.m <= 0) return cudaSuccess;
  k_self_cells<<<blocks_for(a.m), kElementBlock, 0, s.stream>>>(a.m, reinterpret_cast<const dr_uint*>(keys), a.mask + 1u,
                                                                 reinterpret_cast<dr_int*>(a.cell_start),
                                                                 reinterpret_cast<dr_int*>(a.cell_end));
  return cudaGetLastError();
}

static cudaError_t self_counts(const SystemArgs& s, const SelfArgs& a, const std::int32_t* order) {
  if (a.m <= 0) return cudaSuccess;
  k_self_counts<<<blocks_for(a.m), kElementBlock, 0, s.stream>>>(self_view(a, order), reinterpret_cast<dr_int*>(a.count),
                                                                  reinterpret_cast<dr_int*>(a.approach));
  return cudaGetLastError();
}

static cudaError_t self_sweep(const SystemArgs& s, const SelfArgs& a, const std::int32_t* order, void* state) {
  if (a.m <= 0) return cudaSuccess;
  k_self_sweep<<<blocks_for(a.m), kElementBlock, 0, s.stream>>>(self_view(a, order),
                                                                 reinterpret_cast<const dr_int*>(a.count),
                                                                 reinterpret_cast<const dr_int*>(a.approach), s.n,
                                                                 static_cast<dr_real4*>(state));
  return cudaGetLastError();
}
