// The `opencl` backend: the shared kernels (kernels/common, wrapped by
// kernels/opencl/kernels.cl) embedded as a string and compiled at run time for the
// chosen device and precision. OpenCL 1.2 C API only, so it runs on PoCL as on GPUs.
#include <CL/cl.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdlib>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "backends/contact_pairs.hpp"
#include "backends/backend.hpp"
#include "backends/device_errors.hpp"
#include "backends/registry.hpp"
#include "drape/error.hpp"
#include "kernels/common/dr_pack.hpp"

namespace drape {
namespace {

const char* kKernelSource =
#include "drape_opencl_source.inc"
    ;

const char* cl_error_name(cl_int e) {
  switch (e) {
#define DR_CASE(x) \
  case x:          \
    return #x;
    DR_CASE(CL_SUCCESS)
    DR_CASE(CL_DEVICE_NOT_FOUND)
    DR_CASE(CL_DEVICE_NOT_AVAILABLE)
    DR_CASE(CL_COMPILER_NOT_AVAILABLE)
    DR_CASE(CL_MEM_OBJECT_ALLOCATION_FAILURE)
    DR_CASE(CL_OUT_OF_RESOURCES)
    DR_CASE(CL_OUT_OF_HOST_MEMORY)
    DR_CASE(CL_BUILD_PROGRAM_FAILURE)
    DR_CASE(CL_INVALID_VALUE)
    DR_CASE(CL_INVALID_DEVICE)
    DR_CASE(CL_INVALID_CONTEXT)
    DR_CASE(CL_INVALID_COMMAND_QUEUE)
    DR_CASE(CL_INVALID_MEM_OBJECT)
    DR_CASE(CL_INVALID_BUILD_OPTIONS)
    DR_CASE(CL_INVALID_PROGRAM)
    DR_CASE(CL_INVALID_PROGRAM_EXECUTABLE)
    DR_CASE(CL_INVALID_KERNEL_NAME)
    DR_CASE(CL_INVALID_KERNEL)
    DR_CASE(CL_INVALID_ARG_INDEX)
    DR_CASE(CL_INVALID_ARG_VALUE)
    DR_CASE(CL_INVALID_ARG_SIZE)
    DR_CASE(CL_INVALID_KERNEL_ARGS)
    DR_CASE(CL_INVALID_WORK_GROUP_SIZE)
    DR_CASE(CL_INVALID_WORK_ITEM_SIZE)
    DR_CASE(CL_INVALID_GLOBAL_WORK_SIZE)
    DR_CASE(CL_INVALID_BUFFER_SIZE)
    DR_CASE(CL_INVALID_PLATFORM)
#undef DR_CASE
    case -1001:
      return "CL_PLATFORM_NOT_FOUND_KHR";
    default:
      return "unknown OpenCL error";
  }
}

std::string cl_error_text(cl_int e) { return std::string(cl_error_name(e)) + " (" + std::to_string(e) + ")"; }

bool is_out_of_memory(cl_int e) {
  return e == CL_MEM_OBJECT_ALLOCATION_FAILURE || e == CL_OUT_OF_RESOURCES || e == CL_OUT_OF_HOST_MEMORY ||
         e == CL_INVALID_BUFFER_SIZE;
}

void check(cl_int e, const char* what) {
  if (e == CL_SUCCESS) return;
  // A lazily allocating driver reports memory at the first use of a buffer, not at its creation.
  if (e == CL_OUT_OF_HOST_MEMORY)
    throw Error(ExitCode::Failure, std::string("opencl: out of host memory in ") + what + " (" + cl_error_text(e) +
                                       "). " + kOutOfHostMemoryRemedy);
  if (e == CL_MEM_OBJECT_ALLOCATION_FAILURE || e == CL_OUT_OF_RESOURCES)
    throw Error(ExitCode::Failure, std::string("opencl: out of device memory or resources in ") + what + " (" +
                                       cl_error_text(e) + "). " + kOutOfDeviceMemoryRemedy);
  throw Error(ExitCode::Failure, std::string("opencl: ") + what + " failed: " + cl_error_text(e));
}

std::string device_string(cl_device_id d, cl_device_info what) {
  std::size_t size = 0;
  if (clGetDeviceInfo(d, what, 0, nullptr, &size) != CL_SUCCESS || size == 0) return {};
  std::string s(size, '\0');
  clGetDeviceInfo(d, what, size, s.data(), nullptr);
  while (!s.empty() && (s.back() == '\0' || s.back() == ' ')) s.pop_back();
  return s;
}

std::string platform_string(cl_platform_id p, cl_platform_info what) {
  std::size_t size = 0;
  if (clGetPlatformInfo(p, what, 0, nullptr, &size) != CL_SUCCESS || size == 0) return {};
  std::string s(size, '\0');
  clGetPlatformInfo(p, what, size, s.data(), nullptr);
  while (!s.empty() && (s.back() == '\0' || s.back() == ' ')) s.pop_back();
  return s;
}

template <typename T>
T device_value(cl_device_id d, cl_device_info what) {
  T v{};
  if (clGetDeviceInfo(d, what, sizeof(T), &v, nullptr) != CL_SUCCESS) return T{};
  return v;
}

struct ClDevice {
  cl_platform_id platform = nullptr;
  cl_device_id id = nullptr;
  std::string name, platform_name, version;
  bool gpu = false;
  bool fp64 = false;
  cl_ulong max_alloc = 0, global_mem = 0;
  std::size_t max_wg = 1;
  bool fp32_correct_div_sqrt = false;

