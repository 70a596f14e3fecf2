// The `cuda` backend: host side over the CUDA runtime API only (cudart_static, never
// libcuda), so a binary built with it starts on machines without a driver and reports
// why at run time. The kernels are kernels/cuda/kernels_f{32,64}.cu, one launcher table
// per precision; this class is the same for both.
#include <cuda_runtime_api.h>

#include <algorithm>
#include <array>
#include <cstring>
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
#include "kernels/cuda/cuda_kernels.hpp"

namespace drape {
namespace {

std::string cuda_error_text(cudaError_t e) {
  return std::string(cudaGetErrorName(e)) + ": " + cudaGetErrorString(e);
}

std::string mem_info() {
  std::size_t free_b = 0, total_b = 0;
  if (cudaMemGetInfo(&free_b, &total_b) != cudaSuccess) {
    cudaGetLastError();
    return "device memory unknown";
  }
  return std::to_string(free_b) + " of " + std::to_string(total_b) + " bytes free";
}

void check(cudaError_t e, const char* what) {
  if (e == cudaSuccess) return;
  cudaGetLastError();  // clear a non-sticky error so later calls report their own
  if (e == cudaErrorMemoryAllocation)
    throw Error(ExitCode::Failure, std::string("cuda: out of device memory in ") + what + " (" + mem_info() + "). " +
                                       kOutOfDeviceMemoryRemedy);
  throw Error(ExitCode::Failure, std::string("cuda: ") + what + " failed: " + cuda_error_text(e));
}

// Device memory, freed on destruction (errors at teardown are ignored on purpose).
void* device_alloc(std::size_t bytes, const char* what) {
  if (bytes == 0) return nullptr;
  void* p = nullptr;
  const cudaError_t e = cudaMalloc(&p, bytes);
  if (e == cudaErrorMemoryAllocation) {
    cudaGetLastError();
    throw Error(ExitCode::Failure, "cuda: out of device memory: allocating " + std::to_string(bytes) + " bytes for " +
                                       what + " failed (" + mem_info() + "). " + kOutOfDeviceMemoryRemedy);
  }
  check(e, "cudaMalloc");
  return p;
}

struct DeviceBuffer {
  void* ptr = nullptr;
  DeviceBuffer() = default;
  DeviceBuffer(const void* host, std::size_t bytes, const char* what) : ptr(device_alloc(bytes, what)) {
    if (host && bytes) check(cudaMemcpy(ptr, host, bytes, cudaMemcpyHostToDevice), "cudaMemcpy (upload)");
  }
  ~DeviceBuffer() {
    if (ptr) cudaFree(ptr);
  }
  DeviceBuffer(DeviceBuffer&& o) noexcept : ptr(o.ptr) { o.ptr = nullptr; }
  DeviceBuffer& operator=(DeviceBuffer&& o) noexcept {
    std::swap(ptr, o.ptr);
    return *this;
  }
  DeviceBuffer(const DeviceBuffer&) = delete;
  DeviceBuffer& operator=(const DeviceBuffer&) = delete;
};

// The small host lists a step uploads (spawn records, kill lists): copied into pinned
// host memory, and from there into a device buffer by a cudaMemcpyAsync on the backend's
// stream, so an emitting step queues its upload like a kernel and the host goes on (a
// pageable cudaMemcpy would wait for the stream, and a cudaMalloc + cudaFree per call
// would synchronise the device). Both buffers grow on demand; a grow frees the old ones,
// which waits for the device (rare). Reuse is ordered: the kernels that read the device
// buffer are queued on the same stream before the next copy into it, and the pinned
// buffer is rewritten only after the event behind the last copy says it has been read.
class StagingBuffer {
 public:
  StagingBuffer() = default;
  ~StagingBuffer() {  // errors at teardown are ignored, as DeviceBuffer's
    if (done_) cudaEventSynchronize(done_);  // the last copy may still be reading host_
    if (done_) cudaEventDestroy(done_);
    if (host_) cudaFreeHost(host_);
  }
  StagingBuffer(const StagingBuffer&) = delete;
  StagingBuffer& operator=(const StagingBuffer&) = delete;

  // Device address of `bytes` bytes of `data`, valid for the kernels queued next on `stream`.
  const void* upload(cudaStream_t stream, const void* data, std::size_t bytes, const char* what) {
    if (!done_) check(cudaEventCreateWithFlags(&done_, cudaEventDisableTiming), "cudaEventCreate (staging)");
    check(cudaEventSynchronize(done_), "cudaEventSynchronize (staging)");  // the last copy has read host_
    if (bytes > capacity_) {
      const std::size_t grown = std::max(bytes, 2 * capacity_);
      device_ = DeviceBuffer(nullptr, grown, what);
      if (host_) cudaFreeHost(host_);
      host_ = nullptr;
      capacity_ = 0;
      const cudaError_t e = cudaMallocHost(&host_, grown);
      if (e == cudaErrorMemoryAllocation) {
        cudaGetLastError();
        host_ = nullptr;
        throw Error(ExitCode::Failure, "cuda: out of host memory: pinning " + std::to_string(grown) + " bytes for " +
                                           what + " failed. " + kOutOfHostMemoryRemedy);
      }
      check(e, "cudaMallocHost (staging)");
      capacity_ = grown;
    }
    std::memcpy(host_, data, bytes);
    check(cudaMemcpyAsync(device_.ptr, host_, bytes, cudaMemcpyHostToDevice, stream), "cudaMemcpyAsync (upload)");
    check(cudaEventRecord(done_, stream), "cudaEventRecord (staging)");
    return device_.ptr;
  }

 private:
  DeviceBuffer device_;
  void* host_ = nullptr;  // pinned
  std::size_t capacity_ = 0;
  cudaEvent_t done_ = nullptr;
};

class CudaVector final : public DeviceVector {
 public:
  CudaVector(DeviceBuffer b, std::int64_t n) : buf(std::move(b)), count(n) {}
  std::int64_t size() const override { return count; }
  DeviceBuffer buf;  // null when count == 0
  std::int64_t count = 0;
};

const CudaVector& cu_vec(const DeviceVector& v) { return static_cast<const CudaVector&>(v); }
// Writable access: the contents may change, so the vector takes a new stamp (the kept
// implicit Euler blocks are rebuilt for it).
CudaVector& cu_vec(DeviceVector& v) {
  v.renew_stamp();
  return static_cast<CudaVector&>(v);
}

class CudaBackend final : public Backend {
 public:
  explicit CudaBackend(Precision precision)
      : precision_(precision),
        dbl_(precision == Precision::Float64),
        k_(dbl_ ? cuda::kernels_f64() : cuda::kernels_f32()) {
    int count = 0;
    const cudaError_t e = cudaGetDeviceCount(&count);
    if (e != cudaSuccess) {
      cudaGetLastError();
      throw Error(ExitCode::Failure, "cuda: no usable device: " + std::string(cudaGetErrorString(e)));
    }
    if (count == 0) throw Error(ExitCode::Failure, "cuda: no CUDA-capable device is detected");
    check(cudaGetDevice(&device_), "cudaGetDevice");
    cudaDeviceProp prop{};
    check(cudaGetDeviceProperties(&prop, device_), "cudaGetDeviceProperties");
    device_name_ = std::string(prop.name) + " (sm_" + std::to_string(prop.major) + std::to_string(prop.minor) + ", " +
                   std::to_string(prop.totalGlobalMem >> 20) + " MiB)";
    // A blocking stream of our own: capturable into a CUDA graph (the legacy default
    // stream is not), and still ordered with the synchronous cudaMemcpy calls below.
    check(cudaStreamCreate(&stream_), "cudaStreamCreate");
    sys_.stream = stream_;
  }
  ~CudaBackend() override {
    for (cudaEvent_t e : marks_) cudaEventDestroy(e);
    if (check_done_) cudaEventDestroy(check_done_);
    if (check_host_) cudaFreeHost(check_host_);
    if (stream_) cudaStreamDestroy(stream_);
  }
  CudaBackend(const CudaBackend&) = delete;
  CudaBackend& operator=(const CudaBackend&) = delete;

