// DeviceBackend: the broad phase (keys, sort, cell ranges, reorder), sphere-sphere and
// cloth-particle contacts, and cloth self-collision.
#include <algorithm>
#include <string>

#include "backends/contact_pairs.hpp"
#include "backends/device/device_backend.hpp"
#include "drape/error.hpp"

namespace drape::device {

using K = KernelId;

// Every buffer of the broad phase and the contacts, allocated once (no allocation per step).
void DeviceBackend::init_contacts() {
  built_ = false;
  keys_done_ = false;
  cur_ = 0;
  ccur_ = 0;
  for (Buffer* b : {&keys_[0], &keys_[1], &index_[0], &index_[1], &cells_, &tmp_cells_, &start_, &end_, &tmp_state_,
                    &tmp_radius_, &tmp_ids_, &counts_, &approach_, &old_state_, &ckeys_[0], &ckeys_[1], &cindex_[0],
                    &cindex_[1], &ccells_, &cstart_, &cend_, &ccount_, &capproach_})
    *b = Buffer();
  if (!c_.enabled) return;
  const auto m1 = static_cast<std::size_t>(std::max<std::int64_t>(1, c_.m));
  inv_cell_ = devpack::inverse_cell(c_.cell_size, dbl_);
  counts_ = buffer(m1 * sizeof(std::int32_t), "contact counts");
  approach_ = buffer(m1 * sizeof(std::int32_t), "approaching contact counts");
  old_state_ = buffer(bytes_of(std::max<std::int64_t>(1, 2 * n_)), "contact sweep state");
  const auto cm = static_cast<std::size_t>(c_.cm);  // cloth against free particles (0: none)
  if (cm > 0) {
    ccount_ = buffer(cm * sizeof(std::int32_t), "cloth contact counts");
    capproach_ = buffer(cm * sizeof(std::int32_t), "cloth approaching counts");
  }
  if (c_.mode == DR_BROAD_BRUTE) return;
  for (int q = 0; q < 2; ++q) {
    keys_[q] = buffer(m1 * sizeof(std::uint32_t), "cell keys");
    index_[q] = buffer(m1 * sizeof(std::int32_t), "cell key indices");
  }
  cells_ = buffer(m1 * 4 * sizeof(std::int32_t), "cell coordinates");
  tmp_cells_ = buffer(m1 * 4 * sizeof(std::int32_t), "cell coordinates (reorder)");
  const auto kc = static_cast<std::size_t>(c_.key_count);
  start_ = buffer(kc * sizeof(std::int32_t), "cell starts");
  end_ = buffer(kc * sizeof(std::int32_t), "cell ends");
  // Full-size second copies: grid_reorder writes into them and swaps (no copy back).
  const auto n1 = static_cast<std::size_t>(std::max<std::int64_t>(1, n_));
  tmp_state_ = buffer(bytes_of(2 * static_cast<std::int64_t>(n1)), "reorder state");
  tmp_radius_ = buffer(n1 * real_size_, "reorder radii");
  tmp_ids_ = buffer(n1 * sizeof(std::int64_t), "reorder ids");
  if (cm > 0) {  // the cloth vertices' grid (dr_cloth_contacts.h)
    for (int q = 0; q < 2; ++q) {
      ckeys_[q] = buffer(cm * sizeof(std::uint32_t), "cloth cell keys");
      cindex_[q] = buffer(cm * sizeof(std::int32_t), "cloth cell key indices");
    }
    ccells_ = buffer(cm * 4 * sizeof(std::int32_t), "cloth cell coordinates");
    cstart_ = buffer(kc * sizeof(std::int32_t), "cloth cell starts");
    cend_ = buffer(kc * sizeof(std::int32_t), "cloth cell ends");
  }
  ctx_->reserve_sort(static_cast<std::int64_t>(std::max(m1, cm)), c_.end_bit);
}

// Self-collision buffers, allocated once (sizes from the vertex count m).
void DeviceBackend::init_self_collision(const SystemDesc& desc) {
  sc_ = devpack::pack_self_collision(desc);
  for (Buffer* b : {&sc_slots_, &sc_radius_, &sc_excl_offsets_, &sc_excl_, &sc_old_, &sc_keys_[0], &sc_keys_[1],
                    &sc_index_[0], &sc_index_[1], &sc_cells_, &sc_start_, &sc_end_, &sc_counts_, &sc_approach_})
    *b = Buffer();
  if (sc_.m == 0) return;
  const auto m = static_cast<std::size_t>(sc_.m);
  sc_inv_cell_ = devpack::inverse_cell(sc_.cell_size, dbl_);
  sc_slots_ = buffer_of(sc_.slots.data(), sc_.slots.size() * sizeof(std::int32_t), "self-collision slots");
  sc_radius_ = reals_of(sc_.radius, "self-collision radii");
  sc_excl_offsets_ = buffer_of(sc_.exclusion_offsets.data(), sc_.exclusion_offsets.size() * sizeof(std::int64_t),
                               "self-collision exclusion offsets");
  sc_excl_ = buffer_of(sc_.exclusions.data(), sc_.exclusions.size() * sizeof(std::int32_t), "self-collision exclusions");
  sc_old_ = buffer(bytes_of(2 * sc_.m), "self-collision sweep state");
  for (int q = 0; q < 2; ++q) {
    sc_keys_[q] = buffer(m * sizeof(std::uint32_t), "self-collision cell keys");
    sc_index_[q] = buffer(m * sizeof(std::int32_t), "self-collision key indices");
  }
  sc_cells_ = buffer(m * 4 * sizeof(std::int32_t), "self-collision cell coordinates");
  const std::size_t table = static_cast<std::size_t>(sc_.mask) + 1;
  sc_start_ = buffer(table * sizeof(std::int32_t), "self-collision cell starts");
  sc_end_ = buffer(table * sizeof(std::int32_t), "self-collision cell ends");
  sc_counts_ = buffer(m * sizeof(std::int32_t), "self-collision contact counts");
  sc_approach_ = buffer(m * sizeof(std::int32_t), "self-collision approaching counts");
  ctx_->reserve_sort(sc_.m, sc_.end_bit);
}

// ---- broad phase -----------------------------------------------------------------------------

void DeviceBackend::grid_keys(const DeviceVector& state) {
  require_contacts("grid_keys");
  const DeviceArray& s = state_of(state);
  if (c_.mode == DR_BROAD_BRUTE) return;
  invalidate_neighbour_list();  // the slots are about to move
  cur_ = 0;
  keys_done_ = true;
  if (c_.m == 0) return;
  const Real4Arg origin{c_.origin[0], c_.origin[1], c_.origin[2], 0.0};
  launch(K::dr_grid_keys, c_.m, n_, s.buf, grid_args(), origin, RealArg{inv_cell_}, sentinel(), keys_[cur_],
         index_[cur_], cells_);
  ccur_ = 0;
  if (c_.cm > 0)  // the cloth grid: the same kernel over the cloth range
    launch(K::dr_grid_keys, c_.cm, n_, s.buf, grid_args(c_.cb, c_.cm), origin, RealArg{inv_cell_}, sentinel(),
           ckeys_[0], cindex_[0], ccells_);
}

void DeviceBackend::grid_sort() {
  require_contacts("grid_sort");
  if (c_.mode == DR_BROAD_BRUTE || c_.m == 0 || !keys_done_) return;
  void* k[2] = {keys_[0].get(), keys_[1].get()};
  void* v[2] = {index_[0].get(), index_[1].get()};
  ctx_->sort_pairs(k, v, cur_, c_.m, c_.end_bit);
  if (c_.cm > 0) {  // the cloth grid
    void* ck[2] = {ckeys_[0].get(), ckeys_[1].get()};
    void* cv[2] = {cindex_[0].get(), cindex_[1].get()};
    ctx_->sort_pairs(ck, cv, ccur_, c_.cm, c_.end_bit);
  }
}

// Zeroes the start/end of `key_count` keys, then fills those of the m sorted keys.
void DeviceBackend::cell_ranges(void* keys, std::int64_t m, std::int64_t key_count, const Buffer& start,
                                const Buffer& end) {
  const std::size_t bytes = static_cast<std::size_t>(key_count) * sizeof(std::int32_t);
  ctx_->fill_zero(start.get(), bytes, "cell starts");
  ctx_->fill_zero(end.get(), bytes, "cell ends");
  launch(K::dr_grid_cells, m, m, keys, UIntArg{static_cast<std::uint32_t>(key_count)}, start, end);
}

void DeviceBackend::grid_cells() {
  require_contacts("grid_cells");
  if (c_.mode == DR_BROAD_BRUTE) return;
  cell_ranges(keys_[cur_].get(), keys_done_ ? c_.m : 0, c_.key_count, start_, end_);
  if (c_.cm > 0) cell_ranges(ckeys_[ccur_].get(), keys_done_ ? c_.cm : 0, c_.key_count, cstart_, cend_);
  built_ = true;
}

void DeviceBackend::grid_reorder(DeviceVector& state) {
  require_contacts("grid_reorder");
  DeviceArray& s = state_of(state);
  if (c_.mode == DR_BROAD_BRUTE || c_.m == 0 || !keys_done_) return;
  launch(K::dr_reorder_swap, n_, n_, s.buf, grid_args(), index_[cur_], radius_, ids_, cells_, tmp_state_, tmp_radius_,
         tmp_ids_, tmp_cells_);
  take_reordered(s);
}

// The reordered copies become the arrays; the old ones are the next reorder's scratch.
void DeviceBackend::take_reordered(DeviceArray& s) {
  s.buf.swap(tmp_state_);
  radius_.swap(tmp_radius_);
  ids_.swap(tmp_ids_);
  cells_.swap(tmp_cells_);
}

// The four ops in one launch where the API sorts a small system in one thread block
// (DR_CUDA_ONLY_KERNELS): at 10^3 spheres the launches of the composition (keys, sort,
// clears, cells, reorder) cost more than their work. The same keys, order, ranges and
// reordered arrays. Not with a cloth grid (its own keys and sort).
void DeviceBackend::broad_phase(DeviceVector& state) {
  if (!one_block_broad_phase()) {
    Backend::broad_phase(state);
    build_neighbour_list(state);
    return;
  }
  DeviceArray& s = state_of(state);
  cur_ = 0;  // sorted in place
  keys_done_ = true;
  const Real4Arg origin{c_.origin[0], c_.origin[1], c_.origin[2], 0.0};
  launch_groups(K::dr_small_broad_phase, 1, n_, s.buf, grid_args(), origin, RealArg{inv_cell_}, sentinel(),
                keys_[0], index_[0], cells_, start_, end_, radius_, ids_, tmp_state_, tmp_radius_, tmp_ids_,
                tmp_cells_, static_cast<std::int32_t>(c_.end_bit));
  built_ = true;
  take_reordered(s);
  build_neighbour_list(state);
}
bool DeviceBackend::one_block_broad_phase() const {
  // Bounds keep the one block's loops short: the cleared ranges (key_count) and the
  // copied slots (capacity, the unsorted ones included).
  const std::int64_t limit = ctx_->one_block_sort_limit();
  constexpr std::int64_t kMaxKeys = 1 << 16;
  return limit > 0 && c_.enabled && c_.mode != DR_BROAD_BRUTE && c_.m > 0 && c_.m <= limit && c_.cm == 0 &&
         c_.key_count <= kMaxKeys && n_ <= 4 * limit;
}

// ---- arguments -------------------------------------------------------------------------------

GridArgs DeviceBackend::grid_args(std::int64_t b, std::int64_t m) const {
  return {static_cast<std::int32_t>(c_.mode), c_.dims[0], c_.dims[1], c_.dims[2], UIntArg{c_.mask}, b, m};
}

// DR_CROSS_ARGS: side 0 = cloth vertices gather over particles, 1 = the reverse.
CrossArgs DeviceBackend::cross_args(int side) const {
  if (side == 0) return {0, c_.cb, c_.cm, or_dummy(ccells_), or_dummy(start_), or_dummy(end_), dummy_.get()};
  return {1, c_.cb, c_.cm, or_dummy(cells_), or_dummy(cstart_), or_dummy(cend_), or_dummy(cindex_[ccur_])};
}

ForceArgs DeviceBackend::force_args(const DeviceVector& state, const char* op) const {
  const bool dem = c_.enabled && c_.dem;
  if (dem) require_grid(op);
  return {static_cast<std::int32_t>(has_tris_ ? 1 : 0),
          tri_offsets_.get(),
          vertex_tris_.get(),
          tri_v_.get(),
          tri_param_.get(),
          static_cast<std::int32_t>(dem ? 1 : 0),
          grid_args(),
          radius_.get(),
          or_dummy(cells_),
          or_dummy(start_),
          or_dummy(end_),
          dem ? list_for(state) : ListArgs{dummy_.get(), 0},
          Real4Arg{c_.param[0], c_.param[1], c_.param[2], 0.0}};
}

void DeviceBackend::require_contacts(const char* op) const {
  if (!c_.enabled) throw Error(ExitCode::Failure, api_ + ": " + op + ": contacts are off in this system");
}
void DeviceBackend::require_grid(const char* op) const {
  require_contacts(op);
  if (c_.mode != DR_BROAD_BRUTE && !built_)
    throw Error(ExitCode::Failure, api_ + ": " + op + ": no grid yet (call broad_phase first)");
}

// DEM cloth-particle forces of both sides added to out (dr_cross_dem_add_entry); each
// slot adds its own force, so the two launches touch disjoint slots.
void DeviceBackend::cross_dem_add(void* state, void* out, std::int64_t off, int times_w, double h) {
  if (c_.cm == 0) return;
  const Real4Arg cp{c_.param[0], c_.param[1], c_.param[2], 0.0};
  for (int side = 0; side < 2; ++side)
    launch(K::dr_cross_dem_add, side == 0 ? c_.cm : c_.m, n_, state, out, off, static_cast<std::int32_t>(times_w),
           RealArg{h}, radius_, grid_args(), cross_args(side), cp);
}

// ---- sphere-sphere contacts ------------------------------------------------------------------

// Appends the slot pairs a pairs kernel writes (one gather per own position, from the
// per-position counts on the device) to `pairs`.
void DeviceBackend::read_pairs(void* counts, std::int64_t m, std::int64_t total, std::vector<std::int32_t>& pairs,
                               KernelId pairs_kernel, const DeviceArray& s, int side) {
  std::vector<std::int32_t> per(static_cast<std::size_t>(m));
  ctx_->read(per.data(), counts, per.size() * sizeof(std::int32_t), "contact counts");
  std::vector<std::int64_t> offsets(per.size());
  std::int64_t run = 0;
  for (std::size_t k = 0; k < per.size(); ++k) offsets[k] = run, run += per[k];
  const Buffer off = buffer_of(offsets.data(), offsets.size() * sizeof(std::int64_t), "contact pair offsets");
  const std::size_t bytes = static_cast<std::size_t>(total) * 2 * sizeof(std::int32_t);
  const Buffer out = buffer(bytes, "contact pairs");
  if (side < 0)
    launch(pairs_kernel, m, n_, s.buf, radius_, or_dummy(cells_), or_dummy(start_), or_dummy(end_), grid_args(), off,
           out);
  else
    launch(pairs_kernel, m, n_, s.buf, radius_, grid_args(), cross_args(side), off, out);
  const std::size_t at = pairs.size();
  pairs.resize(at + static_cast<std::size_t>(total) * 2);
  ctx_->read(pairs.data() + at, out.get(), bytes, "contact pairs");
}

std::int64_t DeviceBackend::count_contacts(const DeviceVector& state,
                                           std::vector<std::array<std::int64_t, 2>>* id_pairs) {
  require_grid("count_contacts");
  const DeviceArray& s = state_of(state);
  if (id_pairs) id_pairs->clear();
  if (c_.m == 0) return 0;
  launch(K::dr_contact_count, c_.m, n_, s.buf, radius_, or_dummy(cells_), or_dummy(start_), or_dummy(end_),
         grid_args(), static_cast<std::int32_t>(0), counts_);
  const std::int64_t groups = devpack::reduce_groups(c_.m, reduce_wg_);
  launch_groups(K::dr_count_sum_partial, groups, c_.m, counts_, partial_);
  std::int64_t total = read_count_partials(groups);
  std::vector<std::int32_t> pairs;
  if (id_pairs && total > 0) read_pairs(counts_.get(), c_.m, total, pairs, K::dr_contact_pairs, s, -1);
  if (c_.cm > 0) {  // cloth-particle pairs, each once from its cloth vertex
    launch(K::dr_cross_counts, c_.cm, n_, s.buf, radius_, grid_args(), cross_args(0), static_cast<std::int32_t>(0),
           ccount_, capproach_);
    const std::int64_t cgroups = devpack::reduce_groups(c_.cm, reduce_wg_);
    launch_groups(K::dr_count_sum_partial, cgroups, c_.cm, ccount_, partial_);
    const std::int64_t cross = read_count_partials(cgroups);
    total += cross;
    if (id_pairs && cross > 0) read_pairs(ccount_.get(), c_.cm, cross, pairs, K::dr_cross_pairs, s, 0);
  }
  if (id_pairs && !pairs.empty()) {
    std::vector<std::int64_t> ids;
    download_ids(ids);
    slot_pairs_to_sorted_id_pairs(pairs, ids, *id_pairs);
  }
  return total;
}

void DeviceBackend::resolve_contacts(DeviceVector& state) {
  require_grid("resolve_contacts");
  DeviceArray& s = state_of(state);
  if (c_.m == 0) return;
  const Real4Arg param{c_.param[0], c_.param[1], 0.0, 0.0};
  for (int it = 0; it < c_.iterations; ++it) {
    // Jacobi: the sweep reads the state as it was at its start.
    ctx_->copy(old_state_.get(), s.buf.get(), bytes_of(2 * n_), "contact sweep");
    launch(K::dr_impulse_counts, c_.m, n_, old_state_, radius_, or_dummy(cells_), or_dummy(start_), or_dummy(end_),
           grid_args(), counts_, approach_);
    if (c_.cm > 0) {  // the counts of both sides include the cloth-particle contacts
      launch(K::dr_cross_counts, c_.cm, n_, old_state_, radius_, grid_args(), cross_args(0),
             static_cast<std::int32_t>(0), ccount_, capproach_);
      launch(K::dr_cross_counts, c_.m, n_, old_state_, radius_, grid_args(), cross_args(1),
             static_cast<std::int32_t>(1), counts_, approach_);
    }
    launch(K::dr_impulse_sweep, c_.m, n_, old_state_, s.buf, radius_, or_dummy(cells_), or_dummy(start_),
           or_dummy(end_), counts_, approach_, grid_args(), param);
    if (c_.cm > 0) {
      launch(K::dr_cross_impulse, c_.cm, n_, old_state_, s.buf, radius_, grid_args(), cross_args(0), ccount_,
             capproach_, counts_, approach_, param);
      launch(K::dr_cross_impulse, c_.m, n_, old_state_, s.buf, radius_, grid_args(), cross_args(1), counts_,
             approach_, ccount_, capproach_, param);
    }
  }
}

// ---- cloth self-collision ----------------------------------------------------------------------
// Per sweep, all on the device: compact start state + keys, the sort, cell ranges, counts,
// corrections.
void DeviceBackend::resolve_self_collisions(DeviceVector& state) {
  DeviceArray& s = state_of(state);
  if (sc_.m == 0) return;
  const UIntArg mask{sc_.mask};
  for (int it = 0; it < sc_.iterations; ++it) {
    int cur = 0;
    launch(K::dr_self_keys, sc_.m, n_, s.buf, sc_.m, mask, sc_slots_, RealArg{sc_inv_cell_}, sc_old_, sc_keys_[cur],
           sc_index_[cur], sc_cells_);
    void* k[2] = {sc_keys_[0].get(), sc_keys_[1].get()};
    void* v[2] = {sc_index_[0].get(), sc_index_[1].get()};
    ctx_->sort_pairs(k, v, cur, sc_.m, sc_.end_bit);
    cell_ranges(sc_keys_[cur].get(), sc_.m, static_cast<std::int64_t>(sc_.mask) + 1, sc_start_, sc_end_);
    const Buffer& order = sc_index_[cur];
    launch(K::dr_self_counts, sc_.m, sc_.m, mask, sc_old_, sc_slots_, sc_radius_, sc_excl_offsets_, sc_excl_,
           sc_cells_, sc_start_, sc_end_, order, sc_counts_, sc_approach_);
    launch(K::dr_self_sweep, sc_.m, sc_.m, mask, sc_old_, sc_slots_, sc_radius_, sc_excl_offsets_, sc_excl_, sc_cells_,
           sc_start_, sc_end_, order, sc_counts_, sc_approach_, n_, s.buf);
  }
}

}  // namespace drape::device