  std::string label() const { return platform_name + ": " + name + (gpu ? " (GPU)" : ""); }
};

// All devices of all platforms; `error` gets the reason when there are none.
std::vector<ClDevice> list_devices(std::string* error) {
  std::vector<ClDevice> out;
  cl_uint np = 0;
  cl_int e = clGetPlatformIDs(0, nullptr, &np);
  if (e != CL_SUCCESS || np == 0) {
    if (error) *error = e != CL_SUCCESS ? "no OpenCL platform (clGetPlatformIDs: " + cl_error_text(e) + ")" : "no OpenCL platform installed";
    return out;
  }
  std::vector<cl_platform_id> platforms(np);
  clGetPlatformIDs(np, platforms.data(), nullptr);
  for (cl_platform_id p : platforms) {
    cl_uint nd = 0;
    if (clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, 0, nullptr, &nd) != CL_SUCCESS || nd == 0) continue;
    std::vector<cl_device_id> ids(nd);
    clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, nd, ids.data(), nullptr);
    for (cl_device_id id : ids) {
      ClDevice d;
      d.platform = p;
      d.id = id;
      d.name = device_string(id, CL_DEVICE_NAME);
      d.version = device_string(id, CL_DEVICE_VERSION);
      d.platform_name = platform_string(p, CL_PLATFORM_NAME);
      d.gpu = (device_value<cl_device_type>(id, CL_DEVICE_TYPE) & CL_DEVICE_TYPE_GPU) != 0;
      const std::string ext = device_string(id, CL_DEVICE_EXTENSIONS);
      d.fp64 = ext.find("cl_khr_fp64") != std::string::npos ||
               device_value<cl_device_fp_config>(id, CL_DEVICE_DOUBLE_FP_CONFIG) != 0;
      d.fp32_correct_div_sqrt =
          (device_value<cl_device_fp_config>(id, CL_DEVICE_SINGLE_FP_CONFIG) & CL_FP_CORRECTLY_ROUNDED_DIVIDE_SQRT) != 0;
      d.max_alloc = device_value<cl_ulong>(id, CL_DEVICE_MAX_MEM_ALLOC_SIZE);
      d.global_mem = device_value<cl_ulong>(id, CL_DEVICE_GLOBAL_MEM_SIZE);
      d.max_wg = std::max<std::size_t>(1, device_value<std::size_t>(id, CL_DEVICE_MAX_WORK_GROUP_SIZE));
      out.push_back(d);
    }
  }
  if (out.empty() && error) *error = "no OpenCL device found on " + std::to_string(np) + " platform(s)";
  return out;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// DRAPE_OPENCL_DEVICE (substring of "platform: device", case-insensitive) if set;
// else a GPU (one with fp64 first when float64 is asked for), else the first device.
ClDevice choose_device(Precision precision) {
  std::string why;
  std::vector<ClDevice> all = list_devices(&why);
  if (all.empty()) throw Error(ExitCode::Failure, "opencl: " + why);
  const char* env = std::getenv("DRAPE_OPENCL_DEVICE");
  if (env && *env) {
    const std::string want = lower(env);
    for (const ClDevice& d : all)
      if (lower(d.label()).find(want) != std::string::npos) return d;
    std::string names;
    for (const ClDevice& d : all) names += "\n  " + d.label();
    throw Error(ExitCode::Failure, std::string("opencl: DRAPE_OPENCL_DEVICE=\"") + env +
                                       "\" matches no device; devices found:" + names);
  }
  const bool need64 = precision == Precision::Float64;
  auto rank = [&](const ClDevice& d) { return (d.gpu ? 2 : 0) + ((!need64 || d.fp64) ? 1 : 0); };
  std::stable_sort(all.begin(), all.end(), [&](const ClDevice& a, const ClDevice& b) { return rank(a) > rank(b); });
  return all.front();
}

class OpenClVector final : public DeviceVector {
 public:
  OpenClVector(cl_mem m, std::int64_t n) : mem(m), count(n) {}
  ~OpenClVector() override {
    if (mem) clReleaseMemObject(mem);
  }
  OpenClVector(const OpenClVector&) = delete;
  OpenClVector& operator=(const OpenClVector&) = delete;
  std::int64_t size() const override { return count; }
  cl_mem mem = nullptr;  // null when count == 0
  std::int64_t count = 0;
};

const OpenClVector& cl_vec(const DeviceVector& v) { return static_cast<const OpenClVector&>(v); }
// Writable access: the contents may change, so the vector takes a new stamp (the kept
// implicit Euler blocks are rebuilt for it).
OpenClVector& cl_vec(DeviceVector& v) {
  v.renew_stamp();
  return static_cast<OpenClVector&>(v);
}

// Kernel arguments that the launch helper converts to the device precision.
struct RealArg {
  double v;
};
struct AccArg {
  double v;
};
struct Real4Arg {
  double x, y, z, w;
};
struct UIntArg {
  std::uint32_t v;
};

enum Kernel {
  kCombine,
  kDotPartial,
  kScaledErrorPartial,
  kUnstablePartial,
  kDerivative,
  kCollide,
  kSpawn,
  kKill,
  kImplicitMatvec,
  kImplicitRhs,
  kImplicitUpdate,
  kKickDrift,
  kKillIds,
  kGridKeys,
  kGridCells,
  kReorderGather,
  kReorderScatter,
  kContactCount,
  kCountSumPartial,
  kContactPairs,
  kImpulseSweep,
  kImpulseCounts,
  kRsHistogram,
  kRsScan,
  kRsScatter,
  kSelfKeys,
  kSelfCounts,
  kSelfSweep,
  kCrossCounts,
  kCrossPairs,
  kCrossDemAdd,
  kCrossImpulse,
  kSymplecticEuler,
  kImplicitDiagonal,
  kImplicitPreconditionKept,
  kMatvecDotPartial,
  kCgAdvancePartial,
  kMotionPartial,
  kCgLoopMatvecDot,
  kCgLoopCurvature,
  kCgLoopAdvance,
  kCgLoopResidual,
  kCgLoopDirection,
  kKernelCount
};
const char* const kKernelNames[kKernelCount] = {
    "dr_combine", "dr_dot_partial", "dr_scaled_error_partial", "dr_unstable_partial",
    "dr_derivative", "dr_collide", "dr_spawn", "dr_kill",
    "dr_implicit_matvec", "dr_implicit_rhs", "dr_implicit_update", "dr_kick_drift",
    "dr_kill_ids", "dr_grid_keys", "dr_grid_cells", "dr_reorder_gather", "dr_reorder_scatter",
    "dr_contact_count", "dr_count_sum_partial", "dr_contact_pairs", "dr_impulse_sweep", "dr_impulse_counts",
    "dr_rs_histogram", "dr_rs_scan", "dr_rs_scatter", "dr_self_keys", "dr_self_counts", "dr_self_sweep",
    "dr_cross_counts", "dr_cross_pairs", "dr_cross_dem_add", "dr_cross_impulse",
    "dr_symplectic_euler", "dr_implicit_diagonal", "dr_implicit_precondition_apply", "dr_matvec_dot_partial",
    "dr_cg_advance_partial", "dr_motion_partial", "dr_cg_loop_matvec_dot", "dr_cg_loop_curvature",
    "dr_cg_loop_advance", "dr_cg_loop_residual", "dr_cg_loop_direction"};

// The radix sort's launch shape (kernels/opencl/radix_sort.cl).
constexpr int kRsWg = 128;                  // DR_RS_WG
constexpr int kRsBlock = kRsWg * 8;         // DR_RS_BLOCK: entries per group
constexpr int kRsBits = 4, kRsBuckets = 16;  // digit width

class OpenClBackend final : public Backend {
 public:
  explicit OpenClBackend(Precision precision) : precision_(precision), dev_(choose_device(precision)) {
    dbl_ = precision == Precision::Float64;
    if (dbl_ && !dev_.fp64)
      throw Error(ExitCode::Failure, "opencl: device \"" + dev_.label() +
                                         "\" has no float64 support (cl_khr_fp64): use precision float32 or "
                                         "another device (DRAPE_OPENCL_DEVICE)");
    acc_dbl_ = dev_.fp64;
    real_size_ = dbl_ ? sizeof(double) : sizeof(float);
    try {
      cl_int e = CL_SUCCESS;
      ctx_ = clCreateContext(nullptr, 1, &dev_.id, nullptr, nullptr, &e);
      check(e, "clCreateContext");
      queue_ = clCreateCommandQueue(ctx_, dev_.id, 0, &e);  // in order: launches need no events
      check(e, "clCreateCommandQueue");
      build();
    } catch (...) {
      release();  // no destructor runs for a half-built object
      throw;
    }
  }

  ~OpenClBackend() override { release(); }
  OpenClBackend(const OpenClBackend&) = delete;
  OpenClBackend& operator=(const OpenClBackend&) = delete;

  std::string name() const override { return "opencl"; }
  std::string device() const override { return dev_.label() + ", " + dev_.version; }
  Precision precision() const override { return precision_; }
  bool supports(const std::string& feature) const override {
    return feature == kFeatureBoxes || feature == kFeatureTriangleAero || feature == kFeatureClothSelfCollision ||
           Backend::supports(feature);
  }

  void initialize(const SystemDesc& desc) override {
    const devpack::PackedSystem p = devpack::pack_system(desc);
    const devpack::PackedContacts c = devpack::pack_contacts(desc);
    release_static_buffers();  // a second initialize replaces the first
    n_ = p.capacity;
    c_ = c;
    gravity_ = desc.gravity;
    drag_ = desc.drag;
    n_planes_ = p.n_planes;
    n_spheres_ = p.n_spheres;
    n_emitters_ = desc.emitters.size();
    offsets_ = make_buffer(p.link_offsets.data(), p.link_offsets.size() * sizeof(std::int64_t), "spring offsets");
    other_ = make_buffer(p.link_other.data(), p.link_other.size() * sizeof(std::int32_t), "spring links");
    params_ = make_reals(p.link_param, "spring parameters");
    planes_ = make_reals(p.planes, "planes");
    spheres_ = make_reals(p.spheres, "spheres");
    emitters_ = make_reals(p.emitters, "emitters");
    seeds_ = make_buffer(p.seeds.data(), p.seeds.size() * sizeof(std::uint64_t), "emitter seeds");
    radius_ = make_reals(p.radius, "radii");
    // Two sums per group at most (implicit_cg_advance).
    partial_ = make_buffer(nullptr, 2 * devpack::kReduceMaxGroups * sizeof(cl_long), "reduction partials");
    diagonal_stamp_ = 0;
    n_boxes_ = p.n_boxes;
    boxes_ = make_reals(p.boxes, "boxes");
    ids_ = make_buffer(p.slot_id.data(), p.slot_id.size() * sizeof(std::int64_t), "particle ids");
    has_tris_ = p.has_triangles;
    tri_v_ = make_buffer(p.tri_v.data(), p.tri_v.size() * sizeof(std::int32_t), "triangles");
    tri_param_ = make_reals(p.tri_param, "triangle parameters");
    tri_offsets_ = make_buffer(p.tri_offsets.data(), p.tri_offsets.size() * sizeof(std::int64_t), "triangle offsets");
    vertex_tris_ = make_buffer(p.vertex_tris.data(), p.vertex_tris.size() * sizeof(std::int32_t), "vertex triangles");
    dummy_ = make_buffer(nullptr, 64, "placeholder");
    // Broad phase and contacts: every buffer is allocated here, once (no allocation per step).
    built_ = false;
    keys_done_ = false;
    cur_ = 0;
    if (c_.enabled) {
      const auto m1 = static_cast<std::size_t>(std::max<std::int64_t>(1, c_.m));
      inv_cell_ = dbl_ ? 1.0 / c_.cell_size : static_cast<double>(1.0f / static_cast<float>(c_.cell_size));
      counts_ = make_buffer(nullptr, m1 * sizeof(cl_int), "contact counts");
      approach_ = make_buffer(nullptr, m1 * sizeof(cl_int), "approaching contact counts");
      old_state_ = make_buffer(nullptr, bytes_of(std::max<std::int64_t>(1, 2 * n_)), "contact sweep state");
      if (c_.cm > 0) {
        ccount_ = make_buffer(nullptr, static_cast<std::size_t>(c_.cm) * sizeof(cl_int), "cloth contact counts");
        capproach_ = make_buffer(nullptr, static_cast<std::size_t>(c_.cm) * sizeof(cl_int), "cloth approaching counts");
      }
      if (c_.mode != kBrute) {
        for (int q = 0; q < 2; ++q) {
          keys_[q] = make_buffer(nullptr, m1 * sizeof(cl_uint), "cell keys");
          index_[q] = make_buffer(nullptr, m1 * sizeof(cl_int), "cell key indices");
        }
        cells_ = make_buffer(nullptr, m1 * 4 * sizeof(cl_int), "cell coordinates");
        tmp_cells_ = make_buffer(nullptr, m1 * 4 * sizeof(cl_int), "cell coordinates (reorder)");
        const auto kc = static_cast<std::size_t>(c_.key_count);
        start_ = make_buffer(nullptr, kc * sizeof(cl_int), "cell starts");
        end_ = make_buffer(nullptr, kc * sizeof(cl_int), "cell ends");
        tmp_state_ = make_buffer(nullptr, bytes_of(2 * static_cast<std::int64_t>(m1)), "reorder state");
        tmp_radius_ = make_buffer(nullptr, m1 * real_size_, "reorder radii");
        tmp_ids_ = make_buffer(nullptr, m1 * sizeof(cl_long), "reorder ids");
        if (c_.cm > 0) {  // the cloth vertices' grid (dr_cloth_contacts.h)
          const auto cm = static_cast<std::size_t>(c_.cm);
          for (int q = 0; q < 2; ++q) {
            ckeys_[q] = make_buffer(nullptr, cm * sizeof(cl_uint), "cloth cell keys");
            cindex_[q] = make_buffer(nullptr, cm * sizeof(cl_int), "cloth cell key indices");
          }
          ccells_ = make_buffer(nullptr, cm * 4 * sizeof(cl_int), "cloth cell coordinates");
          cstart_ = make_buffer(nullptr, kc * sizeof(cl_int), "cloth cell starts");
          cend_ = make_buffer(nullptr, kc * sizeof(cl_int), "cloth cell ends");
        }
        // One histogram for both sorts (the particles' and the cloth vertices').
        hist_ = make_buffer(nullptr, radix_hist_bytes(std::max(m1, static_cast<std::size_t>(c_.cm))),
                            "radix sort histogram");
      }
    }
    init_self_collision(desc);
  }