  std::string name() const override { return "cuda"; }
  std::string device() const override { return device_name_; }
  Precision precision() const override { return precision_; }
  bool supports(const std::string& feature) const override {
    return feature == kFeatureBoxes || feature == kFeatureTriangleAero || feature == kFeatureClothSelfCollision ||
           Backend::supports(feature);
  }

  void initialize(const SystemDesc& desc) override {
    const devpack::PackedSystem p = devpack::pack_system(desc);
    const devpack::PackedContacts c = devpack::pack_contacts(desc);
    sys_ = cuda::SystemArgs{};
    sys_.stream = stream_;
    c_ = c;
    n_emitters_ = desc.emitters.size();
    offsets_ = DeviceBuffer(p.link_offsets.data(), p.link_offsets.size() * sizeof(std::int64_t), "spring offsets");
    other_ = DeviceBuffer(p.link_other.data(), p.link_other.size() * sizeof(std::int32_t), "spring links");
    params_ = reals(p.link_param, "spring parameters");
    planes_ = reals(p.planes, "planes");
    spheres_ = reals(p.spheres, "spheres");
    emitters_ = reals(p.emitters, "emitters");
    seeds_ = DeviceBuffer(p.seeds.data(), p.seeds.size() * sizeof(std::uint64_t), "emitter seeds");
    radius_ = reals(p.radius, "radii");
    // Two sums per group at most (implicit_cg_advance).
    partial_ = DeviceBuffer(nullptr, 2 * devpack::kReduceMaxGroups * sizeof(double), "reduction partials");
    diagonal_ = DeviceBuffer();
    diagonal_stamp_ = 0;
    sys_.n = p.capacity;
    sys_.link_offsets = static_cast<const std::int64_t*>(offsets_.ptr);
    sys_.link_other = static_cast<const std::int32_t*>(other_.ptr);
    sys_.link_param = params_.ptr;
    sys_.planes = planes_.ptr;
    sys_.n_planes = p.n_planes;
    sys_.spheres = spheres_.ptr;
    sys_.n_spheres = p.n_spheres;
    sys_.radius = radius_.ptr;
    sys_.emitters = emitters_.ptr;
    sys_.seeds = static_cast<const std::uint64_t*>(seeds_.ptr);
    for (int k = 0; k < 3; ++k) sys_.gravity[k] = desc.gravity[k];
    sys_.drag = desc.drag;
    boxes_ = reals(p.boxes, "boxes");
    sys_.boxes = boxes_.ptr;
    sys_.n_boxes = p.n_boxes;
    ids_ = DeviceBuffer(p.slot_id.data(), p.slot_id.size() * sizeof(std::int64_t), "particle ids");
    sys_.ids = static_cast<std::int64_t*>(ids_.ptr);
    tri_v_ = DeviceBuffer(p.tri_v.data(), p.tri_v.size() * sizeof(std::int32_t), "triangles");
    tri_param_ = reals(p.tri_param, "triangle parameters");
    tri_offsets_ = DeviceBuffer(p.tri_offsets.data(), p.tri_offsets.size() * sizeof(std::int64_t), "triangle offsets");
    vertex_tris_ = DeviceBuffer(p.vertex_tris.data(), p.vertex_tris.size() * sizeof(std::int32_t), "vertex triangles");
    sys_.has_triangles = p.has_triangles ? 1 : 0;
    sys_.tri_v = static_cast<const std::int32_t*>(tri_v_.ptr);
    sys_.tri_param = tri_param_.ptr;
    sys_.tri_offsets = static_cast<const std::int64_t*>(tri_offsets_.ptr);
    sys_.vertex_tris = static_cast<const std::int32_t*>(vertex_tris_.ptr);
    // Broad phase and contacts: every buffer (CUB's scratch included) is allocated here,
    // once, so that a step allocates nothing and can be captured in a CUDA graph.
    built_ = false;
    keys_done_ = false;
    cur_ = 0;
    sort_temp_bytes_ = 0;
    for (auto* b : {&keys_buf_[0], &keys_buf_[1], &index_buf_[0], &index_buf_[1], &cells_, &tmp_cells_, &ranges_,
                    &tmp_state_, &tmp_radius_, &tmp_ids_, &counts_, &approach_, &old_state_, &sort_temp_,
                    &ckeys_[0], &ckeys_[1], &cindex_[0], &cindex_[1], &ccells_, &cranges_, &ccount_,
                    &capproach_})
      *b = DeviceBuffer();
    ccur_ = 0;
    sys_.mode = c_.mode;
    for (int a = 0; a < 3; ++a) sys_.dims[a] = c_.dims[a], sys_.origin[a] = c_.origin[a];
    sys_.mask = c_.mask;
    sys_.b = c_.b;
    sys_.m = c_.m;
    sys_.sentinel = static_cast<std::uint32_t>(c_.key_count);
    sys_.inv_cell = dbl_ ? 1.0 / c_.cell_size : static_cast<double>(1.0f / static_cast<float>(c_.cell_size));
    for (int a = 0; a < 4; ++a) sys_.contact_param[a] = c_.param[a];
    sys_.dem = c_.enabled && c_.dem ? 1 : 0;
    dummy_ = DeviceBuffer(nullptr, 64, "placeholder");
    if (c_.enabled) {
      const auto m1 = static_cast<std::size_t>(std::max<std::int64_t>(1, c_.m));
      counts_ = DeviceBuffer(nullptr, m1 * sizeof(std::int32_t), "contact counts");
      approach_ = DeviceBuffer(nullptr, m1 * sizeof(std::int32_t), "approaching contact counts");
      old_state_ = DeviceBuffer(nullptr, bytes_of(std::max<std::int64_t>(1, 2 * sys_.n)), "contact sweep state");
      const auto cm = static_cast<std::size_t>(c_.cm);  // cloth against free particles (0: none)
      if (cm > 0) {
        ccount_ = DeviceBuffer(nullptr, cm * sizeof(std::int32_t), "cloth contact counts");
        capproach_ = DeviceBuffer(nullptr, cm * sizeof(std::int32_t), "cloth approaching contact counts");
      }
      if (c_.mode != kBrute) {
        for (int q = 0; q < 2; ++q) {
          keys_buf_[q] = DeviceBuffer(nullptr, m1 * sizeof(std::uint32_t), "cell keys");
          index_buf_[q] = DeviceBuffer(nullptr, m1 * sizeof(std::int32_t), "cell key indices");
        }
        cells_ = DeviceBuffer(nullptr, m1 * 4 * sizeof(std::int32_t), "cell coordinates");
        tmp_cells_ = DeviceBuffer(nullptr, m1 * 4 * sizeof(std::int32_t), "cell coordinates (reorder)");
        const auto kc = static_cast<std::size_t>(c_.key_count);
        // Starts then ends in one buffer: one memset clears both each step.
        ranges_ = DeviceBuffer(nullptr, 2 * kc * sizeof(std::int32_t), "cell starts and ends");
        // Full-size second copies: grid_reorder writes into them and swaps (no copy back).
        const auto n1 = static_cast<std::size_t>(std::max<std::int64_t>(1, sys_.n));
        tmp_state_ = DeviceBuffer(nullptr, bytes_of(2 * static_cast<std::int64_t>(n1)), "reorder state");
        tmp_radius_ = DeviceBuffer(nullptr, n1 * k_.real_size, "reorder radii");
        tmp_ids_ = DeviceBuffer(nullptr, n1 * sizeof(std::int64_t), "reorder ids");
        if (cm > 0) {  // the cloth vertices' grid
          for (int q = 0; q < 2; ++q) {
            ckeys_[q] = DeviceBuffer(nullptr, cm * sizeof(std::uint32_t), "cloth cell keys");
            cindex_[q] = DeviceBuffer(nullptr, cm * sizeof(std::int32_t), "cloth cell key indices");
          }
          ccells_ = DeviceBuffer(nullptr, cm * 4 * sizeof(std::int32_t), "cloth cell coordinates");
          cranges_ = DeviceBuffer(nullptr, 2 * kc * sizeof(std::int32_t), "cloth cell starts and ends");
        }
        check(cuda::sort_pairs_temp_bytes(static_cast<std::int64_t>(std::max(m1, cm)), c_.end_bit, &sort_temp_bytes_),
              "cub::DeviceRadixSort::SortPairs (scratch size)");
        sort_temp_ = DeviceBuffer(nullptr, std::max<std::size_t>(1, sort_temp_bytes_), "radix sort scratch");
      }
    }
    sys_.cells = static_cast<std::int32_t*>(grid_ptr(cells_));
    sys_.cell_start = static_cast<std::int32_t*>(grid_ptr(ranges_));
    sys_.cell_end = ranges_.ptr ? sys_.cell_start + c_.key_count : sys_.cell_start;
    sys_.cb = c_.cb;
    sys_.cm = c_.cm;
    sys_.cloth_cells = static_cast<std::int32_t*>(grid_ptr(ccells_));
    sys_.cloth_start = static_cast<std::int32_t*>(grid_ptr(cranges_));
    sys_.cloth_end = cranges_.ptr ? sys_.cloth_start + c_.key_count : sys_.cloth_start;
    sys_.cloth_index = static_cast<const std::int32_t*>(grid_ptr(cindex_[0]));
    init_self_collision(desc);
  }

