// The CUDA adapter: the device layer's ComputeContext over the CUDA runtime API only
// (cudart_static, never libcuda), so a binary built with it starts on machines without a
// driver and reports why at run time. The kernels are kernels/cuda/kernels_f{32,64}.cu,
// one launch table per precision; every launch, copy and fill goes to one stream of ours.
#include <cuda_runtime_api.h>
#include <dlfcn.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "backends/cuda/cuda_staging.hpp"
#include "backends/device/compute_context.hpp"
#include "backends/device/device_backend.hpp"
#include "backends/device_errors.hpp"
#include "backends/registry.hpp"
#include "drape/error.hpp"
#include "kernels/common/dr_constants.h"
#include "kernels/cuda/cuda_kernels.hpp"

namespace drape {
namespace cuda {
namespace {

// Whether an NVIDIA driver is installed: the kernel module announces itself in /proc,
// and where it does not (WSL, some containers) the user-space driver libcuda.so.1 can
// still be loaded. Only asked after a failure, so the dlopen costs a normal run nothing.
bool nvidia_driver_present() {
  std::error_code ec;
  if (std::filesystem::exists("/proc/driver/nvidia/version", ec)) return true;
  void* libcuda = ::dlopen("libcuda.so.1", RTLD_LAZY | RTLD_LOCAL);
  if (libcuda == nullptr) return false;
  ::dlclose(libcuda);
  return true;
}

// Why cudaGetDeviceCount failed, in words a user can act on. The static runtime answers
// cudaErrorInsufficientDriver ("CUDA driver version is insufficient for CUDA runtime
// version") both for an old driver and for none at all; only the first is about versions.
std::string device_count_failure(cudaError_t e) {
  if (e == cudaErrorInsufficientDriver && !nvidia_driver_present())
    return "no NVIDIA driver found (install the NVIDIA driver to use --backend cuda)";
  return cudaGetErrorString(e);  // e.g. "no CUDA-capable device is detected"
}

class CudaContext final : public device::ComputeContext {
 public:
  explicit CudaContext(Precision precision)
      : dbl_(precision == Precision::Float64), table_(dbl_ ? kernel_table_f64() : kernel_table_f32()) {
    int count = 0;
    const cudaError_t e = cudaGetDeviceCount(&count);
    if (e != cudaSuccess) {
      cudaGetLastError();
      throw Error(ExitCode::Failure, "cuda: no usable device: " + device_count_failure(e));
    }
    if (count == 0) throw Error(ExitCode::Failure, "cuda: no CUDA-capable device is detected");
    int device = 0;
    check(cudaGetDevice(&device), "cudaGetDevice");
    cudaDeviceProp prop{};
    check(cudaGetDeviceProperties(&prop, device), "cudaGetDeviceProperties");
    device_name_ = std::string(prop.name) + " (sm_" + std::to_string(prop.major) + std::to_string(prop.minor) + ", " +
                   std::to_string(prop.totalGlobalMem >> 20) + " MiB)";
    // A blocking stream of our own: capturable into a CUDA graph (the legacy default
    // stream is not), and still ordered with the synchronous cudaMemcpy calls below.
    check(cudaStreamCreate(&stream_), "cudaStreamCreate");
  }
  ~CudaContext() override {  // errors at teardown are ignored on purpose
    for (cudaEvent_t e : marks_) cudaEventDestroy(e);
    if (read_done_) cudaEventSynchronize(read_done_), cudaEventDestroy(read_done_);
    if (read_host_) cudaFreeHost(read_host_);
    staging_.reset();
    if (sort_temp_) cudaFree(sort_temp_);
    if (stream_) cudaStreamDestroy(stream_);
  }
  CudaContext(const CudaContext&) = delete;
  CudaContext& operator=(const CudaContext&) = delete;

  std::string api() const override { return "cuda"; }
  std::string device() const override { return device_name_; }
  bool real_is_double() const override { return dbl_; }
  bool acc_is_double() const override { return true; }  // every CUDA device has fp64
  int reduce_wg() const override { return DR_REDUCE_WG; }

