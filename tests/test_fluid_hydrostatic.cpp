// A fluid column at rest (docs/fluids.md, "Hydrostatic column"): it settles to its rest
// volume and stays there, and the pressure at depth d is ρ g d, for PBF (pressure from
// the multipliers) and WCSPH (from the equation of state), with both kernels.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cmath>

#include "fluid_column.hpp"

namespace drape {
namespace {

using fluid_test::Column;

// Mass: every particle keeps rest_density · spacing³ (read back from Σ m g y).
double mass_of(Simulation& run) {
  const ParticleSnapshot snap = run.particles();
  double sum_y = 0.0;
  for (const auto& p : snap.positions) sum_y += p[1];
  return run.stats().potential_energy / (9.81 * sum_y);
}

// Settles the column, checks its volume, mass, density error and still surface, and
// returns the settled particles. The surface is compared between 60% and the end.
ParticleSnapshot settle(const Column& c, double max_error, double volume_tolerance) {
  Simulation sim(parse_scene(c.scene()), RunOptions{BackendKind::Cpu, Precision::Float64, std::nullopt, true});
  const double s = c.spacing, mass = 1000.0 * s * s * s;
  const std::size_t layer = static_cast<std::size_t>(c.nx * c.nz);
  EXPECT_NEAR(mass_of(sim), mass, 1e-12 * mass);
  const std::int64_t check_step = std::llround(0.6 * c.duration / c.dt);
  double settled = 0.0;
  while (!sim.done()) {
    sim.advance();
    if (sim.step_index() == check_step) {
      settled = fluid_test::top_layer(sim.particles().positions, layer);
      sim.stats();  // the error below is over the steps after this one
    }
  }
  const ParticleSnapshot end = sim.particles();
  EXPECT_EQ(static_cast<std::int64_t>(end.ids.size()), c.count());
  const SimulationStats last = sim.stats();
  EXPECT_LE(last.density_error_average, max_error);
  EXPECT_GT(last.pressure_iterations, 0);
  const double top = fluid_test::top_layer(end.positions, layer);
  EXPECT_NEAR(top + 0.5 * s, c.rest_height(), volume_tolerance * c.rest_height());
  EXPECT_NEAR(top, settled, 0.1 * s) << "the free surface drifts";
  EXPECT_NEAR(mass_of(sim), mass, 1e-12 * mass);
  return end;
}

// The pressure of the settled column against ρ g d, d below the free surface (the top
// layer's height + s/2), over the particles at least a spacing from the side walls (the
// tank's edges and corners lack some of the walls' density, docs/fluids.md): the bottom
// layer's mean, and the slope of a least-squares line P(d) through the particles deeper
// than two spacings (nearer the surface the kernel lacks neighbours above).
void expect_hydrostatic(const Column& c, const ParticleSnapshot& settled, double tolerance, bool all_columns) {
  const Scene scene = parse_scene(c.scene());
  const fluid_test::Pressures p = fluid_test::pressures_after(scene, settled, std::getenv("AVG") ? std::atoi(std::getenv("AVG")) : 10);
  const double s = c.spacing, rho_g = 1000.0 * 9.81;
  const double surface = fluid_test::top_layer(p.positions, static_cast<std::size_t>(c.nx * c.nz)) + 0.5 * s;
  double bottom_y = INFINITY;
  for (const Vec3& x : p.positions) bottom_y = std::min(bottom_y, x[1]);
  double sd = 0, sp = 0, sdd = 0, sdp = 0, bottom_p = 0, bottom_d = 0;
  int used = 0, bottom = 0;
  for (std::size_t i = 0; i < p.positions.size(); ++i) {
    const Vec3& x = p.positions[i];
    if (!all_columns && (x[0] < s || x[0] > c.width() - s || x[2] < s || x[2] > c.depth() - s)) continue;
    const double d = surface - x[1], pressure = p.pressure[i];
    if (x[1] < bottom_y + 0.5 * s) bottom_p += pressure, bottom_d += d, ++bottom;
    if (d < 2.0 * s) continue;
    sd += d, sp += pressure, sdd += d * d, sdp += d * pressure, ++used;
  }
  ASSERT_GT(used, 20);
  ASSERT_GT(bottom, 4);
  const double slope = (used * sdp - sd * sp) / (used * sdd - sd * sd);
  EXPECT_NEAR(slope, rho_g, tolerance * rho_g) << "dP/dd";
  bottom_p /= bottom, bottom_d /= bottom;
  std::printf("DEBUG slope %.1f bottom %.1f vs %.1f (n %d, %d)\n", slope, bottom_p, rho_g * bottom_d, used, bottom);
  EXPECT_NEAR(bottom_p, rho_g * bottom_d, tolerance * rho_g * bottom_d) << "the bottom layer at depth " << bottom_d;
}

TEST(FluidHydrostatic, PbfColumnSettlesAndItsPressureIsRhoGD) {
  Column c;
  c.ny = 6, c.duration = 0.6;
  const ParticleSnapshot settled = settle(c, 0.001, 0.05);
  expect_hydrostatic(c, settled, 0.02, std::getenv("ALLC") != nullptr);
}

TEST(FluidHydrostatic, WcsphColumnSettlesAndItsPressureIsRhoGD) {
  Column c;
  c.nx = c.nz = 6, c.ny = 5, c.duration = 0.4, c.dt = 0.0008, c.viscosity = 0.3;
  c.fluid = R"({"model": "wcsph"})";
  const ParticleSnapshot settled = settle(c, 0.01, 0.05);
  expect_hydrostatic(c, settled, 0.02, std::getenv("ALLC") != nullptr);
}

TEST(FluidHydrostatic, WcsphWendlandColumnSettlesAndItsPressureIsRhoGD) {
  Column c;
  c.ny = 6, c.duration = 0.6, c.dt = 0.0007, c.viscosity = 0.3;
  c.fluid = R"({"model": "wcsph", "kernel": "wendland"})";
  const ParticleSnapshot settled = settle(c, 0.01, 0.05);
  expect_hydrostatic(c, settled, 0.02, std::getenv("ALLC") != nullptr);
}

}  // namespace
}  // namespace drape