  void synchronize() override { check(clFinish(queue_), "clFinish"); }

  // ---- storage --------------------------------------------------------------------
  std::unique_ptr<DeviceVector> allocate(std::int64_t size) override {
    return std::make_unique<OpenClVector>(alloc_zeroed(size), size);
  }

  void upload(DeviceVector& dst, const std::vector<Real4>& src) override {
    OpenClVector& d = cl_vec(dst);
    ensure_size(d, static_cast<std::int64_t>(src.size()));
    if (src.empty()) return;
    const std::vector<unsigned char> bytes = devpack::to_device_reals(src, dbl_);
    check(clEnqueueWriteBuffer(queue_, d.mem, CL_TRUE, 0, bytes.size(), bytes.data(), 0, nullptr, nullptr),
          "clEnqueueWriteBuffer (upload)");
  }

  void download(const DeviceVector& src, std::vector<Real4>& dst) override {
    const OpenClVector& s = cl_vec(src);
    std::vector<unsigned char> bytes(static_cast<std::size_t>(s.count) * 4 * real_size_);
    if (s.count > 0)
      check(clEnqueueReadBuffer(queue_, s.mem, CL_TRUE, 0, bytes.size(), bytes.data(), 0, nullptr, nullptr),
            "clEnqueueReadBuffer (download)");
    devpack::from_device_reals(bytes, dbl_, dst);
  }

  void copy(DeviceVector& dst, const DeviceVector& src) override {
    const OpenClVector& s = cl_vec(src);
    OpenClVector& d = cl_vec(dst);
    if (&s == &d) return;
    ensure_size(d, s.count);
    if (s.count == 0) return;
    check(clEnqueueCopyBuffer(queue_, s.mem, d.mem, 0, 0, bytes_of(s.count), 0, nullptr, nullptr),
          "clEnqueueCopyBuffer");
  }

  // ---- vector operations ------------------------------------------------------------
  void combine(DeviceVector& out, const DeviceVector& base, const std::vector<double>& coef,
               const std::vector<const DeviceVector*>& terms) override {
    devpack::require_combine("opencl", base, coef, terms);
    const OpenClVector& b = cl_vec(base);
    OpenClVector& o = cl_vec(out);
    // `out` aliasing `base` or a term is fine element-wise, but a resize must not drop them.
    if (o.count != b.count) ensure_size(o, b.count);
    if (b.count == 0) return;
    cl_mem t[devpack::kMaxCombineTerms];
    double c[devpack::kMaxCombineTerms];
    for (int k = 0; k < devpack::kMaxCombineTerms; ++k) {
      const bool used = k < static_cast<int>(terms.size());
      t[k] = used ? cl_vec(*terms[k]).mem : b.mem;
      c[k] = used ? coef[k] : 0.0;
    }
    launch(kCombine, b.count, b.count, o.mem, b.mem, static_cast<cl_int>(terms.size()), t[0], t[1], t[2], t[3], t[4],
           t[5], t[6], t[7], RealArg{c[0]}, RealArg{c[1]}, RealArg{c[2]}, RealArg{c[3]}, RealArg{c[4]},
           RealArg{c[5]}, RealArg{c[6]}, RealArg{c[7]});
  }

  double dot(const DeviceVector& a, const DeviceVector& b) override {
    const OpenClVector& x = cl_vec(a);
    const OpenClVector& y = cl_vec(b);
    const std::int64_t count = std::min(x.count, y.count);
    if (count == 0) return 0.0;
    const std::int64_t groups = devpack::reduce_groups(count, reduce_wg_);
    launch_groups(kDotPartial, groups, count, x.mem, y.mem, partial_);
    double total = 0.0;
    for (double p : read_partials_acc(groups)) total += p;  // fixed order
    return total;
  }

  double scaled_max_error(const DeviceVector& err, const DeviceVector& y0, const DeviceVector& y1) override {
    const OpenClVector& e = cl_vec(err);
    const std::int64_t count = e.count;
    if (y0.size() < count || y1.size() < count)
      throw Error(ExitCode::Failure, "opencl: scaled_max_error: vectors of different sizes");
    if (count == 0) return 0.0;
    const std::int64_t groups = devpack::reduce_groups(count, reduce_wg_);
    launch_groups(kScaledErrorPartial, groups, count, e.mem, cl_vec(y0).mem, cl_vec(y1).mem, partial_);
    double m = 0.0;
    for (double p : read_partials_acc(groups)) m = std::max(m, p);
    return m;
  }

  std::array<double, 2> max_motion(const DeviceVector& state, const DeviceVector& reference) override {
    const OpenClVector& s = state_of(state);
    const OpenClVector& r = state_of(reference);
    if (n_ == 0) return {0.0, 0.0};
    const std::int64_t groups = devpack::reduce_groups(n_, reduce_wg_);
    launch_groups(kMotionPartial, groups, n_, s.mem, r.mem, partial_);
    return devpack::fold_two_maxima_sqrt(read_partials_acc(2 * groups), groups);
  }

  void kick_drift(DeviceVector& state, const DeviceVector& deriv, double h_kick, double h_drift) override {
    OpenClVector& s = state_of(state);
    const OpenClVector& d = state_of(deriv);
    if (n_ == 0) return;
    launch(kKickDrift, n_, n_, s.mem, d.mem, RealArg{h_kick}, RealArg{h_drift});
  }

  // ---- physics ------------------------------------------------------------------------
  void derivative(const DeviceVector& state, DeviceVector& deriv) override {
    const OpenClVector& s = state_of(state);
    OpenClVector& d = cl_vec(deriv);
    ensure_size(d, s.count);
    if (n_ == 0) return;
    const ForceArgs f = force_args("derivative (dem contacts)");
    launch(kDerivative, n_, n_, s.mem, d.mem, gravity_arg(), RealArg{drag_}, offsets_, other_, params_, f);
    if (f.dem) cross_dem_add(s.mem, d.mem, n_, 1, 0.0);
  }

  // In place, or with cloth-particle forces (a second pass over the derivative), the
  // single pass cannot run: the base class composes the step from derivative + update.
  bool single_pass_step(const DeviceVector& u0, const DeviceVector& u1) const {
    return &u0 != &u1 && !(c_.enabled && c_.dem && c_.cm > 0);
  }
  void symplectic_euler_step(const DeviceVector& u0, DeviceVector& u1, DeviceVector& work, double h) override {
    if (!single_pass_step(u0, u1)) return Backend::symplectic_euler_step(u0, u1, work, h);
    launch_symplectic_euler(u0, u1, h, false);
  }
  void symplectic_euler_collide_step(const DeviceVector& u0, DeviceVector& u1, DeviceVector& work,
                                     double h) override {
    if (!single_pass_step(u0, u1)) return Backend::symplectic_euler_collide_step(u0, u1, work, h);
    launch_symplectic_euler(u0, u1, h, true);
  }
  void launch_symplectic_euler(const DeviceVector& u0, DeviceVector& u1, double h, bool with_colliders) {
    const OpenClVector& s = state_of(u0);
    OpenClVector& o = cl_vec(u1);
    ensure_size(o, s.count);
    if (n_ == 0) return;
    const ForceArgs f = force_args("symplectic_euler_step (dem contacts)");
    const auto count = [with_colliders](std::int64_t k) { return static_cast<cl_int>(with_colliders ? k : 0); };
    launch(kSymplecticEuler, n_, n_, s.mem, o.mem, RealArg{h}, gravity_arg(), RealArg{drag_}, offsets_, other_,
           params_, f, planes_, count(n_planes_), spheres_, count(n_spheres_), boxes_, count(n_boxes_));
  }

  void collide(const DeviceVector& before, DeviceVector& after, double dt) override {
    if ((n_planes_ == 0 && n_spheres_ == 0 && n_boxes_ == 0) || n_ == 0) return;
    launch(kCollide, n_, n_, state_of(before).mem, state_of(after).mem, radius_, RealArg{dt}, planes_,
           static_cast<cl_int>(n_planes_), spheres_, static_cast<cl_int>(n_spheres_), boxes_,
           static_cast<cl_int>(n_boxes_));
  }

  void spawn(DeviceVector& state, const std::vector<SpawnRecord>& records) override {
    OpenClVector& s = state_of(state);
    const std::vector<std::uint64_t> rec = devpack::pack_spawn(records, n_, n_emitters_);
    if (rec.empty()) return;
    const std::int64_t count = static_cast<std::int64_t>(rec.size() / 3);
    cl_mem buf = make_buffer(rec.data(), rec.size() * sizeof(std::uint64_t), "spawn records");
    // Released right away: OpenCL keeps it alive until the enqueued kernel is done.
    struct Release {
      cl_mem m;
      ~Release() { clReleaseMemObject(m); }
    } release{buf};
    launch(kSpawn, count, count, buf, n_, s.mem, radius_, ids_, emitters_, seeds_);
  }

