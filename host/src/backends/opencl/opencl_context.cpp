// The OpenCL adapter: the device layer's ComputeContext over the OpenCL 1.2 C API (so it
// runs on PoCL as on GPUs). The kernels (kernels/common, the radix sort of kernels/opencl)
// are embedded as one string and compiled at run time for the chosen device and precision.
#include <CL/cl.h>

#include <algorithm>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "backends/device/compute_context.hpp"
#include "backends/device/device_backend.hpp"
#include "backends/device_errors.hpp"
#include "backends/opencl/opencl_devices.hpp"
#include "backends/registry.hpp"
#include "drape/error.hpp"
#include "kernels/common/dr_constants.h"
#include "kernels/opencl/radix_sort.h"

namespace drape {
namespace opencl {
namespace {

const char* kKernelSource =
#include "drape_opencl_source.inc"
    ;

cl_mem mem(void* handle) { return static_cast<cl_mem>(handle); }
cl_mem mem(const void* handle) { return static_cast<cl_mem>(const_cast<void*>(handle)); }

class OpenClContext final : public device::ComputeContext {
 public:
  explicit OpenClContext(Precision precision) : dev_(choose_device(precision)) {
    dbl_ = precision == Precision::Float64;
    if (dbl_ && !dev_.fp64)
      throw Error(ExitCode::Failure, "opencl: device \"" + dev_.label() +
                                         "\" has no float64 support (cl_khr_fp64): use precision float32 or "
                                         "another device (DRAPE_OPENCL_DEVICE)");
    acc_dbl_ = dev_.fp64;
    try {
      cl_int e = CL_SUCCESS;
      ctx_ = clCreateContext(nullptr, 1, &dev_.id, nullptr, nullptr, &e);
      check(e, "clCreateContext");
      queue_ = clCreateCommandQueue(ctx_, dev_.id, 0, &e);  // in order: launches need no events
      check(e, "clCreateCommandQueue");
      build();
    } catch (...) {
      release_all();  // no destructor runs for a half-built object
      throw;
    }
  }
  ~OpenClContext() override { release_all(); }
  OpenClContext(const OpenClContext&) = delete;
  OpenClContext& operator=(const OpenClContext&) = delete;

  std::string api() const override { return "opencl"; }
  std::string device() const override { return dev_.label() + ", " + dev_.version; }
  bool real_is_double() const override { return dbl_; }
  bool acc_is_double() const override { return acc_dbl_; }
  int reduce_wg() const override { return reduce_wg_; }

  // ---- memory ------------------------------------------------------------------------------
  void* allocate(std::size_t bytes, const char* what) override {
    if (bytes == 0) return nullptr;
    if (dev_.max_alloc && bytes > dev_.max_alloc) out_of_memory(bytes, what, CL_INVALID_BUFFER_SIZE);
    cl_int e = CL_SUCCESS;
    cl_mem m = clCreateBuffer(ctx_, CL_MEM_READ_WRITE, bytes, nullptr, &e);
    if (e != CL_SUCCESS) {
      if (is_out_of_memory(e)) out_of_memory(bytes, what, e);
      check(e, "clCreateBuffer");
    }
    return m;
  }
  void release(void* handle) noexcept override {
    if (handle) clReleaseMemObject(mem(handle));
  }
  void write(void* dst, const void* src, std::size_t bytes, const char* what) override {
    if (bytes) check(clEnqueueWriteBuffer(queue_, mem(dst), CL_TRUE, 0, bytes, src, 0, nullptr, nullptr), what);
  }
  void read(void* dst, const void* src, std::size_t bytes, const char* what) override {
    if (bytes) check(clEnqueueReadBuffer(queue_, mem(src), CL_TRUE, 0, bytes, dst, 0, nullptr, nullptr), what);
  }
  void copy(void* dst, const void* src, std::size_t bytes, const char* what) override {
    if (bytes) check(clEnqueueCopyBuffer(queue_, mem(src), mem(dst), 0, 0, bytes, 0, nullptr, nullptr), what);
  }
  // The fill also makes a lazily allocating driver fail where the size is known.
  void fill_zero(void* dst, std::size_t bytes, const char* what) override {
    if (!bytes) return;
    const cl_int zero = 0;
    const std::size_t pattern = bytes % sizeof(zero) == 0 ? sizeof(zero) : 1;
    const cl_int e = clEnqueueFillBuffer(queue_, mem(dst), &zero, pattern, 0, bytes, 0, nullptr, nullptr);
    if (e != CL_SUCCESS && is_out_of_memory(e)) out_of_memory(bytes, what, e);
    check(e, "clEnqueueFillBuffer");
  }
  // The previous list's buffer is released at once: OpenCL keeps it until the kernels
  // queued with it are done.
  void* stage(const void* src, std::size_t bytes, const char* what) override {
    if (staged_) clReleaseMemObject(staged_), staged_ = nullptr;
    cl_int e = CL_SUCCESS;
    staged_ = clCreateBuffer(ctx_, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, bytes, const_cast<void*>(src), &e);
    if (e != CL_SUCCESS) {
      staged_ = nullptr;
      if (is_out_of_memory(e)) out_of_memory(bytes, what, e);
      check(e, "clCreateBuffer");
    }
    return staged_;
  }