  void synchronize() override { check(cudaDeviceSynchronize(), "cudaDeviceSynchronize"); }
  bool record_mark(std::size_t index) noexcept override {
    while (marks_.size() <= index) {
      cudaEvent_t e = nullptr;
      if (cudaEventCreate(&e) != cudaSuccess) {
        cudaGetLastError();
        return false;
      }
      marks_.push_back(e);
    }
    if (cudaEventRecord(marks_[index], stream_) == cudaSuccess) return true;
    cudaGetLastError();
    return false;
  }
  double mark_seconds(std::size_t from, std::size_t to) noexcept override {
    float ms = 0.0f;
    if (from >= marks_.size() || to >= marks_.size() || cudaEventElapsedTime(&ms, marks_[from], marks_[to]) != cudaSuccess) {
      cudaGetLastError();
      return 0.0;
    }
    return 1e-3 * static_cast<double>(ms);
  }

  // ---- storage --------------------------------------------------------------------
  std::unique_ptr<DeviceVector> allocate(std::int64_t size) override {
    return std::make_unique<CudaVector>(zeroed(size), size);
  }

  void upload(DeviceVector& dst, const std::vector<Real4>& src) override {
    CudaVector& d = cu_vec(dst);
    ensure_size(d, static_cast<std::int64_t>(src.size()));
    if (src.empty()) return;
    const std::vector<unsigned char> bytes = devpack::to_device_reals(src, dbl_);
    check(cudaMemcpy(d.buf.ptr, bytes.data(), bytes.size(), cudaMemcpyHostToDevice), "cudaMemcpy (upload)");
  }

  void download(const DeviceVector& src, std::vector<Real4>& dst) override {
    const CudaVector& s = cu_vec(src);
    std::vector<unsigned char> bytes(bytes_of(s.count));
    if (s.count > 0)
      check(cudaMemcpy(bytes.data(), s.buf.ptr, bytes.size(), cudaMemcpyDeviceToHost), "cudaMemcpy (download)");
    devpack::from_device_reals(bytes, dbl_, dst);
  }

  void copy(DeviceVector& dst, const DeviceVector& src) override {
    const CudaVector& s = cu_vec(src);
    CudaVector& d = cu_vec(dst);
    if (&s == &d) return;
    ensure_size(d, s.count);
    if (s.count > 0)
      check(cudaMemcpyAsync(d.buf.ptr, s.buf.ptr, bytes_of(s.count), cudaMemcpyDeviceToDevice, stream_),
            "cudaMemcpyAsync (copy)");
  }

  // ---- vector operations ------------------------------------------------------------
  void combine(DeviceVector& out, const DeviceVector& base, const std::vector<double>& coef,
               const std::vector<const DeviceVector*>& terms) override {
    devpack::require_combine("cuda", base, coef, terms);
    const CudaVector& b = cu_vec(base);
    CudaVector& o = cu_vec(out);
    if (o.count != b.count) ensure_size(o, b.count);
    if (b.count == 0) return;
    const void* t[devpack::kMaxCombineTerms] = {};
    for (std::size_t k = 0; k < terms.size(); ++k) t[k] = cu_vec(*terms[k]).buf.ptr;
    check(k_.combine(stream_, b.count, o.buf.ptr, b.buf.ptr, static_cast<int>(terms.size()), t, coef.data()), "combine kernel");
  }

  double dot(const DeviceVector& a, const DeviceVector& b) override {
    const std::int64_t count = std::min(a.size(), b.size());
    if (count == 0) return 0.0;
    const std::int64_t groups = devpack::reduce_groups(count, devpack::kReduceWg);
    check(k_.dot_partial(stream_, count, cu_vec(a).buf.ptr, cu_vec(b).buf.ptr, groups, partials()), "dot kernel");
    double total = 0.0;
    for (double p : read_partials<double>(groups)) total += p;  // fixed order
    return total;
  }

  double scaled_max_error(const DeviceVector& err, const DeviceVector& y0, const DeviceVector& y1) override {
    const std::int64_t count = err.size();
    if (y0.size() < count || y1.size() < count)
      throw Error(ExitCode::Failure, "cuda: scaled_max_error: vectors of different sizes");
    if (count == 0) return 0.0;
    const std::int64_t groups = devpack::reduce_groups(count, devpack::kReduceWg);
    check(k_.scaled_error_partial(stream_, count, cu_vec(err).buf.ptr, cu_vec(y0).buf.ptr, cu_vec(y1).buf.ptr, groups,
                                  partials()),
          "scaled_max_error kernel");
    double m = 0.0;
    for (double p : read_partials<double>(groups)) m = std::max(m, p);
    return m;
  }

