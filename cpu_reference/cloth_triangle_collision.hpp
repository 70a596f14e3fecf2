// Cloth triangle collision on the cpu reference (feature "cloth_triangle_collision",
// docs/cloth_collision.md): Bridson, Fedkiw & Anderson 2002 over the step's path x0 -> x
// of every cloth vertex whose cloth has "model": "triangles", x0 where the previous call
// or restart_triangle_paths left the vertex (neither yet: x − dt v).
//   1. proximity: vertex–triangle and edge–edge pairs closer than the pair's thickness h at
//      the end of the step (pairs sharing a vertex excluded) get an inelastic impulse that
//      removes their approach, plus the repulsion of Bridson's stiff-spring limit, a
//      separating speed of 0.1 (h − gap) / dt;
//   2. continuous collision detection: impacts over the step (coplanarity cubic, then the
//      closeness test at its roots), each given the impulse that leaves the pair 0.1 h
//      apart along its normal at the step's end, Gauss–Seidel in a fixed order; up to
//      desc.ccd_passes passes, each detecting afresh;
//   3. impact zones (Provot 1997, Bridson et al. §7.4) for what the passes leave: the
//      vertices of each remaining impact are merged into a zone that moves by the zone's
//      mean displacement (mass-weighted; a pinned member holds it still), until no impact
//      is left; a zone moving as one cannot cross itself.
// Impulses act along the normal with the pair's weights c (cloth_ccd.hpp), J = Δ / Σ c² w,
// vertex k moving by c_k w_k J n: momentum is conserved pair by pair.
// Everything is serial in a fixed order except the detection, whose results are joined in
// order, so results do not depend on the thread count.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "backends/backend.hpp"
#include "cpu_reference/cloth_ccd.hpp"
#include "cpu_reference/cpu_vector.hpp"
#include "cpu_reference/swept_box_grid.hpp"

namespace drape::reference {

// What one call did (for the tests and the bench).
struct TriangleCollisionReport {
  std::int64_t proximity_pairs = 0;   // pairs within the thickness at the step's end
  std::int64_t first_impacts = 0;     // impacts found by the first CCD pass
  std::int32_t passes = 0;            // CCD passes that found impacts
  std::int32_t zone_rounds = 0;       // impact-zone rounds (0: the passes sufficed)
  std::int64_t unresolved = 0;        // impacts left when the zone rounds ran out (should be 0)
};

// One contact: four local vertices, their weights, the unit normal and the pair's thickness.
struct FeaturePair {
  std::array<std::int32_t, 4> v{};
  Weights c{};
  Point3 normal = Point3::UnitZ();
  double thickness = 0.0;
};

struct ClothTriangleCollision {
  // Static: local vertex -> slot; triangles and unique edges over local vertices; the
  // thickness of each (their cloth's); the CCD pass count.
  std::vector<std::int32_t> vertex_slot;
  std::vector<std::array<std::int32_t, 3>> triangles;
  std::vector<std::array<std::int32_t, 2>> edges;
  std::vector<double> vertex_thickness, triangle_thickness, edge_thickness;
  std::int32_t ccd_passes = 0;
  // Per call: start and end positions, velocities and inverse masses of the local vertices.
  std::vector<Point3> x0, x1, v;
  std::vector<double> w;
  SweptBoxGrid triangle_grid, edge_grid;
  // The positions the last call left (the next step's start), once there was a call.
  std::vector<Point3> previous;
  bool has_previous = false;
  bool enabled() const { return !triangles.empty(); }
};

void triangle_collision_setup(ClothTriangleCollision& g, const ClothTriangleCollisionDesc& desc);

// One call on the state (positions [0, n), velocities [n, 2n)) after a step of size dt.
template <typename Real>
TriangleCollisionReport resolve_triangle_collisions(ClothTriangleCollision& g, std::vector<Vec4Of<Real>>& state,
                                                    std::int64_t n, double dt);

// The next call sweeps from the positions in `state` (Backend::restart_cloth_paths).
template <typename Real>
void restart_triangle_paths(ClothTriangleCollision& g, const std::vector<Vec4Of<Real>>& state);

// The parts, for the tests: candidate detection at the current g.x0 / g.x1 and one impulse.
std::vector<FeaturePair> find_proximities(ClothTriangleCollision& g);
std::vector<FeaturePair> find_impacts(ClothTriangleCollision& g, const std::vector<std::int32_t>* zone = nullptr);

}  // namespace drape::reference
