// The distinct (rest length, stiffness, damping) rows of a system's spring links and the
// row of each link, in order of first appearance: a grid cloth has a handful, a mesh at
// most one per spring. Every backend stores a link as its other slot plus a row index
// (8 bytes) instead of the three parameters (cpu_reference/packed_links.hpp,
// host/src/backends/device/device_pack.hpp).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <tuple>
#include <vector>

#include "backends/backend.hpp"

namespace drape {

struct LinkRows {
  std::vector<std::int32_t> row_of_link;     // per link
  std::vector<std::array<double, 3>> rows;  // rest length, stiffness, damping
};

inline LinkRows link_rows(const std::vector<SpringLink>& links) {
  LinkRows r;
  r.row_of_link.reserve(links.size());
  std::map<std::tuple<double, double, double>, std::int32_t> index;
  for (const SpringLink& l : links) {
    const auto at = index.emplace(std::make_tuple(l.rest_length, l.stiffness, l.damping),
                                  static_cast<std::int32_t>(r.rows.size()));
    if (at.second) r.rows.push_back({l.rest_length, l.stiffness, l.damping});
    r.row_of_link.push_back(at.first->second);
  }
  return r;
}

}  // namespace drape
