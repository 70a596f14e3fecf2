#include "cpu_reference/cloth_triangle_collision.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

namespace drape::reference {
namespace {

constexpr double kCcdTolerance = 1e-3;  // of the pair's thickness: an impact is a touch this close
constexpr double kCcdSeparation = 0.1;  // of the pair's thickness: the gap an impact is left with
constexpr double kRepulsionRate = 0.1;  // of the overlap per step: Bridson's separating speed
// Of the thickness: closer than this, the closest points' difference is rounding and gives
// no normal; such a pair is an impact at t = 0 for the CCD, whose normal is the geometry's.
constexpr double kMinProximity = 1e-6;
constexpr int kMaxZoneRounds = 64;
constexpr std::int64_t kParallelThreshold = 512;

Box3 box_of(const std::array<std::int32_t, 3>& verts, int count, const std::vector<Point3>& a,
            const std::vector<Point3>& b, double pad) {
  Box3 box;
  box.lo.fill(INFINITY);
  box.hi.fill(-INFINITY);
  for (int k = 0; k < count; ++k)
    for (const auto* x : {&a, &b}) {
      const Point3& p = (*x)[static_cast<std::size_t>(verts[static_cast<std::size_t>(k)])];
      for (int d = 0; d < 3; ++d) {
        box.lo[d] = std::min(box.lo[d], p[d] - pad);
        box.hi[d] = std::max(box.hi[d], p[d] + pad);
      }
    }
  return box;
}

bool shares(const std::int32_t* a, int na, const std::int32_t* b, int nb) {
  for (int i = 0; i < na; ++i)
    for (int j = 0; j < nb; ++j)
      if (a[i] == b[j]) return true;
  return false;
}

Quad quad_of(const std::vector<Point3>& x, const std::array<std::int32_t, 4>& v) {
  return {x[static_cast<std::size_t>(v[0])], x[static_cast<std::size_t>(v[1])], x[static_cast<std::size_t>(v[2])],
          x[static_cast<std::size_t>(v[3])]};
}

// Narrow phase of one candidate pair: fills `out` and returns whether it is a contact.
using Narrow = bool (*)(const ClothTriangleCollision& g, const std::array<std::int32_t, 4>& v, double h,
                        FeaturePair& out);

// A pair closer than h at the end positions, its normal the closest points' difference.
template <FeatureClosest (*Closest)(const Quad&)>
bool proximity(const ClothTriangleCollision& g, const std::array<std::int32_t, 4>& v, double h, FeaturePair& out) {
  const Quad x = quad_of(g.x1, v);
  const FeatureClosest near = Closest(x);
  if (!(near.distance < h && near.distance > kMinProximity * h)) return false;
  out = {v, near.c, combine(near.c, x) / near.distance, h};
  return true;
}

template <Impact (*Detect)(const Quad&, const Quad&, double)>
bool impact(const ClothTriangleCollision& g, const std::array<std::int32_t, 4>& v, double h, FeaturePair& out) {
  const Impact im = Detect(quad_of(g.x0, v), quad_of(g.x1, v), kCcdTolerance * h);
  if (!(im.t <= 1)) return false;
  out = {v, im.c, im.normal, h};
  return true;
}

// Every vertex–triangle and edge–edge pair whose boxes overlap (boxes over x0 and x1,
// inflated by pad × the primitive's thickness), not sharing a vertex, not inside one
// zone, through the narrow phases; in the order (vertex, triangle) then (edge, edge).
std::vector<FeaturePair> detect(ClothTriangleCollision& g, double pad, Narrow vt, Narrow ee,
                                const std::vector<std::int32_t>* zone) {
  std::vector<Box3> tri_boxes(g.triangles.size()), edge_boxes(g.edges.size());
  for (std::size_t t = 0; t < g.triangles.size(); ++t)
    tri_boxes[t] = box_of(g.triangles[t], 3, g.x0, g.x1, pad * g.triangle_thickness[t]);
  for (std::size_t e = 0; e < g.edges.size(); ++e)
    edge_boxes[e] = box_of({g.edges[e][0], g.edges[e][1], 0}, 2, g.x0, g.x1, pad * g.edge_thickness[e]);
  const double min_cell = 1e-9;
  g.triangle_grid.build(tri_boxes, min_cell);
  g.edge_grid.build(edge_boxes, min_cell);
  const auto nv = static_cast<std::int64_t>(g.vertex_slot.size()), ne = static_cast<std::int64_t>(g.edges.size());
  auto in_one_zone = [&](const std::array<std::int32_t, 4>& v) {
    if (!zone) return false;
    const std::int32_t z = (*zone)[static_cast<std::size_t>(v[0])];
    return z == (*zone)[static_cast<std::size_t>(v[1])] && z == (*zone)[static_cast<std::size_t>(v[2])] &&
           z == (*zone)[static_cast<std::size_t>(v[3])];
  };
  const int threads = nv + ne >= kParallelThreshold ? omp_get_max_threads() : 1;
  std::vector<std::vector<FeaturePair>> found(static_cast<std::size_t>(threads));
#pragma omp parallel num_threads(threads)
  {
    auto& mine = found[static_cast<std::size_t>(omp_get_thread_num())];
    std::vector<std::int32_t> hits, tri_stamp(g.triangles.size(), -1), edge_stamp(g.edges.size(), -1);
    FeaturePair pair;
    // Static schedule: thread k gets the k-th contiguous block, so joining in thread order
    // gives the serial order.
#pragma omp for schedule(static)
    for (std::int64_t q = 0; q < nv + ne; ++q) {
      hits.clear();
      if (q < nv) {
        const auto p = static_cast<std::int32_t>(q);
        const Box3 box = box_of({p, 0, 0}, 1, g.x0, g.x1, pad * g.vertex_thickness[static_cast<std::size_t>(p)]);
        g.triangle_grid.query(box, hits, tri_stamp, p);
        for (std::int32_t t : hits) {
          const auto& tri = g.triangles[static_cast<std::size_t>(t)];
          if (shares(&p, 1, tri.data(), 3)) continue;
          const std::array<std::int32_t, 4> v{p, tri[0], tri[1], tri[2]};
          if (in_one_zone(v)) continue;
          const double h = 0.5 * (g.vertex_thickness[static_cast<std::size_t>(p)] + g.triangle_thickness[static_cast<std::size_t>(t)]);
          if (vt(g, v, h, pair)) mine.push_back(pair);
        }
      } else {
        const auto e = static_cast<std::int32_t>(q - nv);
        g.edge_grid.query(edge_boxes[static_cast<std::size_t>(e)], hits, edge_stamp, e);
        for (std::int32_t f : hits) {
          if (f <= e) continue;
          const auto& a = g.edges[static_cast<std::size_t>(e)];
          const auto& b = g.edges[static_cast<std::size_t>(f)];
          if (shares(a.data(), 2, b.data(), 2)) continue;
          const std::array<std::int32_t, 4> v{a[0], a[1], b[0], b[1]};
          if (in_one_zone(v)) continue;
          const double h = 0.5 * (g.edge_thickness[static_cast<std::size_t>(e)] + g.edge_thickness[static_cast<std::size_t>(f)]);
          if (ee(g, v, h, pair)) mine.push_back(pair);
        }
      }
    }
  }
  std::vector<FeaturePair> all;
  for (auto& part : found) all.insert(all.end(), part.begin(), part.end());
  return all;
}

// Moves the pair's vertices along its normal: the gap Σ c x · n gains `gain` (metres) and
// the relative normal velocity Σ c v · n gains `speed`; each through J = Δ / Σ c² w.
void push_apart(ClothTriangleCollision& g, const FeaturePair& p, double gain, double speed) {
  double den = 0;
  for (int k = 0; k < 4; ++k) den += p.c[k] * p.c[k] * g.w[static_cast<std::size_t>(p.v[k])];
  if (!(den > 0)) return;  // all pinned
  for (int k = 0; k < 4; ++k) {
    const auto i = static_cast<std::size_t>(p.v[k]);
    const Point3 dir = (p.c[k] * g.w[i] / den) * p.normal;
    g.x1[i] += gain * dir;
    g.v[i] += speed * dir;
  }
}

double gap(const ClothTriangleCollision& g, const FeaturePair& p) { return combine(p.c, quad_of(g.x1, p.v)).dot(p.normal); }
double closing(const ClothTriangleCollision& g, const FeaturePair& p) {
  return combine(p.c, quad_of(g.v, p.v)).dot(p.normal);
}

// Proximity impulse: the relative normal speed raised to kRepulsionRate (h − gap) / dt
// (which removes any approach), the position moving with it over the step.
void repel(ClothTriangleCollision& g, const FeaturePair& p, double dt) {
  const double overlap = p.thickness - gap(g, p);
  if (!(overlap > 0)) return;
  const double du = kRepulsionRate * overlap / dt - closing(g, p);
  if (du > 0) push_apart(g, p, dt * du, du);
}

// Impact impulse: the end gap raised to kCcdSeparation h, the approach removed.
void stop_impact(ClothTriangleCollision& g, const FeaturePair& p) {
  const double short_by = kCcdSeparation * p.thickness - gap(g, p);
  if (short_by > 0) push_apart(g, p, short_by, 0.0);
  const double approach = -closing(g, p);
  if (approach > 0) push_apart(g, p, 0.0, approach);
}

std::int32_t find_root(std::vector<std::int32_t>& parent, std::int32_t i) {
  while (parent[static_cast<std::size_t>(i)] != i) {
    parent[static_cast<std::size_t>(i)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
    i = parent[static_cast<std::size_t>(i)];
  }
  return i;
}

// Each zone of two or more vertices moves by its mean displacement over the step
// (mass-weighted; the pinned members' mean when it has any, so it holds still).
void move_zones_rigidly(ClothTriangleCollision& g, std::vector<std::int32_t>& parent, double dt) {
  const auto nv = g.vertex_slot.size();
  std::vector<Point3> sum(nv, Point3::Zero()), pinned_sum(nv, Point3::Zero());
  std::vector<double> mass(nv, 0.0), pinned(nv, 0.0), members(nv, 0.0);
  for (std::size_t i = 0; i < nv; ++i) {
    const auto r = static_cast<std::size_t>(find_root(parent, static_cast<std::int32_t>(i)));
    const Point3 d = g.x1[i] - g.x0[i];
    members[r] += 1;
    if (g.w[i] > 0) {
      sum[r] += d / g.w[i];
      mass[r] += 1 / g.w[i];
    } else {
      pinned_sum[r] += d;
      pinned[r] += 1;
    }
  }
  for (std::size_t i = 0; i < nv; ++i) {
    const auto r = static_cast<std::size_t>(find_root(parent, static_cast<std::int32_t>(i)));
    if (members[r] < 2 || !(g.w[i] > 0)) continue;
    const Point3 target = pinned[r] > 0 ? Point3(pinned_sum[r] / pinned[r]) : Point3(sum[r] / mass[r]);
    const Point3 delta = target - (g.x1[i] - g.x0[i]);
    g.x1[i] += delta;
    g.v[i] += delta / dt;
  }
}


}  // namespace

void triangle_collision_setup(ClothTriangleCollision& g, const ClothTriangleCollisionDesc& desc) {
  g = ClothTriangleCollision{};
  g.ccd_passes = desc.ccd_passes;
  std::map<std::int32_t, std::int32_t> local;
  for (const auto& t : desc.triangles)
    for (std::int32_t s : t) local.emplace(s, 0);
  for (auto& [slot, index] : local) {
    index = static_cast<std::int32_t>(g.vertex_slot.size());
    g.vertex_slot.push_back(slot);
  }
  g.vertex_thickness.assign(g.vertex_slot.size(), 0.0);
  std::map<std::pair<std::int32_t, std::int32_t>, double> edges;
  for (std::size_t t = 0; t < desc.triangles.size(); ++t) {
    std::array<std::int32_t, 3> tri{};
    for (int k = 0; k < 3; ++k) tri[k] = local.at(desc.triangles[t][k]);
    const double h = desc.thickness[t];
    g.triangles.push_back(tri);
    g.triangle_thickness.push_back(h);
    for (int k = 0; k < 3; ++k) {
      auto& vh = g.vertex_thickness[static_cast<std::size_t>(tri[k])];
      vh = std::max(vh, h);
      const auto key = std::minmax(tri[k], tri[(k + 1) % 3]);
      auto& eh = edges[{key.first, key.second}];
      eh = std::max(eh, h);
    }
  }
  for (const auto& [e, h] : edges) {
    g.edges.push_back({e.first, e.second});
    g.edge_thickness.push_back(h);
  }
}

std::vector<FeaturePair> find_proximities(ClothTriangleCollision& g) {
  const std::vector<Point3> start = g.x0;
  g.x0 = g.x1;  // boxes around the end positions only
  std::vector<FeaturePair> pairs = detect(g, 0.5, proximity<vertex_triangle_closest>, proximity<edge_edge_closest>, nullptr);
  g.x0 = start;
  return pairs;
}

std::vector<FeaturePair> find_impacts(ClothTriangleCollision& g, const std::vector<std::int32_t>* zone) {
  return detect(g, 0.5 * kCcdTolerance, impact<vertex_triangle_impact>, impact<edge_edge_impact>, zone);
}

template <typename Real>
TriangleCollisionReport resolve_triangle_collisions(ClothTriangleCollision& g, std::vector<Vec4Of<Real>>& s,
                                                    std::int64_t n, double dt) {
  TriangleCollisionReport report;
  if (!g.enabled() || !(dt > 0)) return report;
  const auto nv = g.vertex_slot.size();
  g.x0.resize(nv);
  g.x1.resize(nv);
  g.v.resize(nv);
  g.w.resize(nv);
  for (std::size_t i = 0; i < nv; ++i) {
    const auto& x = s[static_cast<std::size_t>(g.vertex_slot[i])];
    const auto& u = s[static_cast<std::size_t>(n + g.vertex_slot[i])];
    g.x1[i] = Point3(x[0], x[1], x[2]);
    g.v[i] = Point3(u[0], u[1], u[2]);
    g.w[i] = u[3] == Real(0) ? 0.0 : static_cast<double>(x[3]);  // a dead slot never moves
    // From where the last call left it: the path x − dt v is wrong wherever a collider or
    // friction changed the velocity within the step (a sheet on the floor).
    g.x0[i] = g.has_previous ? g.previous[i] : Point3(g.x1[i] - dt * g.v[i]);
  }
  const std::vector<FeaturePair> near = find_proximities(g);
  report.proximity_pairs = static_cast<std::int64_t>(near.size());
  for (const FeaturePair& p : near) repel(g, p, dt);
  std::vector<FeaturePair> impacts;
  for (std::int32_t pass = 0; pass < g.ccd_passes; ++pass) {
    impacts = find_impacts(g);
    if (pass == 0) report.first_impacts = static_cast<std::int64_t>(impacts.size());
    if (impacts.empty()) break;
    ++report.passes;
    for (const FeaturePair& p : impacts) stop_impact(g, p);
  }
  if (report.passes == g.ccd_passes) {  // the last pass may have left impacts: the zones
    std::vector<std::int32_t> parent(nv), zone(nv);
    std::iota(parent.begin(), parent.end(), 0);
    for (; report.zone_rounds < kMaxZoneRounds; ++report.zone_rounds) {
      for (std::size_t i = 0; i < nv; ++i) zone[i] = find_root(parent, static_cast<std::int32_t>(i));
      impacts = find_impacts(g, &zone);
      if (impacts.empty()) break;
      for (const FeaturePair& p : impacts)
        for (int k = 1; k < 4; ++k) parent[static_cast<std::size_t>(find_root(parent, p.v[k]))] = find_root(parent, p.v[0]);
      move_zones_rigidly(g, parent, dt);
    }
    report.unresolved = static_cast<std::int64_t>(impacts.size());
  }
  for (std::size_t i = 0; i < nv; ++i) {
    if (!(g.w[i] > 0)) continue;
    auto& x = s[static_cast<std::size_t>(g.vertex_slot[i])];
    auto& u = s[static_cast<std::size_t>(n + g.vertex_slot[i])];
    for (int d = 0; d < 3; ++d) {
      x[static_cast<std::size_t>(d)] = static_cast<Real>(g.x1[i][d]);
      u[static_cast<std::size_t>(d)] = static_cast<Real>(g.v[i][d]);
    }
  }
  restart_triangle_paths(g, s);  // as stored (rounded to Real)
  return report;
}

template <typename Real>
void restart_triangle_paths(ClothTriangleCollision& g, const std::vector<Vec4Of<Real>>& s) {
  if (!g.enabled()) return;
  g.previous.resize(g.vertex_slot.size());
  for (std::size_t i = 0; i < g.vertex_slot.size(); ++i) {
    const auto& x = s[static_cast<std::size_t>(g.vertex_slot[i])];
    g.previous[i] = Point3(x[0], x[1], x[2]);
  }
  g.has_previous = true;
}

template void restart_triangle_paths<float>(ClothTriangleCollision&, const std::vector<Vec4Of<float>>&);
template void restart_triangle_paths<double>(ClothTriangleCollision&, const std::vector<Vec4Of<double>>&);
template TriangleCollisionReport resolve_triangle_collisions<float>(ClothTriangleCollision&,
                                                                    std::vector<Vec4Of<float>>&, std::int64_t, double);
template TriangleCollisionReport resolve_triangle_collisions<double>(ClothTriangleCollision&,
                                                                     std::vector<Vec4Of<double>>&, std::int64_t, double);

}  // namespace drape::reference