  std::array<double, 2> max_motion(const DeviceVector& state, const DeviceVector& reference) override {
    const CudaVector& s = state_of(state);
    const CudaVector& r = state_of(reference);
    if (sys_.n == 0) return {0.0, 0.0};
    const std::int64_t groups = devpack::reduce_groups(sys_.n, devpack::kReduceWg);
    check(k_.motion_partial(stream_, sys_.n, s.buf.ptr, r.buf.ptr, groups, partials()), "max_motion kernel");
    return devpack::fold_two_maxima_sqrt(read_partials<double>(2 * groups), groups);
  }

  void kick_drift(DeviceVector& state, const DeviceVector& deriv, double h_kick, double h_drift) override {
    CudaVector& s = state_of(state);
    const CudaVector& d = state_of(deriv);
    if (sys_.n > 0) check(k_.kick_drift(sys_, s.buf.ptr, d.buf.ptr, h_kick, h_drift), "kick_drift kernel");
  }

  // ---- physics ------------------------------------------------------------------------
  void derivative(const DeviceVector& state, DeviceVector& deriv) override {
    const CudaVector& s = state_of(state);
    CudaVector& d = cu_vec(deriv);
    ensure_size(d, s.count);
    if (sys_.dem) require_grid("derivative (dem contacts)");
    if (sys_.n > 0) check(k_.derivative(sys_, s.buf.ptr, d.buf.ptr), "derivative kernel");
    if (sys_.dem) check(k_.cross_dem_add(sys_, s.buf.ptr, d.buf.ptr, sys_.n, 1, 0.0), "cross_dem_add kernel");
  }

  // In place, or with cloth-particle forces (a second pass over the derivative), the
  // single pass cannot run: the base class composes the step from derivative + update.
  bool single_pass_step(const DeviceVector& u0, const DeviceVector& u1) const {
    return &u0 != &u1 && !(sys_.dem && sys_.cm > 0);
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
    const CudaVector& s = state_of(u0);
    CudaVector& o = cu_vec(u1);
    ensure_size(o, s.count);
    if (sys_.dem) require_grid("symplectic_euler_step (dem contacts)");
    if (sys_.n > 0)
      check(k_.symplectic_euler(sys_, s.buf.ptr, o.buf.ptr, h, with_colliders), "symplectic_euler kernel");
  }

  void collide(const DeviceVector& before, DeviceVector& after, double dt) override {
    if ((sys_.n_planes == 0 && sys_.n_spheres == 0 && sys_.n_boxes == 0) || sys_.n == 0) return;
    check(k_.collide(sys_, state_of(before).buf.ptr, state_of(after).buf.ptr, dt), "collide kernel");
  }

  void spawn(DeviceVector& state, const std::vector<SpawnRecord>& records) override {
    CudaVector& s = state_of(state);
    const std::vector<std::uint64_t> rec = devpack::pack_spawn(records, sys_.n, n_emitters_);
    if (rec.empty()) return;
    const void* buf = staging_.upload(stream_, rec.data(), rec.size() * sizeof(std::uint64_t), "spawn records");
    check(k_.spawn(sys_, static_cast<std::int64_t>(rec.size() / 3), static_cast<const std::uint64_t*>(buf), s.buf.ptr),
          "spawn kernel");
  }

  void kill(DeviceVector& state, const std::vector<std::int32_t>& slots) override {
    CudaVector& s = state_of(state);
    if (slots.empty()) return;
    devpack::require_kill("cuda", slots, sys_.n);
    const void* buf = staging_.upload(stream_, slots.data(), slots.size() * sizeof(std::int32_t), "kill list");
    check(k_.kill(sys_, static_cast<std::int64_t>(slots.size()), static_cast<const std::int32_t*>(buf), s.buf.ptr),
          "kill kernel");
  }

  InstabilityReport find_unstable(const DeviceVector& state, const Vec3& center, double limit) override {
    const std::int64_t groups = launch_unstable_partial(state, center, limit);
    if (groups == 0) return {};
    return devpack::decode_unstable(read_partials<long long>(groups).data(), groups);
  }
  // Deferred: the partials go to pinned host memory behind the kernel, and an event says
  // when they are there.
  bool defers_unstable_checks() const override { return true; }
  void queue_unstable_check(const DeviceVector& state, const Vec3& center, double limit) override {
    check_groups_ = 0;
    if (sys_.n > 0 && !check_host_) {
      check(cudaMallocHost(&check_host_, devpack::kReduceMaxGroups * sizeof(long long)), "cudaMallocHost (check)");
      check(cudaEventCreateWithFlags(&check_done_, cudaEventDisableTiming), "cudaEventCreate (check)");
    }
    check_groups_ = launch_unstable_partial(state, center, limit);
    if (check_groups_ == 0) return;
    check(cudaMemcpyAsync(check_host_, partial_.ptr, static_cast<std::size_t>(check_groups_) * sizeof(long long),
                          cudaMemcpyDeviceToHost, stream_),
          "cudaMemcpyAsync (check)");
    check(cudaEventRecord(check_done_, stream_), "cudaEventRecord (check)");
  }
  InstabilityReport take_unstable_check() override {
    if (check_groups_ == 0) return {};
    check(cudaEventSynchronize(check_done_), "cudaEventSynchronize (check)");
    const InstabilityReport r = devpack::decode_unstable(static_cast<const long long*>(check_host_), check_groups_);
    check_groups_ = 0;
    return r;
  }
  // The check's kernel into partial_; returns the number of groups (0: no slots, no kernel).
  std::int64_t launch_unstable_partial(const DeviceVector& state, const Vec3& center, double limit) {
    const CudaVector& s = state_of(state);
    if (sys_.n == 0) return 0;
    const std::int64_t groups = devpack::reduce_groups(sys_.n, devpack::kReduceWg);
    const double c[3] = {center[0], center[1], center[2]};
    check(k_.unstable_partial(sys_, s.buf.ptr, c, limit, groups, static_cast<long long*>(partial_.ptr)),
          "find_unstable kernel");
    return groups;
  }

  // ---- implicit Euler -------------------------------------------------------------------
  void implicit_matvec(const DeviceVector& state, double h, const DeviceVector& in, DeviceVector& out) override {
    const CudaVector& s = state_of(state);
    const CudaVector& p = velocity_sized(in);
    CudaVector& o = cu_vec(out);
    ensure_size(o, p.count);
    if (sys_.n > 0) check(k_.implicit_matvec(sys_, s.buf.ptr, h, p.buf.ptr, o.buf.ptr), "implicit_matvec kernel");
  }

  void implicit_rhs(const DeviceVector& state, double h, DeviceVector& rhs) override {
    const CudaVector& s = state_of(state);
    CudaVector& o = cu_vec(rhs);
    ensure_size(o, sys_.n);
    if (sys_.dem) require_grid("implicit_rhs (dem contacts)");
    if (sys_.n > 0) check(k_.implicit_rhs(sys_, s.buf.ptr, h, o.buf.ptr), "implicit_rhs kernel");
    if (sys_.dem) check(k_.cross_dem_add(sys_, s.buf.ptr, o.buf.ptr, 0, 0, h), "cross_dem_add kernel");  // explicit
  }

  void implicit_precondition(const DeviceVector& state, double h, const DeviceVector& in,
                             DeviceVector& out) override {
    const CudaVector& s = state_of(state);
    const CudaVector& p = velocity_sized(in);
    CudaVector& o = cu_vec(out);
    ensure_size(o, p.count);
    if (sys_.n > 0)
      check(k_.implicit_precondition_kept(sys_, kept_diagonal(s, h), p.buf.ptr, o.buf.ptr),
            "implicit_precondition kernel");
  }