  void kill(DeviceVector& state, const std::vector<std::int32_t>& slots) override {
    OpenClVector& s = state_of(state);
    if (slots.empty()) return;
    devpack::require_kill("opencl", slots, n_);
    const std::int64_t count = static_cast<std::int64_t>(slots.size());
    cl_mem buf = make_buffer(slots.data(), slots.size() * sizeof(std::int32_t), "kill list");
    struct Release {
      cl_mem m;
      ~Release() { clReleaseMemObject(m); }
    } release{buf};
    launch(kKill, count, count, buf, n_, s.mem, ids_);
  }

  InstabilityReport find_unstable(const DeviceVector& state, const Vec3& center, double limit) override {
    const std::int64_t groups = launch_unstable_partial(state, center, limit);
    if (groups == 0) return {};
    std::vector<cl_long> part(static_cast<std::size_t>(groups));
    check(clEnqueueReadBuffer(queue_, partial_, CL_TRUE, 0, part.size() * sizeof(cl_long), part.data(), 0, nullptr,
                              nullptr),
          "clEnqueueReadBuffer (find_unstable)");
    return devpack::decode_unstable(part.data(), groups);
  }
  // Deferred: a non-blocking read of the partials behind the kernel, waited for at take.
  bool defers_unstable_checks() const override { return true; }
  void queue_unstable_check(const DeviceVector& state, const Vec3& center, double limit) override {
    wait_for_check();
    check_part_.clear();
    check_part_.resize(static_cast<std::size_t>(launch_unstable_partial(state, center, limit)));
    if (check_part_.empty()) return;
    check(clEnqueueReadBuffer(queue_, partial_, CL_FALSE, 0, check_part_.size() * sizeof(cl_long), check_part_.data(),
                              0, nullptr, &check_done_),
          "clEnqueueReadBuffer (queued instability check)");
    check(clFlush(queue_), "clFlush (queued instability check)");
  }
  InstabilityReport take_unstable_check() override {
    if (check_part_.empty()) return {};
    wait_for_check();
    const InstabilityReport r =
        devpack::decode_unstable(check_part_.data(), static_cast<std::int64_t>(check_part_.size()));
    check_part_.clear();
    return r;
  }
  // The check's kernel into partial_; returns the number of groups (0: no slots, no kernel).
  std::int64_t launch_unstable_partial(const DeviceVector& state, const Vec3& center, double limit) {
    const OpenClVector& s = state_of(state);
    if (n_ == 0) return 0;
    const std::int64_t groups = devpack::reduce_groups(n_, reduce_wg_);
    launch_groups(kUnstablePartial, groups, n_, s.mem, AccArg{center[0]}, AccArg{center[1]}, AccArg{center[2]},
                  AccArg{limit}, partial_);
    return groups;
  }

  // ---- implicit Euler -------------------------------------------------------------------
  void implicit_matvec(const DeviceVector& state, double h, const DeviceVector& in, DeviceVector& out) override {
    const OpenClVector& s = state_of(state);
    const OpenClVector& p = velocity_sized(in);
    OpenClVector& o = cl_vec(out);
    ensure_size(o, p.count);
    if (n_ == 0) return;
    launch(kImplicitMatvec, n_, n_, s.mem, RealArg{h}, RealArg{drag_}, p.mem, o.mem, offsets_, other_, params_);
  }

  void implicit_rhs(const DeviceVector& state, double h, DeviceVector& rhs) override {
    const OpenClVector& s = state_of(state);
    OpenClVector& o = cl_vec(rhs);
    ensure_size(o, n_);
    if (n_ == 0) return;
    const ForceArgs f = force_args("implicit_rhs (dem contacts)");
    launch(kImplicitRhs, n_, n_, s.mem, RealArg{h}, gravity_arg(), RealArg{drag_}, o.mem, offsets_, other_, params_,
           f);
    if (f.dem) cross_dem_add(s.mem, o.mem, 0, 0, h);  // explicit, as the particle-particle contacts
  }

  void implicit_precondition(const DeviceVector& state, double h, const DeviceVector& in,
                             DeviceVector& out) override {
    const OpenClVector& s = state_of(state);
    const OpenClVector& p = velocity_sized(in);
    OpenClVector& o = cl_vec(out);
    ensure_size(o, p.count);
    if (n_ == 0) return;
    launch(kImplicitPreconditionKept, n_, n_, kept_diagonal(s, h), p.mem, o.mem);
  }

  double implicit_matvec_dot(const DeviceVector& state, double h, const DeviceVector& in, DeviceVector& out) override {
    const OpenClVector& s = state_of(state);
    const OpenClVector& p = velocity_sized(in);
    OpenClVector& o = cl_vec(out);
    ensure_size(o, p.count);
    if (n_ == 0) return 0.0;
    const std::int64_t groups = devpack::reduce_groups(n_, reduce_wg_);
    launch_groups(kMatvecDotPartial, groups, n_, s.mem, RealArg{h}, RealArg{drag_}, p.mem, o.mem, offsets_, other_,
                  params_, partial_);
    double total = 0.0;
    for (double q : read_partials_acc(groups)) total += q;  // fixed order, as dot()
    return total;
  }

  std::array<double, 2> implicit_cg_advance(const DeviceVector& state, double h, double alpha, DeviceVector& x,
                                            DeviceVector& r, DeviceVector& z, const DeviceVector& p,
                                            const DeviceVector& ap) override {
    const OpenClVector& s = state_of(state);
    OpenClVector &xv = cl_vec(x), &rv = cl_vec(r), &zv = cl_vec(z);
    const OpenClVector &pv = velocity_sized(p), &qv = velocity_sized(ap);
    velocity_sized(x);  // size checks
    velocity_sized(r);
    ensure_size(zv, n_);
    if (n_ == 0) return {0.0, 0.0};
    const cl_mem blocks = kept_diagonal(s, h);
    const std::int64_t groups = devpack::reduce_groups(n_, reduce_wg_);
    launch_groups(kCgAdvancePartial, groups, n_, blocks, RealArg{alpha}, RealArg{-alpha}, xv.mem, rv.mem, zv.mem,
                  pv.mem, qv.mem, partial_);
    return devpack::fold_two_sums(read_partials_acc(2 * groups), groups);
  }

  // The CG loop with its scalars on the device (dr_cg.h): five launches an iteration and
  // no host wait until cg_outcome. A device without fp64 reduces in float, where the host
  // sums in double: it keeps Backend's host loop, so every device gives the same bits.
  void cg_start(const CgLoop& loop) override {
    if (!acc_dbl_) return Backend::cg_start(loop);
    const std::array<double, devpack::kCgScalars> scalars = devpack::cg_scalars_of(loop);
    constexpr std::size_t kCgBytes = devpack::kCgScalars * sizeof(double);
    if (!cg_scalars_) cg_scalars_ = make_buffer(nullptr, kCgBytes, "CG scalars");
    check(clEnqueueWriteBuffer(queue_, cg_scalars_, CL_TRUE, 0, kCgBytes, scalars.data(), 0, nullptr, nullptr),
          "clEnqueueWriteBuffer (CG scalars)");
    cg_outcome_ = devpack::cg_outcome_of(scalars.data());
    cg_queued_ = false;
  }
  void cg_iterate(const DeviceVector& state, double h, DeviceVector& x, DeviceVector& r, DeviceVector& z,
                  DeviceVector& p, DeviceVector& ap, std::int64_t count) override {
    if (!acc_dbl_) return Backend::cg_iterate(state, h, x, r, z, p, ap, count);
    const OpenClVector& s = state_of(state);
    OpenClVector &xv = cl_vec(x), &rv = cl_vec(r), &zv = cl_vec(z), &pv = cl_vec(p), &qv = cl_vec(ap);
    for (const OpenClVector* v : {&xv, &rv, &pv}) velocity_sized(*v);  // size checks
    ensure_size(zv, n_);
    ensure_size(qv, n_);
    if (n_ == 0 || count <= 0 || cg_outcome_.stop != CgStop::Running) return;
    const cl_mem blocks = kept_diagonal(s, h);
    const std::int64_t groups = devpack::reduce_groups(n_, reduce_wg_);
    for (std::int64_t k = 0; k < count; ++k) {
      launch_groups(kCgLoopMatvecDot, groups, n_, s.mem, RealArg{h}, RealArg{drag_}, pv.mem, qv.mem, offsets_, other_,
                    params_, cg_scalars_, partial_);
      launch(kCgLoopCurvature, 1, cg_scalars_, partial_, groups);
      launch_groups(kCgLoopAdvance, groups, n_, blocks, cg_scalars_, xv.mem, rv.mem, zv.mem, pv.mem, qv.mem, partial_);
      launch(kCgLoopResidual, 1, cg_scalars_, partial_, groups);
      launch(kCgLoopDirection, n_, n_, cg_scalars_, zv.mem, pv.mem);
    }
    cg_queued_ = true;
  }
  CgOutcome cg_outcome() override {
    if (!acc_dbl_) return Backend::cg_outcome();
    if (cg_queued_) {
      double scalars[devpack::kCgScalars];
      check(clEnqueueReadBuffer(queue_, cg_scalars_, CL_TRUE, 0, sizeof scalars, scalars, 0, nullptr, nullptr),
            "clEnqueueReadBuffer (CG scalars)");
      cg_outcome_ = devpack::cg_outcome_of(scalars);
      cg_queued_ = false;
    }
    return cg_outcome_;
  }

