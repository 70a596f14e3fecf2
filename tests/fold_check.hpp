// Cloth self-collision checks shared by the fast folding test
// (tests/test_cloth_self_collision.cpp) and the long one on scenes/fold.json
// (tests/long/test_fold_scene.cpp): exclusion sets, close vertex pairs, and the fold check.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "backend_matrix.hpp"
#include "pipeline/cloth_builder.hpp"
#include "pipeline/system_builder.hpp"

namespace drape::testing {

// Per vertex id (cloths only, no declared particles) the ids it must not repel.
inline std::vector<std::vector<std::int64_t>> exclusions_of(Scene scene) {
  const ClothSurfaces surfaces = expand_cloths(scene);
  SystemLayout layout = build_system(scene, Precision::Float64);
  attach_cloth_self_collision(surfaces, layout.slot_of_id, layout.desc);
  std::vector<std::int64_t> id_of_slot(static_cast<std::size_t>(layout.capacity), -1);
  for (std::size_t id = 0; id < layout.slot_of_id.size(); ++id)
    id_of_slot[static_cast<std::size_t>(layout.slot_of_id[id])] = static_cast<std::int64_t>(id);
  std::vector<std::vector<std::int64_t>> out(static_cast<std::size_t>(surfaces.vertex_count));
  for (std::size_t k = 0; k < layout.desc.self_slots.size(); ++k) {
    auto& e = out[static_cast<std::size_t>(id_of_slot[static_cast<std::size_t>(layout.desc.self_slots[k])])];
    for (auto j = layout.desc.self_exclusion_offsets[k]; j < layout.desc.self_exclusion_offsets[k + 1]; ++j)
      e.push_back(id_of_slot[static_cast<std::size_t>(layout.desc.self_exclusions[static_cast<std::size_t>(j)])]);
    std::sort(e.begin(), e.end());
  }
  return out;
}

// The closest vertex pair outside the exclusion sets, and how many pairs are closer than `limit`.
struct ClosePairs {
  double closest = 1e30;
  std::int64_t below = 0;
};
inline ClosePairs close_pairs(const ParticleSnapshot& p, const std::vector<std::vector<std::int64_t>>& excl, double limit) {
  ClosePairs r;
  for (std::size_t a = 0; a < p.positions.size(); ++a)
    for (std::size_t b = a + 1; b < p.positions.size(); ++b) {
      const auto& e = excl[static_cast<std::size_t>(p.ids[a])];
      if (std::binary_search(e.begin(), e.end(), p.ids[b])) continue;
      double d2 = 0;
      for (int k = 0; k < 3; ++k) d2 += (p.positions[a][k] - p.positions[b][k]) * (p.positions[a][k] - p.positions[b][k]);
      const double d = std::sqrt(d2);
      r.closest = std::min(r.closest, d);
      if (d < limit) ++r.below;
    }
  return r;
}

// How many vertices of the part past the hinge (columns > hinge + 2, away from the fold
// itself) have a vertex of the part before it (columns < hinge) within `limit`: those
// lying on the other half.
inline std::int64_t landed_on_the_other_half(const ParticleSnapshot& p, std::int64_t cols, std::int64_t hinge, double limit) {
  std::int64_t count = 0;
  for (std::size_t a = 0; a < p.positions.size(); ++a) {
    if (p.ids[a] % cols <= hinge + 2) continue;
    for (std::size_t b = 0; b < p.positions.size(); ++b) {
      if (p.ids[b] % cols >= hinge) continue;
      double d2 = 0;
      for (int k = 0; k < 3; ++k) d2 += (p.positions[a][k] - p.positions[b][k]) * (p.positions[a][k] - p.positions[b][k]);
      if (d2 < limit * limit) {
        ++count;
        break;
      }
    }
  }
  return count;
}

// A half-closed book (the mesh of scenes/fold.obj, smaller): a rows × cols sheet whose
// columns 0 .. hinge lie flat just above the floor and whose columns past the hinge rise
// back over them at `alpha_deg` (so the upper part is shorter and lands inside the lower
// one). Under gravity the upper part falls onto the lower one: the sheet folds onto itself.
// Thickness = spacing (vertex–vertex repulsion needs thickness above spacing/√2 to keep a
// vertex from slipping between the vertices of another layer).
inline Cloth folded_sheet(std::int64_t rows, std::int64_t cols, std::int64_t hinge, double alpha_deg, bool self_collision) {
  const double sp = 0.02, thickness = 0.02, y0 = thickness + 0.002, a = alpha_deg * std::acos(-1.0) / 180.0;
  Cloth c;
  c.mesh_path = "folded_sheet (built in the test)";
  for (std::int64_t r = 0; r < rows; ++r)
    for (std::int64_t col = 0; col < cols; ++col) {
      const double z = (static_cast<double>(r) - 0.5 * static_cast<double>(rows - 1)) * sp;
      const double s = static_cast<double>(col - hinge) * sp;  // signed distance from the hinge
      c.mesh_vertices.push_back(col <= hinge ? Vec3{s, y0, z} : Vec3{-s * std::cos(a), y0 + s * std::sin(a), z});
    }
  for (std::int64_t r = 0; r + 1 < rows; ++r)
    for (std::int64_t col = 0; col + 1 < cols; ++col) {
      const std::int64_t v = r * cols + col;
      c.mesh_triangles.push_back({v, v + 1, v + cols + 1});
      c.mesh_triangles.push_back({v, v + cols + 1, v + cols});
    }
  c.total_mass = 0.05;
  c.structural = {1500, 0.1};
  c.bend = {2, 0.01};
  c.thickness = thickness;
  c.self_collision = self_collision;
  return c;
}

// A sheet folded at column `hinge` of `cols` (vertex id = r · cols + c, the part past
// the hinge shorter and above the rest, as scenes/fold.obj): under gravity it folds onto
// itself. Checks that it really folded: nearly all vertices of the upper part (away from
// the hinge) come within two thicknesses of a vertex of the lower part at some frame
// (contact), at the end no pair outside the exclusion sets is closer than half the
// thickness and the upper part lies on the lower one (above 1.5 thicknesses, the lower
// one lying at one). And, as the control, that the same scene without self-collision
// (`off`) ends with the upper part fallen through the lower one onto the floor: many
// pairs closer than half the thickness (so the check can fail).
inline void check_fold(const Scene& on, const Scene& off, const RunOptions& options, std::int64_t cols,
                       std::int64_t hinge) {
  const auto excl = exclusions_of(on);
  const double thickness = on.cloths.at(0).thickness;
  const std::int64_t rows = on.cloths[0].vertex_count() / cols;
  const std::int64_t upper = rows * (cols - hinge - 3);  // columns > hinge + 2
  Simulation sim(on, options);
  std::int64_t most_landed = 0;
  while (!sim.done()) {
    sim.advance();
    if (sim.step_index() % 10 == 0)
      most_landed = std::max(most_landed, landed_on_the_other_half(sim.particles(), cols, hinge, 2 * thickness));
  }
  const ParticleSnapshot p = sim.particles();
  ::testing::Test::RecordProperty("most_landed", std::to_string(most_landed));
  EXPECT_GE(most_landed, upper * 9 / 10) << "of " << upper << ": the sheet did not fold onto itself";
  const ClosePairs with = close_pairs(p, excl, 0.5 * thickness);
  ::testing::Test::RecordProperty("closest_pair", std::to_string(with.closest));
  EXPECT_EQ(with.below, 0) << "closest non-neighbour pair " << with.closest;
  for (std::size_t k = 0; k < p.positions.size(); ++k) {
    if (p.ids[k] % cols <= hinge + 2) continue;
    EXPECT_GT(p.positions[k][1], 1.5 * thickness) << "vertex " << p.ids[k] << " should lie on the lower layer";
  }

  Simulation control(off, options);
  const ClosePairs without = close_pairs(run_to_end(control), excl, 0.5 * thickness);
  ::testing::Test::RecordProperty("pairs_closer_than_half_a_thickness_without", std::to_string(without.below));
  EXPECT_GT(without.below, upper / 2) << "without self-collision the upper part should end inside the lower one";
}

}  // namespace drape::testing
