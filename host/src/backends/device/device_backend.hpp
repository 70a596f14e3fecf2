// The Backend of every device API, written once over a ComputeContext (the API's adapter):
// the shared kernels (kernels/common/dr_kernels.h) launched with flat arguments, the
// static system packed by device_pack.hpp, every buffer allocated at initialize() so that
// a step allocates nothing. Vector ops, physics and implicit Euler are in
// device_backend.cpp; the broad phase, contacts and self-collision in device_contacts.cpp.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "backends/backend.hpp"
#include "backends/device/compute_context.hpp"
#include "backends/device/device_fluid.hpp"
#include "backends/device/device_pack.hpp"
#include "backends/device/kernel_args.hpp"
#include "cpu_reference/posed_colliders.hpp"

namespace drape::device {

// A DeviceVector in a context's memory.
class DeviceArray final : public DeviceVector {
 public:
  DeviceArray(Buffer b, std::int64_t n) : buf(std::move(b)), count(n) {}
  std::int64_t size() const override { return count; }
  Buffer buf;  // null when count == 0
  std::int64_t count = 0;
};

class DeviceBackend final : public Backend {
 public:
  DeviceBackend(std::unique_ptr<ComputeContext> ctx, Precision precision);
  ~DeviceBackend() override;

  std::string name() const override { return ctx_->api(); }
  std::string device() const override { return ctx_->device(); }
  Precision precision() const override { return precision_; }
  bool supports(const std::string& feature) const override;
  void initialize(const SystemDesc& desc) override;
  void synchronize() override { ctx_->synchronize(); }
  bool record_mark(std::size_t index) noexcept override { return ctx_->record_mark(index); }
  double mark_seconds(std::size_t from, std::size_t to) noexcept override { return ctx_->mark_seconds(from, to); }

  // ---- storage and vector operations (device_backend.cpp)
  std::unique_ptr<DeviceVector> allocate(std::int64_t size) override;
  void upload(DeviceVector& dst, const std::vector<Real4>& src) override;
  void download(const DeviceVector& src, std::vector<Real4>& dst) override;
  void copy(DeviceVector& dst, const DeviceVector& src) override;
  void combine(DeviceVector& out, const DeviceVector& base, const std::vector<double>& coef,
               const std::vector<const DeviceVector*>& terms) override;
  double dot(const DeviceVector& a, const DeviceVector& b) override;
  double scaled_max_error(const DeviceVector& err, const DeviceVector& y0, const DeviceVector& y1) override;
  std::array<double, 2> max_motion(const DeviceVector& state, const DeviceVector& reference) override;
  void kick_drift(DeviceVector& state, const DeviceVector& deriv, double h_kick, double h_drift) override;

  // ---- physics
  void derivative(const DeviceVector& state, DeviceVector& deriv) override;
  void symplectic_euler_step(const DeviceVector& u0, DeviceVector& u1, DeviceVector& work, double h) override;
  void symplectic_euler_collide_step(const DeviceVector& u0, DeviceVector& u1, DeviceVector& work,
                                     double h) override;
  void collide(const DeviceVector& before, DeviceVector& after, double dt) override;
  void set_collider_time(double t) override { collider_time_ = t; }
  std::vector<MeshQueryHit> mesh_query(int mesh, const std::vector<Vec3>& points, double radius,
                                       bool segments) override;
  void spawn(DeviceVector& state, const std::vector<SpawnRecord>& records) override;
  void kill(DeviceVector& state, const std::vector<std::int32_t>& slots) override;
  InstabilityReport find_unstable(const DeviceVector& state, const Vec3& center, double limit) override;
  bool defers_unstable_checks() const override { return true; }
  void queue_unstable_check(const DeviceVector& state, const Vec3& center, double limit) override;
  InstabilityReport take_unstable_check() override;
  void measure_steps(const DeviceVector* reference, const Vec3& center, double limit) override;

