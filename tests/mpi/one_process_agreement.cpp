#include "one_process_agreement.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "mpi/comm.hpp"

namespace drape::mpi {

Agreement step_beside_one_process(const Scene& scene, DecomposedSimulation& sim,
                                  const std::function<void()>& after_step) {
  Simulation reference(scene);
  const MPI_Comm world = MPI_COMM_WORLD;
  const std::int64_t n = scene.declared_particle_count();
  std::vector<std::int64_t> expected(static_cast<std::size_t>(n));
  std::iota(expected.begin(), expected.end(), 0);
  std::map<std::int64_t, int> owner_before;
  Agreement a;
  bool ownership_failed = false;
  while (!sim.done()) {
    reference.advance();
    sim.advance();
    // Ownership: the owned ids of all ranks are 0..n-1, each exactly once.
    std::vector<std::int64_t> tagged;  // id, rank
    for (auto id : sim.owned_ids()) tagged.insert(tagged.end(), {id, sim.rank()});
    const std::vector<std::int64_t> all = gather_to_root(world, tagged);
    if (sim.rank() == 0) {
      std::vector<std::int64_t> ids;
      const ParticleSnapshot ref = reference.particles();
      for (std::size_t k = 0; k < all.size(); k += 2) {
        ids.push_back(all[k]);
        auto it = owner_before.find(all[k]);
        if (it != owner_before.end() && it->second != all[k + 1]) {
          ++a.migrations;
          const Vec3& v = ref.velocities[static_cast<std::size_t>(all[k])];
          a.fastest_migrant = std::max(a.fastest_migrant, std::abs(v[0]));
        }
        owner_before[all[k]] = static_cast<int>(all[k + 1]);
      }
      std::sort(ids.begin(), ids.end());
      if (!ownership_failed && ids != expected) {
        ADD_FAILURE() << "step " << sim.step_index() << ": an id lost or owned twice";
        ownership_failed = true;
      }
    }
    if (after_step) after_step();
    EXPECT_EQ(sim.frame_due(), reference.frame_due());
    if (!sim.frame_due()) continue;
    ++a.frames;
    const SimulationStats st = sim.stats();
    const SimulationStats rs = reference.stats();
    EXPECT_EQ(st.contacts, rs.contacts) << "step " << st.step;
    a.most_contacts = std::max(a.most_contacts, rs.contacts);
    EXPECT_EQ(st.particles, rs.particles);
    EXPECT_NEAR(st.kinetic_energy, rs.kinetic_energy, 1e-12 * (1.0 + rs.kinetic_energy));
    EXPECT_NEAR(st.momentum[0], rs.momentum[0], 1e-12);
    EXPECT_EQ(st.step, rs.step);
    EXPECT_DOUBLE_EQ(st.time, rs.time);
    const ParticleSnapshot got = sim.gather();
    if (sim.rank() != 0) continue;
    const ParticleSnapshot want = reference.particles();
    EXPECT_EQ(got.ids, want.ids);
    if (got.ids != want.ids) continue;
    for (std::size_t i = 0; i < want.ids.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        a.worst = std::max(a.worst, std::abs(got.positions[i][k] - want.positions[i][k]));
        a.worst = std::max(a.worst, std::abs(got.velocities[i][k] - want.velocities[i][k]) * scene.time.dt);
      }
  }
  return a;
}

}  // namespace drape::mpi
