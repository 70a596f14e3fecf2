#include "mpi/contact_count.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>

namespace drape::mpi {

namespace {
bool finite(const Vec3& a) { return std::isfinite(a[0]) && std::isfinite(a[1]) && std::isfinite(a[2]); }
}  // namespace

std::int64_t count_owned_contacts(const std::vector<ParticleRecord>& owned, const std::vector<ParticleRecord>& ghosts,
                                  double cell) {
  if (owned.empty() || !(cell > 0.0)) return 0;
  // A hashed grid of cell = the largest diameter over owned and ghosts; each pair in
  // contact with an owned i is counted here when id_i < id_j, so the rank owning a
  // pair's lower id counts it, once. Pinned particles are not counted (as the backends
  // do: their inverse mass is 0).
  auto key = [cell](const Vec3& x) {
    std::array<std::int64_t, 3> k{};
    for (int a = 0; a < 3; ++a)  // clamped: a far (finite) particle must not overflow the cast
      k[static_cast<std::size_t>(a)] = static_cast<std::int64_t>(std::clamp(std::floor(x[a] / cell), -1e15, 1e15));
    return k;
  };
  auto hash = [](const std::array<std::int64_t, 3>& c) {
    return static_cast<std::uint64_t>(c[0]) * 73856093u ^ static_cast<std::uint64_t>(c[1]) * 19349663u ^
           static_cast<std::uint64_t>(c[2]) * 83492791u;
  };
  std::vector<const ParticleRecord*> pts;
  for (const ParticleRecord& p : owned) pts.push_back(&p);
  for (const ParticleRecord& p : ghosts) pts.push_back(&p);
  std::unordered_multimap<std::uint64_t, const ParticleRecord*> grid;
  grid.reserve(pts.size());
  for (const ParticleRecord* p : pts)
    if (!p->pinned && finite(p->x)) grid.emplace(hash(key(p->x)), p);
  std::int64_t count = 0;
  for (const ParticleRecord& a : owned) {
    if (a.pinned || !finite(a.x)) continue;
    const auto c = key(a.x);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto range = grid.equal_range(hash({c[0] + dx, c[1] + dy, c[2] + dz}));
          for (auto it = range.first; it != range.second; ++it) {
            const ParticleRecord& b = *it->second;
            if (b.id <= a.id || key(b.x) != std::array<std::int64_t, 3>{c[0] + dx, c[1] + dy, c[2] + dz}) continue;
            const double ex = b.x[0] - a.x[0], ey = b.x[1] - a.x[1], ez = b.x[2] - a.x[2];
            const double rr = a.radius + b.radius;
            if (ex * ex + ey * ey + ez * ez < rr * rr) ++count;
          }
        }
  }
  return count;
}

}  // namespace drape::mpi
