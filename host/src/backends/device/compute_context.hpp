// The few primitives a device API offers the device backend (DeviceBackend, written once
// for every device API): memory, copies, kernel launches by id with flat arguments, the
// stable (key, value) sort of the broad phase, one queued read and timestamps. An adapter
// per API (backends/opencl, backends/cuda) implements this and nothing else. All work
// goes to one in-order queue; the calls that return data wait for what is queued before.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>

#include "kernels/common/dr_kernel_list.h"

namespace drape::device {

// Kernel ids, in the order of the kernel list (dr_kernel_list.h).
enum class KernelId : int {
#define DR_KERNEL_ID(name) name,
  DR_KERNELS(DR_KERNEL_ID) DR_CUDA_ONLY_KERNELS(DR_KERNEL_ID)
#undef DR_KERNEL_ID
      count
};
inline constexpr int kKernelCount = static_cast<int>(KernelId::count);
// The first kCommonKernelCount ids are in dr_kernels.h (every API has them).
#define DR_KERNEL_ONE(name) +1
inline constexpr int kCommonKernelCount = 0 DR_KERNELS(DR_KERNEL_ONE);
#undef DR_KERNEL_ONE
const char* kernel_name(KernelId id);

// One kernel argument as the host knows it; the adapter converts it to the kernel's type
// (Real and Real4 to dr_real, Acc to dr_acc: float or double per the context).
struct KernelArg {
  enum class Kind { Buffer, Int32, Int64, UInt32, Real, Acc, Real4 };
  Kind kind = Kind::Int32;
  void* buffer = nullptr;  // Kind::Buffer: a handle of this context
  std::int64_t integer = 0;
  double real[4] = {0, 0, 0, 0};
};

class ComputeContext {
 public:
  virtual ~ComputeContext() = default;

  virtual std::string api() const = 0;     // "opencl" | "cuda": the backend's name
  virtual std::string device() const = 0;  // human-readable device name
  virtual bool real_is_double() const = 0;  // dr_real
  virtual bool acc_is_double() const = 0;   // dr_acc: the reductions' accumulator
  virtual int reduce_wg() const = 0;        // items of a reduction group (DR_REDUCE_WG)

  // Device memory of `bytes` (0: a null handle), contents undefined; `what` names it in
  // the out-of-memory error. release() takes any handle allocate() gave, or null.
  virtual void* allocate(std::size_t bytes, const char* what) = 0;
  virtual void release(void* handle) noexcept = 0;
  // Host <-> device copies that wait; device copies and fills that are queued.
  virtual void write(void* dst, const void* src, std::size_t bytes, const char* what) = 0;
  virtual void read(void* dst, const void* src, std::size_t bytes, const char* what) = 0;
  virtual void copy(void* dst, const void* src, std::size_t bytes, const char* what) = 0;
  virtual void fill_zero(void* dst, std::size_t bytes, const char* what) = 0;
  // A small host list for the kernels queued next (spawn records, kill lists), without a
  // wait for the device: its device handle, valid until the next stage().
  virtual void* stage(const void* src, std::size_t bytes, const char* what) = 0;

  // `items` work items (one an entry, in groups of DR_ELEMENT_WG; none when items <= 0),
  // or `groups` groups of reduce_wg() items (a reduction).
  virtual void launch(KernelId kernel, std::int64_t items, const KernelArg* args, int count) = 0;
  virtual void launch_groups(KernelId kernel, std::int64_t groups, const KernelArg* args, int count) = 0;

  // Sorts m (key: uint32, value: int32) pairs by the key's bits [0, end_bit), stably,
  // between ping-pong buffers: keys[current] / values[current] in, and current names the
  // sorted ones on return (decided on the host: nothing waits). reserve_sort() before,
  // with the largest m and end_bit, so that a sort allocates nothing.
  virtual void reserve_sort(std::int64_t m, int end_bit) = 0;
  virtual void sort_pairs(void* keys[2], void* values[2], int& current, std::int64_t m, int end_bit) = 0;
  // The most pairs one thread block sorts (DR_CUDA_ONLY_KERNELS' small broad phase); 0:
  // none on this API.
  virtual std::int64_t one_block_sort_limit() const { return 0; }

  // One read at a time behind the queued work, into host memory of the context's:
  // queue_read() starts it (after waiting for the previous one), take_read() waits and
  // returns the bytes, valid until the next queue_read().
  virtual void queue_read(const void* src, std::size_t bytes) = 0;
  virtual const void* take_read() = 0;

  virtual void synchronize() = 0;
  // Device timestamps (Backend::record_mark / mark_seconds); false: none on this API.
  virtual bool record_mark(std::size_t /*index*/) noexcept { return false; }
  virtual double mark_seconds(std::size_t /*from*/, std::size_t /*to*/) noexcept { return 0.0; }
};

// Device memory owned by the holder, released through its context.
class Buffer {
 public:
  Buffer() = default;
  Buffer(ComputeContext& ctx, std::size_t bytes, const char* what)
      : ctx_(&ctx), handle_(ctx.allocate(bytes, what)), bytes_(bytes) {}
  ~Buffer() {
    if (handle_) ctx_->release(handle_);
  }
  Buffer(Buffer&& o) noexcept { swap(o); }
  Buffer& operator=(Buffer&& o) noexcept {
    Buffer(std::move(o)).swap(*this);
    return *this;
  }
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;
  void swap(Buffer& o) noexcept {
    std::swap(ctx_, o.ctx_);
    std::swap(handle_, o.handle_);
    std::swap(bytes_, o.bytes_);
  }

  void* get() const { return handle_; }
  std::size_t bytes() const { return bytes_; }
  explicit operator bool() const { return handle_ != nullptr; }

 private:
  ComputeContext* ctx_ = nullptr;
  void* handle_ = nullptr;
  std::size_t bytes_ = 0;
};

}  // namespace drape::device