  // The preconditioner's diagonal blocks of (state, h) (dr_implicit_diagonal_slot), built
  // when a solve first asks and kept while the state's stamp and h are unchanged: every
  // CG iteration's preconditioning then reads 3 entries a slot instead of every spring.
  cl_mem kept_diagonal(const OpenClVector& s, double h) {
    if (diagonal_ && diagonal_stamp_ == s.stamp() && diagonal_h_ == h) return diagonal_;
    if (!diagonal_) diagonal_ = alloc_zeroed(3 * n_);
    launch(kImplicitDiagonal, n_, n_, s.mem, RealArg{h}, RealArg{drag_}, offsets_, other_, params_, diagonal_);
    diagonal_stamp_ = s.stamp();
    diagonal_h_ = h;
    return diagonal_;
  }

  void implicit_update(DeviceVector& state, const DeviceVector& dv, double h) override {
    OpenClVector& s = state_of(state);
    const OpenClVector& d = velocity_sized(dv);
    if (n_ == 0) return;
    launch(kImplicitUpdate, n_, n_, s.mem, d.mem, RealArg{h});
  }

  // ---- particle ids ------------------------------------------------------------------
  void download_ids(std::vector<std::int64_t>& ids) override {
    ids.assign(static_cast<std::size_t>(n_), -1);
    if (n_ > 0)
      check(clEnqueueReadBuffer(queue_, ids_, CL_TRUE, 0, ids.size() * sizeof(std::int64_t), ids.data(), 0, nullptr,
                                nullptr),
            "clEnqueueReadBuffer (ids)");
  }

  void kill_ids(DeviceVector& state, const std::vector<std::int64_t>& sorted_ids) override {
    OpenClVector& s = state_of(state);
    if (sorted_ids.empty() || n_ == 0) return;
    cl_mem buf = make_buffer(sorted_ids.data(), sorted_ids.size() * sizeof(std::int64_t), "kill ids");
    struct Release {
      cl_mem m;
      ~Release() { clReleaseMemObject(m); }
    } release{buf};
    launch(kKillIds, n_, n_, s.mem, ids_, buf, static_cast<std::int64_t>(sorted_ids.size()));
  }

  // ---- broad phase -------------------------------------------------------------------
  void grid_keys(const DeviceVector& state) override {
    require_contacts("grid_keys");
    const OpenClVector& s = state_of(state);
    if (c_.mode == kBrute) return;
    cur_ = 0;
    keys_done_ = true;
    if (c_.m == 0) return;
    launch(kGridKeys, c_.m, n_, s.mem, grid_args(),
           Real4Arg{c_.origin[0], c_.origin[1], c_.origin[2], 0.0}, RealArg{inv_cell_}, sentinel(), keys_[cur_],
           index_[cur_], cells_);
    ccur_ = 0;
    if (c_.cm > 0)  // the cloth grid: the same kernel over the cloth range
      launch(kGridKeys, c_.cm, n_, s.mem, grid_args(c_.cb, c_.cm),
             Real4Arg{c_.origin[0], c_.origin[1], c_.origin[2], 0.0}, RealArg{inv_cell_}, sentinel(), ckeys_[0],
             cindex_[0], ccells_);
  }

  void grid_sort() override {
    require_contacts("grid_sort");
    if (c_.mode == kBrute || c_.m == 0 || !keys_done_) return;
    radix_sort(keys_, index_, cur_, c_.m, c_.end_bit, hist_);
    if (c_.cm > 0) radix_sort(ckeys_, cindex_, ccur_, c_.cm, c_.end_bit, hist_);  // the cloth grid
  }

  // Zeroes the start/end of `key_count` keys, then fills those of the m sorted keys.
  void cell_ranges(cl_mem keys, std::int64_t m, std::int64_t key_count, cl_mem start, cl_mem end) {
    const cl_int zero = 0;
    const std::size_t bytes = static_cast<std::size_t>(key_count) * sizeof(cl_int);
    check(clEnqueueFillBuffer(queue_, start, &zero, sizeof(zero), 0, bytes, 0, nullptr, nullptr),
          "clEnqueueFillBuffer (cell starts)");
    check(clEnqueueFillBuffer(queue_, end, &zero, sizeof(zero), 0, bytes, 0, nullptr, nullptr),
          "clEnqueueFillBuffer (cell ends)");
    if (m > 0) launch(kGridCells, m, m, keys, UIntArg{static_cast<std::uint32_t>(key_count)}, start, end);
  }

  void grid_cells() override {
    require_contacts("grid_cells");
    if (c_.mode == kBrute) return;
    cell_ranges(keys_[cur_], keys_done_ ? c_.m : 0, c_.key_count, start_, end_);
    if (c_.cm > 0) cell_ranges(ckeys_[ccur_], keys_done_ ? c_.cm : 0, c_.key_count, cstart_, cend_);
    built_ = true;
  }

  void grid_reorder(DeviceVector& state) override {
    require_contacts("grid_reorder");
    OpenClVector& s = state_of(state);
    if (c_.mode == kBrute || c_.m == 0 || !keys_done_) return;
    launch(kReorderGather, c_.m, n_, s.mem, grid_args(), index_[cur_], radius_, ids_, cells_, tmp_state_, tmp_radius_,
           tmp_ids_, tmp_cells_);
    launch(kReorderScatter, c_.m, n_, s.mem, grid_args(), radius_, ids_, cells_, tmp_state_, tmp_radius_, tmp_ids_,
           tmp_cells_);
  }

  // ---- sphere-sphere contacts ----------------------------------------------------------
  std::int64_t count_contacts(const DeviceVector& state, std::vector<std::array<std::int64_t, 2>>* id_pairs) override {
    require_grid("count_contacts");
    const OpenClVector& s = state_of(state);
    if (id_pairs) id_pairs->clear();
    if (c_.m == 0) return 0;
    launch(kContactCount, c_.m, n_, s.mem, radius_, grid_buf(cells_), grid_buf(start_), grid_buf(end_), grid_args(),
           static_cast<cl_int>(0), counts_);
    const std::int64_t groups = devpack::reduce_groups(c_.m, reduce_wg_);
    launch_groups(kCountSumPartial, groups, c_.m, counts_, partial_);
    std::vector<cl_long> part(static_cast<std::size_t>(groups));
    check(clEnqueueReadBuffer(queue_, partial_, CL_TRUE, 0, part.size() * sizeof(cl_long), part.data(), 0, nullptr,
                              nullptr),
          "clEnqueueReadBuffer (contact count)");
    std::int64_t total = 0;
    for (cl_long v : part) total += v;
    std::vector<cl_int> pairs;
    if (id_pairs && total > 0)
      read_pairs(counts_, c_.m, total, pairs, [&](cl_mem off, cl_mem out) {
        launch(kContactPairs, c_.m, n_, s.mem, radius_, grid_buf(cells_), grid_buf(start_), grid_buf(end_),
               grid_args(), off, out);
      });
    if (c_.cm > 0) {  // cloth-particle pairs, each once from its cloth vertex
      launch(kCrossCounts, c_.cm, n_, s.mem, radius_, grid_args(), cross_args(0), static_cast<cl_int>(0), ccount_,
             capproach_);
      const std::int64_t cgroups = devpack::reduce_groups(c_.cm, reduce_wg_);
      launch_groups(kCountSumPartial, cgroups, c_.cm, ccount_, partial_);
      std::vector<cl_long> cpart(static_cast<std::size_t>(cgroups));
      check(clEnqueueReadBuffer(queue_, partial_, CL_TRUE, 0, cpart.size() * sizeof(cl_long), cpart.data(), 0,
                                nullptr, nullptr),
            "clEnqueueReadBuffer (cloth contact count)");
      std::int64_t cross = 0;
      for (cl_long v : cpart) cross += v;
      total += cross;
      if (id_pairs && cross > 0)
        read_pairs(ccount_, c_.cm, cross, pairs, [&](cl_mem off, cl_mem out) {
          launch(kCrossPairs, c_.cm, n_, s.mem, radius_, grid_args(), cross_args(0), off, out);
        });
    }
    if (id_pairs && !pairs.empty()) {
      std::vector<std::int64_t> ids;
      download_ids(ids);
      slot_pairs_to_sorted_id_pairs(pairs, ids, *id_pairs);
    }
    return total;
  }

  void resolve_contacts(DeviceVector& state) override {
    require_grid("resolve_contacts");
    OpenClVector& s = state_of(state);
    if (c_.m == 0) return;
    const Real4Arg param{c_.param[0], c_.param[1], 0.0, 0.0};
    for (int it = 0; it < c_.iterations; ++it) {
      // Jacobi: the sweep reads the state as it was at its start.
      check(clEnqueueCopyBuffer(queue_, s.mem, old_state_, 0, 0, bytes_of(2 * n_), 0, nullptr, nullptr),
            "clEnqueueCopyBuffer (contact sweep)");
      launch(kImpulseCounts, c_.m, n_, old_state_, radius_, grid_buf(cells_), grid_buf(start_), grid_buf(end_),
             grid_args(), counts_, approach_);
      if (c_.cm > 0) {  // the counts of both sides include the cloth-particle contacts
        launch(kCrossCounts, c_.cm, n_, old_state_, radius_, grid_args(), cross_args(0), static_cast<cl_int>(0),
               ccount_, capproach_);
        launch(kCrossCounts, c_.m, n_, old_state_, radius_, grid_args(), cross_args(1), static_cast<cl_int>(1),
               counts_, approach_);
      }
      launch(kImpulseSweep, c_.m, n_, old_state_, s.mem, radius_, grid_buf(cells_), grid_buf(start_), grid_buf(end_),
             counts_, approach_, grid_args(), param);
      if (c_.cm > 0) {
        launch(kCrossImpulse, c_.cm, n_, old_state_, s.mem, radius_, grid_args(), cross_args(0), ccount_, capproach_,
               counts_, approach_, param);
        launch(kCrossImpulse, c_.m, n_, old_state_, s.mem, radius_, grid_args(), cross_args(1), counts_, approach_,
               ccount_, capproach_, param);
      }
    }
  }