  double implicit_matvec_dot(const DeviceVector& state, double h, const DeviceVector& in, DeviceVector& out) override {
    const CudaVector& s = state_of(state);
    const CudaVector& p = velocity_sized(in);
    CudaVector& o = cu_vec(out);
    ensure_size(o, p.count);
    if (sys_.n == 0) return 0.0;
    const std::int64_t groups = devpack::reduce_groups(sys_.n, devpack::kReduceWg);
    check(k_.matvec_dot_partial(sys_, s.buf.ptr, h, p.buf.ptr, o.buf.ptr, groups, partials()), "matvec_dot kernel");
    double total = 0.0;
    for (double q : read_partials<double>(groups)) total += q;  // fixed order, as dot()
    return total;
  }

  std::array<double, 2> implicit_cg_advance(const DeviceVector& state, double h, double alpha, DeviceVector& x,
                                            DeviceVector& r, DeviceVector& z, const DeviceVector& p,
                                            const DeviceVector& ap) override {
    const CudaVector& s = state_of(state);
    CudaVector &xv = cu_vec(x), &rv = cu_vec(r), &zv = cu_vec(z);
    const CudaVector &pv = velocity_sized(p), &qv = velocity_sized(ap);
    velocity_sized(x);  // size checks
    velocity_sized(r);
    ensure_size(zv, sys_.n);
    if (sys_.n == 0) return {0.0, 0.0};
    const void* blocks = kept_diagonal(s, h);
    const std::int64_t groups = devpack::reduce_groups(sys_.n, devpack::kReduceWg);
    check(k_.cg_advance_partial(sys_, blocks, alpha, xv.buf.ptr, rv.buf.ptr, zv.buf.ptr, pv.buf.ptr, qv.buf.ptr, groups,
                                partials()),
          "cg_advance kernel");
    return devpack::fold_two_sums(read_partials<double>(2 * groups), groups);
  }

  // The CG loop with its scalars on the device (dr_cg.h): five launches an iteration and
  // no host wait until cg_outcome.
  void cg_start(const CgLoop& loop) override {
    const std::array<double, devpack::kCgScalars> scalars = devpack::cg_scalars_of(loop);
    constexpr std::size_t kCgBytes = devpack::kCgScalars * sizeof(double);
    if (!cg_scalars_.ptr) cg_scalars_ = DeviceBuffer(nullptr, kCgBytes, "CG scalars");
    check(cudaMemcpy(cg_scalars_.ptr, scalars.data(), kCgBytes, cudaMemcpyHostToDevice),
          "cudaMemcpy (CG scalars)");
    cg_outcome_ = devpack::cg_outcome_of(scalars.data());
    cg_queued_ = false;
  }
  void cg_iterate(const DeviceVector& state, double h, DeviceVector& x, DeviceVector& r, DeviceVector& z,
                  DeviceVector& p, DeviceVector& ap, std::int64_t count) override {
    const CudaVector& s = state_of(state);
    CudaVector &xv = cu_vec(x), &rv = cu_vec(r), &zv = cu_vec(z), &pv = cu_vec(p), &qv = cu_vec(ap);
    for (const CudaVector* v : {&xv, &rv, &pv}) velocity_sized(*v);  // size checks
    ensure_size(zv, sys_.n);
    ensure_size(qv, sys_.n);
    if (sys_.n == 0 || count <= 0 || cg_outcome_.stop != CgStop::Running) return;
    const void* blocks = kept_diagonal(s, h);
    const std::int64_t groups = devpack::reduce_groups(sys_.n, devpack::kReduceWg);
    for (std::int64_t k = 0; k < count; ++k)
      check(k_.cg_loop_iteration(sys_, s.buf.ptr, h, blocks, xv.buf.ptr, rv.buf.ptr, zv.buf.ptr, pv.buf.ptr,
                                 qv.buf.ptr, static_cast<double*>(cg_scalars_.ptr), groups, partials()),
            "CG iteration kernels");
    cg_queued_ = true;
  }
  CgOutcome cg_outcome() override {
    if (cg_queued_) {
      double scalars[devpack::kCgScalars];
      check(cudaMemcpy(scalars, cg_scalars_.ptr, sizeof scalars, cudaMemcpyDeviceToHost), "cudaMemcpy (CG scalars)");
      cg_outcome_ = devpack::cg_outcome_of(scalars);
      cg_queued_ = false;
    }
    return cg_outcome_;
  }

  // The preconditioner's diagonal blocks of (state, h) (dr_implicit_diagonal_slot), built
  // when a solve first asks and kept while the state's stamp and h are unchanged: every
  // CG iteration's preconditioning then reads 3 entries a slot instead of every spring.
  const void* kept_diagonal(const CudaVector& s, double h) {
    if (diagonal_.ptr && diagonal_stamp_ == s.stamp() && diagonal_h_ == h) return diagonal_.ptr;
    if (!diagonal_.ptr) diagonal_ = zeroed(3 * sys_.n);
    check(k_.implicit_diagonal(sys_, s.buf.ptr, h, diagonal_.ptr), "implicit_diagonal kernel");
    diagonal_stamp_ = s.stamp();
    diagonal_h_ = h;
    return diagonal_.ptr;
  }

  void implicit_update(DeviceVector& state, const DeviceVector& dv, double h) override {
    CudaVector& s = state_of(state);
    const CudaVector& d = velocity_sized(dv);
    if (sys_.n > 0) check(k_.implicit_update(sys_, s.buf.ptr, d.buf.ptr, h), "implicit_update kernel");
  }

  // ---- particle ids ------------------------------------------------------------------
  void download_ids(std::vector<std::int64_t>& ids) override {
    ids.assign(static_cast<std::size_t>(sys_.n), -1);
    if (sys_.n > 0)
      check(cudaMemcpy(ids.data(), ids_.ptr, ids.size() * sizeof(std::int64_t), cudaMemcpyDeviceToHost),
            "cudaMemcpy (ids)");
  }

  void kill_ids(DeviceVector& state, const std::vector<std::int64_t>& sorted_ids) override {
    CudaVector& s = state_of(state);
    if (sorted_ids.empty() || sys_.n == 0) return;
    const void* buf = staging_.upload(stream_, sorted_ids.data(), sorted_ids.size() * sizeof(std::int64_t), "kill ids");
    check(k_.kill_ids(sys_, s.buf.ptr, static_cast<const std::int64_t*>(buf),
                      static_cast<std::int64_t>(sorted_ids.size())),
          "kill_ids kernel");
  }

  // ---- broad phase: keys -> CUB sort -> cell ranges -> reorder, no host sync ----------
  void grid_keys(const DeviceVector& state) override {
    require_contacts("grid_keys");
    const CudaVector& s = state_of(state);
    if (c_.mode == kBrute) return;
    cur_ = 0;
    keys_done_ = true;
    check(k_.grid_keys(sys_, s.buf.ptr, keys(cur_), index(cur_)), "grid_keys kernel");
    ccur_ = 0;
    if (c_.cm > 0) check(k_.cloth_grid_keys(sys_, s.buf.ptr, ckey(0), cindex(0)), "cloth_grid_keys kernel");
  }