  // ---- implicit Euler and its CG loop
  void implicit_matvec(const DeviceVector& state, double h, const DeviceVector& in, DeviceVector& out) override;
  void implicit_rhs(const DeviceVector& state, double h, DeviceVector& rhs) override;
  void implicit_precondition(const DeviceVector& state, double h, const DeviceVector& in,
                             DeviceVector& out) override;
  double implicit_matvec_dot(const DeviceVector& state, double h, const DeviceVector& in, DeviceVector& out) override;
  std::array<double, 2> implicit_cg_advance(const DeviceVector& state, double h, double alpha, DeviceVector& x,
                                            DeviceVector& r, DeviceVector& z, const DeviceVector& p,
                                            const DeviceVector& ap) override;
  void cg_start(const CgLoop& loop) override;
  void cg_iterate(const DeviceVector& state, double h, DeviceVector& x, DeviceVector& r, DeviceVector& z,
                  DeviceVector& p, DeviceVector& ap, std::int64_t count) override;
  CgOutcome cg_outcome() override;
  void implicit_update(DeviceVector& state, const DeviceVector& dv, double h) override;
  void xpbd_predict(const DeviceVector& u0, DeviceVector& u1, double h) override;
  void xpbd_sweep(const DeviceVector& prev, const DeviceVector& from, DeviceVector& to, DeviceVector& lambda,
                  double h, bool first) override;
  void xpbd_velocity(const DeviceVector& prev, DeviceVector& state, double h) override;
  void vbd_sweep(const DeviceVector& start, const DeviceVector& target, DeviceVector& state, double h) override;
  std::int64_t vbd_colours() const override;
  std::int64_t listed_force_passes() const override { return listed_passes_; }

  // ---- ids
  void download_ids(std::vector<std::int64_t>& ids) override;
  void kill_ids(DeviceVector& state, const std::vector<std::int64_t>& sorted_ids) override;

  // ---- broad phase, contacts, self-collision (device_contacts.cpp)
  void grid_keys(const DeviceVector& state) override;
  void grid_sort() override;
  void grid_cells() override;
  void grid_reorder(DeviceVector& state) override;
  void broad_phase(DeviceVector& state) override;
  std::int64_t count_contacts(const DeviceVector& state, std::vector<std::array<std::int64_t, 2>>* id_pairs) override;
  void resolve_contacts(DeviceVector& state) override;
  void resolve_self_collisions(DeviceVector& state) override;

  // ---- SPH fluid (device_fluid.cpp): PBF and WCSPH
  FluidReport solve_fluid(DeviceVector& state, double dt) override;
  void fluid_densities(const DeviceVector& state, std::vector<double>& density,
                       std::vector<std::int64_t>& neighbours) override;

 private:
  // ---- launches: the arguments in the kernel's order
  template <typename... Args>
  void launch(KernelId k, std::int64_t items, const Args&... args) {
    const ArgList list = arg_list(args...);
    ctx_->launch(k, items, list.data(), list.size());
  }
  template <typename... Args>
  void launch_groups(KernelId k, std::int64_t groups, const Args&... args) {
    const ArgList list = arg_list(args...);
    ctx_->launch_groups(k, groups, list.data(), list.size());
  }

  // ---- memory
  std::size_t bytes_of(std::int64_t count) const { return static_cast<std::size_t>(count) * 4 * real_size_; }
  Buffer buffer(std::size_t bytes, const char* what) { return Buffer(*ctx_, bytes, what); }
  Buffer buffer_of(const void* data, std::size_t bytes, const char* what);
  Buffer reals_of(const std::vector<double>& v, const char* what);
  Buffer zeroed(std::int64_t count);  // `count` zero Real4 entries, as the cpu backend's vectors
  void ensure_size(DeviceArray& v, std::int64_t count);
  void* or_dummy(const Buffer& b) const { return b ? b.get() : dummy_.get(); }
  std::vector<double> read_partials(std::int64_t count);  // accumulators of partial_, as double
  std::vector<double> read_partials(const Buffer& from, std::int64_t count);
  std::int64_t read_count_partials(std::int64_t groups);  // the sum of integer partials

  DeviceArray& state_of(DeviceVector& v);
  const DeviceArray& state_of(const DeviceVector& v) const;
  const DeviceArray& velocity_sized(const DeviceVector& v) const;
  // The operands of a velocity-space operator out = A(state) in, checked, with `out`
  // sized as `in`: the prologue every implicit-Euler op shares.
  struct VelocityOperands {
    const DeviceArray& state;
    const DeviceArray& in;
    DeviceArray& out;
  };
  VelocityOperands velocity_operands(const DeviceVector& state, const DeviceVector& in, DeviceVector& out);