  // ---- launches ------------------------------------------------------------------------------
  void launch(device::KernelId kernel, std::int64_t items, const device::KernelArg* args, int count) override {
    if (items <= 0) return;
    const std::size_t local = local_[index_of(kernel)];
    enqueue(kernel_of(kernel), device::kernel_name(kernel), (static_cast<std::size_t>(items) + local - 1) / local * local,
            local, args, count);
  }
  void launch_groups(device::KernelId kernel, std::int64_t groups, const device::KernelArg* args,
                     int count) override {
    if (groups <= 0) return;
    const auto wg = static_cast<std::size_t>(reduce_wg_);
    enqueue(kernel_of(kernel), device::kernel_name(kernel), static_cast<std::size_t>(groups) * wg, wg, args, count);
  }

  // ---- the radix sort (radix_sort.cl) ------------------------------------------------------
  void reserve_sort(std::int64_t m, int /*end_bit*/) override {
    const std::size_t bytes = hist_bytes(m);
    if (bytes <= hist_bytes_) return;
    if (hist_) clReleaseMemObject(hist_), hist_ = nullptr;
    hist_ = mem(allocate(bytes, "radix sort histogram"));
    hist_bytes_ = bytes;
  }
  void sort_pairs(void* keys[2], void* values[2], int& current, std::int64_t m, int end_bit) override {
    if (m <= 0) return;
    reserve_sort(m, end_bit);
    const std::int64_t groups = (m + DR_RS_BLOCK - 1) / DR_RS_BLOCK;
    const auto global = static_cast<std::size_t>(groups) * DR_RS_WG;
    for (int shift = 0; shift < end_bit; shift += DR_RS_BITS) {
      const int next = 1 - current;
      const device::ArgList histogram = device::arg_list(m, static_cast<std::int32_t>(shift), keys[current],
                                                         static_cast<void*>(hist_), groups);
      enqueue(rs_[0], "dr_rs_histogram", global, DR_RS_WG, histogram.data(), histogram.size());
      const device::ArgList scan = device::arg_list(static_cast<void*>(hist_), groups * DR_RS_BUCKETS);
      enqueue(rs_[1], "dr_rs_scan", DR_RS_WG, DR_RS_WG, scan.data(), scan.size());
      const device::ArgList scatter =
          device::arg_list(m, static_cast<std::int32_t>(shift), keys[current], values[current], keys[next],
                           values[next], static_cast<void*>(hist_), groups);
      enqueue(rs_[2], "dr_rs_scatter", global, DR_RS_WG, scatter.data(), scatter.size());
      current = next;
    }
  }

  // ---- the queued read and waits ---------------------------------------------------------------
  void queue_read(const void* src, std::size_t bytes) override {
    wait_for_read();
    read_host_.resize(bytes);
    if (!bytes) return;
    check(clEnqueueReadBuffer(queue_, mem(src), CL_FALSE, 0, bytes, read_host_.data(), 0, nullptr, &read_done_),
          "clEnqueueReadBuffer (queued read)");
    check(clFlush(queue_), "clFlush (queued read)");
  }
  const void* take_read() override {
    wait_for_read();
    return read_host_.data();
  }
  void synchronize() override { check(clFinish(queue_), "clFinish"); }

