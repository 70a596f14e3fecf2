// Host side of the kernels' data layout: packs a SystemDesc into the flat arrays that
// kernels/common/*.h read, and converts Real4 arrays to and from device precision, for
// the device backend (device_backend.hpp) of every device API.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <unordered_set>
#include <vector>

#include "backends/backend.hpp"
#include "backends/link_rows.hpp"
#include "backends/self_collision_grid.hpp"
#include "drape/error.hpp"
#include "kernels/common/dr_constants.h"

namespace drape::devpack {

inline constexpr int kReduceMaxGroups = DR_REDUCE_MAX_GROUPS;
inline constexpr int kMaxCombineTerms = DR_MAX_COMBINE_TERMS;

// The CG loop's device scalars (Backend::cg_start .. cg_outcome): indices into the array of
// DR_CG_SCALARS doubles; the stop codes are CgStop's values.
inline constexpr int kCgRz = DR_CG_RZ, kCgBNorm = DR_CG_B_NORM, kCgTolerance = DR_CG_TOL,
                     kCgMaxIterations = DR_CG_MAX, kCgIterations = DR_CG_ITER, kCgStop = DR_CG_STOP,
                     kCgRNorm = DR_CG_R_NORM, kCgScalars = DR_CG_SCALARS;
static_assert(static_cast<int>(CgStop::Converged) == DR_CG_CONVERGED &&
                  static_cast<int>(CgStop::MaxIterations) == DR_CG_MAX_ITERATIONS &&
                  static_cast<int>(CgStop::NonPositiveCurvature) == DR_CG_NON_POSITIVE_CURVATURE &&
                  static_cast<int>(CgStop::NonFiniteCurvature) == DR_CG_NON_FINITE_CURVATURE &&
                  static_cast<int>(CgStop::NonFiniteResidual) == DR_CG_NON_FINITE_RESIDUAL &&
                  static_cast<int>(CgStop::Running) == DR_CG_RUNNING,
              "CgStop's values are the kernels' stop codes");
inline std::array<double, kCgScalars> cg_scalars_of(const CgLoop& loop) {  // at cg_start
  const CgOutcome start = cg_start_outcome(loop);
  std::array<double, kCgScalars> s{};
  s[kCgRz] = loop.rz;
  s[kCgBNorm] = loop.b_norm;
  s[kCgTolerance] = loop.tolerance;
  s[kCgMaxIterations] = static_cast<double>(loop.max_iterations);
  s[kCgIterations] = static_cast<double>(start.iterations);
  s[kCgRNorm] = start.r_norm;
  s[kCgStop] = static_cast<double>(start.stop);
  return s;
}
inline CgOutcome cg_outcome_of(const double* scalars) {
  CgOutcome out;
  out.iterations = static_cast<std::int64_t>(scalars[kCgIterations]);
  out.r_norm = scalars[kCgRNorm];
  out.stop = static_cast<CgStop>(static_cast<int>(scalars[kCgStop]));
  return out;
}

// Groups of a reduction over `count` entries: a function of count only (determinism).
inline std::int64_t reduce_groups(std::int64_t count, int wg) {
  const std::int64_t g = (count + wg - 1) / wg;
  return g < 1 ? 1 : (g > kReduceMaxGroups ? kReduceMaxGroups : g);
}

// Sums of a two-sum reduction (implicit_cg_advance: r·r over the first `groups` partials,
// r·z over the next), each folded in group order as dot() folds its one.
inline std::array<double, 2> fold_two_sums(const std::vector<double>& part, std::int64_t groups) {
  std::array<double, 2> sums{0.0, 0.0};
  for (std::int64_t g = 0; g < groups; ++g) sums[0] += part[static_cast<std::size_t>(g)];
  for (std::int64_t g = 0; g < groups; ++g) sums[1] += part[static_cast<std::size_t>(groups + g)];
  return sums;
}

// max_motion's per-group partials (dr_motion_group): squared maxima in two halves, folded
// into {max displacement, max speed}.
inline std::array<double, 2> fold_two_maxima_sqrt(const std::vector<double>& part, std::int64_t groups) {
  double d2 = 0.0, v2 = 0.0;
  for (std::int64_t g = 0; g < groups; ++g) {
    d2 = std::max(d2, part[static_cast<std::size_t>(g)]);
    v2 = std::max(v2, part[static_cast<std::size_t>(groups + g)]);
  }
  return {std::sqrt(d2), std::sqrt(v2)};
}

// find_unstable's per-group partials (dr_unstable_code, dr_reduce.h): 2 × the first bad
// slot + 1 if its values are non-finite, or the largest value where all is well.
template <typename Code>
InstabilityReport decode_unstable(const Code* part, std::int64_t groups) {
  Code code = std::numeric_limits<Code>::max();
  for (std::int64_t g = 0; g < groups; ++g) code = part[g] < code ? part[g] : code;
  if (code == std::numeric_limits<Code>::max()) return {};
  return {static_cast<std::int64_t>(code / 2), (code & 1) != 0};
}

// Arrays in kernel layout; every real is a double here and converted on upload. Empty
// tables get one dummy entry so that no device buffer has size zero.
struct PackedSystem {
  std::int64_t capacity = 0;
  std::vector<std::int64_t> link_offsets;  // capacity + 1
  std::vector<std::int32_t> link_other;    // 2 per link: the other slot, its row of link_param (dr_springs.h)
  std::vector<double> link_param;          // 4 per distinct row: rest length, stiffness, damping, 0
  std::vector<double> planes;              // 8 per plane: point, restitution, normal, friction
  std::vector<double> spheres;             // 8 per sphere: center, radius, restitution, friction, 0, 0
  std::vector<double> emitters;            // 12 per emitter (DR_EMITTER_STRIDE real4)
  std::vector<std::uint64_t> seeds;        // per emitter
  std::vector<double> radius;              // per slot
  std::vector<double> boxes;               // 8 per box: center, restitution, half extents, friction
  std::vector<std::int64_t> slot_id;       // per slot (-1: none)
  // Triangle aerodynamics (has_triangles): tri_v 4 per triangle (vertex slots, 0),
  // tri_param 4 per triangle (wind, drag), the vertex -> triangle CSR.
  std::vector<std::int32_t> tri_v;
  std::vector<double> tri_param;
  std::vector<std::int64_t> tri_offsets;  // capacity + 1
  std::vector<std::int32_t> vertex_tris;
  int n_planes = 0, n_spheres = 0, n_boxes = 0;
  bool has_triangles = false;
};

// The grid and contact constants the kernels take (see dr_contacts.h), resolved from
// ContactDesc. mode: 0 hashed, 1 grid, 2 brute force (DR_BROAD_*).
struct PackedContacts {
  bool enabled = false, dem = false;
  bool neighbour_list = true;  // ContactLaw::neighbour_list
  int mode = DR_BROAD_BRUTE;
  std::int64_t dims[3] = {1, 1, 1};
  std::uint32_t mask = 0;
  std::int64_t b = 0, m = 0;      // sortable range [b, b + m)
  std::int64_t cb = 0, cm = 0;    // cloth vertices against particles: [cb, cb + cm) (cm = 0: none)
  std::int64_t key_count = 0;     // the sentinel key; keys are in [0, key_count]
  int end_bit = 0;                // bits of the sort: enough for key_count
  double origin[3] = {0, 0, 0};
  double cell_size = 1.0;
  double param[4] = {0, 0, 0, 0};  // dem: stiffness, damping, friction; impulse: restitution, friction
  int iterations = 0;
};

// Number of bits needed to hold v (v >= 0): the radix sort's end bit for keys <= key_count.
inline int bit_width(std::uint64_t v) {
  int w = 0;
  while (v) ++w, v >>= 1;
  return w;
}

inline PackedContacts pack_contacts(const SystemDesc& d) {
  PackedContacts p;
  const ContactDesc& c = d.contacts;
  p.enabled = c.enabled;
  if (!c.enabled) return p;
  p.dem = c.model == ContactModel::Dem;
  p.neighbour_list = c.neighbour_list;
  p.mode = c.broad_phase == BroadPhase::HashedGrid ? DR_BROAD_HASHED
         : (c.broad_phase == BroadPhase::Grid ? DR_BROAD_GRID : DR_BROAD_BRUTE);
  if (c.sortable_begin < 0 || c.sortable_begin > d.capacity)
    throw Error(ExitCode::Failure, "backend: contacts.sortable_begin " + std::to_string(c.sortable_begin) + " out of range");
  if (!(c.cell_size > 0)) throw Error(ExitCode::Failure, "backend: contacts.cell_size must be > 0");
  p.b = c.sortable_begin;
  p.m = d.capacity - c.sortable_begin;
  if (c.cloth_count() > 0) {
    if (c.cloth_begin < 0 || c.cloth_end > c.sortable_begin)
      throw Error(ExitCode::Failure, "backend: contacts cloth range [" + std::to_string(c.cloth_begin) + ", " +
                                         std::to_string(c.cloth_end) + ") must lie below sortable_begin");
    if (p.m > 0) {  // no particles: nothing for the cloth to hit
      p.cb = c.cloth_begin;
      p.cm = c.cloth_count();
    }
  }
  for (int a = 0; a < 3; ++a) {
    p.dims[a] = c.grid_dims[static_cast<std::size_t>(a)];
    p.origin[a] = c.grid_origin[static_cast<std::size_t>(a)];
  }
  p.cell_size = c.cell_size;
  if (p.mode != DR_BROAD_BRUTE) {
    p.key_count = c.key_count();
    if (p.mode == DR_BROAD_GRID && (p.dims[0] < 1 || p.dims[1] < 1 || p.dims[2] < 1))
      throw Error(ExitCode::Failure, "backend: contacts.grid_dims must be >= 1");
    if (p.mode == DR_BROAD_HASHED && (c.hash_table_size < 1 || (c.hash_table_size & (c.hash_table_size - 1)) != 0))
      throw Error(ExitCode::Failure, "backend: contacts.hash_table_size must be a power of two");
    if (p.key_count < 1 || p.key_count >= (std::int64_t(1) << 31))
      throw Error(ExitCode::Failure, "backend: contacts key count " + std::to_string(p.key_count) + " out of range");
    p.mask = static_cast<std::uint32_t>(c.hash_table_size - 1);
    p.end_bit = bit_width(static_cast<std::uint64_t>(p.key_count));
  }
  if (p.dem) {
    p.param[0] = c.stiffness;
    p.param[1] = c.damping;
    p.param[2] = c.friction;
  } else {
    p.param[0] = c.restitution;
    p.param[1] = c.friction;
  }
  p.iterations = static_cast<std::int32_t>(c.iterations);  // <= the scene rules' maximum
  return p;
}

// 1 / cell size in the state's precision, as the cpu reference's cell_of computes it.
inline double inverse_cell(double cell_size, bool dbl) {
  return dbl ? 1.0 / cell_size : static_cast<double>(1.0f / static_cast<float>(cell_size));
}

// Cloth self-collision (dr_self_collision.h): per self-colliding vertex k its slot, its
// radius and its exclusions (CSR, ascending slots), and the grid's constants
// (backends/self_collision_grid.hpp). m == 0: off. Empty arrays get one dummy entry.
struct PackedSelfCollision {
  std::int64_t m = 0;
  std::vector<std::int32_t> slots;
  std::vector<double> radius;
  std::vector<std::int64_t> exclusion_offsets;  // m + 1
  std::vector<std::int32_t> exclusions;
  std::uint32_t mask = 0;  // hash table size - 1
  int end_bit = 0;         // bits of the key sort
  double cell_size = 1.0;
  int iterations = 0;
};

inline PackedSelfCollision pack_self_collision(const SystemDesc& d) {
  PackedSelfCollision p;
  const SelfCollisionGridParams g = self_collision_grid_params(d);
  if (g.enabled) {
    const auto m = d.self_slots.size();
    const bool has_excl = !d.self_exclusion_offsets.empty();
    if (has_excl && (d.self_exclusion_offsets.size() != m + 1 || d.self_exclusion_offsets.front() != 0 ||
                     d.self_exclusion_offsets.back() != static_cast<std::int64_t>(d.self_exclusions.size())))
      throw Error(ExitCode::Failure, "backend: self_exclusion_offsets must have self_slots.size() + 1 entries from 0 to self_exclusions.size()");
    for (std::int32_t s : d.self_slots)
      if (s < 0 || s >= d.capacity)
        throw Error(ExitCode::Failure, "backend: self-collision slot " + std::to_string(s) + " out of range");
    p.m = static_cast<std::int64_t>(m);
    p.slots = d.self_slots;
    for (std::int32_t s : d.self_slots) p.radius.push_back(d.radius[static_cast<std::size_t>(s)]);
    p.exclusion_offsets = has_excl ? d.self_exclusion_offsets : std::vector<std::int64_t>(m + 1, 0);
    p.exclusions = d.self_exclusions;
    p.mask = g.mask;
    p.end_bit = bit_width(g.mask);
    p.cell_size = g.cell_size;
    p.iterations = d.self_collision_iterations;
  }
  if (p.slots.empty()) p.slots.push_back(0);
  if (p.radius.empty()) p.radius.push_back(0.0);
  if (p.exclusion_offsets.empty()) p.exclusion_offsets.assign(2, 0);
  if (p.exclusions.empty()) p.exclusions.push_back(0);
  return p;
}

inline PackedSystem pack_system(const SystemDesc& d) {
  PackedSystem p;
  const std::int64_t n = d.capacity;
  if (n < 0 || n > std::numeric_limits<std::int32_t>::max()) throw Error(ExitCode::Failure, "backend: capacity " + std::to_string(n) + " out of range");
  p.capacity = n;
  if (d.link_offsets.empty()) {
    if (!d.links.empty()) throw Error(ExitCode::Failure, "backend: springs given without link_offsets");
    p.link_offsets.assign(static_cast<std::size_t>(n + 1), 0);
  } else {
    if (static_cast<std::int64_t>(d.link_offsets.size()) != n + 1 || d.link_offsets.front() != 0 ||
        d.link_offsets.back() != static_cast<std::int64_t>(d.links.size()))
      throw Error(ExitCode::Failure, "backend: link_offsets must have capacity + 1 entries from 0 to links.size()");
    p.link_offsets = d.link_offsets;
  }
  const LinkRows rows = link_rows(d.links);
  p.link_other.reserve(2 * d.links.size());
  for (std::size_t k = 0; k < d.links.size(); ++k) {
    const SpringLink& l = d.links[k];
    if (l.other < 0 || l.other >= n) throw Error(ExitCode::Failure, "backend: spring link to slot " + std::to_string(l.other) + " out of range");
    p.link_other.push_back(l.other);
    p.link_other.push_back(rows.row_of_link[k]);
  }
  for (const auto& q : rows.rows) p.link_param.insert(p.link_param.end(), {q[0], q[1], q[2], 0.0});
  for (const Plane& pl : d.planes)
    p.planes.insert(p.planes.end(), {pl.point[0], pl.point[1], pl.point[2], pl.restitution, pl.normal[0], pl.normal[1],
                                     pl.normal[2], pl.friction});
  for (const Sphere& s : d.spheres)
    p.spheres.insert(p.spheres.end(), {s.center[0], s.center[1], s.center[2], s.radius, s.restitution, s.friction, 0.0, 0.0});
  for (const Emitter& e : d.emitters) {
    p.emitters.insert(p.emitters.end(), {e.position[0], e.position[1], e.position[2], e.mass, e.direction[0],
                                         e.direction[1], e.direction[2], e.speed, e.spread_deg, e.radius, 0.0, 0.0});
    p.seeds.push_back(e.seed);
  }
  for (const Box& b : d.boxes)
    p.boxes.insert(p.boxes.end(), {b.center[0], b.center[1], b.center[2], b.restitution, b.half_extents[0],
                                   b.half_extents[1], b.half_extents[2], b.friction});
  p.n_boxes = static_cast<int>(d.boxes.size());
  p.slot_id.assign(d.slot_id.begin(), d.slot_id.end());
  p.slot_id.resize(static_cast<std::size_t>(n), -1);
  if (!d.triangle_offsets.empty()) {
    if (static_cast<std::int64_t>(d.triangle_offsets.size()) != n + 1 || d.triangle_offsets.front() != 0 ||
        d.triangle_offsets.back() != static_cast<std::int64_t>(d.vertex_triangles.size()))
      throw Error(ExitCode::Failure, "backend: triangle_offsets must have capacity + 1 entries from 0 to vertex_triangles.size()");
    for (std::int32_t t : d.vertex_triangles)
      if (t < 0 || static_cast<std::size_t>(t) >= d.triangles.size())
        throw Error(ExitCode::Failure, "backend: vertex triangle " + std::to_string(t) + " out of range");
    for (const SurfaceTriangle& t : d.triangles) {
      for (int k = 0; k < 3; ++k)
        if (t.v[static_cast<std::size_t>(k)] < 0 || t.v[static_cast<std::size_t>(k)] >= n)
          throw Error(ExitCode::Failure, "backend: triangle vertex slot " + std::to_string(t.v[static_cast<std::size_t>(k)]) + " out of range");
      p.tri_v.insert(p.tri_v.end(), {t.v[0], t.v[1], t.v[2], 0});
      p.tri_param.insert(p.tri_param.end(), {t.wind[0], t.wind[1], t.wind[2], t.drag});
    }
    p.tri_offsets = d.triangle_offsets;
    p.vertex_tris = d.vertex_triangles;
    p.has_triangles = true;
  }
  p.n_planes = static_cast<int>(d.planes.size());
  p.n_spheres = static_cast<int>(d.spheres.size());
  p.radius.assign(d.radius.begin(), d.radius.end());
  p.radius.resize(static_cast<std::size_t>(n), 0.0);
  if (p.link_other.empty()) p.link_other.assign(2, 0);
  if (p.link_param.empty()) p.link_param.assign(4, 0.0);
  if (p.planes.empty()) p.planes.assign(8, 0.0);
  if (p.spheres.empty()) p.spheres.assign(8, 0.0);
  if (p.emitters.empty()) p.emitters.assign(12, 0.0);
  if (p.seeds.empty()) p.seeds.push_back(0);
  if (p.radius.empty()) p.radius.push_back(0.0);
  if (p.boxes.empty()) p.boxes.assign(8, 0.0);
  if (p.slot_id.empty()) p.slot_id.push_back(-1);
  if (p.tri_v.empty()) p.tri_v.assign(4, 0);
  if (p.tri_param.empty()) p.tri_param.assign(4, 0.0);
  if (p.tri_offsets.empty()) p.tri_offsets.assign(2, 0);
  if (p.vertex_tris.empty()) p.vertex_tris.push_back(0);
  return p;
}

// Spawn records as (slot | emitter << 32, index, id) triples. When a slot appears twice
// the last record wins (as the sequential oracle has it), so the kernel's writes never race.
inline std::vector<std::uint64_t> pack_spawn(const std::vector<SpawnRecord>& records, std::int64_t capacity,
                                             std::size_t n_emitters) {
  std::vector<std::uint64_t> out;
  std::unordered_set<std::int32_t> seen;
  out.reserve(records.size() * 3);
  for (auto it = records.rbegin(); it != records.rend(); ++it) {
    if (it->slot < 0 || it->slot >= capacity || it->emitter < 0 || static_cast<std::size_t>(it->emitter) >= n_emitters)
      throw Error(ExitCode::Failure, "backend: spawn record slot " + std::to_string(it->slot) + " / emitter " +
                                         std::to_string(it->emitter) + " out of range");
    if (!seen.insert(it->slot).second) continue;
    out.push_back(static_cast<std::uint32_t>(it->slot) | (static_cast<std::uint64_t>(it->emitter) << 32));
    out.push_back(it->index);
    out.push_back(static_cast<std::uint64_t>(it->id));
  }
  return out;
}

// Argument checks of the device backend (`who`: its name, "opencl" | "cuda").
inline void require_state(const char* who, const DeviceVector& v, std::int64_t capacity) {
  if (v.size() != 2 * capacity)
    throw Error(ExitCode::Failure, std::string(who) + ": a state vector must have 2 x capacity = " +
                                       std::to_string(2 * capacity) + " entries, got " + std::to_string(v.size()));
}
inline void require_velocity_sized(const char* who, const DeviceVector& v, std::int64_t capacity) {
  if (v.size() < capacity)
    throw Error(ExitCode::Failure, std::string(who) + ": an implicit-solve vector must have capacity = " +
                                       std::to_string(capacity) + " entries, got " + std::to_string(v.size()));
}
inline void require_combine(const char* who, const DeviceVector& base, const std::vector<double>& coef,
                            const std::vector<const DeviceVector*>& terms) {
  if (terms.size() > static_cast<std::size_t>(kMaxCombineTerms) || coef.size() != terms.size())
    throw Error(ExitCode::Failure, std::string(who) + ": combine takes at most 8 terms, one coefficient each");
  for (const DeviceVector* t : terms)
    if (t->size() != base.size())
      throw Error(ExitCode::Failure, std::string(who) + ": combine: a term's size differs from the base's");
}
inline void require_kill(const char* who, const std::vector<std::int32_t>& slots, std::int64_t capacity) {
  for (std::int32_t slot : slots)
    if (slot < 0 || slot >= capacity)
      throw Error(ExitCode::Failure, std::string(who) + ": kill: slot " + std::to_string(slot) + " out of range");
}

// Doubles -> device reals (float or double), as raw bytes.
inline std::vector<unsigned char> to_device_reals(const double* src, std::size_t count, bool dbl) {
  std::vector<unsigned char> bytes(count * (dbl ? sizeof(double) : sizeof(float)));
  if (dbl) {
    if (count) std::memcpy(bytes.data(), src, count * sizeof(double));
  } else {
    auto* f = reinterpret_cast<float*>(bytes.data());
    for (std::size_t i = 0; i < count; ++i) f[i] = static_cast<float>(src[i]);
  }
  return bytes;
}
inline std::vector<unsigned char> to_device_reals(const std::vector<Real4>& src, bool dbl) {
  return to_device_reals(src.empty() ? nullptr : src.front().data(), src.size() * 4, dbl);
}
inline std::vector<unsigned char> to_device_reals(const std::vector<double>& src, bool dbl) {
  return to_device_reals(src.data(), src.size(), dbl);
}
inline void from_device_reals(const std::vector<unsigned char>& bytes, bool dbl, std::vector<Real4>& dst) {
  const std::size_t count = bytes.size() / (dbl ? sizeof(double) : sizeof(float));
  dst.resize(count / 4);
  if (dst.empty()) return;
  if (dbl) {
    std::memcpy(dst.front().data(), bytes.data(), count * sizeof(double));
  } else {
    const auto* f = reinterpret_cast<const float*>(bytes.data());
    double* d = dst.front().data();
    for (std::size_t i = 0; i < count; ++i) d[i] = static_cast<double>(f[i]);
  }
}

}  // namespace drape::devpack