  // ---- pieces of the ops
  void launch_symplectic_euler(const DeviceVector& u0, DeviceVector& u1, double h, bool with_colliders);
  bool single_pass_step(const DeviceVector& u0, const DeviceVector& u1) const;
  std::int64_t launch_unstable_partial(const DeviceVector& state, const Vec3& center, double limit);
  void* kept_diagonal(const DeviceArray& s, double h);
  Real4Arg gravity_arg() const { return {gravity_[0], gravity_[1], gravity_[2], 0.0}; }

  void init_meshes(SystemDesc& desc);  // device_meshes.cpp
  void* stage_posed(double dt);
  void collide_posed(const DeviceArray& before, DeviceArray& after, double dt);
  void init_contacts();
  void init_self_collision(const SystemDesc& desc);
  bool one_block_broad_phase() const;
  void take_reordered(DeviceArray& s);
  void cell_ranges(void* keys, std::int64_t m, std::int64_t key_count, const Buffer& start, const Buffer& end);
  GridArgs grid_args() const { return grid_args(c_.b, c_.m); }
  GridArgs grid_args(std::int64_t b, std::int64_t m) const;
  CrossArgs cross_args(int side) const;
  ForceArgs force_args(const DeviceVector& state, const char* op) const;
  void cross_dem_add(void* state, void* out, std::int64_t off, int times_w, double h);
  std::int64_t count_pairs(KernelId count_kernel, const std::vector<std::int32_t>& counts);
  void read_pairs(void* counts, std::int64_t m, std::int64_t total, std::vector<std::int32_t>& pairs,
                  KernelId pairs_kernel, const DeviceArray& s, int side);
  UIntArg sentinel() const { return UIntArg{static_cast<std::uint32_t>(c_.key_count)}; }
  void require_contacts(const char* op) const;
  void require_grid(const char* op) const;
  // ---- the fluid (device_fluid.cpp)
  void init_fluid(const SystemDesc& desc);
  void allocate_fluid_rows();
  void build_fluid_rows(const DeviceArray& s);
  struct FluidErrors {
    double average = 0.0, max = 0.0;
    std::int64_t longest_row = 0;
  };
  FluidErrors fluid_density(int mode, int from);
  FluidErrors fluid_errors(const Buffer& of);
  FluidReport solve_dfsph(const DeviceArray& s, double dt);  // device_dfsph.cpp
  FluidErrors fluid_density_checked(const DeviceArray& s, int mode, int from);
  SphArgs sph_args() const;
  RowsArgs rows_args() const;
  // ---- the DEM neighbour list (device_neighbour_list.cpp)
  void init_neighbour_list(const SystemDesc& desc);
  void invalidate_neighbour_list();
  void build_neighbour_list(const DeviceVector& state);
  void note_copy(const DeviceVector& dst, const DeviceVector& src);
  void note_motion(const DeviceVector& state, const DeviceVector& reference, double moved);
  ListArgs list_for(const DeviceVector& state) const;

  std::unique_ptr<ComputeContext> ctx_;  // first: every Buffer below goes before it
  Precision precision_;
  std::string api_;
  bool dbl_ = true, acc_dbl_ = true;
  std::size_t real_size_ = 8;
  int reduce_wg_ = DR_REDUCE_WG;