 private:
  static std::size_t hist_bytes(std::int64_t m) {
    return static_cast<std::size_t>((m + DR_RS_BLOCK - 1) / DR_RS_BLOCK) * DR_RS_BUCKETS * sizeof(cl_uint);
  }

  void wait_for_read() {
    if (!read_done_) return;
    const cl_int e = clWaitForEvents(1, &read_done_);
    clReleaseEvent(read_done_);
    read_done_ = nullptr;
    check(e, "clWaitForEvents (queued read)");
  }

  void release_all() {
    if (read_done_) clWaitForEvents(1, &read_done_), clReleaseEvent(read_done_), read_done_ = nullptr;
    for (cl_kernel& k : kernels_)
      if (k) clReleaseKernel(k), k = nullptr;
    for (cl_kernel& k : rs_)
      if (k) clReleaseKernel(k), k = nullptr;
    for (cl_mem* m : {&hist_, &staged_})
      if (*m) clReleaseMemObject(*m), *m = nullptr;
    if (program_) clReleaseProgram(program_), program_ = nullptr;
    if (queue_) clReleaseCommandQueue(queue_), queue_ = nullptr;
    if (ctx_) clReleaseContext(ctx_), ctx_ = nullptr;
  }

  void build() {
    // Reductions use one fixed work-group size; a smaller device gets a smaller power of two.
    reduce_wg_ = DR_REDUCE_WG;
    while (static_cast<std::size_t>(reduce_wg_) > dev_.max_wg) reduce_wg_ /= 2;
    if (dev_.max_wg < static_cast<std::size_t>(DR_RS_WG))
      throw Error(ExitCode::Failure, "opencl: device \"" + dev_.label() + "\" allows work-groups of " +
                                         std::to_string(dev_.max_wg) + " items; the radix sort needs " +
                                         std::to_string(DR_RS_WG));
    std::string options = "-cl-std=CL1.2 -DDR_REDUCE_WG=" + std::to_string(reduce_wg_);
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
    for (int k = 0; k < device::kCommonKernelCount; ++k) {
      kernels_[static_cast<std::size_t>(k)] =
          clCreateKernel(program_, device::kernel_name(static_cast<device::KernelId>(k)), &e);
      check(e, "clCreateKernel");
    }
    const char* const rs_names[3] = {"dr_rs_histogram", "dr_rs_scan", "dr_rs_scatter"};
    for (int k = 0; k < 3; ++k) {
      rs_[static_cast<std::size_t>(k)] = clCreateKernel(program_, rs_names[k], &e);
      check(e, "clCreateKernel");
    }
    // Element-wise launches use DR_ELEMENT_WG items per group (or what the kernel allows).
    for (int k = 0; k < device::kCommonKernelCount; ++k) {
      std::size_t kmax = 0;
      const cl_kernel kernel = kernels_[static_cast<std::size_t>(k)];
      local_[static_cast<std::size_t>(k)] =
          clGetKernelWorkGroupInfo(kernel, dev_.id, CL_KERNEL_WORK_GROUP_SIZE, sizeof(kmax), &kmax, nullptr) ==
                      CL_SUCCESS &&
                  kmax > 0
              ? std::min<std::size_t>(DR_ELEMENT_WG, kmax)
              : 1;
    }
  }

  static std::size_t index_of(device::KernelId kernel) { return static_cast<std::size_t>(kernel); }
  cl_kernel kernel_of(device::KernelId kernel) const {
    const auto k = index_of(kernel);
    if (k >= static_cast<std::size_t>(device::kCommonKernelCount))
      throw Error(ExitCode::Failure, std::string("opencl: kernel ") + device::kernel_name(kernel) +
                                         " exists on CUDA only");
    return kernels_[k];
  }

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

