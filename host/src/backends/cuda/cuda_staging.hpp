// The CUDA adapter's memory helpers: errors with their remedy, device buffers, and the
// staging of small host lists (cuda_context.cpp).
#pragma once

#include <cuda_runtime_api.h>

#include <algorithm>
#include <cstring>
#include <string>
#include <utility>

#include "backends/device_errors.hpp"
#include "drape/error.hpp"

namespace drape::cuda {

inline std::string cuda_error_text(cudaError_t e) {
  return std::string(cudaGetErrorName(e)) + ": " + cudaGetErrorString(e);
}

inline std::string mem_info() {
  std::size_t free_b = 0, total_b = 0;
  if (cudaMemGetInfo(&free_b, &total_b) != cudaSuccess) {
    cudaGetLastError();
    return "device memory unknown";
  }
  return std::to_string(free_b) + " of " + std::to_string(total_b) + " bytes free";
}

inline void check(cudaError_t e, const char* what) {
  if (e == cudaSuccess) return;
  cudaGetLastError();  // clear a non-sticky error so later calls report their own
  if (e == cudaErrorMemoryAllocation)
    throw Error(ExitCode::Failure, std::string("cuda: out of device memory in ") + what + " (" + mem_info() + "). " +
                                       kOutOfDeviceMemoryRemedy);
  throw Error(ExitCode::Failure, std::string("cuda: ") + what + " failed: " + cuda_error_text(e));
}

// Device memory, freed on destruction (errors at teardown are ignored on purpose).
inline void* device_alloc(std::size_t bytes, const char* what) {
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
  void* upload(cudaStream_t stream, const void* data, std::size_t bytes, const char* what) {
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

}  // namespace drape::cuda