  std::int64_t n_ = 0;
  Vec3 gravity_{0, 0, 0};
  double drag_ = 0.0;
  std::int64_t link_count_ = 0;  // SystemDesc::links.size() (XPBD's λ: one a link end)
  // VBD: slots sorted by colour, colour c at vbd_starts_[c] .. vbd_starts_[c + 1].
  Buffer vbd_slots_;
  void init_vbd(const SystemDesc& desc);  // device_vbd.cpp
  std::vector<std::int64_t> vbd_starts_;
  int n_planes_ = 0, n_spheres_ = 0, n_boxes_ = 0;
  std::size_t n_emitters_ = 0;
  bool has_tris_ = false;
  Buffer offsets_, other_, params_, planes_, spheres_, emitters_, seeds_, radius_, partial_, boxes_, ids_, tri_v_,
      tri_param_, tri_offsets_, vertex_tris_, dummy_;
  // Meshes and posed colliders (device_meshes.cpp): the posed ones' poses as the cpu
  // backend has them, the device mesh of each posed mesh (-1: a sphere or box), the
  // trees of every mesh flat, and the staged records' bytes (kept until the next stage).
  reference::PosedColliders posed_;
  std::vector<int> posed_mesh_index_;
  int n_posed_ = 0, n_static_meshes_ = 0, n_meshes_ = 0;
  bool ext_colliders_ = false;  // meshes or posed colliders: dr_collide_posed
  double collider_time_ = 0.0;
  Buffer mesh_info_, mesh_coef_, mesh_nodes_, mesh_links_, mesh_corners_, mesh_tri_id_;
  std::vector<unsigned char> posed_bytes_;
  std::int64_t check_groups_ = 0;  // the queued instability check's partials (0: none queued)
  // measure_steps(): the pipeline's reference and check bounds; the measured step's
  // partials (motion, check codes) and the stamps of the state they describe and of the
  // reference when they were taken.
  bool measuring_ = false;
  const DeviceVector* measure_ref_ = nullptr;
  Vec3 measure_center_{0, 0, 0};
  double measure_limit_ = 0.0;
  Buffer step_motion_, step_check_;
  std::uint64_t measured_stamp_ = 0, measured_ref_stamp_ = 0;
  bool measured_for(const DeviceVector& state) const { return measuring_ && state.stamp() == measured_stamp_; }

  // Broad phase and contacts: (keys, index) ping-pong pairs of the sort, keys_[cur_]
  // current; cells per sortable position; start/end per key; the reorder's full-size
  // copies (taken in place of the arrays); the impulse sweep's start state and counts.
  devpack::PackedContacts c_;
  double inv_cell_ = 1.0;
  bool built_ = false, keys_done_ = false;
  int cur_ = 0;
  Buffer keys_[2], index_[2], cells_, tmp_cells_, start_, end_, tmp_state_, tmp_radius_, tmp_ids_, counts_,
      approach_, old_state_;
  // The DEM neighbour list: (1 + cap) rows of c_.m ints (cap 0: none for this system);
  // the stamps of the state it was built from, of a copy of that state (the pipeline's
  // reference) and of the latest state max_motion showed it holds for.
  Buffer nbr_;
  std::int64_t nbr_cap_ = 0;
  double list_r_max_ = 0.0;  // the largest radius a sortable slot can have
  bool nbr_built_ = false, skin_seen_ = false;
  std::uint64_t list_state_stamp_ = 0, list_ref_stamp_ = 0, list_holds_stamp_ = 0;
  mutable std::int64_t listed_passes_ = 0;  // listed_force_passes()
  // Cloth against free particles (c_.cm > 0): the cloth vertices' grid (ckeys_[ccur_]
  // current), and per cloth vertex its impulse-sweep counts.
  int ccur_ = 0;
  Buffer ckeys_[2], cindex_[2], ccells_, cstart_, cend_, ccount_, capproach_;
  // Cloth self-collision: static per-vertex data, the compact sweep state, the grid's
  // (keys, index) ping-pong pairs, cells per vertex, start/end per key, counts.
  devpack::PackedSelfCollision sc_;
  double sc_inv_cell_ = 1.0;
  Buffer sc_slots_, sc_radius_, sc_excl_offsets_, sc_excl_, sc_old_, sc_keys_[2], sc_index_[2], sc_cells_, sc_start_,
      sc_end_, sc_counts_, sc_approach_;
  // Implicit Euler's kept preconditioner blocks (kept_diagonal): of the state with this
  // stamp (0: none) and this h.
  Buffer diagonal_;
  std::uint64_t diagonal_stamp_ = 0;
  double diagonal_h_ = 0.0;
  // The CG loop's scalars on the device (DR_CG_*), and the host's last look at them.
  Buffer cg_scalars_;
  CgOutcome cg_outcome_;
  bool cg_queued_ = false;  // iterations queued since the last look
  DeviceFluid fl_;
};

// The backend of a device API whose adapter is Context (constructed from the precision).
template <typename Context>
std::unique_ptr<Backend> make_device_backend(Precision precision) {
  return std::make_unique<DeviceBackend>(std::make_unique<Context>(precision), precision);
}

}  // namespace drape::device