  // Sets the arguments in order (converted to the kernel's types), then enqueues. A
  // refused argument names the kernel and its index, so that the call site is found.
  void set_arg(cl_kernel k, const char* name, cl_uint i, const device::KernelArg& a) {
    using Kind = device::KernelArg::Kind;
    cl_int e = CL_SUCCESS;
    switch (a.kind) {
      case Kind::Buffer: {
        const cl_mem m = mem(a.buffer);
        e = clSetKernelArg(k, i, sizeof(cl_mem), &m);
        break;
      }
      case Kind::Int32: {
        const auto v = static_cast<cl_int>(a.integer);
        e = clSetKernelArg(k, i, sizeof(v), &v);
        break;
      }
      case Kind::Int64: {
        const auto v = static_cast<cl_long>(a.integer);
        e = clSetKernelArg(k, i, sizeof(v), &v);
        break;
      }
      case Kind::UInt32: {
        const auto v = static_cast<cl_uint>(a.integer);
        e = clSetKernelArg(k, i, sizeof(v), &v);
        break;
      }
      case Kind::Real:
      case Kind::Acc:
        if (a.kind == Kind::Real ? dbl_ : acc_dbl_) {
          e = clSetKernelArg(k, i, sizeof(cl_double), &a.real[0]);
        } else {
          const auto f = static_cast<cl_float>(a.real[0]);
          e = clSetKernelArg(k, i, sizeof(f), &f);
        }
        break;
      case Kind::Real4:
        if (dbl_) {
          cl_double4 x;
          for (int c = 0; c < 4; ++c) x.s[c] = a.real[c];
          e = clSetKernelArg(k, i, sizeof(x), &x);
        } else {
          cl_float4 x;
          for (int c = 0; c < 4; ++c) x.s[c] = static_cast<cl_float>(a.real[c]);
          e = clSetKernelArg(k, i, sizeof(x), &x);
        }
        break;
    }
    if (e != CL_SUCCESS)
      throw Error(ExitCode::Failure, std::string("opencl: clSetKernelArg(") + name + ", argument " + std::to_string(i) +
                                         ") failed: " + cl_error_text(e));
  }
  void enqueue(cl_kernel k, const char* name, std::size_t global, std::size_t local, const device::KernelArg* args,
               int count) {
    for (int i = 0; i < count; ++i) set_arg(k, name, static_cast<cl_uint>(i), args[i]);
    const cl_int e = clEnqueueNDRangeKernel(queue_, k, 1, nullptr, &global, &local, 0, nullptr, nullptr);
    if (e != CL_SUCCESS)
      throw Error(ExitCode::Failure, std::string("opencl: clEnqueueNDRangeKernel(") + name +
                                         ") failed: " + cl_error_text(e));
  }

  ClDevice dev_;
  bool dbl_ = true, acc_dbl_ = true;
  int reduce_wg_ = DR_REDUCE_WG;
  cl_context ctx_ = nullptr;
  cl_command_queue queue_ = nullptr;
  cl_program program_ = nullptr;
  std::array<cl_kernel, device::kCommonKernelCount> kernels_{};
  std::array<std::size_t, device::kCommonKernelCount> local_{};
  std::array<cl_kernel, 3> rs_{};  // the radix sort's passes
  cl_mem hist_ = nullptr;          // the radix sort's histogram, for the largest reserved sort
  std::size_t hist_bytes_ = 0;
  cl_mem staged_ = nullptr;           // the last stage()d list
  cl_event read_done_ = nullptr;      // the queued read, until waited for
  std::vector<unsigned char> read_host_;  // its destination
};

}  // namespace
}  // namespace opencl

std::unique_ptr<Backend> make_opencl_backend(Precision precision) {
  return device::make_device_backend<opencl::OpenClContext>(precision);
}

BackendAvailability probe_opencl() {
  std::string why;
  std::vector<std::string> devices;
  for (const opencl::ClDevice& d : opencl::list_devices(&why))
    devices.push_back(d.label() + (d.fp64 ? "" : " [float32 only]"));
  const bool any = !devices.empty();
  return {"opencl", any, devices, any ? std::string() : why};
}

bool opencl_has_gpu() {
  for (const opencl::ClDevice& d : opencl::list_devices(nullptr))
    if (d.gpu) return true;
  return false;
}

}  // namespace drape
