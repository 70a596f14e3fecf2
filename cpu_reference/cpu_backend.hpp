// The `cpu` backend: the oracle every other backend is compared with, and the CPU
// fallback. Plain C++ with Eigen, parallel over particles with OpenMP. It is written
// independently of kernels/ so that a bug in a kernel is not also a bug in its oracle.
#pragma once

#include <memory>

#include "backends/backend.hpp"
#include "cpu_reference/lane_links.hpp"
#include "cpu_reference/packed_links.hpp"
#include "cpu_reference/broad_phase.hpp"
#include "cpu_reference/cloth_contacts.hpp"
#include "cpu_reference/cloth_self_collision.hpp"
#include "cpu_reference/cloth_triangle_collision.hpp"
#include "cpu_reference/collide.hpp"
#include "cpu_reference/contacts.hpp"
#include "cpu_reference/dfsph_step.hpp"
#include "cpu_reference/implicit_blocks.hpp"
#include "cpu_reference/posed_colliders.hpp"

namespace drape::reference {

template <typename Real>
class CpuBackend final : public Backend {
 public:
  std::string name() const override { return "cpu"; }
  std::string device() const override;
  Precision precision() const override;
  bool supports(const std::string& feature) const override;
  void initialize(const SystemDesc& desc) override;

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
  // The derivative, then the kick and drift from u0 straight into u1 (no state copy).
  void symplectic_euler_step(const DeviceVector& u0, DeviceVector& u1, DeviceVector& work, double h) override;
  void symplectic_euler_collide_step(const DeviceVector& u0, DeviceVector& u1, DeviceVector& work,
                                     double h) override;
  void derivative(const DeviceVector& state, DeviceVector& deriv) override;
  void collide(const DeviceVector& before, DeviceVector& after, double dt) override;
  void set_collider_time(double t) override { collider_time_ = t; }
  std::vector<MeshQueryHit> mesh_query(int mesh, const std::vector<Vec3>& points, double radius,
                                       bool segments) override;
  void spawn(DeviceVector& state, const std::vector<SpawnRecord>& records) override;
  void kill(DeviceVector& state, const std::vector<std::int32_t>& slots) override;
  InstabilityReport find_unstable(const DeviceVector& state, const Vec3& center, double limit) override;

  void implicit_matvec(const DeviceVector& state, double h, const DeviceVector& in, DeviceVector& out) override;
  void implicit_rhs(const DeviceVector& state, double h, DeviceVector& rhs) override;
  void implicit_precondition(const DeviceVector& state, double h, const DeviceVector& in,
                             DeviceVector& out) override;
  void implicit_update(DeviceVector& state, const DeviceVector& dv, double h) override;
  // Conjugate gradients in fused passes over the assembled blocks (implicit_blocks.hpp):
  // A·p with p·Ap in one pass; x, r, z = P⁻¹ r with r·r and r·z in one; p = z + β p. The
  // loop's scalars and control are Backend::cg_iterate's; the sums are summed in fixed
  // chunks (kCgChunk rows, then over chunks in order), so the same bits at any thread count.
  double implicit_matvec_dot(const DeviceVector& state, double h, const DeviceVector& p, DeviceVector& out) override;
  std::array<double, 2> implicit_cg_advance(const DeviceVector& state, double h, double alpha, DeviceVector& x,
                                            DeviceVector& r, DeviceVector& z, const DeviceVector& p,
                                            const DeviceVector& ap) override;
  void cg_start(const CgLoop& loop) override;
  void cg_iterate(const DeviceVector& state, double h, DeviceVector& x, DeviceVector& r, DeviceVector& z,
                  DeviceVector& p, DeviceVector& ap, std::int64_t count) override;
  CgOutcome cg_outcome() override { return cg_out_; }
  // For the tests: implicit_matvec row by row in scalar code over the same blocks (float32
  // with AVX2: implicit_row_lanes, the twin of the 8-lane product), and whether the blocks
  // are in the lanes' layout.
  void implicit_matvec_scalar(const DeviceVector& state, double h, const DeviceVector& in, DeviceVector& out);
  bool implicit_lanes() const;
  // Off: the scalar assembly and product over the spring CSR even where AVX2 would run.
  void use_implicit_lanes(bool on);
  void xpbd_predict(const DeviceVector& u0, DeviceVector& u1, double h) override;
  void xpbd_sweep(const DeviceVector& prev, const DeviceVector& from, DeviceVector& to, DeviceVector& lambda,
                  double h, bool first) override;
  void xpbd_velocity(const DeviceVector& prev, DeviceVector& state, double h) override;
  void vbd_sweep(const DeviceVector& start, const DeviceVector& target, DeviceVector& state, double h) override;
  std::int64_t vbd_colours() const override;

  void download_ids(std::vector<std::int64_t>& ids) override;
  void kill_ids(DeviceVector& state, const std::vector<std::int64_t>& sorted_ids) override;
  void grid_keys(const DeviceVector& state) override;
  void grid_sort() override;
  void grid_cells() override;
  void grid_reorder(DeviceVector& state) override;
  std::int64_t count_contacts(const DeviceVector& state, std::vector<std::array<std::int64_t, 2>>* id_pairs) override;
  void resolve_contacts(DeviceVector& state) override;
  void resolve_self_collisions(DeviceVector& state) override;
  void resolve_cloth_triangle_collisions(DeviceVector& state, double dt) override;
  void restart_cloth_paths(const DeviceVector& state) override;
  // What the last resolve_cloth_triangle_collisions did (tests, bench).
  const TriangleCollisionReport& triangle_collision_report() const { return triangle_report_; }
  FluidReport solve_fluid(DeviceVector& state, double dt) override;
  void fluid_densities(const DeviceVector& state, std::vector<double>& density,
                       std::vector<std::int64_t>& neighbours) override;

