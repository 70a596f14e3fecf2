// Storage of the cpu backend: a plain array of 4-wide vectors in the chosen precision.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "backends/backend.hpp"

namespace drape::reference {

template <typename Real>
using Vec4Of = std::array<Real, 4>;

template <typename Real>
class CpuVector final : public DeviceVector {
 public:
  explicit CpuVector(std::int64_t n) : data(static_cast<std::size_t>(n), Vec4Of<Real>{0, 0, 0, 0}) {}
  std::int64_t size() const override { return static_cast<std::int64_t>(data.size()); }
  std::vector<Vec4Of<Real>> data;  // DeviceVector::stamp() renewed by every writable access (as_cpu below)
};

// Writable access: the contents may change, so the vector takes a new stamp.
template <typename Real>
CpuVector<Real>& as_cpu(DeviceVector& v) {
  auto& c = static_cast<CpuVector<Real>&>(v);
  c.renew_stamp();
  return c;
}
template <typename Real>
const CpuVector<Real>& as_cpu(const DeviceVector& v) { return static_cast<const CpuVector<Real>&>(v); }

}  // namespace drape::reference