  void grid_sort() override {
    require_contacts("grid_sort");
    if (c_.mode == kBrute || c_.m == 0 || !keys_done_) return;
    std::uint32_t* k[2] = {keys(0), keys(1)};
    std::int32_t* v[2] = {index(0), index(1)};
    check(cuda::sort_pairs(stream_, sort_temp_.ptr, sort_temp_bytes_, k, v, &cur_, c_.m, c_.end_bit),
          "cub::DeviceRadixSort::SortPairs");
    if (c_.cm > 0) {
      std::uint32_t* ck[2] = {ckey(0), ckey(1)};
      std::int32_t* cv[2] = {cindex(0), cindex(1)};
      check(cuda::sort_pairs(stream_, sort_temp_.ptr, sort_temp_bytes_, ck, cv, &ccur_, c_.cm, c_.end_bit),
            "cub::DeviceRadixSort::SortPairs (cloth)");
      sys_.cloth_index = cindex(ccur_);
    }
  }

  void grid_cells() override {
    require_contacts("grid_cells");
    if (c_.mode == kBrute) return;
    const std::size_t bytes = static_cast<std::size_t>(c_.key_count) * sizeof(std::int32_t);
    check(cudaMemsetAsync(ranges_.ptr, 0, 2 * bytes, stream_), "cudaMemsetAsync (cell starts and ends)");
    if (keys_done_) check(k_.grid_cells(sys_, keys(cur_)), "grid_cells kernel");
    if (c_.cm > 0) {
      check(cudaMemsetAsync(cranges_.ptr, 0, 2 * bytes, stream_), "cudaMemsetAsync (cloth cell starts and ends)");
      if (keys_done_) check(k_.cloth_grid_cells(sys_, ckey(ccur_)), "cloth_grid_cells kernel");
    }
    built_ = true;
  }

  void grid_reorder(DeviceVector& state) override {
    require_contacts("grid_reorder");
    CudaVector& s = state_of(state);
    if (c_.mode == kBrute || c_.m == 0 || !keys_done_) return;
    check(k_.grid_reorder(sys_, s.buf.ptr, index(cur_), reorder_scratch()), "grid_reorder kernel");
    take_reordered(s);
  }

  // The four ops above in one launch where the system is small enough for one thread
  // block (kernels_body.cuh k_small_broad_phase): at 10^3 spheres the five launches of the
  // composition (keys, sort, memset, cells, reorder) cost more than their work. The same
  // keys, order, ranges and reordered arrays. Not with a cloth grid (its own keys and sort).
  void broad_phase(DeviceVector& state) override {
    if (!one_block_broad_phase()) {
      Backend::broad_phase(state);
      return;
    }
    CudaVector& s = state_of(state);
    cur_ = 0;  // sorted in place
    keys_done_ = true;
    check(k_.small_broad_phase(sys_, s.buf.ptr, keys(0), index(0), reorder_scratch(), c_.end_bit),
          "small_broad_phase kernel");
    built_ = true;
    take_reordered(s);
  }
  bool one_block_broad_phase() const {
    // Bounds keep the one block's loops short: the cleared ranges (key_count) and the
    // copied slots (capacity, the unsorted ones included).
    constexpr std::int64_t kMaxKeys = 1 << 16, kMaxSlots = 4 * cuda::kSmallSortPairs;
    return c_.enabled && c_.mode != kBrute && c_.m > 0 && c_.m <= cuda::kSmallSortPairs && c_.cm == 0 &&
           c_.key_count <= kMaxKeys && sys_.n <= kMaxSlots;
  }
  cuda::ReorderScratch reorder_scratch() {
    cuda::ReorderScratch tmp;
    tmp.state = tmp_state_.ptr;
    tmp.radius = tmp_radius_.ptr;
    tmp.ids = static_cast<std::int64_t*>(tmp_ids_.ptr);
    tmp.cells = static_cast<std::int32_t*>(tmp_cells_.ptr);
    return tmp;
  }
  // The reordered copies become the arrays; the old ones are the next reorder's scratch.
  void take_reordered(CudaVector& s) {
    std::swap(s.buf, tmp_state_);
    std::swap(radius_, tmp_radius_);
    std::swap(ids_, tmp_ids_);
    std::swap(cells_, tmp_cells_);
    sys_.radius = radius_.ptr;
    sys_.ids = static_cast<std::int64_t*>(ids_.ptr);
    sys_.cells = static_cast<std::int32_t*>(cells_.ptr);
  }

