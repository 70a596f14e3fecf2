#include "cpu_reference/cpu_backend.hpp"
#include "cpu_reference/pbf_projection.hpp"

#include <omp.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

#include "backends/registry.hpp"
#include "cpu_reference/collide.hpp"
#include "cpu_reference/contacts.hpp"
#include "cpu_reference/cpu_vector.hpp"
#include "cpu_reference/implicit_lanes.hpp"
#include "cpu_reference/rng.hpp"
#include "cpu_reference/sph_common.hpp"
#include "cpu_reference/spring_gather.hpp"
#include "cpu_reference/spring_terms.hpp"
#include "cpu_reference/vbd_solve.hpp"
#include "cpu_reference/xpbd_constraints.hpp"

namespace drape::reference {
namespace {

template <typename Real>
using V3 = Eigen::Matrix<Real, 3, 1>;

template <typename Real>
V3<Real> xyz(const Vec4Of<Real>& a) { return V3<Real>(a[0], a[1], a[2]); }

template <typename Real>
void set_xyz(Vec4Of<Real>& a, const V3<Real>& v) { a[0] = v[0]; a[1] = v[1]; a[2] = v[2]; }

// Reductions are summed in fixed chunks, then over chunks in order, so that the result
// is the same bit for bit whatever the number of threads.
constexpr std::int64_t kReductionChunk = 4096;

// Below this many entries a parallel region costs more than it saves: waking the other
// thread takes ~10 µs on a quiet machine and far more on a loaded one, while a combine of
// 16k entries is ~30 µs of work. (Results do not depend on it: reductions are chunked
// independently of the thread count.)
constexpr std::int64_t kParallelThreshold = 16384;

template <typename Fn>
double chunked_sum(std::int64_t n, Fn&& term) {
  const std::int64_t chunks = (n + kReductionChunk - 1) / kReductionChunk;
  std::vector<double> partial(static_cast<std::size_t>(chunks), 0.0);
#pragma omp parallel for schedule(static) if (chunks > 1)
  for (std::int64_t c = 0; c < chunks; ++c) {
    double s = 0.0;
    const std::int64_t end = std::min(n, (c + 1) * kReductionChunk);
    for (std::int64_t i = c * kReductionChunk; i < end; ++i) s += term(i);
    partial[static_cast<std::size_t>(c)] = s;
  }
  double total = 0.0;
  for (double p : partial) total += p;
  return total;
}

// Aerodynamic force on one surface triangle, its share for each vertex (a third):
// f = −drag · area · ((v_rel·n̂) n̂), v_rel = mean vertex velocity − wind. Only the normal
// component of the relative air flow pushes (the Provot / "cloth in the wind" model): a
// sheet moving edge-on through still air, or lying in a wind parallel to it, feels none.
template <typename Real>
V3<Real> triangle_aero_share(const std::vector<Vec4Of<Real>>& s, std::int64_t n, const SurfaceTriangle& t) {
  const V3<Real> x0 = xyz(s[t.v[0]]), x1 = xyz(s[t.v[1]]), x2 = xyz(s[t.v[2]]);
  const V3<Real> cross = (x1 - x0).cross(x2 - x0);
  const Real twice_area = cross.norm();
  if (!(twice_area > Real(0))) return V3<Real>::Zero();
  const V3<Real> normal = cross / twice_area;
  const V3<Real> wind(Real(t.wind[0]), Real(t.wind[1]), Real(t.wind[2]));
  const V3<Real> v_rel = (xyz(s[n + t.v[0]]) + xyz(s[n + t.v[1]]) + xyz(s[n + t.v[2]])) / Real(3) - wind;
  // drag · (twice_area / 2) / 3 per vertex
  return (-Real(t.drag) * twice_area / Real(6) * v_rel.dot(normal)) * normal;
}

// The aerodynamic force on slot i: a gather over the triangles it belongs to.
template <typename Real>
V3<Real> aero_force(const SystemDesc& desc, const std::vector<Vec4Of<Real>>& s, std::int64_t n, std::int64_t i) {
  V3<Real> f = V3<Real>::Zero();
  if (desc.triangle_offsets.empty()) return f;
  for (std::int64_t k = desc.triangle_offsets[i]; k < desc.triangle_offsets[i + 1]; ++k)
    f += triangle_aero_share<Real>(s, n, desc.triangles[static_cast<std::size_t>(desc.vertex_triangles[k])]);
  return f;
}

}  // namespace

template <typename Real>
bool CpuBackend<Real>::supports(const std::string& feature) const {
  return feature == kFeatureBoxes || feature == kFeatureTriangleAero || feature == kFeatureClothSelfCollision ||
         feature == kFeatureClothTriangleCollision ||
         feature == kFeatureMeshes || feature == kFeatureFluids || feature == kFeatureMovingColliders ||
         feature == kFeatureOrientedBoxes || Backend::supports(feature);
}

template <typename Real>
std::string CpuBackend<Real>::device() const {
  return "CPU reference (Eigen, OpenMP, " + std::to_string(omp_get_max_threads()) + " threads)";
}

template <typename Real>
Precision CpuBackend<Real>::precision() const {
  return sizeof(Real) == 4 ? Precision::Float32 : Precision::Float64;
}

template <typename Real>
void CpuBackend<Real>::initialize(const SystemDesc& desc) {
  desc_ = desc;
  posed_.build(desc_.spheres, desc_.boxes, desc_.meshes);
  meshes_ = build_mesh_obstacles(desc_.meshes);
  radius_.assign(desc.radius.begin(), desc.radius.end());
  radius_.resize(static_cast<std::size_t>(desc.capacity), Real(0));
  pack_links<Real>(desc, packed_links_, link_params_);
  vbd_colour_slots_ = vbd_colour_slots(desc.capacity, desc.link_offsets, packed_links_);
  lane_links_ = LaneLinks{};
  if (std::is_same_v<Real, float> && cpu_has_avx2())
    lane_links_ = LaneLinks::build(desc.capacity, desc.link_offsets.data(), packed_links_);
  lane_other_.clear();
  for (const PackedLink& l : lane_links_.links) lane_other_.push_back(l.other);
  ids_ = desc.slot_id;
  ids_.resize(static_cast<std::size_t>(desc.capacity), -1);
  grid_ = CpuGrid{};
  self_collision_setup(self_grid_, desc);
  triangle_collision_setup(triangle_collision_, desc.cloth_triangles);
  dem_ = desc.contacts.enabled && desc.contacts.model == ContactModel::Dem;
  dem_list_ = NeighbourList{};
  implicit_ = ImplicitBlocks<Real>{};
  cloth_contacts_ = desc.contacts.enabled && desc.contacts.cloth_count() > 0;
  cloth_grid_ = CpuGrid{};
}

template <typename Real>
std::unique_ptr<DeviceVector> CpuBackend<Real>::allocate(std::int64_t size) {
  return std::make_unique<CpuVector<Real>>(size);
}

template <typename Real>
void CpuBackend<Real>::upload(DeviceVector& dst, const std::vector<Real4>& src) {
  auto& d = as_cpu<Real>(dst).data;
  d.resize(src.size());
  for (std::size_t i = 0; i < src.size(); ++i)
    for (int k = 0; k < 4; ++k) d[i][k] = static_cast<Real>(src[i][k]);
}

template <typename Real>
void CpuBackend<Real>::download(const DeviceVector& src, std::vector<Real4>& dst) {
  const auto& s = as_cpu<Real>(src).data;
  dst.resize(s.size());
  for (std::size_t i = 0; i < s.size(); ++i)
    for (int k = 0; k < 4; ++k) dst[i][k] = static_cast<double>(s[i][k]);
}

template <typename Real>
void CpuBackend<Real>::copy(DeviceVector& dst, const DeviceVector& src) {
  as_cpu<Real>(dst).data = as_cpu<Real>(src).data;
  if (built_stamp_ != 0 && src.stamp() == built_stamp_) reference_stamp_ = dst.stamp();  // the grid's reference
}

template <typename Real>
void CpuBackend<Real>::combine(DeviceVector& out, const DeviceVector& base, const std::vector<double>& coef,
                               const std::vector<const DeviceVector*>& terms) {
  auto& o = as_cpu<Real>(out).data;
  const auto& b = as_cpu<Real>(base).data;
  std::vector<const Vec4Of<Real>*> t;
  std::vector<Real> c;
  for (std::size_t k = 0; k < terms.size(); ++k) {
    t.push_back(as_cpu<Real>(*terms[k]).data.data());
    c.push_back(static_cast<Real>(coef[k]));
  }
  const std::int64_t n = static_cast<std::int64_t>(b.size());
  o.resize(b.size());
#pragma omp parallel for schedule(static) if (n >= kParallelThreshold)
  for (std::int64_t i = 0; i < n; ++i) {
    Vec4Of<Real> r = b[i];
    for (std::size_t k = 0; k < t.size(); ++k)
      for (int d = 0; d < 3; ++d) r[d] += c[k] * t[k][i][d];
    o[i] = r;
  }
}

template <typename Real>
double CpuBackend<Real>::dot(const DeviceVector& a, const DeviceVector& b) {
  const auto& x = as_cpu<Real>(a).data;
  const auto& y = as_cpu<Real>(b).data;
  return chunked_sum(static_cast<std::int64_t>(x.size()), [&](std::int64_t i) {
    return double(x[i][0]) * y[i][0] + double(x[i][1]) * y[i][1] + double(x[i][2]) * y[i][2];
  });
}

template <typename Real>
double CpuBackend<Real>::scaled_max_error(const DeviceVector& err, const DeviceVector& y0, const DeviceVector& y1) {
  const auto& e = as_cpu<Real>(err).data;
  const auto& a = as_cpu<Real>(y0).data;
  const auto& b = as_cpu<Real>(y1).data;
  double m = 0.0;
  const std::int64_t n = static_cast<std::int64_t>(e.size());
#pragma omp parallel for reduction(max : m) schedule(static) if (n >= kParallelThreshold)
  for (std::int64_t i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) {
      const double scale = 1.0 + std::max(std::abs(double(a[i][d])), std::abs(double(b[i][d])));
      const double r = std::abs(double(e[i][d])) / scale;
      m = std::isnan(r) ? std::numeric_limits<double>::infinity() : std::max(m, r);
    }
  return m;
}

template <typename Real>
std::array<double, 2> CpuBackend<Real>::max_motion(const DeviceVector& state, const DeviceVector& reference) {
  const auto& u = as_cpu<Real>(state).data;
  const auto& u0 = as_cpu<Real>(reference).data;
  if (u.size() != u0.size() || u.size() % 2 != 0)
    throw Error(ExitCode::Failure, "cpu: max_motion: the state and its reference differ in size");
  const StepStats& st = step_stats_;
  if (st.motion && st.stamp == state.stamp() && st.list_build == dem_list_builds_ && reference_stamp_ != 0 &&
      reference.stamp() == reference_stamp_)
    return {std::sqrt(st.moved2), std::sqrt(st.speed2)};  // measured by particle_step
  const std::int64_t n = static_cast<std::int64_t>(u.size() / 2);
  const auto nan_inf = [](double e) { return std::isnan(e) ? std::numeric_limits<double>::infinity() : e; };
  double d2 = 0.0, v2 = 0.0;
#pragma omp parallel for reduction(max : d2, v2) schedule(static) if (n >= kParallelThreshold)
  for (std::int64_t i = 0; i < n; ++i) {
    const auto& v = u[static_cast<std::size_t>(n + i)];
    if (v[3] == Real(0)) continue;  // dead slot
    const auto& x = u[static_cast<std::size_t>(i)];
    const auto& x0 = u0[static_cast<std::size_t>(i)];
    double e = 0.0, s = 0.0;
    for (int d = 0; d < 3; ++d) {
      e += (double(x[d]) - double(x0[d])) * (double(x[d]) - double(x0[d]));
      s += double(v[d]) * double(v[d]);
    }
    d2 = std::max(d2, nan_inf(e));
    v2 = std::max(v2, nan_inf(s));
  }
  return {std::sqrt(d2), std::sqrt(v2)};
}

// v += hk a, then x += hd v (the new v) for the free slots of `from`, written to `to`
// (which may be `from`; fixed slots are copied).
template <typename Real>
static void kick_drift_into(const std::vector<Vec4Of<Real>>& from, const std::vector<Vec4Of<Real>>& d,
                            std::vector<Vec4Of<Real>>& to, std::int64_t n, Real hk, Real hd) {
#pragma omp parallel for schedule(static) if (n >= kParallelThreshold / 4)
  for (std::int64_t i = 0; i < n; ++i) {
    Vec4Of<Real> x = from[i], v = from[n + i];
    if (x[3] != Real(0) && v[3] != Real(0))
      for (int k = 0; k < 3; ++k) {
        v[k] += hk * d[n + i][k];
        x[k] += hd * v[k];
      }
    to[i] = x;
    to[n + i] = v;
  }
}

template <typename Real>
void CpuBackend<Real>::kick_drift(DeviceVector& state_vec, const DeviceVector& deriv_vec, double h_kick,
                                  double h_drift) {
  auto& s = as_cpu<Real>(state_vec).data;
  kick_drift_into(s, as_cpu<Real>(deriv_vec).data, s, desc_.capacity, Real(h_kick), Real(h_drift));
}

// Particles with no springs and no cloth (a DEM pile): the derivative, the kick and drift
// and, with `colliders`, collide(u0, u1, h) in one pass over the slots instead of three,
// each slot computed by the very operations of those three (so the same bits). Returns
// false where the scene has more than this pass computes.
template <typename Real>
bool CpuBackend<Real>::particle_step(const DeviceVector& u0, DeviceVector& u1, double h, bool colliders) {
  if (&u0 == &u1 || !packed_links_.empty() || !desc_.triangle_offsets.empty() || cloth_contacts_) return false;
  const auto& s = as_cpu<Real>(u0).data;
  auto& to = as_cpu<Real>(u1).data;
  const std::int64_t n = desc_.capacity, b = desc_.contacts.sortable_begin;
  to.resize(s.size());
  if (dem_) require_grid("derivative (dem contacts)");
  const Vec4Of<Real>* dem_f = nullptr;
  if (dem_) {
    ContactView<Real> cv = dem_view(s);
    if (step_stats_.stamp == u0.stamp() && step_stats_.list_build == dem_list_builds_) cv.list_holds = step_stats_.holds;
    dem_f = dem_forces<Real>(cv, dem_scratch_, grid_.dem_force<Real>());
  }
  const V3<Real> g(Real(desc_.gravity[0]), Real(desc_.gravity[1]), Real(desc_.gravity[2]));
  const Real drag = Real(desc_.drag), hr = Real(h);
  colliders = colliders && has_colliders();
  const bool planes_only = has_only_planes();
  if (colliders) prepare_colliders(h);
  const std::vector<RealPlane<Real>> planes = real_planes<Real>(desc_.planes);
  // The new state measured on the way (StepStats): against the list's build positions
  // when every slot is sortable (they are then the grid schedule's reference too).
  const bool listed = dem_ && dem_list_.built && static_cast<std::int64_t>(dem_list_.built_at.size()) == 3 * (n - b);
  const bool motion = listed && b == 0;
  const double* at0 = listed ? dem_list_.built_at.data() : nullptr;
  double moved2 = 0, speed2 = 0, reach = 0;
  int nan_moved = 0, unlisted = 0;
  const double inf = std::numeric_limits<double>::infinity();
  double lox = inf, loy = inf, loz = inf, hix = -inf, hiy = -inf, hiz = -inf;
  // In chunks: the step (branches, colliders), then the measures over the chunk just
  // written while it is in L1, branch-free so that they vectorise.
  constexpr std::int64_t kChunk = 256;
  const std::int64_t chunks = (n + kChunk - 1) / kChunk;
  double nonfinite = 0;  // NaN once a live slot is not finite (0 · x; an overflow of the sum too)
#pragma omp parallel for schedule(static) if (n >= kParallelThreshold / 4) \
    reduction(max : moved2, speed2, reach, hix, hiy, hiz) reduction(min : lox, loy, loz) \
    reduction(| : nan_moved, unlisted) reduction(+ : nonfinite)
  for (std::int64_t c = 0; c < chunks; ++c) {
    const std::int64_t i0 = c * kChunk, i1 = std::min(n, i0 + kChunk);
    for (std::int64_t i = i0; i < i1; ++i) {
      Vec4Of<Real> x = s[i], v = s[n + i];
      if (x[3] != Real(0) && v[3] != Real(0)) {
        // derivative(): the spring and aerodynamic sums are zero here, then the contacts.
        V3<Real> force(Real(0), Real(0), Real(0));
        if (dem_ && i >= b) force += V3<Real>(dem_f[i - b][0], dem_f[i - b][1], dem_f[i - b][2]);
        const V3<Real> a = g - drag * xyz(v) + x[3] * force;
        for (int k = 0; k < 3; ++k) {  // kick_drift_into()
          v[k] += hr * a[k];
          x[k] += hr * v[k];
        }
        if (colliders) collide_slot(s[i], s[n + i], x, v, radius_[i], hr, planes, planes_only);
      }
      to[i] = x;
      to[n + i] = v;
    }
    // find_unstable's finiteness and bounds, max_motion's speed (in its order); a dead slot
    // counts in none.
    for (std::int64_t i = i0; i < i1; ++i) {
      const Vec4Of<Real>& x = to[i];
      const Vec4Of<Real>& v = to[n + i];
      const bool live = v[3] != Real(0);
      const double px = double(x[0]), py = double(x[1]), pz = double(x[2]);
      const double vx = double(v[0]), vy = double(v[1]), vz = double(v[2]);
      nonfinite += live ? 0.0 * (((px + py) + (pz + vx)) + (vy + vz)) : 0.0;
      lox = live && px < lox ? px : lox;
      loy = live && py < loy ? py : loy;
      loz = live && pz < loz ? pz : loz;
      hix = live && px > hix ? px : hix;
      hiy = live && py > hiy ? py : hiy;
      hiz = live && pz > hiz ? pz : hiz;
      const double s2 = live ? ((0.0 + vx * vx) + vy * vy) + vz * vz : 0.0;
      nan_moved |= s2 != s2;
      speed2 = s2 > speed2 ? s2 : speed2;
    }
    if (!listed) continue;
    // neighbour_list_holds' and max_motion's distances from the build, in their orders.
    for (std::int64_t i = std::max(i0, b); i < i1; ++i) {
      const Vec4Of<Real>& x = to[i];
      const bool live = to[n + i][3] != Real(0);
      const double* a0 = at0 + 3 * (i - b);
      const double dx = double(x[0]) - a0[0], dy = double(x[1]) - a0[1], dz = double(x[2]) - a0[2];
      const double e2 = live ? ((0.0 + dx * dx) + dy * dy) + dz * dz : 0.0;
      nan_moved |= e2 != e2;
      moved2 = e2 > moved2 ? e2 : moved2;
      const double e = live ? std::sqrt(dx * dx + dy * dy + dz * dz) + double(radius_[i]) : 0.0;
      unlisted |= e != e;
      reach = e > reach ? e : reach;
    }
  }
  StepStats& st = step_stats_;
  st.stamp = st.bounds_stamp = u1.stamp();
  st.list_build = dem_list_builds_;
  st.motion = motion && !nan_moved;  // a NaN: let max_motion decide from the reference itself
  st.moved2 = moved2;
  st.speed2 = speed2;
  st.holds = listed ? (!dem_list_.overflowed && unlisted == 0 && 2.0 * reach <= desc_.contacts.cell_size) : -1;
  st.finite = nonfinite == 0.0;
  st.lo[0] = lox, st.lo[1] = loy, st.lo[2] = loz;
  st.hi[0] = hix, st.hi[1] = hiy, st.hi[2] = hiz;
  return true;
}

template <typename Real>
void CpuBackend<Real>::symplectic_euler_collide_step(const DeviceVector& u0, DeviceVector& u1, DeviceVector& work,
                                                     double h) {
  if (!particle_step(u0, u1, h, true)) Backend::symplectic_euler_collide_step(u0, u1, work, h);
}

template <typename Real>
void CpuBackend<Real>::symplectic_euler_step(const DeviceVector& u0, DeviceVector& u1, DeviceVector& work, double h) {
  if (&u0 == &u1) return Backend::symplectic_euler_step(u0, u1, work, h);
  if (particle_step(u0, u1, h, false)) return;
  derivative(u0, work);
  const auto& from = as_cpu<Real>(u0).data;
  auto& to = as_cpu<Real>(u1).data;
  to.resize(from.size());
  kick_drift_into(from, as_cpu<Real>(work).data, to, desc_.capacity, Real(h), Real(h));
}

template <typename Real>
void CpuBackend<Real>::derivative(const DeviceVector& state_vec, DeviceVector& deriv_vec) {
  const auto& s = as_cpu<Real>(state_vec).data;
  auto& d = as_cpu<Real>(deriv_vec).data;
  const std::int64_t n = desc_.capacity;
  d.resize(s.size());
  const V3<Real> g(Real(desc_.gravity[0]), Real(desc_.gravity[1]), Real(desc_.gravity[2]));
  const Real drag = Real(desc_.drag);
  if (dem_) require_grid("derivative (dem contacts)");
  const Vec4Of<Real>* dem_f =
      dem_ ? dem_forces<Real>(dem_view(s), dem_scratch_, grid_.dem_force<Real>())
           : nullptr;
  // Slot i's derivative from its spring sum (fx, fy, fz) and the other forces.
  const auto finish = [&](std::int64_t i, Real fx, Real fy, Real fz) {
    const auto& xi = s[i];
    const auto& vi = s[n + i];
    if (xi[3] == Real(0) || vi[3] == Real(0)) {  // pinned or dead: no motion
      d[i] = {0, 0, 0, 0};
      d[n + i] = {0, 0, 0, 0};
      return;
    }
    const V3<Real> v = xyz(vi);
    V3<Real> force(fx, fy, fz);
    force += aero_force<Real>(desc_, s, n, i);
    if (dem_ && i >= desc_.contacts.sortable_begin) {
      const Vec4Of<Real>& fc = dem_f[i - desc_.contacts.sortable_begin];
      force += V3<Real>(fc[0], fc[1], fc[2]);
    }
    const V3<Real> a = g - drag * v + xi[3] * force;
    d[i] = {vi[0], vi[1], vi[2], 0};
    d[n + i] = {a[0], a[1], a[2], 0};
  };
  // A link end costs about as much as a combine of several entries: a cloth of 10^4
  // vertices (1.2·10^5 link ends, ~0.5 ms) is worth both threads, unlike a combine of 10^4.
  const bool split = n >= kParallelThreshold || static_cast<std::int64_t>(packed_links_.size()) >= kParallelThreshold;
  bool gathered = false;
  if constexpr (std::is_same_v<Real, float>) {
    if (!lane_links_.empty()) {  // AVX2: 8 slots at a time (lane_links.hpp)
      const std::int64_t blocks = (n + 7) / 8;
#pragma omp parallel for schedule(static) if (split)
      for (std::int64_t blk = 0; blk < blocks; ++blk) {
        float springs[3][8];
        spring_forces8_avx2(s.data(), n, lane_links_, link_params_.data(), blk, springs);
        const int lanes = static_cast<int>(std::min<std::int64_t>(8, n - 8 * blk));
        for (int l = 0; l < lanes; ++l) finish(8 * blk + l, springs[0][l], springs[1][l], springs[2][l]);
      }
      gathered = true;
    }
  }
  if (!gathered) {
    const std::int64_t blocks = (n + 3) / 4;
#pragma omp parallel for schedule(static) if (split)
    for (std::int64_t blk = 0; blk < blocks; ++blk) {
      const std::int64_t i0 = 4 * blk;
      const int lanes = static_cast<int>(std::min<std::int64_t>(4, n - i0));
      Real springs[3][4];  // the spring sums of slots i0 .. i0 + 3 (spring_gather.hpp)
      spring_forces4<Real>(s.data(), n, desc_.link_offsets.data(), packed_links_.data(), link_params_.data(), i0,
                           lanes, springs);
      for (int l = 0; l < lanes; ++l) finish(i0 + l, springs[0][l], springs[1][l], springs[2][l]);
    }
  }
  if (dem_ && cloth_contacts_) cross_dem_add<Real>(cross_view(s), d, n, true, Real(0));
}

template <typename Real>
std::vector<MeshQueryHit> CpuBackend<Real>::mesh_query(int mesh, const std::vector<Vec3>& points, double radius,
                                                       bool segments) {
  std::vector<const TriangleBvh*> trees;
  for (const MeshObstacle& o : meshes_) trees.push_back(&o.bvh);
  for (std::size_t i = 0; i < posed_.size(); ++i)
    if (posed_[i].shape == PosedCollider::Shape::Mesh) trees.push_back(&posed_[i].mesh->bvh);
  if (mesh < 0 || mesh >= static_cast<int>(trees.size()))
    throw Error(ExitCode::Failure, "cpu: mesh_query: no mesh " + std::to_string(mesh));
  const TriangleBvh& bvh = *trees[static_cast<std::size_t>(mesh)];
  const auto p = [&](std::size_t k) { return Point3(points[k][0], points[k][1], points[k][2]); };
  std::vector<MeshQueryHit> out;
  if (segments) {
    for (std::size_t k = 0; k + 1 < points.size(); k += 2) {
      const FirstContact c = first_contact(bvh, p(k), p(k + 1), radius);
      out.push_back({c.triangle, c.s});
    }
  } else {
    for (std::size_t k = 0; k < points.size(); ++k) {
      const NearestTriangle t = nearest_triangle(bvh, p(k), radius);
      out.push_back({t.triangle, t.distance});
    }
  }
  return out;
}

template <typename Real>
bool CpuBackend<Real>::has_colliders() const {
  return !desc_.planes.empty() || !has_only_planes();
}

template <typename Real>
bool CpuBackend<Real>::has_only_planes() const {
  return desc_.spheres.empty() && desc_.boxes.empty() && meshes_.empty() && posed_.empty();
}

template <typename Real>
void CpuBackend<Real>::prepare_colliders(double dt) {
  if (!posed_.empty()) posed_.prepare(collider_time_, collider_time_ + dt);
}

template <typename Real>
void CpuBackend<Real>::collide_slot(const Vec4Of<Real>& x0, const Vec4Of<Real>& v0, Vec4Of<Real>& x1,
                                    Vec4Of<Real>& v1, Real r, Real dt, const std::vector<RealPlane<Real>>& planes,
                                    bool planes_only) const {
  if (planes_only && clear_of_planes<Real>(planes, xyz(x1), r)) return;
  ParticleMotion<Real> mo{xyz(x0), xyz(v0), xyz(x1), xyz(v1)};
  resolve_collider_impacts<Real>(mo, r, dt, desc_.planes, desc_.spheres, desc_.boxes, meshes_, &posed_);
  set_xyz(x1, mo.x1);
  set_xyz(v1, mo.v1);
}

template <typename Real>
void CpuBackend<Real>::collide(const DeviceVector& before_vec, DeviceVector& after_vec, double dt) {
  if (!has_colliders()) return;
  prepare_colliders(dt);
  const auto& b = as_cpu<Real>(before_vec).data;
  auto& a = as_cpu<Real>(after_vec).data;
  const std::int64_t n = desc_.capacity;
  // ~10 ns a particle and collider: a parallel region pays from a few thousand of those.
  // A mesh costs a tree walk: count it as ten colliders.
  const auto colliders =
      static_cast<std::int64_t>(desc_.planes.size() + desc_.spheres.size() + desc_.boxes.size() + 10 * meshes_.size() +
                                10 * posed_.size());
  const bool planes_only = has_only_planes();
  const std::vector<RealPlane<Real>> planes = real_planes<Real>(desc_.planes);
#pragma omp parallel for schedule(static) if (n * colliders >= 4096)
  for (std::int64_t i = 0; i < n; ++i) {
    if (a[i][3] == Real(0) || a[n + i][3] == Real(0)) continue;  // pinned or dead
    collide_slot(b[i], b[n + i], a[i], a[n + i], radius_[i], Real(dt), planes, planes_only);
  }
}

template <typename Real>
void CpuBackend<Real>::spawn(DeviceVector& state_vec, const std::vector<SpawnRecord>& records) {
  auto& s = as_cpu<Real>(state_vec).data;
  const std::int64_t n = desc_.capacity;
  for (const SpawnRecord& rec : records) {
    const Emitter& em = desc_.emitters[static_cast<std::size_t>(rec.emitter)];
    const auto u = random_uniform4(em.seed, static_cast<std::uint32_t>(rec.emitter), rec.index, kRngPurposeEmit);
    // Uniform direction on the spherical cap of half-angle spread around `direction`.
    const Real pi = Real(3.14159265358979323846);
    const Real cos_spread = std::cos(Real(em.spread_deg) * pi / Real(180));
    const Real cos_a = Real(1) - Real(u[0]) * (Real(1) - cos_spread);
    const Real sin_a = std::sqrt(std::max(Real(0), Real(1) - cos_a * cos_a));
    const Real phi = Real(2) * pi * Real(u[1]);
    const V3<Real> axis(Real(em.direction[0]), Real(em.direction[1]), Real(em.direction[2]));
    const V3<Real> helper = std::abs(axis[0]) < Real(0.9) ? V3<Real>(1, 0, 0) : V3<Real>(0, 1, 0);
    const V3<Real> t = axis.cross(helper).normalized();
    const V3<Real> bt = axis.cross(t);
    const V3<Real> dir = cos_a * axis + sin_a * (std::cos(phi) * t + std::sin(phi) * bt);
    const V3<Real> v = Real(em.speed) * dir;
    s[rec.slot] = {Real(em.position[0]), Real(em.position[1]), Real(em.position[2]), Real(1) / Real(em.mass)};
    s[n + rec.slot] = {v[0], v[1], v[2], Real(1)};
    radius_[rec.slot] = Real(em.radius);
    ids_[static_cast<std::size_t>(rec.slot)] = rec.id;
  }
}

template <typename Real>
void CpuBackend<Real>::kill(DeviceVector& state_vec, const std::vector<std::int32_t>& slots) {
  auto& s = as_cpu<Real>(state_vec).data;
  const std::int64_t n = desc_.capacity;
  for (std::int32_t slot : slots) {
    s[n + slot] = {0, 0, 0, 0};
    ids_[static_cast<std::size_t>(slot)] = -1;
  }
}

template <typename Real>
InstabilityReport CpuBackend<Real>::find_unstable(const DeviceVector& state_vec, const Vec3& center, double limit) {
  const auto& s = as_cpu<Real>(state_vec).data;
  const std::int64_t n = desc_.capacity;
  InstabilityReport rep;
  const StepStats& st = step_stats_;
  if (st.bounds_stamp == state_vec.stamp() && st.finite) {
    // Every live position lies in the bounds particle_step measured, and the distance
    // below grows with each coordinate's, so the farthest corner bounds them all.
    const double ex = std::max(std::abs(st.lo[0] - center[0]), std::abs(st.hi[0] - center[0]));
    const double ey = std::max(std::abs(st.lo[1] - center[1]), std::abs(st.hi[1] - center[1]));
    const double ez = std::max(std::abs(st.lo[2] - center[2]), std::abs(st.hi[2] - center[2]));
    if (ex * ex + ey * ey + ez * ez <= limit * limit) return rep;
  }
  // A branch-free sweep of each chunk first (it vectorises; every step runs it), and the
  // exact scan below only in a chunk it flags, so the first bad slot is still the one named.
  constexpr std::int64_t kChunk = 1024;
  const double limit2 = limit * limit;
  std::int64_t from = n;
  for (std::int64_t c0 = 0; c0 < n && from == n; c0 += kChunk) {
    const std::int64_t c1 = std::min(n, c0 + kChunk);
    double nonfinite = 0.0, far = 0.0;  // 0 · x is NaN exactly where x is not finite
    for (std::int64_t i = c0; i < c1; ++i) {
      const bool live = s[n + i][3] != Real(0);
      const double dx = double(s[i][0]) - center[0], dy = double(s[i][1]) - center[1], dz = double(s[i][2]) - center[2];
      const double z = 0.0 * (dx + dy + dz) + 0.0 * (double(s[n + i][0]) + double(s[n + i][1]) + double(s[n + i][2]));
      const double d2 = dx * dx + dy * dy + dz * dz;
      nonfinite += live ? z : 0.0;
      far = std::max(far, live ? d2 : 0.0);
    }
    if (!(nonfinite == 0.0) || !(far <= limit2)) from = c0;
  }
  for (std::int64_t i = from; i < n; ++i) {
    if (s[n + i][3] == Real(0)) continue;
    bool finite = true;
    for (int d = 0; d < 3; ++d) finite = finite && std::isfinite(s[i][d]) && std::isfinite(s[n + i][d]);
    if (!finite) return {i, true};
    const double dx = double(s[i][0]) - center[0], dy = double(s[i][1]) - center[1], dz = double(s[i][2]) - center[2];
    if (dx * dx + dy * dy + dz * dz > limit * limit) return {i, false};
  }
  return rep;
}

// ---- implicit Euler ------------------------------------------------------------------

namespace {

// The fused CG passes sum in chunks of this many rows (then over the chunks in order):
// smaller than kReductionChunk so that a 10^4-vertex cloth splits evenly over 2 threads.
constexpr std::int64_t kCgChunk = 1024;

template <typename Real>
inline bool slot_free(const std::vector<Vec4Of<Real>>& s, std::int64_t n, std::int64_t i) {
  return s[i][3] != Real(0) && s[n + i][3] != Real(0);
}

// Row i of A p (implicit_blocks.hpp): M_i p_i + Σ_k (β_k d + u_k (u_k · d)), d = p_i − p_j.
template <typename Real>
inline void system_row(const ImplicitBlocks<Real>& B, const std::int64_t* offsets, const PackedLink* links,
                       const Vec4Of<Real>* p, std::int64_t i, Real& r0, Real& r1, Real& r2) {
  const Vec4Of<Real>& pi = p[i];
  sym_mul(B.diagonal[static_cast<std::size_t>(i)].data(), pi[0], pi[1], pi[2], r0, r1, r2);
  const std::array<Real, 4>* rec = B.link.data();
  for (std::int64_t k = offsets[i]; k < offsets[i + 1]; ++k) {
    const Vec4Of<Real>& pj = p[links[k].other];
    const std::array<Real, 4>& u = rec[k];
    const Real d0 = pi[0] - pj[0], d1 = pi[1] - pj[1], d2 = pi[2] - pj[2];
    const Real s = u[0] * d0 + u[1] * d1 + u[2] * d2;
    r0 = r0 + (u[3] * d0 + u[0] * s);
    r1 = r1 + (u[3] * d1 + u[1] * s);
    r2 = r2 + (u[3] * d2 + u[2] * s);
  }
}

// Runs body(c, begin, end) over the fixed chunks of [0, n) and returns the per-chunk
// sums that body returns, added in chunk order: bitwise the same at any thread count.
template <std::size_t K, typename Fn>
std::array<double, K> cg_chunks(std::int64_t n, bool split, std::vector<double>& partial, Fn&& body) {
  const std::int64_t chunks = (n + kCgChunk - 1) / kCgChunk;
  partial.resize(static_cast<std::size_t>(chunks) * K);
#pragma omp parallel for schedule(static) if (split && chunks > 1)
  for (std::int64_t c = 0; c < chunks; ++c) {
    const std::array<double, K> s = body(c * kCgChunk, std::min(n, (c + 1) * kCgChunk));
    for (std::size_t q = 0; q < K; ++q) partial[static_cast<std::size_t>(c) * K + q] = s[q];
  }
  std::array<double, K> total{};
  for (std::int64_t c = 0; c < chunks; ++c)
    for (std::size_t q = 0; q < K; ++q) total[q] += partial[static_cast<std::size_t>(c) * K + q];
  return total;
}

}  // namespace

template <typename Real>
bool CpuBackend<Real>::implicit_lanes() const {
  return std::is_same_v<Real, float> && !lane_links_.empty() && implicit_lanes_enabled_;
}

template <typename Real>
void CpuBackend<Real>::use_implicit_lanes(bool on) {
  implicit_lanes_enabled_ = on;
  implicit_ = ImplicitBlocks<Real>{};  // the layout changes: assemble again
}

// Rows [begin, end) of A p into o (begin a multiple of 8): 8 at a time with AVX2 over the
// lanes' layout, else row by row over the spring CSR; then, per row in order, `each(i)`.
template <typename Real>
template <typename Each>
void CpuBackend<Real>::implicit_rows(const std::vector<Vec4Of<Real>>& p, std::vector<Vec4Of<Real>>& o,
                                     std::int64_t begin, std::int64_t end, Each&& each) const {
  const ImplicitBlocks<Real>& B = implicit_;
  if constexpr (std::is_same_v<Real, float>) {
    if (implicit_lanes()) {
      const std::int64_t n = desc_.capacity;
      for (std::int64_t b = begin / 8; 8 * b < end; ++b) {
        float rows[3][8];
        implicit_rows8_avx2(p.data(), n, lane_links_, lane_other_.data(), B.diagonal.data(), B.link.data(), b, rows);
        const int lanes = static_cast<int>(std::min<std::int64_t>(8, end - 8 * b));
        for (int l = 0; l < lanes; ++l) {
          const std::int64_t i = 8 * b + l;
          o[i] = B.free[static_cast<std::size_t>(i)] ? Vec4Of<Real>{rows[0][l], rows[1][l], rows[2][l], 0} : p[i];
          each(i);
        }
      }
      return;
    }
  }
  const std::int64_t* offsets = desc_.link_offsets.data();
  const PackedLink* links = packed_links_.data();
  for (std::int64_t i = begin; i < end; ++i) {
    Real r0, r1, r2;
    system_row(B, offsets, links, p.data(), i, r0, r1, r2);
    o[i] = B.free[static_cast<std::size_t>(i)] ? Vec4Of<Real>{r0, r1, r2, 0} : p[i];
    each(i);
  }
}

template <typename Real>
void CpuBackend<Real>::implicit_matvec_scalar(const DeviceVector& state_vec, double h, const DeviceVector& in_vec,
                                              DeviceVector& out_vec) {
  const ImplicitBlocks<Real>& B = implicit_blocks(state_vec, h);
  const auto& p = as_cpu<Real>(in_vec).data;
  auto& o = as_cpu<Real>(out_vec).data;
  o.resize(p.size());
  for (std::int64_t i = 0; i < desc_.capacity; ++i) {
    Real r0, r1, r2;
    if constexpr (std::is_same_v<Real, float>) {
      if (implicit_lanes()) {
        implicit_row_lanes(p.data(), lane_links_, lane_other_.data(), B.diagonal.data(), B.link.data(), i, r0, r1, r2);
        o[i] = B.free[static_cast<std::size_t>(i)] ? Vec4Of<Real>{r0, r1, r2, 0} : p[i];
        continue;
      }
    }
    system_row(B, desc_.link_offsets.data(), packed_links_.data(), p.data(), i, r0, r1, r2);
    o[i] = B.free[static_cast<std::size_t>(i)] ? Vec4Of<Real>{r0, r1, r2, 0} : p[i];
  }
}

template <typename Real>
bool CpuBackend<Real>::implicit_split() const {
  // As derivative(): a link end costs about as much as a combine of several entries.
  return desc_.capacity >= kParallelThreshold || static_cast<std::int64_t>(packed_links_.size()) >= kParallelThreshold;
}

template <typename Real>
void CpuBackend<Real>::assemble_implicit(const std::vector<Vec4Of<Real>>& s, std::uint64_t stamp, double h,
                                         std::vector<Vec4Of<Real>>* rhs, const Vec4Of<Real>* dem_f) {
  ImplicitBlocks<Real>& c = implicit_;
  const std::int64_t n = desc_.capacity;
  const Real hr = Real(h), h2 = hr * hr, drag = Real(desc_.drag);
  const V3<Real> g(Real(desc_.gravity[0]), Real(desc_.gravity[1]), Real(desc_.gravity[2]));
  const bool lanes = implicit_lanes();
  // Lanes: the records in LaneLinks' order (implicit_lanes.hpp); the padding's stay zero.
  c.link.resize(lanes ? lane_links_.links.size() : packed_links_.size(), {0, 0, 0, 0});
  c.diagonal.resize(static_cast<std::size_t>(n + 1), {0, 0, 0, 0, 0, 0});
  c.inverse.resize(static_cast<std::size_t>(n + 1), {0, 0, 0, 0, 0, 0});
  c.free.resize(static_cast<std::size_t>(n));
  if (rhs) rhs->resize(static_cast<std::size_t>(n));
  const std::int64_t* offsets = desc_.link_offsets.data();
  // D's start: m (1 + h drag) I for a free slot, the identity for a fixed or dead one.
  auto diagonal_start = [&](std::int64_t i) {
    return slot_free(s, n, i) ? (Real(1) + hr * drag) / s[i][3] : Real(1);
  };
  // f's start for a free slot, as the oracle has always summed it: m (g − drag v) +
  // aerodynamics (explicit), then the links (implicit_link_share), then the contacts.
  auto force_start = [&](std::int64_t i, Real f[3]) {
    const V3<Real> b = slot_free(s, n, i) ? V3<Real>(Real(1) / s[i][3] * (g - drag * xyz(s[n + i])) +
                                                     aero_force<Real>(desc_, s, n, i))
                                          : V3<Real>::Zero();
    f[0] = b[0], f[1] = b[1], f[2] = b[2];
  };
  // Slot i once its links are summed (D, f): D⁻¹, and the right-hand side h (f + contacts).
  auto finish = [&](std::int64_t i, const Real D[12], const Real f[3]) {
    typename ImplicitBlocks<Real>::Sym3& inv = c.inverse[static_cast<std::size_t>(i)];
    for (int e = 0; e < 6; ++e) c.diagonal[static_cast<std::size_t>(i)][e] = D[6 + e];
    c.free[static_cast<std::size_t>(i)] = slot_free(s, n, i) ? 1 : 0;
    if (!slot_free(s, n, i)) {
      for (int e = 0; e < 6; ++e) inv[e] = 0;
      if (rhs) (*rhs)[static_cast<std::size_t>(i)] = {0, 0, 0, 0};
      return;
    }
    // The symmetric inverse by cofactors (D is symmetric positive definite).
    const Real c00 = D[1] * D[2] - D[5] * D[5], c11 = D[0] * D[2] - D[4] * D[4], c22 = D[0] * D[1] - D[3] * D[3];
    const Real c01 = D[4] * D[5] - D[3] * D[2], c02 = D[3] * D[5] - D[4] * D[1], c12 = D[3] * D[4] - D[0] * D[5];
    const Real inv_det = Real(1) / (D[0] * c00 + D[3] * c01 + D[4] * c02);
    inv[0] = c00 * inv_det, inv[1] = c11 * inv_det, inv[2] = c22 * inv_det;
    inv[3] = c01 * inv_det, inv[4] = c02 * inv_det, inv[5] = c12 * inv_det;
    if (rhs) {
      V3<Real> fi(f[0], f[1], f[2]);
      if (dem_f && i >= desc_.contacts.sortable_begin) {  // contacts: explicit (docs/numerics.md, correction 7)
        const Vec4Of<Real>& fc = dem_f[i - desc_.contacts.sortable_begin];
        fi += V3<Real>(fc[0], fc[1], fc[2]);
      }
      const V3<Real> r = hr * fi;
      (*rhs)[static_cast<std::size_t>(i)] = {r[0], r[1], r[2], 0};
    }
  };
  if constexpr (std::is_same_v<Real, float>) {
    if (lanes) {  // 8 slots at a time (implicit_assemble8_avx2, bit for bit the loop below)
      const std::int64_t blocks = (n + 7) / 8;
#pragma omp parallel for schedule(static) if (implicit_split())
      for (std::int64_t b = 0; b < blocks; ++b) {
        float D[12][8] = {}, f[3][8];
        for (int l = 0; l < 8; ++l) {
          const std::int64_t i = std::min(8 * b + l, n - 1);
          D[0][l] = D[1][l] = D[2][l] = D[6][l] = D[7][l] = D[8][l] = diagonal_start(i);
          float fl[3];
          force_start(i, fl);
          for (int q = 0; q < 3; ++q) f[q][l] = fl[q];
        }
        implicit_assemble8_avx2(s.data(), n, lane_links_, link_params_.data(), hr, h2, b, D, f, c.link.data());
        const int count = static_cast<int>(std::min<std::int64_t>(8, n - 8 * b));
        for (int l = 0; l < count; ++l) {
          float Dl[12];
          for (int e = 0; e < 12; ++e) Dl[e] = D[e][l];
          const float fl[3] = {f[0][l], f[1][l], f[2][l]};
          finish(8 * b + l, Dl, fl);
        }
      }
      c.stamp = stamp;
      c.h = h;
      return;
    }
  }
#pragma omp parallel for schedule(static) if (implicit_split())
  for (std::int64_t i = 0; i < n; ++i) {
    const bool free = slot_free(s, n, i);
    const Real m = diagonal_start(i);
    Real D[12] = {m, m, m, 0, 0, 0, m, m, m, 0, 0, 0}, f[3];
    force_start(i, f);
    for (std::int64_t k = offsets[i]; k < offsets[i + 1]; ++k) {
      const PackedLink& L = packed_links_[static_cast<std::size_t>(k)];
      const LinkParams<Real>& q = link_params_[static_cast<std::size_t>(L.param)];
      Real* rec = c.link[static_cast<std::size_t>(k)].data();
      rec[0] = rec[1] = rec[2] = rec[3] = 0;
      if (!free) continue;
      implicit_link_share<Real>(s[i].data(), s[n + i].data(), s[L.other].data(), s[n + L.other].data(), q.rest_length,
                                q.stiffness, q.damping, hr, h2, slot_free(s, n, L.other), D, f, rec);
    }
    finish(i, D, f);
  }
  c.stamp = stamp;
  c.h = h;
}

template <typename Real>
const ImplicitBlocks<Real>& CpuBackend<Real>::implicit_blocks(const DeviceVector& state_vec, double h) {
  const auto& state = as_cpu<Real>(state_vec);
  if (!implicit_.holds(state.stamp(), h)) assemble_implicit(state.data, state.stamp(), h, nullptr);
  return implicit_;
}

template <typename Real>
void CpuBackend<Real>::implicit_matvec(const DeviceVector& state_vec, double h, const DeviceVector& in_vec,
                                       DeviceVector& out_vec) {
  implicit_blocks(state_vec, h);  // assembled for (state, h): implicit_rows reads them
  const auto& p = as_cpu<Real>(in_vec).data;
  auto& o = as_cpu<Real>(out_vec).data;
  const std::int64_t n = desc_.capacity;
  o.resize(p.size());
  const std::int64_t chunks = (n + kCgChunk - 1) / kCgChunk;
#pragma omp parallel for schedule(static) if (implicit_split() && chunks > 1)
  for (std::int64_t c = 0; c < chunks; ++c)
    implicit_rows(p, o, c * kCgChunk, std::min(n, (c + 1) * kCgChunk), [](std::int64_t) {});
}

template <typename Real>
void CpuBackend<Real>::implicit_rhs(const DeviceVector& state_vec, double h, DeviceVector& rhs_vec) {
  const auto& state = as_cpu<Real>(state_vec);
  const auto& s = state.data;
  auto& o = as_cpu<Real>(rhs_vec).data;
  const std::int64_t n = desc_.capacity;
  // The springs' part and the system's blocks in one pass (the blocks are what the
  // solve's products and preconditioner read next, for this same state and h).
  const Vec4Of<Real>* dem_f = dem_ ? dem_forces<Real>(dem_view(s), dem_scratch_, grid_.dem_force<Real>()) : nullptr;
  assemble_implicit(s, state.stamp(), h, &o, dem_f);
  (void)n;
  if (dem_ && cloth_contacts_) cross_dem_add<Real>(cross_view(s), o, 0, false, Real(h));  // explicit too
}

template <typename Real>
void CpuBackend<Real>::implicit_precondition(const DeviceVector& state_vec, double h, const DeviceVector& in_vec,
                                             DeviceVector& out_vec) {
  const ImplicitBlocks<Real>& blocks = implicit_blocks(state_vec, h);
  const auto& p = as_cpu<Real>(in_vec).data;
  auto& o = as_cpu<Real>(out_vec).data;
  const std::int64_t n = desc_.capacity;
  o.resize(p.size());
#pragma omp parallel for schedule(static) if (n >= kParallelThreshold)
  for (std::int64_t i = 0; i < n; ++i) {
    Real r0, r1, r2;
    sym_mul(blocks.inverse[static_cast<std::size_t>(i)].data(), p[i][0], p[i][1], p[i][2], r0, r1, r2);
    o[i] = {r0, r1, r2, 0};
  }
}

template <typename Real>
double CpuBackend<Real>::implicit_matvec_dot(const DeviceVector& state_vec, double h, const DeviceVector& p_vec,
                                             DeviceVector& out_vec) {
  implicit_blocks(state_vec, h);  // assembled for (state, h): implicit_rows reads them
  const auto& p = as_cpu<Real>(p_vec).data;
  auto& o = as_cpu<Real>(out_vec).data;
  o.resize(p.size());
  return cg_chunks<1>(desc_.capacity, implicit_split(), cg_partial_, [&](std::int64_t begin, std::int64_t end) {
    double pap = 0.0;
    implicit_rows(p, o, begin, end, [&](std::int64_t i) {
      pap += double(p[i][0]) * o[i][0] + double(p[i][1]) * o[i][1] + double(p[i][2]) * o[i][2];
    });
    return std::array<double, 1>{pap};
  })[0];
}

template <typename Real>
std::array<double, 2> CpuBackend<Real>::implicit_cg_advance(const DeviceVector& state_vec, double h, double alpha,
                                                            DeviceVector& x_vec, DeviceVector& r_vec,
                                                            DeviceVector& z_vec, const DeviceVector& p_vec,
                                                            const DeviceVector& ap_vec) {
  const ImplicitBlocks<Real>& blocks = implicit_blocks(state_vec, h);
  auto& x = as_cpu<Real>(x_vec).data;
  auto& r = as_cpu<Real>(r_vec).data;
  auto& z = as_cpu<Real>(z_vec).data;
  const auto& p = as_cpu<Real>(p_vec).data;
  const auto& ap = as_cpu<Real>(ap_vec).data;
  z.resize(r.size());
  const Real a = Real(alpha), minus_a = Real(-alpha);
  return cg_chunks<2>(desc_.capacity, implicit_split(), cg_partial_, [&](std::int64_t begin, std::int64_t end) {
    double rr = 0.0, rz = 0.0;
    std::int64_t i = begin;
    if constexpr (std::is_same_v<Real, float>) {
      if (implicit_lanes())  // whole blocks of 8 rows (implicit_advance8_avx2, bit for bit the loop below)
        for (; i + 8 <= end; i += 8) {
          double trr[8], trz[8];
          implicit_advance8_avx2(x.data(), r.data(), z.data(), p.data(), ap.data(), blocks.inverse.data(), a, minus_a,
                                 i / 8, trr, trz);
          for (int l = 0; l < 8; ++l) {
            rr += trr[l];
            rz += trz[l];
          }
        }
    }
    for (; i < end; ++i) {
      for (int d = 0; d < 3; ++d) {
        x[i][d] += a * p[i][d];
        r[i][d] += minus_a * ap[i][d];
      }
      Real z0, z1, z2;
      sym_mul(blocks.inverse[static_cast<std::size_t>(i)].data(), r[i][0], r[i][1], r[i][2], z0, z1, z2);
      z[i] = {z0, z1, z2, 0};
      rr += double(r[i][0]) * r[i][0] + double(r[i][1]) * r[i][1] + double(r[i][2]) * r[i][2];
      rz += double(r[i][0]) * z0 + double(r[i][1]) * z1 + double(r[i][2]) * z2;
    }
    return std::array<double, 2>{rr, rz};
  });
}

template <typename Real>
void CpuBackend<Real>::cg_start(const CgLoop& loop) {
  cg_loop_ = loop;
  cg_out_ = cg_start_outcome(loop);
}

// Backend::cg_iterate's loop over the fused passes above, and p = z + β p without
// combine's per-call vectors.
template <typename Real>
void CpuBackend<Real>::cg_iterate(const DeviceVector& state, double h, DeviceVector& x, DeviceVector& r,
                                  DeviceVector& z, DeviceVector& p_vec, DeviceVector& ap, std::int64_t count) {
  for (std::int64_t k = 0; k < count && cg_out_.stop == CgStop::Running; ++k) {
    const double pap = implicit_matvec_dot(state, h, p_vec, ap);
    if (!std::isfinite(pap)) {
      cg_out_.stop = CgStop::NonFiniteCurvature;
      return;
    }
    if (!(pap > 0.0)) {
      cg_out_.stop = CgStop::NonPositiveCurvature;
      return;
    }
    const double alpha = cg_loop_.rz / pap;
    const std::array<double, 2> sums = implicit_cg_advance(state, h, alpha, x, r, z, p_vec, ap);
    cg_out_.r_norm = std::sqrt(sums[0]);
    ++cg_out_.iterations;
    if (!std::isfinite(cg_out_.r_norm)) {
      cg_out_.stop = CgStop::NonFiniteResidual;
      return;
    }
    if (cg_out_.r_norm <= cg_loop_.tolerance * cg_loop_.b_norm) {
      cg_out_.stop = CgStop::Converged;
      return;
    }
    const double beta = sums[1] / cg_loop_.rz;
    cg_loop_.rz = sums[1];
    if (cg_out_.iterations >= cg_loop_.max_iterations) {
      cg_out_.stop = CgStop::MaxIterations;
      return;
    }
    auto& p = as_cpu<Real>(p_vec).data;
    const auto& zz = as_cpu<Real>(z).data;
    const Real b = Real(beta);
    const std::int64_t n = static_cast<std::int64_t>(p.size());
#pragma omp parallel for schedule(static) if (n >= kParallelThreshold)
    for (std::int64_t i = 0; i < n; ++i) {
      Vec4Of<Real> q = zz[i];
      for (int d = 0; d < 3; ++d) q[d] += b * p[i][d];
      p[i] = q;
    }
  }
}

template <typename Real>
void CpuBackend<Real>::implicit_update(DeviceVector& state_vec, const DeviceVector& dv_vec, double h) {
  auto& s = as_cpu<Real>(state_vec).data;
  const auto& dv = as_cpu<Real>(dv_vec).data;
  const std::int64_t n = desc_.capacity;
  const Real hr = Real(h);
#pragma omp parallel for schedule(static) if (n >= kParallelThreshold)
  for (std::int64_t i = 0; i < n; ++i) {
    if (s[i][3] == Real(0) || s[n + i][3] == Real(0)) continue;
    for (int d = 0; d < 3; ++d) {
      s[n + i][d] += dv[i][d];
      s[i][d] += hr * s[n + i][d];
    }
  }
}

// ---- XPBD (xpbd_constraints.hpp) ------------------------------------------------------

template <typename Real>
void CpuBackend<Real>::xpbd_predict(const DeviceVector& u0, DeviceVector& u1, double h) {
  const Vec3R<Real> g(Real(desc_.gravity[0]), Real(desc_.gravity[1]), Real(desc_.gravity[2]));
  xpbd_predict_slots(as_cpu<Real>(u0).data, as_cpu<Real>(u1).data, desc_.capacity, Real(h), g, Real(desc_.drag));
}

template <typename Real>
void CpuBackend<Real>::xpbd_sweep(const DeviceVector& prev, const DeviceVector& from, DeviceVector& to,
                                  DeviceVector& lambda, double h, bool first) {
  auto& l = as_cpu<Real>(lambda).data;
  if (l.size() < packed_links_.size())
    throw Error(ExitCode::Failure, "cpu: xpbd_sweep needs one lambda entry per spring link end (" +
                                       std::to_string(packed_links_.size()) + "), got " + std::to_string(l.size()));
  xpbd_sweep_slots(as_cpu<Real>(prev).data, as_cpu<Real>(from).data, as_cpu<Real>(to).data, l, desc_.capacity,
                   Real(h), first, desc_.link_offsets, packed_links_, link_params_);
}

template <typename Real>
void CpuBackend<Real>::xpbd_velocity(const DeviceVector& prev, DeviceVector& state, double h) {
  xpbd_velocity_slots(as_cpu<Real>(prev).data, as_cpu<Real>(state).data, desc_.capacity, Real(h));
}

// ---- VBD (vbd_solve.hpp) ----------------------------------------------------------------

template <typename Real>
void CpuBackend<Real>::vbd_sweep(const DeviceVector& start, const DeviceVector& target, DeviceVector& state,
                                 double h) {
  vbd_sweep_slots(as_cpu<Real>(start).data, as_cpu<Real>(target).data, as_cpu<Real>(state).data, desc_.capacity,
                  Real(h), vbd_colour_slots_, desc_.link_offsets, packed_links_, link_params_);
}

template <typename Real>
std::int64_t CpuBackend<Real>::vbd_colours() const {
  return static_cast<std::int64_t>(vbd_colour_slots_.size());
}

// ---- particle ids, broad phase and contacts ------------------------------------------

template <typename Real>
void CpuBackend<Real>::download_ids(std::vector<std::int64_t>& ids) {
  ids = ids_;
}

template <typename Real>
void CpuBackend<Real>::kill_ids(DeviceVector& state_vec, const std::vector<std::int64_t>& sorted_ids) {
  if (sorted_ids.empty()) return;
  auto& s = as_cpu<Real>(state_vec).data;
  const std::int64_t n = desc_.capacity;
  for (std::int64_t i = 0; i < n; ++i) {
    const std::int64_t id = ids_[static_cast<std::size_t>(i)];
    if (id < 0 || s[n + i][3] == Real(0)) continue;
    if (std::binary_search(sorted_ids.begin(), sorted_ids.end(), id)) {
      s[n + i] = {0, 0, 0, 0};
      ids_[static_cast<std::size_t>(i)] = -1;
    }
  }
}

template <typename Real>
void CpuBackend<Real>::require_grid(const char* op) const {
  if (!desc_.contacts.enabled) throw Error(ExitCode::Failure, std::string(op) + ": contacts are off in this system");
  if (desc_.contacts.broad_phase != BroadPhase::BruteForce && !grid_.built)
    throw Error(ExitCode::Failure, std::string(op) + ": no grid yet (call broad_phase first)");
}

template <typename Real>
void CpuBackend<Real>::grid_keys(const DeviceVector& state_vec) {
  if (desc_.contacts.broad_phase == BroadPhase::BruteForce) return;
  dem_list_.built = false;
  grid_compute_keys<Real>(grid_, desc_.contacts, as_cpu<Real>(state_vec).data, desc_.capacity);
  if (cloth_contacts_) cloth_grid_keys<Real>(cloth_grid_, desc_.contacts, as_cpu<Real>(state_vec).data, desc_.capacity);
}

template <typename Real>
void CpuBackend<Real>::grid_sort() {
  if (desc_.contacts.broad_phase == BroadPhase::BruteForce) return;
  grid_counting_sort(grid_, desc_.contacts);
  if (cloth_contacts_) cloth_grid_sort(cloth_grid_, desc_.contacts);
}

template <typename Real>
void CpuBackend<Real>::grid_cells() {
  if (desc_.contacts.broad_phase == BroadPhase::BruteForce) return;
  grid_cell_ranges(grid_, desc_.contacts);
  if (cloth_contacts_) cloth_grid_cells(cloth_grid_, desc_.contacts);
}

template <typename Real>
void CpuBackend<Real>::grid_reorder(DeviceVector& state_vec) {
  if (desc_.contacts.broad_phase == BroadPhase::BruteForce) return;
  const bool measured = step_stats_.bounds_stamp == state_vec.stamp();
  auto& s = as_cpu<Real>(state_vec).data;
  const std::int64_t b = desc_.contacts.sortable_begin, n = desc_.capacity;
  permute_ranges(s, grid_.scratch<Vec4Of<Real>>(), {b, n + b}, grid_.index);
  permute_ranges(radius_, grid_.scratch<Real>(), {b}, grid_.index);
  permute_ranges(ids_, grid_.scratch<std::int64_t>(), {b}, grid_.index);
  permute_ranges(grid_.cells, grid_.scratch<CellCoord>(), {0}, grid_.index);
  // The slots now are in sorted order: sorted position k is slot b + k.
  const auto m = static_cast<std::int64_t>(grid_.index.size());
  std::int32_t* index = grid_.index.data();
  for (std::int64_t k = 0; k < m; ++k) index[k] = static_cast<std::int32_t>(k);
  if (dem_) build_neighbour_list<Real>(dem_list_, grid_, desc_.contacts, s.data(), n);
  ++dem_list_builds_;
  // A permutation of the slots keeps the bounds and finiteness particle_step measured.
  if (measured) step_stats_.bounds_stamp = state_vec.stamp();
  built_stamp_ = state_vec.stamp();
  reference_stamp_ = 0;  // until this state is copied: an older reference is not of this list
}

template <typename Real>
std::int64_t CpuBackend<Real>::count_contacts(const DeviceVector& state_vec,
                                              std::vector<std::array<std::int64_t, 2>>* id_pairs) {
  require_grid("count_contacts");
  const auto& s = as_cpu<Real>(state_vec).data;
  std::int64_t total = reference::count_contacts<Real>(
      {s.data(), desc_.capacity, radius_.data(), &grid_, &desc_.contacts}, ids_, id_pairs);
  if (cloth_contacts_) {
    total += cross_count<Real>(cross_view(s), ids_, id_pairs);
    if (id_pairs) std::sort(id_pairs->begin(), id_pairs->end());
  }
  return total;
}

template <typename Real>
void CpuBackend<Real>::resolve_contacts(DeviceVector& state_vec) {
  require_grid("resolve_contacts");
  impulse_sweeps<Real>(grid_, desc_.contacts, as_cpu<Real>(state_vec).data, desc_.capacity, radius_,
                       cloth_contacts_ ? &cloth_grid_ : nullptr);
}

template <typename Real>
void CpuBackend<Real>::resolve_self_collisions(DeviceVector& state_vec) {
  self_collision_sweeps<Real>(self_grid_, as_cpu<Real>(state_vec).data, desc_.capacity, radius_);
}

template <typename Real>
void CpuBackend<Real>::resolve_cloth_triangle_collisions(DeviceVector& state_vec, double dt) {
  triangle_report_ = resolve_triangle_collisions<Real>(triangle_collision_, as_cpu<Real>(state_vec).data, desc_.capacity, dt);
}

template <typename Real>
void CpuBackend<Real>::restart_cloth_paths(const DeviceVector& state_vec) {
  restart_triangle_paths<Real>(triangle_collision_, as_cpu<Real>(state_vec).data);
}

template <typename Real>
FluidReport CpuBackend<Real>::solve_fluid(DeviceVector& state_vec, double dt) {
  return solve_fluid_model<Real>(as_cpu<Real>(state_vec).data, desc_, radius_, dt, nullptr, &dfsph_warm_);
}

template <typename Real>
void CpuBackend<Real>::fluid_densities(const DeviceVector& state_vec, std::vector<double>& density,
                                       std::vector<std::int64_t>& neighbours) {
  const FluidDesc& f = desc_.fluid;
  const sph::FluidFrame<Real> fr(f);
  const auto p = sph::fluid_positions(as_cpu<Real>(state_vec).data, f);
  const NeighbourLists nb = find_neighbours<Real>(p, fr.w.h);
  std::vector<Real> rho(p.size()), err(p.size());
  sph::densities(p, nb, fr, desc_.planes, rho, err);
  density.assign(rho.begin(), rho.end());
  neighbours.resize(p.size());
  for (std::int64_t i = 0; i < f.count(); ++i) neighbours[static_cast<std::size_t>(i)] = nb.count_of(i);
}

template class CpuBackend<float>;
template class CpuBackend<double>;

}  // namespace drape::reference

namespace drape {
std::unique_ptr<Backend> make_cpu_backend(Precision precision) {
  if (precision == Precision::Float32) return std::make_unique<reference::CpuBackend<float>>();
  return std::make_unique<reference::CpuBackend<double>>();
}
}  // namespace drape
