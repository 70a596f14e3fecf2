// The hydrostatic column at the first slice's size (768 particles in a 0.32 m tank, 1.4 s;
// 2.6 s in Release since small fluids run on one thread, 19–21 s before): the same checks
// as tests/test_fluid_hydrostatic.cpp's small column, with less of the fluid at the edges.
#include <gtest/gtest.h>

#include "fluid_column.hpp"

namespace drape {
namespace {

TEST(FluidColumnLong, PbfSettlesToItsRestVolume) {
  const fluid_test::Column c;  // 8 × 12 × 8 particles, spacing 0.04 m, dt 0.004 s, 1.4 s
  Simulation sim(parse_scene(c.scene()), RunOptions{BackendKind::Cpu, Precision::Float64, std::nullopt, true});
  double settled = 0.0;
  while (!sim.done()) {
    sim.advance();
    if (sim.step_index() == 200) {
      settled = fluid_test::top_layer(sim.particles().positions, 64);
      sim.stats();
    }
  }
  const ParticleSnapshot end = sim.particles();
  const SimulationStats last = sim.stats();
  EXPECT_LE(last.density_error_average, 0.001);
  const double top = fluid_test::top_layer(end.positions, 64);
  EXPECT_NEAR(top + 0.5 * c.spacing, c.rest_height(), 0.05 * c.rest_height());
  EXPECT_NEAR(top, settled, 0.1 * c.spacing);
}

}  // namespace
}  // namespace drape