  // ---- memory ------------------------------------------------------------------------------
  void* allocate(std::size_t bytes, const char* what) override { return device_alloc(bytes, what); }
  void release(void* handle) noexcept override {
    if (handle) cudaFree(handle);
  }
  void write(void* dst, const void* src, std::size_t bytes, const char* what) override {
    if (bytes) check(cudaMemcpy(dst, src, bytes, cudaMemcpyHostToDevice), what);
  }
  void read(void* dst, const void* src, std::size_t bytes, const char* what) override {
    if (bytes) check(cudaMemcpy(dst, src, bytes, cudaMemcpyDeviceToHost), what);
  }
  void copy(void* dst, const void* src, std::size_t bytes, const char* what) override {
    if (bytes) check(cudaMemcpyAsync(dst, src, bytes, cudaMemcpyDeviceToDevice, stream_), what);
  }
  void fill_zero(void* dst, std::size_t bytes, const char* what) override {
    if (bytes) check(cudaMemsetAsync(dst, 0, bytes, stream_), what);
  }
  void* stage(const void* src, std::size_t bytes, const char* what) override {
    return staging_->upload(stream_, src, bytes, what);
  }

  // ---- launches ------------------------------------------------------------------------------
  void launch(device::KernelId kernel, std::int64_t items, const device::KernelArg* args, int count) override {
    if (items <= 0) return;
    const auto blocks = static_cast<unsigned>((items + DR_ELEMENT_WG - 1) / DR_ELEMENT_WG);
    enqueue(kernel, blocks, DR_ELEMENT_WG, args, count);
  }
  void launch_groups(device::KernelId kernel, std::int64_t groups, const device::KernelArg* args,
                     int count) override {
    if (groups > 0) enqueue(kernel, static_cast<unsigned>(groups), DR_REDUCE_WG, args, count);
  }

  // ---- the sort: CUB (kernels_sort.cu) -------------------------------------------------------
  void reserve_sort(std::int64_t m, int end_bit) override {
    if (m <= 0 || end_bit <= 0) return;
    std::size_t bytes = 0;
    check(sort_pairs_temp_bytes(m, end_bit, &bytes), "cub::DeviceRadixSort::SortPairs (scratch size)");
    bytes = std::max<std::size_t>(1, bytes);
    if (bytes <= sort_temp_bytes_) return;
    if (sort_temp_) cudaFree(sort_temp_), sort_temp_ = nullptr, sort_temp_bytes_ = 0;
    sort_temp_ = device_alloc(bytes, "radix sort scratch");
    sort_temp_bytes_ = bytes;
  }
  void sort_pairs(void* keys[2], void* values[2], int& current, std::int64_t m, int end_bit) override {
    reserve_sort(m, end_bit);  // grows only where initialize() reserved too little
    std::uint32_t* k[2] = {static_cast<std::uint32_t*>(keys[0]), static_cast<std::uint32_t*>(keys[1])};
    std::int32_t* v[2] = {static_cast<std::int32_t*>(values[0]), static_cast<std::int32_t*>(values[1])};
    check(cuda::sort_pairs(stream_, sort_temp_, sort_temp_bytes_, k, v, &current, m, end_bit),
          "cub::DeviceRadixSort::SortPairs");
  }
  std::int64_t one_block_sort_limit() const override { return kSmallSortPairs; }

  // ---- the queued read: into pinned memory, an event says when it is there ----------------------
  void queue_read(const void* src, std::size_t bytes) override {
    if (read_done_) check(cudaEventSynchronize(read_done_), "cudaEventSynchronize (queued read)");
    else check(cudaEventCreateWithFlags(&read_done_, cudaEventDisableTiming), "cudaEventCreate (queued read)");
    if (bytes > read_bytes_) {
      if (read_host_) cudaFreeHost(read_host_), read_host_ = nullptr, read_bytes_ = 0;
      check(cudaMallocHost(&read_host_, bytes), "cudaMallocHost (queued read)");
      read_bytes_ = bytes;
    }
    if (!bytes) return;
    check(cudaMemcpyAsync(read_host_, src, bytes, cudaMemcpyDeviceToHost, stream_), "cudaMemcpyAsync (queued read)");
    check(cudaEventRecord(read_done_, stream_), "cudaEventRecord (queued read)");
  }
  const void* take_read() override {
    if (read_done_) check(cudaEventSynchronize(read_done_), "cudaEventSynchronize (queued read)");
    return read_host_;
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
    if (from >= marks_.size() || to >= marks_.size() ||
        cudaEventElapsedTime(&ms, marks_[from], marks_[to]) != cudaSuccess) {
      cudaGetLastError();
      return 0.0;
    }
    return 1e-3 * static_cast<double>(ms);
  }

