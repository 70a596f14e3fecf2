// Storage of the cpu backend: a plain array of 4-wide vectors in the chosen precision.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <vector>

#include "backends/backend.hpp"

namespace drape::reference {

template <typename Real>
using Vec4Of = std::array<Real, 4>;

// A stamp that no vector has had before: caches derived from a vector's contents (the
// implicit Euler blocks) are valid while its stamp is unchanged.
inline std::uint64_t fresh_stamp() {
  static std::atomic<std::uint64_t> counter{0};
  return ++counter;
}

template <typename Real>
class CpuVector final : public DeviceVector {
 public:
  explicit CpuVector(std::int64_t n) : data(static_cast<std::size_t>(n), Vec4Of<Real>{0, 0, 0, 0}) {}
  std::int64_t size() const override { return static_cast<std::int64_t>(data.size()); }
  std::vector<Vec4Of<Real>> data;
  std::uint64_t stamp = fresh_stamp();  // renewed by every writable access (as_cpu below)
};

// Writable access: the contents may change, so the vector takes a new stamp.
template <typename Real>
CpuVector<Real>& as_cpu(DeviceVector& v) {
  auto& c = static_cast<CpuVector<Real>&>(v);
  c.stamp = fresh_stamp();
  return c;
}
template <typename Real>
const CpuVector<Real>& as_cpu(const DeviceVector& v) { return static_cast<const CpuVector<Real>&>(v); }

}  // namespace drape::reference