  // ---- sphere-sphere contacts ----------------------------------------------------------
  std::int64_t count_contacts(const DeviceVector& state, std::vector<std::array<std::int64_t, 2>>* id_pairs) override {
    require_grid("count_contacts");
    const CudaVector& s = state_of(state);
    if (id_pairs) id_pairs->clear();
    if (c_.m == 0) return 0;
    std::int32_t* counts = static_cast<std::int32_t*>(counts_.ptr);
    check(k_.contact_count(sys_, s.buf.ptr, 0, counts), "contact_count kernel");
    const std::int64_t groups = devpack::reduce_groups(c_.m, devpack::kReduceWg);
    check(k_.count_sum_partial(stream_, c_.m, counts, groups, static_cast<long long*>(partial_.ptr)), "count_sum kernel");
    std::int64_t total = 0;
    for (long long v : read_partials<long long>(groups)) total += v;
    std::vector<std::int32_t> pairs;
    if (id_pairs && total > 0)
      read_pairs(counts, c_.m, total, pairs, [&](const std::int64_t* off, std::int32_t* out) {
        check(k_.contact_pairs(sys_, s.buf.ptr, off, out), "contact_pairs kernel");
      });
    if (c_.cm > 0) {  // cloth-particle pairs, each once from its cloth vertex
      std::int32_t* cc = static_cast<std::int32_t*>(ccount_.ptr);
      check(k_.cross_counts(sys_, s.buf.ptr, 0, 0, cc, static_cast<std::int32_t*>(capproach_.ptr)),
            "cross_counts kernel");
      const std::int64_t cgroups = devpack::reduce_groups(c_.cm, devpack::kReduceWg);
      check(k_.count_sum_partial(stream_, c_.cm, cc, cgroups, static_cast<long long*>(partial_.ptr)),
            "count_sum kernel");
      std::int64_t cross = 0;
      for (long long v : read_partials<long long>(cgroups)) cross += v;
      total += cross;
      if (id_pairs && cross > 0)
        read_pairs(cc, c_.cm, cross, pairs, [&](const std::int64_t* off, std::int32_t* out) {
          check(k_.cross_pairs(sys_, s.buf.ptr, off, out), "cross_pairs kernel");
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
    CudaVector& s = state_of(state);
    if (c_.m == 0) return;
    std::int32_t* counts = static_cast<std::int32_t*>(counts_.ptr);
    std::int32_t* approach = static_cast<std::int32_t*>(approach_.ptr);
    for (int it = 0; it < c_.iterations; ++it) {
      // Jacobi: the sweep reads the state as it was at its start.
      check(cudaMemcpyAsync(old_state_.ptr, s.buf.ptr, bytes_of(2 * sys_.n), cudaMemcpyDeviceToDevice, stream_),
            "cudaMemcpyAsync (contact sweep)");
      check(k_.impulse_counts(sys_, old_state_.ptr, counts, approach), "impulse_counts kernel");
      std::int32_t* cc = static_cast<std::int32_t*>(ccount_.ptr);
      std::int32_t* ca = static_cast<std::int32_t*>(capproach_.ptr);
      if (c_.cm > 0) {  // the counts of both sides include the cloth-particle contacts
        check(k_.cross_counts(sys_, old_state_.ptr, 0, 0, cc, ca), "cross_counts kernel");
        check(k_.cross_counts(sys_, old_state_.ptr, 1, 1, counts, approach), "cross_counts kernel");
      }
      check(k_.impulse_sweep(sys_, old_state_.ptr, s.buf.ptr, counts, approach), "impulse_sweep kernel");
      if (c_.cm > 0) {
        check(k_.cross_impulse(sys_, old_state_.ptr, s.buf.ptr, 0, cc, ca, counts, approach), "cross_impulse kernel");
        check(k_.cross_impulse(sys_, old_state_.ptr, s.buf.ptr, 1, counts, approach, cc, ca), "cross_impulse kernel");
      }
    }
  }

  // ---- cloth self-collision ------------------------------------------------------------
  // Per sweep, all on the stream (no host sync): compact start state + keys, CUB sort,
  // cell ranges, counts, corrections (kernels/cuda/kernels_self_collision.cuh).
  void resolve_self_collisions(DeviceVector& state) override {
    CudaVector& s = state_of(state);
    if (sc_.m == 0) return;
    const std::size_t range_bytes = (static_cast<std::size_t>(sc_.mask) + 1) * sizeof(std::int32_t);
    for (int it = 0; it < sc_.iterations; ++it) {
      int cur = 0;
      std::uint32_t* k[2] = {static_cast<std::uint32_t*>(sc_keys_[0].ptr), static_cast<std::uint32_t*>(sc_keys_[1].ptr)};
      std::int32_t* v[2] = {static_cast<std::int32_t*>(sc_index_[0].ptr), static_cast<std::int32_t*>(sc_index_[1].ptr)};
      check(k_.self_keys(sys_, sa_, s.buf.ptr, k[cur], v[cur]), "self_keys kernel");
      check(cuda::sort_pairs(stream_, sc_sort_temp_.ptr, sc_sort_temp_bytes_, k, v, &cur, sc_.m, sc_.end_bit),
            "cub::DeviceRadixSort::SortPairs (self-collision)");
      check(cudaMemsetAsync(sa_.cell_start, 0, range_bytes, stream_), "cudaMemsetAsync (self-collision cell starts)");
      check(cudaMemsetAsync(sa_.cell_end, 0, range_bytes, stream_), "cudaMemsetAsync (self-collision cell ends)");
      check(k_.self_cells(sys_, sa_, k[cur]), "self_cells kernel");
      check(k_.self_counts(sys_, sa_, v[cur]), "self_counts kernel");
      check(k_.self_sweep(sys_, sa_, v[cur], s.buf.ptr), "self_sweep kernel");
    }
  }

 private:
  static constexpr int kBrute = 2;  // PackedContacts::mode of BroadPhase::BruteForce

  // Self-collision buffers (CUB's scratch included), allocated once.
  void init_self_collision(const SystemDesc& desc) {
    sc_ = devpack::pack_self_collision(desc);
    sa_ = cuda::SelfArgs{};
    for (auto* b : {&sc_slots_, &sc_radius_, &sc_excl_offsets_, &sc_excl_, &sc_old_, &sc_keys_[0], &sc_keys_[1],
                    &sc_index_[0], &sc_index_[1], &sc_cells_, &sc_start_, &sc_end_, &sc_counts_, &sc_approach_,
                    &sc_sort_temp_})
      *b = DeviceBuffer();
    sc_sort_temp_bytes_ = 0;
    if (sc_.m == 0) return;
    const auto m = static_cast<std::size_t>(sc_.m);
    sc_slots_ = DeviceBuffer(sc_.slots.data(), sc_.slots.size() * sizeof(std::int32_t), "self-collision slots");
    sc_radius_ = reals(sc_.radius, "self-collision radii");
    sc_excl_offsets_ = DeviceBuffer(sc_.exclusion_offsets.data(), sc_.exclusion_offsets.size() * sizeof(std::int64_t),
                                    "self-collision exclusion offsets");
    sc_excl_ = DeviceBuffer(sc_.exclusions.data(), sc_.exclusions.size() * sizeof(std::int32_t),
                            "self-collision exclusions");
    sc_old_ = DeviceBuffer(nullptr, bytes_of(2 * sc_.m), "self-collision sweep state");
    for (int q = 0; q < 2; ++q) {
      sc_keys_[q] = DeviceBuffer(nullptr, m * sizeof(std::uint32_t), "self-collision cell keys");
      sc_index_[q] = DeviceBuffer(nullptr, m * sizeof(std::int32_t), "self-collision key indices");
    }
    sc_cells_ = DeviceBuffer(nullptr, m * 4 * sizeof(std::int32_t), "self-collision cell coordinates");
    const std::size_t table = static_cast<std::size_t>(sc_.mask) + 1;
    sc_start_ = DeviceBuffer(nullptr, table * sizeof(std::int32_t), "self-collision cell starts");
    sc_end_ = DeviceBuffer(nullptr, table * sizeof(std::int32_t), "self-collision cell ends");
    sc_counts_ = DeviceBuffer(nullptr, m * sizeof(std::int32_t), "self-collision contact counts");
    sc_approach_ = DeviceBuffer(nullptr, m * sizeof(std::int32_t), "self-collision approaching counts");
    check(cuda::sort_pairs_temp_bytes(sc_.m, sc_.end_bit, &sc_sort_temp_bytes_),
          "cub::DeviceRadixSort::SortPairs (self-collision scratch size)");
    sc_sort_temp_ = DeviceBuffer(nullptr, std::max<std::size_t>(1, sc_sort_temp_bytes_), "self-collision sort scratch");
    sa_.m = sc_.m;
    sa_.mask = sc_.mask;
    sa_.inv_cell = devpack::inverse_cell(sc_.cell_size, dbl_);
    sa_.slots = static_cast<const std::int32_t*>(sc_slots_.ptr);
    sa_.radius = sc_radius_.ptr;
    sa_.exclusion_offsets = static_cast<const std::int64_t*>(sc_excl_offsets_.ptr);
    sa_.exclusions = static_cast<const std::int32_t*>(sc_excl_.ptr);
    sa_.old = sc_old_.ptr;
    sa_.cells = static_cast<std::int32_t*>(sc_cells_.ptr);
    sa_.cell_start = static_cast<std::int32_t*>(sc_start_.ptr);
    sa_.cell_end = static_cast<std::int32_t*>(sc_end_.ptr);
    sa_.count = static_cast<std::int32_t*>(sc_counts_.ptr);
    sa_.approach = static_cast<std::int32_t*>(sc_approach_.ptr);
  }

  void require_contacts(const char* op) const {
    if (!c_.enabled) throw Error(ExitCode::Failure, std::string("cuda: ") + op + ": contacts are off in this system");
  }
  void require_grid(const char* op) const {
    require_contacts(op);
    if (c_.mode != kBrute && !built_)
      throw Error(ExitCode::Failure, std::string("cuda: ") + op + ": no grid yet (call broad_phase first)");
  }
  void* grid_ptr(const DeviceBuffer& b) const { return b.ptr ? b.ptr : dummy_.ptr; }
  std::uint32_t* ckey(int q) { return static_cast<std::uint32_t*>(ckeys_[q].ptr); }
  std::int32_t* cindex(int q) { return static_cast<std::int32_t*>(cindex_[q].ptr); }
  // Appends the slot pairs a pairs kernel writes (one gather per own position, from the
  // per-position counts on the device) to `pairs`.
  template <typename WritePairs>
  void read_pairs(const std::int32_t* counts, std::int64_t m, std::int64_t total, std::vector<std::int32_t>& pairs,
                  WritePairs write) {
    std::vector<std::int32_t> per(static_cast<std::size_t>(m));
    check(cudaMemcpy(per.data(), counts, per.size() * sizeof(std::int32_t), cudaMemcpyDeviceToHost),
          "cudaMemcpy (contact counts)");
    std::vector<std::int64_t> offsets(per.size());
    std::int64_t run = 0;
    for (std::size_t k = 0; k < per.size(); ++k) offsets[k] = run, run += per[k];
    DeviceBuffer off(offsets.data(), offsets.size() * sizeof(std::int64_t), "contact pair offsets");
    DeviceBuffer out(nullptr, static_cast<std::size_t>(total) * 2 * sizeof(std::int32_t), "contact pairs");
    write(static_cast<const std::int64_t*>(off.ptr), static_cast<std::int32_t*>(out.ptr));
    const std::size_t at = pairs.size();
    pairs.resize(at + static_cast<std::size_t>(total) * 2);
    check(cudaMemcpy(pairs.data() + at, out.ptr, static_cast<std::size_t>(total) * 2 * sizeof(std::int32_t),
                     cudaMemcpyDeviceToHost),
          "cudaMemcpy (contact pairs)");
  }
  std::uint32_t* keys(int q) { return static_cast<std::uint32_t*>(keys_buf_[q].ptr); }
  std::int32_t* index(int q) { return static_cast<std::int32_t*>(index_buf_[q].ptr); }

  std::size_t bytes_of(std::int64_t count) const { return static_cast<std::size_t>(count) * 4 * k_.real_size; }

  // Zero-filled like the cpu backend's vectors.
  DeviceBuffer zeroed(std::int64_t count) {
    if (count < 0) throw Error(ExitCode::Failure, "cuda: negative vector size");
    DeviceBuffer b(nullptr, bytes_of(count), "a state vector");
    if (b.ptr) check(cudaMemsetAsync(b.ptr, 0, bytes_of(count), stream_), "cudaMemsetAsync");
    return b;
  }
  void ensure_size(CudaVector& v, std::int64_t count) {
    if (v.count == count) return;
    v.buf = zeroed(count);
    v.count = count;
  }
  DeviceBuffer reals(const std::vector<double>& v, const char* what) {
    const std::vector<unsigned char> bytes = devpack::to_device_reals(v, dbl_);
    return DeviceBuffer(bytes.data(), bytes.size(), what);
  }
  double* partials() { return static_cast<double*>(partial_.ptr); }
  template <typename T>
  std::vector<T> read_partials(std::int64_t groups) {
    std::vector<T> out(static_cast<std::size_t>(groups));
    check(cudaMemcpy(out.data(), partial_.ptr, out.size() * sizeof(T), cudaMemcpyDeviceToHost),
          "cudaMemcpy (reduction partials)");
    return out;
  }

  CudaVector& state_of(DeviceVector& v) {
    devpack::require_state("cuda", v, sys_.n);
    return cu_vec(v);
  }
  const CudaVector& state_of(const DeviceVector& v) const {
    devpack::require_state("cuda", v, sys_.n);
    return cu_vec(v);
  }
  const CudaVector& velocity_sized(const DeviceVector& v) const {
    devpack::require_velocity_sized("cuda", v, sys_.n);
    return cu_vec(v);
  }

  Precision precision_;
  bool dbl_;
  const cuda::Kernels& k_;
  cudaStream_t stream_ = nullptr;
  std::vector<cudaEvent_t> marks_;  // stage-timing timestamps (record_mark), grown on demand
  // The queued instability check: its partials in pinned memory, and when they land.
  void* check_host_ = nullptr;
  cudaEvent_t check_done_ = nullptr;
  std::int64_t check_groups_ = 0;
  int device_ = 0;
  std::string device_name_;
  std::size_t n_emitters_ = 0;
  cuda::SystemArgs sys_;
  DeviceBuffer offsets_, other_, params_, planes_, spheres_, emitters_, seeds_, radius_, partial_;
  DeviceBuffer boxes_, ids_, tri_v_, tri_param_, tri_offsets_, vertex_tris_, dummy_;
  StagingBuffer staging_;  // spawn records and kill lists
  // Broad phase and contacts: (keys, index) ping-pong pairs for CUB, keys_buf_[cur_]
  // current; cells per sortable position; start/end per key; reorder and sweep scratch.
  devpack::PackedContacts c_;
  bool built_ = false, keys_done_ = false;
  int cur_ = 0;
  std::size_t sort_temp_bytes_ = 0;
  DeviceBuffer keys_buf_[2], index_buf_[2], cells_, tmp_cells_, ranges_, tmp_state_, tmp_radius_, tmp_ids_,
      counts_, approach_, old_state_, sort_temp_;
  // Cloth self-collision: static per-vertex data, the compact sweep state, the grid's
  // (keys, index) ping-pong pairs for CUB, cells per vertex, start/end per key, counts.
  devpack::PackedSelfCollision sc_;
  cuda::SelfArgs sa_;
  std::size_t sc_sort_temp_bytes_ = 0;
  DeviceBuffer sc_slots_, sc_radius_, sc_excl_offsets_, sc_excl_, sc_old_, sc_keys_[2], sc_index_[2], sc_cells_,
      sc_start_, sc_end_, sc_counts_, sc_approach_, sc_sort_temp_;
  // Cloth against free particles (c_.cm > 0): the cloth vertices' grid (ckeys_[ccur_]
  // current), per cloth vertex its impulse-sweep counts.
  int ccur_ = 0;
  DeviceBuffer ckeys_[2], cindex_[2], ccells_, cranges_, ccount_, capproach_;
  // Implicit Euler's kept preconditioner blocks (kept_diagonal): of the state with this
  // stamp (0: none) and this h.
  DeviceBuffer diagonal_;
  std::uint64_t diagonal_stamp_ = 0;
  double diagonal_h_ = 0.0;
  // The CG loop's scalars on the device (devpack::kCg*), and the host's last look at them.
  DeviceBuffer cg_scalars_;
  CgOutcome cg_outcome_;
  bool cg_queued_ = false;  // iterations queued since the last look
};

}  // namespace

std::unique_ptr<Backend> make_cuda_backend(Precision precision) { return std::make_unique<CudaBackend>(precision); }

BackendAvailability probe_cuda() {
  BackendAvailability a;
  a.name = "cuda";
  int count = 0;
  const cudaError_t e = cudaGetDeviceCount(&count);
  if (e != cudaSuccess) {
    cudaGetLastError();
    a.reason = cudaGetErrorString(e);  // e.g. "no CUDA-capable device is detected"
    return a;
  }
  if (count == 0) {
    a.reason = "no CUDA-capable device is detected";
    return a;
  }
  for (int d = 0; d < count; ++d) {
    cudaDeviceProp prop{};
    if (cudaGetDeviceProperties(&prop, d) == cudaSuccess)
      a.devices.push_back(std::string(prop.name) + " (sm_" + std::to_string(prop.major) + std::to_string(prop.minor) +
                          ")");
  }
  a.available = !a.devices.empty();
  if (!a.available) a.reason = "no CUDA device could be queried";
  return a;
}

}  // namespace drape