  // ---- cloth self-collision ------------------------------------------------------------
  // Per sweep, all on the device: compact start state + keys, the radix sort, cell
  // ranges, counts, corrections (kernels/opencl/self_collision.cl).
  void resolve_self_collisions(DeviceVector& state) override {
    OpenClVector& s = state_of(state);
    if (sc_.m == 0) return;
    const UIntArg mask{sc_.mask};
    for (int it = 0; it < sc_.iterations; ++it) {
      int cur = 0;
      launch(kSelfKeys, sc_.m, n_, s.mem, sc_.m, mask, sc_slots_, RealArg{sc_inv_cell_}, sc_old_, sc_keys_[cur],
             sc_index_[cur], sc_cells_);
      radix_sort(sc_keys_, sc_index_, cur, sc_.m, sc_.end_bit, sc_hist_);
      cell_ranges(sc_keys_[cur], sc_.m, static_cast<std::int64_t>(sc_.mask) + 1, sc_start_, sc_end_);
      const cl_mem order = sc_index_[cur];
      launch(kSelfCounts, sc_.m, sc_.m, mask, sc_old_, sc_slots_, sc_radius_, sc_excl_offsets_, sc_excl_, sc_cells_,
             sc_start_, sc_end_, order, sc_counts_, sc_approach_);
      launch(kSelfSweep, sc_.m, sc_.m, mask, sc_old_, sc_slots_, sc_radius_, sc_excl_offsets_, sc_excl_, sc_cells_,
             sc_start_, sc_end_, order, sc_counts_, sc_approach_, n_, s.mem);
    }
  }

 private:
  static constexpr int kBrute = 2;  // PackedContacts::mode of BroadPhase::BruteForce

  // Self-collision buffers, allocated once (sizes from the vertex count m).
  void init_self_collision(const SystemDesc& desc) {
    sc_ = devpack::pack_self_collision(desc);
    if (sc_.m == 0) return;
    const auto m = static_cast<std::size_t>(sc_.m);
    sc_inv_cell_ = devpack::inverse_cell(sc_.cell_size, dbl_);
    sc_slots_ = make_buffer(sc_.slots.data(), sc_.slots.size() * sizeof(std::int32_t), "self-collision slots");
    sc_radius_ = make_reals(sc_.radius, "self-collision radii");
    sc_excl_offsets_ = make_buffer(sc_.exclusion_offsets.data(), sc_.exclusion_offsets.size() * sizeof(std::int64_t),
                                   "self-collision exclusion offsets");
    sc_excl_ = make_buffer(sc_.exclusions.data(), sc_.exclusions.size() * sizeof(std::int32_t),
                           "self-collision exclusions");
    sc_old_ = make_buffer(nullptr, bytes_of(2 * sc_.m), "self-collision sweep state");
    for (int q = 0; q < 2; ++q) {
      sc_keys_[q] = make_buffer(nullptr, m * sizeof(cl_uint), "self-collision cell keys");
      sc_index_[q] = make_buffer(nullptr, m * sizeof(cl_int), "self-collision key indices");
    }
    sc_cells_ = make_buffer(nullptr, m * 4 * sizeof(cl_int), "self-collision cell coordinates");
    const std::size_t table = static_cast<std::size_t>(sc_.mask) + 1;
    sc_start_ = make_buffer(nullptr, table * sizeof(cl_int), "self-collision cell starts");
    sc_end_ = make_buffer(nullptr, table * sizeof(cl_int), "self-collision cell ends");
    sc_counts_ = make_buffer(nullptr, m * sizeof(cl_int), "self-collision contact counts");
    sc_approach_ = make_buffer(nullptr, m * sizeof(cl_int), "self-collision approaching counts");
    sc_hist_ = make_buffer(nullptr, radix_hist_bytes(m), "self-collision radix sort histogram");
  }

  // The radix sort (radix_sort.cl) of m (key, index) pairs over bits [0, end_bit), between
  // the ping-pong buffers keys[cur] / index[cur] (input) and keys[1 - cur]; cur names the
  // sorted output on return (decided here, no device read).
  static std::size_t radix_hist_bytes(std::size_t m) {
    return (m + kRsBlock - 1) / kRsBlock * kRsBuckets * sizeof(cl_uint);
  }
  void radix_sort(cl_mem keys[2], cl_mem index[2], int& cur, std::int64_t m, int end_bit, cl_mem hist) {
    if (m == 0) return;
    const std::int64_t groups = (m + kRsBlock - 1) / kRsBlock;
    for (int shift = 0; shift < end_bit; shift += kRsBits) {
      const int nxt = 1 - cur;
      enqueue(kRsHistogram, static_cast<std::size_t>(groups) * kRsWg, kRsWg, m, static_cast<cl_int>(shift), keys[cur],
              hist, groups);
      enqueue(kRsScan, kRsWg, kRsWg, hist, groups * kRsBuckets);
      enqueue(kRsScatter, static_cast<std::size_t>(groups) * kRsWg, kRsWg, m, static_cast<cl_int>(shift), keys[cur],
              index[cur], keys[nxt], index[nxt], hist, groups);
      cur = nxt;
    }
  }

  // The grid and force arguments of the kernels (DR_GRID_ARGS / DR_FORCE_ARGS in kernels.cl).
  struct GridArgs {
    cl_int mode;
    std::int64_t dx, dy, dz;
    UIntArg mask;
    std::int64_t b, m;
  };
  struct ForceArgs {
    cl_int has_tris;
    cl_mem tri_offsets, vertex_tris, tri_v, tri_param;
    cl_int dem;
    GridArgs grid;
    cl_mem radius, cells, start, end;
    Real4Arg contact_param;
  };
  GridArgs grid_args() const { return grid_args(c_.b, c_.m); }
  GridArgs grid_args(std::int64_t b, std::int64_t m) const {
    return {static_cast<cl_int>(c_.mode), c_.dims[0], c_.dims[1], c_.dims[2], UIntArg{c_.mask}, b, m};
  }
  // DR_CROSS_ARGS of kernels.cl: side 0 = cloth vertices gather over particles, 1 = the
  // reverse.
  struct CrossArgs {
    cl_int side;
    std::int64_t cb, cm;
    cl_mem own_cells, other_start, other_end, other_index;
  };
  CrossArgs cross_args(int side) const {
    if (side == 0)
      return {0, c_.cb, c_.cm, grid_buf(ccells_), grid_buf(start_), grid_buf(end_), dummy_};
    return {1, c_.cb, c_.cm, grid_buf(cells_), grid_buf(cstart_), grid_buf(cend_), grid_buf(cindex_[ccur_])};
  }
  // DEM cloth-particle forces of both sides added to out (dr_cross_dem_add_entry).
  void cross_dem_add(cl_mem state, cl_mem out, std::int64_t off, int times_w, double h) {
    if (c_.cm == 0) return;
    const Real4Arg cp{c_.param[0], c_.param[1], c_.param[2], 0.0};
    launch(kCrossDemAdd, c_.cm, n_, state, out, off, static_cast<cl_int>(times_w), RealArg{h}, radius_, grid_args(),
           cross_args(0), cp);
    launch(kCrossDemAdd, c_.m, n_, state, out, off, static_cast<cl_int>(times_w), RealArg{h}, radius_, grid_args(),
           cross_args(1), cp);
  }
  // Appends the slot pairs a pairs kernel writes (one gather per own position, from
  // per-position counts) to `pairs`.
  template <typename WritePairs>
  void read_pairs(cl_mem counts, std::int64_t m, std::int64_t total, std::vector<cl_int>& pairs, WritePairs write) {
    std::vector<cl_int> per(static_cast<std::size_t>(m));
    check(clEnqueueReadBuffer(queue_, counts, CL_TRUE, 0, per.size() * sizeof(cl_int), per.data(), 0, nullptr, nullptr),
          "clEnqueueReadBuffer (contact counts)");
    std::vector<std::int64_t> offsets(per.size());
    std::int64_t run = 0;
    for (std::size_t k = 0; k < per.size(); ++k) offsets[k] = run, run += per[k];
    cl_mem off = make_buffer(offsets.data(), offsets.size() * sizeof(std::int64_t), "contact pair offsets");
    cl_mem out = make_buffer(nullptr, static_cast<std::size_t>(total) * 2 * sizeof(cl_int), "contact pairs");
    struct Release {
      cl_mem a, b;
      ~Release() { clReleaseMemObject(a), clReleaseMemObject(b); }
    } release{off, out};
    write(off, out);
    const std::size_t at = pairs.size();
    pairs.resize(at + static_cast<std::size_t>(total) * 2);
    check(clEnqueueReadBuffer(queue_, out, CL_TRUE, 0, static_cast<std::size_t>(total) * 2 * sizeof(cl_int),
                              pairs.data() + at, 0, nullptr, nullptr),
          "clEnqueueReadBuffer (contact pairs)");
  }
  UIntArg sentinel() const { return UIntArg{static_cast<std::uint32_t>(c_.key_count)}; }
  cl_mem grid_buf(cl_mem m) const { return m ? m : dummy_; }
  ForceArgs force_args(const char* op) const {
    const bool dem = c_.enabled && c_.dem;
    if (dem) require_grid(op);
    return {static_cast<cl_int>(has_tris_ ? 1 : 0), tri_offsets_, vertex_tris_, tri_v_, tri_param_,
            static_cast<cl_int>(dem ? 1 : 0), grid_args(), radius_, grid_buf(cells_), grid_buf(start_),
            grid_buf(end_), Real4Arg{c_.param[0], c_.param[1], c_.param[2], 0.0}};
  }
  void require_contacts(const char* op) const {
    if (!c_.enabled) throw Error(ExitCode::Failure, std::string("opencl: ") + op + ": contacts are off in this system");
  }
  void require_grid(const char* op) const {
    require_contacts(op);
    if (c_.mode != kBrute && !built_)
      throw Error(ExitCode::Failure, std::string("opencl: ") + op + ": no grid yet (call broad_phase first)");
  }