 private:
  // The arguments, each converted to the kernel's type in a slot of its own (aligned for
  // the widest, a 32-byte double4), and cudaLaunchKernel's array of pointers to them.
  void enqueue(device::KernelId kernel, unsigned blocks, unsigned threads, const device::KernelArg* args, int count) {
    struct alignas(32) Slot {
      unsigned char bytes[32];
    };
    std::array<Slot, device::ArgList::kMax> slots;
    std::array<void*, device::ArgList::kMax> pointers{};
    for (int i = 0; i < count; ++i) {
      unsigned char* to = slots[static_cast<std::size_t>(i)].bytes;
      pointers[static_cast<std::size_t>(i)] = to;
      const device::KernelArg& a = args[i];
      using Kind = device::KernelArg::Kind;
      switch (a.kind) {
        case Kind::Buffer:
          std::memcpy(to, &a.buffer, sizeof(void*));
          break;
        case Kind::Int32: {
          const auto v = static_cast<std::int32_t>(a.integer);
          std::memcpy(to, &v, sizeof v);
          break;
        }
        case Kind::Int64:
          std::memcpy(to, &a.integer, sizeof a.integer);
          break;
        case Kind::UInt32: {
          const auto v = static_cast<std::uint32_t>(a.integer);
          std::memcpy(to, &v, sizeof v);
          break;
        }
        case Kind::Acc:  // dr_acc is double on CUDA
          std::memcpy(to, &a.real[0], sizeof(double));
          break;
        case Kind::Real:
        case Kind::Real4: {
          const int n = a.kind == Kind::Real ? 1 : 4;
          if (dbl_) {
            std::memcpy(to, a.real, static_cast<std::size_t>(n) * sizeof(double));
          } else {
            float f[4];
            for (int c = 0; c < n; ++c) f[c] = static_cast<float>(a.real[c]);
            std::memcpy(to, f, static_cast<std::size_t>(n) * sizeof(float));
          }
          break;
        }
      }
    }
    const cudaError_t e = cudaLaunchKernel(table_[static_cast<int>(kernel)], dim3(blocks), dim3(threads),
                                           pointers.data(), 0, stream_);
    if (e != cudaSuccess) check(e, (std::string("launching ") + device::kernel_name(kernel)).c_str());
  }

  bool dbl_;
  const void* const* table_;  // kernel addresses by KernelId
  std::string device_name_;
  cudaStream_t stream_ = nullptr;
  std::unique_ptr<StagingBuffer> staging_ = std::make_unique<StagingBuffer>();  // stage()
  void* sort_temp_ = nullptr;  // CUB's scratch, for the largest reserved sort
  std::size_t sort_temp_bytes_ = 0;
  void* read_host_ = nullptr;  // pinned: the queued read's destination
  std::size_t read_bytes_ = 0;
  cudaEvent_t read_done_ = nullptr;
  std::vector<cudaEvent_t> marks_;  // stage-timing timestamps (record_mark), grown on demand
};

}  // namespace
}  // namespace cuda

std::unique_ptr<Backend> make_cuda_backend(Precision precision) {
  return device::make_device_backend<cuda::CudaContext>(precision);
}

BackendAvailability probe_cuda() {
  BackendAvailability a;
  a.name = "cuda";
  int count = 0;
  const cudaError_t e = cudaGetDeviceCount(&count);
  if (e != cudaSuccess) {
    cudaGetLastError();
    a.reason = cuda::device_count_failure(e);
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
