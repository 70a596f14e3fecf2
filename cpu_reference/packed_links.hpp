// The cpu backend's compact copy of the spring gather lists: SystemDesc::links holds a
// 32-byte SpringLink per link end (three doubles); a cloth of 10^6 vertices has 2.4·10^7
// of them, and reading 770 MB per force evaluation made the gather memory bound. Here a
// link end is 8 bytes (the other slot and an index into a table of distinct
// (rest length, stiffness, damping) triples, in the backend's precision): a grid cloth
// has a handful of distinct triples, a mesh at most one per spring.
//
// The forces and Jacobian blocks stay spring_terms.hpp's (bit for bit: a hand-written
// scalar version rounded differently from Eigen's in float32, 3e-4 relative in net forces
// that are sums of large opposing spring forces, and the device kernels follow the
// oracle's order).
#pragma once

#include <cstdint>
#include <vector>

#include "backends/backend.hpp"
#include "backends/link_rows.hpp"
#include "cpu_reference/cpu_vector.hpp"

namespace drape::reference {

struct PackedLink {
  std::int32_t other = 0;
  std::int32_t param = 0;
};

// Padded to 4 reals: the float32 gather loads a record as one 16-byte vector
// (spring_gather.hpp).
template <typename Real>
struct LinkParams {
  Real rest_length, stiffness, damping;
  Real unused = 0;
};

template <typename Real>
void pack_links(const SystemDesc& desc, std::vector<PackedLink>& packed, std::vector<LinkParams<Real>>& params) {
  const LinkRows rows = link_rows(desc.links);
  packed.resize(desc.links.size());
  for (std::size_t k = 0; k < desc.links.size(); ++k) packed[k] = {desc.links[k].other, rows.row_of_link[k]};
  params.clear();
  for (const auto& q : rows.rows) params.push_back({Real(q[0]), Real(q[1]), Real(q[2])});
}

// The link as SpringLink (for the Jacobian blocks of spring_terms.hpp): the same values
// the backend's precision sees.
template <typename Real>
SpringLink unpack_link(const PackedLink& p, const LinkParams<Real>& q) {
  return {p.other, double(q.rest_length), double(q.stiffness), double(q.damping)};
}

}  // namespace drape::reference