  void release_static_buffers() {
    for (cl_mem* m : {&offsets_, &other_, &params_, &planes_, &spheres_, &emitters_, &seeds_, &radius_, &partial_,
                      &boxes_, &ids_, &tri_v_, &tri_param_, &tri_offsets_, &vertex_tris_, &dummy_, &keys_[0],
                      &keys_[1], &index_[0], &index_[1], &cells_, &tmp_cells_, &start_, &end_, &tmp_state_,
                      &tmp_radius_, &tmp_ids_, &counts_, &approach_, &old_state_, &hist_, &sc_slots_, &sc_radius_,
                      &sc_excl_offsets_, &sc_excl_, &sc_old_, &sc_keys_[0], &sc_keys_[1], &sc_index_[0],
                      &sc_index_[1], &sc_cells_, &sc_start_, &sc_end_, &sc_counts_, &sc_approach_, &sc_hist_,
                      &ckeys_[0], &ckeys_[1], &cindex_[0], &cindex_[1], &ccells_, &cstart_, &cend_, &ccount_,
                      &capproach_, &diagonal_, &cg_scalars_})
      if (*m) clReleaseMemObject(*m), *m = nullptr;
  }

  // The queued check's read lands in check_part_: wait for it before that memory or the
  // queue goes away.
  void wait_for_check() {
    if (!check_done_) return;
    const cl_int e = clWaitForEvents(1, &check_done_);
    clReleaseEvent(check_done_);
    check_done_ = nullptr;
    check(e, "clWaitForEvents (queued instability check)");
  }

  void release() {
    if (check_done_) clWaitForEvents(1, &check_done_), clReleaseEvent(check_done_), check_done_ = nullptr;
    for (cl_kernel& k : kernels_)
      if (k) clReleaseKernel(k), k = nullptr;
    release_static_buffers();
    if (program_) clReleaseProgram(program_), program_ = nullptr;
    if (queue_) clReleaseCommandQueue(queue_), queue_ = nullptr;
    if (ctx_) clReleaseContext(ctx_), ctx_ = nullptr;
  }

  void build() {
    // Reductions use one fixed work-group size; a smaller device gets a smaller power of two.
    reduce_wg_ = devpack::kReduceWg;
    while (static_cast<std::size_t>(reduce_wg_) > dev_.max_wg) reduce_wg_ /= 2;
    if (dev_.max_wg < static_cast<std::size_t>(kRsWg))
      throw Error(ExitCode::Failure, "opencl: device \"" + dev_.label() + "\" allows work-groups of " +
                                         std::to_string(dev_.max_wg) + " items; the radix sort needs " +
                                         std::to_string(kRsWg));
    std::string options = "-cl-std=CL1.2 -DDR_REDUCE_WG=" + std::to_string(reduce_wg_) +
                          " -DDR_RS_WG=" + std::to_string(kRsWg);
    if (dbl_) options += " -DDR_REAL_IS_DOUBLE";
    if (acc_dbl_) options += " -DDR_ACC_IS_DOUBLE";
    // Default float division and sqrt may be off by ulps; ask for IEEE rounding when offered,
    // so float32 agrees with the oracle as closely as it can.
    if (!dbl_ && dev_.fp32_correct_div_sqrt) options += " -cl-fp32-correctly-rounded-divide-sqrt";
    cl_int e = CL_SUCCESS;
    program_ = clCreateProgramWithSource(ctx_, 1, &kKernelSource, nullptr, &e);
    check(e, "clCreateProgramWithSource");
    e = clBuildProgram(program_, 1, &dev_.id, options.c_str(), nullptr, nullptr);
    if (e != CL_SUCCESS) {
      std::size_t size = 0;
      clGetProgramBuildInfo(program_, dev_.id, CL_PROGRAM_BUILD_LOG, 0, nullptr, &size);
      std::string log(size, '\0');
      if (size) clGetProgramBuildInfo(program_, dev_.id, CL_PROGRAM_BUILD_LOG, size, log.data(), nullptr);
      throw Error(ExitCode::Failure, "opencl: building the kernels for \"" + dev_.label() + "\" failed (" +
                                         cl_error_text(e) + ", options: " + options + "); build log:\n" + log);
    }
    for (int k = 0; k < kKernelCount; ++k) {
      kernels_[k] = clCreateKernel(program_, kKernelNames[k], &e);
      check(e, "clCreateKernel");
    }
    // Element-wise launches use 128 items per group (or what the kernel allows).
    std::size_t wg = 128;
    for (int k = 0; k < kKernelCount; ++k) {
      std::size_t kmax = 0;
      if (clGetKernelWorkGroupInfo(kernels_[k], dev_.id, CL_KERNEL_WORK_GROUP_SIZE, sizeof(kmax), &kmax, nullptr) ==
              CL_SUCCESS &&
          kmax > 0)
        local_[k] = std::min(wg, kmax);
      else
        local_[k] = 1;
    }
  }

  std::size_t bytes_of(std::int64_t count) const { return static_cast<std::size_t>(count) * 4 * real_size_; }

  [[noreturn]] void out_of_memory(std::size_t bytes, const char* what, cl_int e) const {
    if (e == CL_OUT_OF_HOST_MEMORY)
      throw Error(ExitCode::Failure, "opencl: out of host memory: allocating " + std::to_string(bytes) + " bytes for " +
                                         what + " on \"" + dev_.label() + "\" failed (" + cl_error_text(e) + "). " +
                                         kOutOfHostMemoryRemedy);
    throw Error(ExitCode::Failure, "opencl: out of device memory: allocating " + std::to_string(bytes) +
                                       " bytes for " + what + " on \"" + dev_.label() + "\" failed (" +
                                       cl_error_text(e) + "; device memory " + std::to_string(dev_.global_mem) +
                                       " bytes, largest single allocation " + std::to_string(dev_.max_alloc) +
                                       " bytes). " + kOutOfDeviceMemoryRemedy);
  }

  // A device buffer, zero-filled (as the cpu backend's vectors are). The fill also makes
  // a lazily allocating driver fail here, where the size is known, rather than later.
  cl_mem alloc_zeroed(std::int64_t count) {
    if (count < 0) throw Error(ExitCode::Failure, "opencl: negative vector size");
    if (count == 0) return nullptr;
    const std::size_t bytes = bytes_of(count);
    if (dev_.max_alloc && bytes > dev_.max_alloc) out_of_memory(bytes, "a state vector", CL_INVALID_BUFFER_SIZE);
    cl_int e = CL_SUCCESS;
    cl_mem m = clCreateBuffer(ctx_, CL_MEM_READ_WRITE, bytes, nullptr, &e);
    if (e != CL_SUCCESS) {
      if (is_out_of_memory(e)) out_of_memory(bytes, "a state vector", e);
      check(e, "clCreateBuffer");
    }
    const cl_uchar zero = 0;
    e = clEnqueueFillBuffer(queue_, m, &zero, sizeof(zero), 0, bytes, 0, nullptr, nullptr);
    if (e != CL_SUCCESS) {
      clReleaseMemObject(m);
      if (is_out_of_memory(e)) out_of_memory(bytes, "a state vector", e);
      check(e, "clEnqueueFillBuffer");
    }
    return m;
  }

  // Resizes a vector as the cpu backend's std::vector resize would (contents are then
  // overwritten by the caller).
  void ensure_size(OpenClVector& v, std::int64_t count) {
    if (v.count == count) return;
    cl_mem m = alloc_zeroed(count);
    if (v.mem) clReleaseMemObject(v.mem);
    v.mem = m;
    v.count = count;
  }

  cl_mem make_buffer(const void* data, std::size_t bytes, const char* what) {
    cl_int e = CL_SUCCESS;
    cl_mem m = clCreateBuffer(ctx_, CL_MEM_READ_WRITE | (data ? CL_MEM_COPY_HOST_PTR : 0), bytes,
                              const_cast<void*>(data), &e);
    if (e != CL_SUCCESS) {
      if (is_out_of_memory(e)) out_of_memory(bytes, what, e);
      check(e, "clCreateBuffer");
    }
    return m;
  }
  cl_mem make_reals(const std::vector<double>& v, const char* what) {
    const std::vector<unsigned char> bytes = devpack::to_device_reals(v, dbl_);
    return make_buffer(bytes.data(), bytes.size(), what);
  }

  OpenClVector& state_of(DeviceVector& v) {
    devpack::require_state("opencl", v, n_);
    return cl_vec(v);
  }
  const OpenClVector& state_of(const DeviceVector& v) const {
    devpack::require_state("opencl", v, n_);
    return cl_vec(v);
  }
  const OpenClVector& velocity_sized(const DeviceVector& v) const {
    devpack::require_velocity_sized("opencl", v, n_);
    return cl_vec(v);
  }

  Real4Arg gravity_arg() const { return {gravity_[0], gravity_[1], gravity_[2], 0.0}; }