 private:
  SystemDesc desc_;
  std::vector<MeshObstacle> meshes_;  // desc_.meshes with their trees (they point into desc_)
  // The moving and turned colliders, taken out of desc_'s spheres, boxes and meshes.
  PosedColliders posed_;
  double collider_time_ = 0.0;  // the start of the step collide() runs over next
  std::vector<Real> radius_;
  DfsphWarmStart dfsph_warm_;  // model dfsph: the divergence solve's last multipliers (dfsph_step.hpp)
  std::vector<PackedLink> packed_links_;     // desc_.links, 8 bytes a link end (packed_links.hpp)
  std::vector<LinkParams<Real>> link_params_;
  // VBD's Gauss–Seidel order: the slots of each colour (vbd_colouring.hpp).
  std::vector<std::vector<std::int64_t>> vbd_colour_slots_;
  LaneLinks lane_links_;  // float32 with AVX2: the links regrouped for the 8-wide gather, else empty
  std::vector<std::int32_t> lane_other_;  // lane_links_.links' other slots alone (the implicit product)
  SpringLink link(std::int64_t k) const {
    const PackedLink& p = packed_links_[static_cast<std::size_t>(k)];
    return unpack_link(p, link_params_[static_cast<std::size_t>(p.param)]);
  }
  std::vector<std::int64_t> ids_;  // per slot, -1: unused or dead
  CpuGrid grid_;
  SelfCollisionGrid self_grid_;  // cloth self-collision: its own grid over the cloth vertices
  ClothTriangleCollision triangle_collision_;  // cloth triangle collision ("model": "triangles")
  TriangleCollisionReport triangle_report_;
  ImplicitBlocks<Real> implicit_;  // implicit Euler's blocks for the last (state, h) (implicit_blocks.hpp)
  const ImplicitBlocks<Real>& implicit_blocks(const DeviceVector& state, double h);
  // Assembles implicit_ for (state, h); with `rhs`, implicit_rhs's right-hand side in the
  // same pass (with the DEM forces `dem_f` of the sortable slots; not the cloth–particle ones).
  void assemble_implicit(const std::vector<Vec4Of<Real>>& s, std::uint64_t stamp, double h,
                         std::vector<Vec4Of<Real>>* rhs, const Vec4Of<Real>* dem_f = nullptr);
  bool implicit_split() const;  // whether the implicit passes run on all threads
  template <typename Each>
  void implicit_rows(const std::vector<Vec4Of<Real>>& p, std::vector<Vec4Of<Real>>& o, std::int64_t begin,
                     std::int64_t end, Each&& each) const;
  bool implicit_lanes_enabled_ = true;
  std::vector<double> cg_partial_;  // per chunk: the fused passes' partial sums
  CgLoop cg_loop_;                  // the fused loop's scalars (rz as it evolves)
  CgOutcome cg_out_;
  bool dem_ = false;  // contacts on with the dem model: derivative() adds contact forces
  NeighbourList dem_list_;        // dem over a grid: the pairs of the last broad phase
  DemScratch<Real> dem_scratch_;  // and dem_forces' scratch
  ContactView<Real> dem_view(const std::vector<Vec4Of<Real>>& s) const {
    return {s.data(), desc_.capacity, radius_.data(), &grid_, &desc_.contacts, &dem_list_};
  }
  bool cloth_contacts_ = false;  // cloth vertices collide with the free particles
  CpuGrid cloth_grid_;           // their grid (cloth_contacts.hpp)
  CrossView<Real> cross_view(const std::vector<Vec4Of<Real>>& s) const {
    return {s.data(), desc_.capacity, radius_.data(), &grid_, &cloth_grid_, &desc_.contacts};
  }
  void require_grid(const char* op) const;
  bool particle_step(const DeviceVector& u0, DeviceVector& u1, double h, bool colliders);
  // collide()'s work, shared with particle_step: whether the scene has colliders, their
  // poses made ready for a step of length dt, and one live slot's response over it
  // (x0, v0 before the step; x1, v1 after it, corrected in place).
  bool has_colliders() const;
  bool has_only_planes() const;
  void prepare_colliders(double dt);
  void collide_slot(const Vec4Of<Real>& x0, const Vec4Of<Real>& v0, Vec4Of<Real>& x1, Vec4Of<Real>& v1, Real r,
                    Real dt, const std::vector<RealPlane<Real>>& planes, bool planes_only) const;
  // What particle_step measured of the state it wrote, so that the per-step passes over that
  // state (max_motion, the list's check, find_unstable) need not read it again. Each part
  // holds while the state keeps its stamp (and the list and the grid's reference are the
  // ones it was measured against); any other write renews the stamp and drops it.
  struct StepStats {
    std::uint64_t stamp = 0;         // of the state measured; 0: none
    std::uint64_t bounds_stamp = 0;  // the same, or the state's after a reorder (a permutation)
    std::int64_t list_build = -1;    // dem_list_builds_ when measured
    bool motion = false;             // moved2/speed2 are max_motion's against the build positions
    double moved2 = 0, speed2 = 0;   // squared, as max_motion takes its maxima
    int holds = -1;                  // neighbour_list_holds, -1: not measured
    bool finite = true;              // every live slot's position and velocity
    double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};  // bounds of the live positions
  };
  StepStats step_stats_;
  std::int64_t dem_list_builds_ = 0;
  std::uint64_t built_stamp_ = 0;      // the state as grid_reorder left it
  std::uint64_t reference_stamp_ = 0;  // a copy of that state (the grid schedule's reference)
};

}  // namespace drape::reference
