// The hydrostatic column at the first slice's size (768 particles in a 0.32 m tank, 1.4 s;
// 2.6 s in Release since small fluids run on one thread, 19–21 s before): the same checks
// as tests/test_fluid_hydrostatic.cpp's small column, with less of the fluid at the edges.
#include <gtest/gtest.h>

#include <vector>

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

// The pressure against depth (docs/fluids.md, "Hydrostatic column"): the same column
// settled for 1.4 s, then its layer-mean pressure (PBF's, from the multipliers, over 50
// further steps) fitted by a line over the layers a support radius (2 s) or more from the
// floor and from the free surface (layers 2 .. 9 of 12). With the walls' hydrostatic
// boundary pressure the pressure grows as ρ g per metre of depth within 2% and reaches 0
// within 0.3 s of the surface (top layer + s/2). Measured (settles of 1.2 to 2.0 s): slope
// 1.0006 to 1.0081 ρg, zero 0.16 to 0.2 s above the surface. With the default mirrored
// walls the slope is 1.10 ρg: the side walls' band, whose truncated kernels carry only part
// of the vertical gradient; the test checks that too, so that it shows the cause.
fluid_test::PressureLine settled_pressure_line(const fluid_test::Column& c) {
  Simulation sim(parse_scene(c.scene()), RunOptions{BackendKind::Cpu, Precision::Float64, std::nullopt, true});
  while (!sim.done()) sim.advance();
  const fluid_test::Pressures p = fluid_test::pressures_after(parse_scene(c.scene()), sim.particles(), 50);
  const std::vector<fluid_test::Layer> layers = fluid_test::layer_means(p, static_cast<std::size_t>(c.nx * c.nz));
  EXPECT_EQ(layers.size(), static_cast<std::size_t>(c.ny));
  fluid_test::PressureLine line = fluid_test::fit_pressure(layers, 2, layers.size() - 3);
  line.zero -= layers.back().y + 0.5 * c.spacing;  // from the free surface
  return line;
}

TEST(FluidColumnLong, PbfPressureGrowsAsRhoGDepthWithHydrostaticWalls) {
  fluid_test::Column c;  // 8 × 12 × 8 particles, spacing 0.04 m, dt 0.004 s, 1.4 s
  c.fluid = R"({"wall_pressure": "hydrostatic"})";
  const fluid_test::PressureLine hydrostatic = settled_pressure_line(c);
  const double rho_g = 1000.0 * 9.81;
  EXPECT_NEAR(hydrostatic.slope / rho_g, 1.0, 0.02);
  EXPECT_NEAR(hydrostatic.zero, 0.0, 0.3 * c.spacing);
  c.fluid = R"({"wall_pressure": "mirror"})";
  EXPECT_GT(settled_pressure_line(c).slope / rho_g, 1.05) << "the mirrored walls' band no longer steepens the gradient";
}

}  // namespace
}  // namespace drape