  std::vector<double> read_partials_acc(std::int64_t groups) {
    std::vector<double> out(static_cast<std::size_t>(groups));
    if (acc_dbl_) {
      check(clEnqueueReadBuffer(queue_, partial_, CL_TRUE, 0, out.size() * sizeof(double), out.data(), 0, nullptr,
                                nullptr),
            "clEnqueueReadBuffer (reduction)");
    } else {
      std::vector<float> f(out.size());
      check(clEnqueueReadBuffer(queue_, partial_, CL_TRUE, 0, f.size() * sizeof(float), f.data(), 0, nullptr,
                                nullptr),
            "clEnqueueReadBuffer (reduction)");
      std::copy(f.begin(), f.end(), out.begin());
    }
    return out;
  }

  // ---- the launch helper: sets the arguments in order, then enqueues ---------------------
  void set_arg(cl_kernel k, cl_uint i, cl_mem m) { check(clSetKernelArg(k, i, sizeof(cl_mem), &m), "clSetKernelArg"); }
  void set_arg(cl_kernel k, cl_uint i, std::int64_t v) {
    const cl_long x = v;
    check(clSetKernelArg(k, i, sizeof(x), &x), "clSetKernelArg");
  }
  void set_arg(cl_kernel k, cl_uint i, cl_int v) { check(clSetKernelArg(k, i, sizeof(v), &v), "clSetKernelArg"); }
  void set_real(cl_kernel k, cl_uint i, double v, bool dbl) {
    if (dbl) {
      check(clSetKernelArg(k, i, sizeof(cl_double), &v), "clSetKernelArg");
    } else {
      const cl_float f = static_cast<cl_float>(v);
      check(clSetKernelArg(k, i, sizeof(f), &f), "clSetKernelArg");
    }
  }
  void set_arg(cl_kernel k, cl_uint i, UIntArg v) {
    const cl_uint x = v.v;
    check(clSetKernelArg(k, i, sizeof(x), &x), "clSetKernelArg");
  }
  void set_arg(cl_kernel k, cl_uint i, RealArg v) { set_real(k, i, v.v, dbl_); }
  void set_arg(cl_kernel k, cl_uint i, AccArg v) { set_real(k, i, v.v, acc_dbl_); }
  void set_arg(cl_kernel k, cl_uint i, Real4Arg v) {
    if (dbl_) {
      cl_double4 x;
      x.s[0] = v.x, x.s[1] = v.y, x.s[2] = v.z, x.s[3] = v.w;
      check(clSetKernelArg(k, i, sizeof(x), &x), "clSetKernelArg");
    } else {
      cl_float4 x;
      x.s[0] = static_cast<cl_float>(v.x), x.s[1] = static_cast<cl_float>(v.y);
      x.s[2] = static_cast<cl_float>(v.z), x.s[3] = static_cast<cl_float>(v.w);
      check(clSetKernelArg(k, i, sizeof(x), &x), "clSetKernelArg");
    }
  }

  // put(): one kernel argument, or the several a GridArgs / ForceArgs stands for.
  template <typename T>
  void put(cl_kernel k, cl_uint& i, const T& v) {
    set_arg(k, i++, v);
  }
  void put(cl_kernel k, cl_uint& i, const GridArgs& g) {
    put(k, i, g.mode), put(k, i, g.dx), put(k, i, g.dy), put(k, i, g.dz), put(k, i, g.mask), put(k, i, g.b);
    put(k, i, g.m);
  }
  void put(cl_kernel k, cl_uint& i, const CrossArgs& x) {
    put(k, i, x.side), put(k, i, x.cb), put(k, i, x.cm), put(k, i, x.own_cells), put(k, i, x.other_start);
    put(k, i, x.other_end), put(k, i, x.other_index);
  }
  void put(cl_kernel k, cl_uint& i, const ForceArgs& f) {
    put(k, i, f.has_tris), put(k, i, f.tri_offsets), put(k, i, f.vertex_tris), put(k, i, f.tri_v);
    put(k, i, f.tri_param), put(k, i, f.dem), put(k, i, f.grid), put(k, i, f.radius), put(k, i, f.cells);
    put(k, i, f.start), put(k, i, f.end), put(k, i, f.contact_param);
  }

  template <typename... Args>
  void enqueue(Kernel which, std::size_t global, std::size_t local, const Args&... args) {
    cl_kernel k = kernels_[which];
    cl_uint i = 0;
    (put(k, i, args), ...);
    const cl_int e = clEnqueueNDRangeKernel(queue_, k, 1, nullptr, &global, &local, 0, nullptr, nullptr);
    if (e != CL_SUCCESS)
      throw Error(ExitCode::Failure, std::string("opencl: clEnqueueNDRangeKernel(") + kKernelNames[which] +
                                         ") failed: " + cl_error_text(e));
  }
  // One item per element (items >= 1), the global size rounded up to the group size.
  template <typename... Args>
  void launch(Kernel which, std::int64_t items, const Args&... args) {
    const std::size_t local = local_[which];
    const std::size_t global = (static_cast<std::size_t>(items) + local - 1) / local * local;
    enqueue(which, global, local, args...);
  }
  // A reduction: `groups` groups of reduce_wg_ items.
  template <typename... Args>
  void launch_groups(Kernel which, std::int64_t groups, const Args&... args) {
    enqueue(which, static_cast<std::size_t>(groups) * reduce_wg_, static_cast<std::size_t>(reduce_wg_), args...);
  }

  Precision precision_;
  ClDevice dev_;
  bool dbl_ = true, acc_dbl_ = true;
  std::size_t real_size_ = 8;
  int reduce_wg_ = devpack::kReduceWg;
  cl_context ctx_ = nullptr;
  cl_command_queue queue_ = nullptr;
  cl_event check_done_ = nullptr;     // the queued instability check's read, until waited for
  std::vector<cl_long> check_part_;  // its destination
  cl_program program_ = nullptr;
  std::array<cl_kernel, kKernelCount> kernels_{};
  std::array<std::size_t, kKernelCount> local_{};

  std::int64_t n_ = 0;
  Vec3 gravity_{0, 0, 0};
  double drag_ = 0.0;
  int n_planes_ = 0, n_spheres_ = 0;
  std::size_t n_emitters_ = 0;
  cl_mem offsets_ = nullptr, other_ = nullptr, params_ = nullptr, planes_ = nullptr, spheres_ = nullptr,
         emitters_ = nullptr, seeds_ = nullptr, radius_ = nullptr, partial_ = nullptr;
  // Boxes, ids, triangles.
  int n_boxes_ = 0;
  bool has_tris_ = false;
  cl_mem boxes_ = nullptr, ids_ = nullptr, tri_v_ = nullptr, tri_param_ = nullptr, tri_offsets_ = nullptr,
         vertex_tris_ = nullptr, dummy_ = nullptr;
  // Broad phase and contacts: (keys, index) ping-pong pairs of the radix sort, keys_[cur_]
  // current; cells per sortable position; start/end per key; reorder and sweep scratch.
  devpack::PackedContacts c_;
  double inv_cell_ = 1.0;
  bool built_ = false, keys_done_ = false;
  int cur_ = 0;
  cl_mem keys_[2] = {nullptr, nullptr}, index_[2] = {nullptr, nullptr};
  cl_mem cells_ = nullptr, tmp_cells_ = nullptr, start_ = nullptr, end_ = nullptr, tmp_state_ = nullptr,
         tmp_radius_ = nullptr, tmp_ids_ = nullptr, counts_ = nullptr, approach_ = nullptr, old_state_ = nullptr,
         hist_ = nullptr;
  // Cloth self-collision: static per-vertex data, the compact sweep state, the grid's
  // (keys, index) ping-pong pairs, cells per vertex, start/end per key, counts.
  devpack::PackedSelfCollision sc_;
  double sc_inv_cell_ = 1.0;
  cl_mem sc_slots_ = nullptr, sc_radius_ = nullptr, sc_excl_offsets_ = nullptr, sc_excl_ = nullptr, sc_old_ = nullptr;
  cl_mem sc_keys_[2] = {nullptr, nullptr}, sc_index_[2] = {nullptr, nullptr};
  cl_mem sc_cells_ = nullptr, sc_start_ = nullptr, sc_end_ = nullptr, sc_counts_ = nullptr, sc_approach_ = nullptr,
         sc_hist_ = nullptr;
  // Cloth against free particles (c_.cm > 0): the cloth vertices' grid (ckeys_[ccur_]
  // current), and per cloth vertex its contact counts of the impulse sweep.
  int ccur_ = 0;
  cl_mem ckeys_[2] = {nullptr, nullptr}, cindex_[2] = {nullptr, nullptr};
  cl_mem ccells_ = nullptr, cstart_ = nullptr, cend_ = nullptr, ccount_ = nullptr, capproach_ = nullptr;
  // Implicit Euler's kept preconditioner blocks (kept_diagonal): of the state with this
  // stamp (0: none) and this h.
  cl_mem diagonal_ = nullptr;
  std::uint64_t diagonal_stamp_ = 0;
  double diagonal_h_ = 0.0;
  // The CG loop's scalars on the device (devpack::kCg*), and the host's last look at them.
  cl_mem cg_scalars_ = nullptr;
  CgOutcome cg_outcome_;
  bool cg_queued_ = false;  // iterations queued since the last look
};

}  // namespace

std::unique_ptr<Backend> make_opencl_backend(Precision precision) {
  return std::make_unique<OpenClBackend>(precision);
}

BackendAvailability probe_opencl() {
  BackendAvailability a;
  a.name = "opencl";
  std::string why;
  for (const ClDevice& d : list_devices(&why))
    a.devices.push_back(d.label() + (d.fp64 ? "" : " [float32 only]"));
  a.available = !a.devices.empty();
  if (!a.available) a.reason = why;
  return a;
}

bool opencl_has_gpu() {
  for (const ClDevice& d : list_devices(nullptr))
    if (d.gpu) return true;
  return false;
}

}  // namespace drape
