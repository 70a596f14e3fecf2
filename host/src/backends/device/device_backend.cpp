// DeviceBackend: construction, storage, vector operations, physics, implicit Euler and
// its CG loop (the broad phase and contacts: device_contacts.cpp).
#include "backends/device/device_backend.hpp"

#include <algorithm>
#include <string>
#include <utility>

#include "drape/error.hpp"

namespace drape::device {

using K = KernelId;

namespace {

const DeviceArray& array_of(const DeviceVector& v) { return static_cast<const DeviceArray&>(v); }
// Writable access: the contents may change, so the vector takes a new stamp (the kept
// implicit Euler blocks are rebuilt for it).
DeviceArray& array_of(DeviceVector& v) {
  v.renew_stamp();
  return static_cast<DeviceArray&>(v);
}

}  // namespace

const char* kernel_name(KernelId id) {
  static const char* const names[] = {
#define DR_KERNEL_NAME(name) #name,
      DR_KERNELS(DR_KERNEL_NAME) DR_CUDA_ONLY_KERNELS(DR_KERNEL_NAME)
#undef DR_KERNEL_NAME
  };
  const int k = static_cast<int>(id);
  return k >= 0 && k < kKernelCount ? names[k] : "unknown kernel";
}

DeviceBackend::DeviceBackend(std::unique_ptr<ComputeContext> ctx, Precision precision)
    : ctx_(std::move(ctx)), precision_(precision), api_(ctx_->api()) {
  dbl_ = ctx_->real_is_double();
  acc_dbl_ = ctx_->acc_is_double();
  real_size_ = dbl_ ? sizeof(double) : sizeof(float);
  reduce_wg_ = ctx_->reduce_wg();
}

DeviceBackend::~DeviceBackend() {
  // The queued check's read lands in the context's host memory: done before it goes.
  if (check_groups_ > 0) {
    try {
      ctx_->take_read();
    } catch (...) {  // teardown: nothing to report to
    }
  }
}

bool DeviceBackend::supports(const std::string& feature) const {
  return feature == kFeatureBoxes || feature == kFeatureTriangleAero || feature == kFeatureClothSelfCollision ||
         feature == kFeatureMeshes || feature == kFeatureMovingColliders || feature == kFeatureOrientedBoxes ||
         feature == kFeatureFluids || Backend::supports(feature);
}

void DeviceBackend::initialize(const SystemDesc& desc_in) {
  SystemDesc desc = desc_in;
  dummy_ = buffer(64, "placeholder");
  init_meshes(desc);  // takes the posed colliders out of desc's spheres, boxes and meshes
  const devpack::PackedSystem p = devpack::pack_system(desc);
  c_ = devpack::pack_contacts(desc);
  n_ = p.capacity;
  gravity_ = desc.gravity;
  drag_ = desc.drag;
  link_count_ = static_cast<std::int64_t>(desc.links.size());
  n_planes_ = p.n_planes;
  n_spheres_ = p.n_spheres;
  n_boxes_ = p.n_boxes;
  n_emitters_ = desc.emitters.size();
  has_tris_ = p.has_triangles;
  offsets_ = buffer_of(p.link_offsets.data(), p.link_offsets.size() * sizeof(std::int64_t), "spring offsets");
  other_ = buffer_of(p.link_other.data(), p.link_other.size() * sizeof(std::int32_t), "spring links");
  params_ = reals_of(p.link_param, "spring parameters");
  planes_ = reals_of(p.planes, "planes");
  spheres_ = reals_of(p.spheres, "spheres");
  emitters_ = reals_of(p.emitters, "emitters");
  seeds_ = buffer_of(p.seeds.data(), p.seeds.size() * sizeof(std::uint64_t), "emitter seeds");
  radius_ = reals_of(p.radius, "radii");
  // Two sums per group at most (implicit_cg_advance), of 8 bytes (double or int64).
  partial_ = buffer(2 * devpack::kReduceMaxGroups * sizeof(double), "reduction partials");
  diagonal_ = Buffer();
  diagonal_stamp_ = 0;
  measuring_ = false;  // until the pipeline announces its measures (measure_steps)
  measure_ref_ = nullptr;
  measured_stamp_ = measured_ref_stamp_ = 0;
  boxes_ = reals_of(p.boxes, "boxes");
  ids_ = buffer_of(p.slot_id.data(), p.slot_id.size() * sizeof(std::int64_t), "particle ids");
  tri_v_ = buffer_of(p.tri_v.data(), p.tri_v.size() * sizeof(std::int32_t), "triangles");
  tri_param_ = reals_of(p.tri_param, "triangle parameters");
  tri_offsets_ = buffer_of(p.tri_offsets.data(), p.tri_offsets.size() * sizeof(std::int64_t), "triangle offsets");
  vertex_tris_ = buffer_of(p.vertex_tris.data(), p.vertex_tris.size() * sizeof(std::int32_t), "vertex triangles");
  init_contacts();
  init_neighbour_list(desc);
  init_self_collision(desc);
  init_vbd(desc);
  init_fluid(desc);
}

// ---- memory ------------------------------------------------------------------------------

Buffer DeviceBackend::buffer_of(const void* data, std::size_t bytes, const char* what) {
  Buffer b = buffer(bytes, what);
  if (data && bytes) ctx_->write(b.get(), data, bytes, what);
  return b;
}

Buffer DeviceBackend::reals_of(const std::vector<double>& v, const char* what) {
  const std::vector<unsigned char> bytes = devpack::to_device_reals(v, dbl_);
  return buffer_of(bytes.data(), bytes.size(), what);
}

Buffer DeviceBackend::zeroed(std::int64_t count) {
  if (count < 0) throw Error(ExitCode::Failure, api_ + ": negative vector size");
  Buffer b = buffer(bytes_of(count), "a state vector");
  if (b) ctx_->fill_zero(b.get(), b.bytes(), "a state vector");
  return b;
}

// Resizes a vector as the cpu backend's std::vector resize would (contents are then
// overwritten by the caller).
void DeviceBackend::ensure_size(DeviceArray& v, std::int64_t count) {
  if (v.count == count) return;
  v.buf = zeroed(count);
  v.count = count;
}

std::vector<double> DeviceBackend::read_partials(std::int64_t count) { return read_partials(partial_, count); }
std::vector<double> DeviceBackend::read_partials(const Buffer& from, std::int64_t count) {
  std::vector<double> out(static_cast<std::size_t>(count));
  if (acc_dbl_) {
    ctx_->read(out.data(), from.get(), out.size() * sizeof(double), "reduction partials");
  } else {
    std::vector<float> f(out.size());
    ctx_->read(f.data(), from.get(), f.size() * sizeof(float), "reduction partials");
    std::copy(f.begin(), f.end(), out.begin());
  }
  return out;
}

std::int64_t DeviceBackend::read_count_partials(std::int64_t groups) {
  std::vector<std::int64_t> part(static_cast<std::size_t>(groups));
  ctx_->read(part.data(), partial_.get(), part.size() * sizeof(std::int64_t), "contact count partials");
  std::int64_t total = 0;
  for (std::int64_t v : part) total += v;
  return total;
}

DeviceArray& DeviceBackend::state_of(DeviceVector& v) {
  devpack::require_state(api_.c_str(), v, n_);
  return array_of(v);
}
const DeviceArray& DeviceBackend::state_of(const DeviceVector& v) const {
  devpack::require_state(api_.c_str(), v, n_);
  return array_of(v);
}
const DeviceArray& DeviceBackend::velocity_sized(const DeviceVector& v) const {
  devpack::require_velocity_sized(api_.c_str(), v, n_);
  return array_of(v);
}

DeviceBackend::VelocityOperands DeviceBackend::velocity_operands(const DeviceVector& state, const DeviceVector& in,
                                                                 DeviceVector& out) {
  VelocityOperands v{state_of(state), velocity_sized(in), array_of(out)};
  ensure_size(v.out, v.in.count);
  return v;
}

// ---- storage -----------------------------------------------------------------------------

std::unique_ptr<DeviceVector> DeviceBackend::allocate(std::int64_t size) {
  return std::make_unique<DeviceArray>(zeroed(size), size);
}

void DeviceBackend::upload(DeviceVector& dst, const std::vector<Real4>& src) {
  DeviceArray& d = array_of(dst);
  ensure_size(d, static_cast<std::int64_t>(src.size()));
  if (src.empty()) return;
  const std::vector<unsigned char> bytes = devpack::to_device_reals(src, dbl_);
  ctx_->write(d.buf.get(), bytes.data(), bytes.size(), "upload");
}

void DeviceBackend::download(const DeviceVector& src, std::vector<Real4>& dst) {
  const DeviceArray& s = array_of(src);
  std::vector<unsigned char> bytes(bytes_of(s.count));
  if (s.count > 0) ctx_->read(bytes.data(), s.buf.get(), bytes.size(), "download");
  devpack::from_device_reals(bytes, dbl_, dst);
}

void DeviceBackend::copy(DeviceVector& dst, const DeviceVector& src) {
  const DeviceArray& s = array_of(src);
  DeviceArray& d = array_of(dst);
  if (&s == &d) return;
  ensure_size(d, s.count);
  if (s.count > 0) ctx_->copy(d.buf.get(), s.buf.get(), bytes_of(s.count), "copy");
  note_copy(dst, src);
}

// ---- vector operations ---------------------------------------------------------------------

void DeviceBackend::combine(DeviceVector& out, const DeviceVector& base, const std::vector<double>& coef,
                            const std::vector<const DeviceVector*>& terms) {
  devpack::require_combine(api_.c_str(), base, coef, terms);
  const DeviceArray& b = array_of(base);
  DeviceArray& o = array_of(out);
  // `out` aliasing `base` or a term is fine element-wise, but a resize must not drop them.
  if (o.count != b.count) ensure_size(o, b.count);
  if (b.count == 0) return;
  void* t[devpack::kMaxCombineTerms];
  double c[devpack::kMaxCombineTerms];
  for (int k = 0; k < devpack::kMaxCombineTerms; ++k) {
    const bool used = k < static_cast<int>(terms.size());
    t[k] = used ? array_of(*terms[k]).buf.get() : b.buf.get();
    c[k] = used ? coef[k] : 0.0;
  }
  launch(K::dr_combine, b.count, b.count, o.buf, b.buf, static_cast<std::int32_t>(terms.size()), t[0], t[1], t[2],
         t[3], t[4], t[5], t[6], t[7], RealArg{c[0]}, RealArg{c[1]}, RealArg{c[2]}, RealArg{c[3]}, RealArg{c[4]},
         RealArg{c[5]}, RealArg{c[6]}, RealArg{c[7]});
}

double DeviceBackend::dot(const DeviceVector& a, const DeviceVector& b) {
  const DeviceArray& x = array_of(a);
  const DeviceArray& y = array_of(b);
  const std::int64_t count = std::min(x.count, y.count);
  if (count == 0) return 0.0;
  const std::int64_t groups = devpack::reduce_groups(count, reduce_wg_);
  launch_groups(K::dr_dot_partial, groups, count, x.buf, y.buf, partial_);
  double total = 0.0;
  for (double p : read_partials(groups)) total += p;  // fixed order
  return total;
}

double DeviceBackend::scaled_max_error(const DeviceVector& err, const DeviceVector& y0, const DeviceVector& y1) {
  const DeviceArray& e = array_of(err);
  const std::int64_t count = e.count;
  if (y0.size() < count || y1.size() < count)
    throw Error(ExitCode::Failure, api_ + ": scaled_max_error: vectors of different sizes");
  if (count == 0) return 0.0;
  const std::int64_t groups = devpack::reduce_groups(count, reduce_wg_);
  launch_groups(K::dr_scaled_error_partial, groups, count, e.buf, array_of(y0).buf, array_of(y1).buf, partial_);
  double m = 0.0;
  for (double p : read_partials(groups)) m = std::max(m, p);
  return m;
}

std::array<double, 2> DeviceBackend::max_motion(const DeviceVector& state, const DeviceVector& reference) {
  const DeviceArray& s = state_of(state);
  const DeviceArray& r = state_of(reference);
  if (n_ == 0) return {0.0, 0.0};
  const std::int64_t groups = devpack::reduce_groups(n_, reduce_wg_);
  // The step that wrote this state measured it against this reference already.
  const bool measured = measured_for(state) && measure_ref_ == &reference && reference.stamp() == measured_ref_stamp_;
  if (!measured) launch_groups(K::dr_motion_partial, groups, n_, s.buf, r.buf, partial_);
  const std::array<double, 2> motion =
      devpack::fold_two_maxima_sqrt(read_partials(measured ? step_motion_ : partial_, 2 * groups), groups);
  note_motion(state, reference, motion[0]);
  return motion;
}

void DeviceBackend::kick_drift(DeviceVector& state, const DeviceVector& deriv, double h_kick, double h_drift) {
  DeviceArray& s = state_of(state);
  const DeviceArray& d = state_of(deriv);
  launch(K::dr_kick_drift, n_, n_, s.buf, d.buf, RealArg{h_kick}, RealArg{h_drift});
}

// ---- physics -------------------------------------------------------------------------------

void DeviceBackend::derivative(const DeviceVector& state, DeviceVector& deriv) {
  const DeviceArray& s = state_of(state);
  DeviceArray& d = array_of(deriv);
  ensure_size(d, s.count);
  if (n_ == 0) return;
  const ForceArgs f = force_args(state, "derivative (dem contacts)");
  launch(K::dr_derivative, n_, n_, s.buf, d.buf, gravity_arg(), RealArg{drag_}, offsets_, other_, params_, f);
  if (f.dem) cross_dem_add(s.buf.get(), d.buf.get(), n_, 1, 0.0);
}

// In place, or with cloth-particle forces (a second pass over the derivative), the
// single pass cannot run: the base class composes the step from derivative + update.
bool DeviceBackend::single_pass_step(const DeviceVector& u0, const DeviceVector& u1) const {
  return &u0 != &u1 && !(c_.enabled && c_.dem && c_.cm > 0);
}
void DeviceBackend::symplectic_euler_step(const DeviceVector& u0, DeviceVector& u1, DeviceVector& work, double h) {
  if (!single_pass_step(u0, u1)) return Backend::symplectic_euler_step(u0, u1, work, h);
  launch_symplectic_euler(u0, u1, h, false);
}
void DeviceBackend::symplectic_euler_collide_step(const DeviceVector& u0, DeviceVector& u1, DeviceVector& work,
                                                  double h) {
  if (!single_pass_step(u0, u1)) return Backend::symplectic_euler_collide_step(u0, u1, work, h);
  if (ext_colliders_) {  // the fused pass without colliders, then dr_collide_posed: the same composition
    launch_symplectic_euler(u0, u1, h, false);
    return collide(u0, u1, h);
  }
  launch_symplectic_euler(u0, u1, h, true);
}
void DeviceBackend::launch_symplectic_euler(const DeviceVector& u0, DeviceVector& u1, double h, bool with_colliders) {
  const DeviceArray& s = state_of(u0);
  DeviceArray& o = array_of(u1);
  ensure_size(o, s.count);
  if (n_ == 0) return;
  const ForceArgs f = force_args(u0, "symplectic_euler_step (dem contacts)");
  const auto count = [with_colliders](int k) { return static_cast<std::int32_t>(with_colliders ? k : 0); };
  if (!measuring_) {
    launch(K::dr_symplectic_euler, n_, n_, s.buf, o.buf, RealArg{h}, gravity_arg(), RealArg{drag_}, offsets_, other_,
           params_, f, planes_, count(n_planes_), spheres_, count(n_spheres_), boxes_, count(n_boxes_));
    return;
  }
  // The same step in the reductions' groups, measuring u1 for max_motion and the check.
  const std::int64_t groups = devpack::reduce_groups(n_, reduce_wg_);
  const DeviceArray* ref = measure_ref_ ? &state_of(*measure_ref_) : nullptr;
  launch_groups(K::dr_symplectic_euler_measured, groups, n_, s.buf, o.buf, RealArg{h}, gravity_arg(), RealArg{drag_},
                offsets_, other_, params_, f, planes_, count(n_planes_), spheres_, count(n_spheres_), boxes_,
                count(n_boxes_), ref ? ref->buf.get() : dummy_.get(), static_cast<std::int32_t>(ref ? 1 : 0),
                AccArg{measure_center_[0]}, AccArg{measure_center_[1]}, AccArg{measure_center_[2]},
                AccArg{measure_limit_}, step_motion_, step_check_);
  measured_stamp_ = u1.stamp();
  measured_ref_stamp_ = measure_ref_ ? measure_ref_->stamp() : 0;
}

void DeviceBackend::measure_steps(const DeviceVector* reference, const Vec3& center, double limit) {
  measuring_ = n_ > 0;
  measure_ref_ = reference;
  measure_center_ = center;
  measure_limit_ = limit;
  measured_stamp_ = measured_ref_stamp_ = 0;
  if (!measuring_) return;
  // As partial_: two accumulators a group at most, 8 bytes each (double or int64).
  if (!step_motion_) step_motion_ = buffer(2 * devpack::kReduceMaxGroups * sizeof(double), "step motion partials");
  if (!step_check_) step_check_ = buffer(devpack::kReduceMaxGroups * sizeof(std::int64_t), "step check partials");
}

void DeviceBackend::collide(const DeviceVector& before, DeviceVector& after, double dt) {
  if ((n_planes_ == 0 && n_spheres_ == 0 && n_boxes_ == 0 && !ext_colliders_) || n_ == 0) return;
  if (ext_colliders_) return collide_posed(state_of(before), array_of(after), dt);
  launch(K::dr_collide, n_, n_, state_of(before).buf, array_of(after).buf, radius_, RealArg{dt}, planes_,
         static_cast<std::int32_t>(n_planes_), spheres_, static_cast<std::int32_t>(n_spheres_), boxes_,
         static_cast<std::int32_t>(n_boxes_));
}

void DeviceBackend::spawn(DeviceVector& state, const std::vector<SpawnRecord>& records) {
  DeviceArray& s = state_of(state);
  const std::vector<std::uint64_t> rec = devpack::pack_spawn(records, n_, n_emitters_);
  if (rec.empty()) return;
  const auto count = static_cast<std::int64_t>(rec.size() / 3);
  void* buf = ctx_->stage(rec.data(), rec.size() * sizeof(std::uint64_t), "spawn records");
  invalidate_neighbour_list();  // a slot dead at the build is in no row
  launch(K::dr_spawn, count, count, buf, n_, s.buf, radius_, ids_, emitters_, seeds_);
}

void DeviceBackend::kill(DeviceVector& state, const std::vector<std::int32_t>& slots) {
  DeviceArray& s = state_of(state);
  if (slots.empty()) return;
  devpack::require_kill(api_.c_str(), slots, n_);
  const auto count = static_cast<std::int64_t>(slots.size());
  void* buf = ctx_->stage(slots.data(), slots.size() * sizeof(std::int32_t), "kill list");
  launch(K::dr_kill, count, count, buf, n_, s.buf, ids_);
}

InstabilityReport DeviceBackend::find_unstable(const DeviceVector& state, const Vec3& center, double limit) {
  const std::int64_t groups = launch_unstable_partial(state, center, limit);
  if (groups == 0) return {};
  std::vector<std::int64_t> part(static_cast<std::size_t>(groups));
  ctx_->read(part.data(), partial_.get(), part.size() * sizeof(std::int64_t), "find_unstable");
  return devpack::decode_unstable(part.data(), groups);
}
// Deferred: the context's one queued read brings the partials behind the kernel.
void DeviceBackend::queue_unstable_check(const DeviceVector& state, const Vec3& center, double limit) {
  if (check_groups_ > 0) ctx_->take_read();  // the previous one is done with its memory
  // The step that wrote this state measured it with these bounds already.
  if (measured_for(state) && center == measure_center_ && limit == measure_limit_) {
    state_of(state);  // the same checks as a launch
    check_groups_ = devpack::reduce_groups(n_, reduce_wg_);
    ctx_->queue_read(step_check_.get(), static_cast<std::size_t>(check_groups_) * sizeof(std::int64_t));
    return;
  }
  check_groups_ = launch_unstable_partial(state, center, limit);
  if (check_groups_ > 0) ctx_->queue_read(partial_.get(), static_cast<std::size_t>(check_groups_) * sizeof(std::int64_t));
}
InstabilityReport DeviceBackend::take_unstable_check() {
  if (check_groups_ == 0) return {};
  const auto* part = static_cast<const std::int64_t*>(ctx_->take_read());
  const InstabilityReport r = devpack::decode_unstable(part, check_groups_);
  check_groups_ = 0;
  return r;
}
// The check's kernel into partial_; returns the number of groups (0: no slots, no kernel).
std::int64_t DeviceBackend::launch_unstable_partial(const DeviceVector& state, const Vec3& center, double limit) {
  const DeviceArray& s = state_of(state);
  if (n_ == 0) return 0;
  const std::int64_t groups = devpack::reduce_groups(n_, reduce_wg_);
  launch_groups(K::dr_unstable_partial, groups, n_, s.buf, AccArg{center[0]}, AccArg{center[1]}, AccArg{center[2]},
                AccArg{limit}, partial_);
  return groups;
}

// ---- implicit Euler ------------------------------------------------------------------------

void DeviceBackend::implicit_matvec(const DeviceVector& state, double h, const DeviceVector& in, DeviceVector& out) {
  const VelocityOperands v = velocity_operands(state, in, out);
  launch(K::dr_implicit_matvec, n_, n_, v.state.buf, RealArg{h}, RealArg{drag_}, v.in.buf, v.out.buf, offsets_, other_,
         params_);
}

void DeviceBackend::implicit_rhs(const DeviceVector& state, double h, DeviceVector& rhs) {
  const DeviceArray& s = state_of(state);
  DeviceArray& o = array_of(rhs);
  ensure_size(o, n_);
  if (n_ == 0) return;
  const ForceArgs f = force_args(state, "implicit_rhs (dem contacts)");
  launch(K::dr_implicit_rhs, n_, n_, s.buf, RealArg{h}, gravity_arg(), RealArg{drag_}, o.buf, offsets_, other_,
         params_, f);
  if (f.dem) cross_dem_add(s.buf.get(), o.buf.get(), 0, 0, h);  // explicit, as the particle-particle contacts
}

void DeviceBackend::implicit_precondition(const DeviceVector& state, double h, const DeviceVector& in,
                                          DeviceVector& out) {
  const VelocityOperands v = velocity_operands(state, in, out);
  if (n_ == 0) return;
  launch(K::dr_implicit_precondition_apply, n_, n_, kept_diagonal(v.state, h), v.in.buf, v.out.buf);
}

double DeviceBackend::implicit_matvec_dot(const DeviceVector& state, double h, const DeviceVector& in,
                                          DeviceVector& out) {
  const VelocityOperands v = velocity_operands(state, in, out);
  if (n_ == 0) return 0.0;
  const std::int64_t groups = devpack::reduce_groups(n_, reduce_wg_);
  launch_groups(K::dr_matvec_dot_partial, groups, n_, v.state.buf, RealArg{h}, RealArg{drag_}, v.in.buf, v.out.buf,
                offsets_, other_, params_, partial_);
  double total = 0.0;
  for (double q : read_partials(groups)) total += q;  // fixed order, as dot()
  return total;
}

std::array<double, 2> DeviceBackend::implicit_cg_advance(const DeviceVector& state, double h, double alpha,
                                                         DeviceVector& x, DeviceVector& r, DeviceVector& z,
                                                         const DeviceVector& p, const DeviceVector& ap) {
  const DeviceArray& s = state_of(state);
  DeviceArray &xv = array_of(x), &rv = array_of(r), &zv = array_of(z);
  const DeviceArray &pv = velocity_sized(p), &qv = velocity_sized(ap);
  velocity_sized(x);  // size checks
  velocity_sized(r);
  ensure_size(zv, n_);
  if (n_ == 0) return {0.0, 0.0};
  void* blocks = kept_diagonal(s, h);
  const std::int64_t groups = devpack::reduce_groups(n_, reduce_wg_);
  launch_groups(K::dr_cg_advance_partial, groups, n_, blocks, RealArg{alpha}, RealArg{-alpha}, xv.buf, rv.buf,
                zv.buf, pv.buf, qv.buf, partial_);
  return devpack::fold_two_sums(read_partials(2 * groups), groups);
}

// The CG loop with its scalars on the device (dr_cg.h): five launches an iteration and no
// host wait until cg_outcome. A device without fp64 reduces in float, where the host sums
// in double: it keeps Backend's host loop, so every device gives the same bits.
void DeviceBackend::cg_start(const CgLoop& loop) {
  if (!acc_dbl_) return Backend::cg_start(loop);
  const std::array<double, devpack::kCgScalars> scalars = devpack::cg_scalars_of(loop);
  constexpr std::size_t kCgBytes = devpack::kCgScalars * sizeof(double);
  if (!cg_scalars_) cg_scalars_ = buffer(kCgBytes, "CG scalars");
  ctx_->write(cg_scalars_.get(), scalars.data(), kCgBytes, "CG scalars");
  cg_outcome_ = devpack::cg_outcome_of(scalars.data());
  cg_queued_ = false;
}

void DeviceBackend::cg_iterate(const DeviceVector& state, double h, DeviceVector& x, DeviceVector& r, DeviceVector& z,
                               DeviceVector& p, DeviceVector& ap, std::int64_t count) {
  if (!acc_dbl_) return Backend::cg_iterate(state, h, x, r, z, p, ap, count);
  const DeviceArray& s = state_of(state);
  DeviceArray &xv = array_of(x), &rv = array_of(r), &zv = array_of(z), &pv = array_of(p), &qv = array_of(ap);
  for (const DeviceArray* v : {&xv, &rv, &pv}) velocity_sized(*v);  // size checks
  ensure_size(zv, n_);
  ensure_size(qv, n_);
  if (n_ == 0 || count <= 0 || cg_outcome_.stop != CgStop::Running) return;
  void* blocks = kept_diagonal(s, h);
  const std::int64_t groups = devpack::reduce_groups(n_, reduce_wg_);
  for (std::int64_t k = 0; k < count; ++k) {
    launch_groups(K::dr_cg_loop_matvec_dot, groups, n_, s.buf, RealArg{h}, RealArg{drag_}, pv.buf, qv.buf, offsets_,
                  other_, params_, cg_scalars_, partial_);
    launch_groups(K::dr_cg_loop_curvature, 1, cg_scalars_, partial_, groups);
    launch_groups(K::dr_cg_loop_advance, groups, n_, blocks, cg_scalars_, xv.buf, rv.buf, zv.buf, pv.buf, qv.buf,
                  partial_);
    launch_groups(K::dr_cg_loop_residual, 1, cg_scalars_, partial_, groups);
    launch(K::dr_cg_loop_direction, n_, n_, cg_scalars_, zv.buf, pv.buf);
  }
  cg_queued_ = true;
}

CgOutcome DeviceBackend::cg_outcome() {
  if (!acc_dbl_) return Backend::cg_outcome();
  if (cg_queued_) {
    double scalars[devpack::kCgScalars];
    ctx_->read(scalars, cg_scalars_.get(), sizeof scalars, "CG scalars");
    cg_outcome_ = devpack::cg_outcome_of(scalars);
    cg_queued_ = false;
  }
  return cg_outcome_;
}

// The preconditioner's diagonal blocks of (state, h) (dr_implicit_diagonal_slot), built
// when a solve first asks and kept while the state's stamp and h are unchanged: every CG
// iteration's preconditioning then reads 3 entries a slot instead of every spring.
void* DeviceBackend::kept_diagonal(const DeviceArray& s, double h) {
  if (diagonal_ && diagonal_stamp_ == s.stamp() && diagonal_h_ == h) return diagonal_.get();
  if (!diagonal_) diagonal_ = zeroed(3 * n_);
  launch(K::dr_implicit_diagonal, n_, n_, s.buf, RealArg{h}, RealArg{drag_}, offsets_, other_, params_, diagonal_);
  diagonal_stamp_ = s.stamp();
  diagonal_h_ = h;
  return diagonal_.get();
}

void DeviceBackend::implicit_update(DeviceVector& state, const DeviceVector& dv, double h) {
  DeviceArray& s = state_of(state);
  const DeviceArray& d = velocity_sized(dv);
  launch(K::dr_implicit_update, n_, n_, s.buf, d.buf, RealArg{h});
}

// ---- particle ids --------------------------------------------------------------------------

void DeviceBackend::download_ids(std::vector<std::int64_t>& ids) {
  ids.assign(static_cast<std::size_t>(n_), -1);
  if (n_ > 0) ctx_->read(ids.data(), ids_.get(), ids.size() * sizeof(std::int64_t), "ids");
}

void DeviceBackend::kill_ids(DeviceVector& state, const std::vector<std::int64_t>& sorted_ids) {
  DeviceArray& s = state_of(state);
  if (sorted_ids.empty() || n_ == 0) return;
  void* buf = ctx_->stage(sorted_ids.data(), sorted_ids.size() * sizeof(std::int64_t), "kill ids");
  launch(K::dr_kill_ids, n_, n_, s.buf, ids_, buf, static_cast<std::int64_t>(sorted_ids.size()));
}

}  // namespace drape::device
