// SPH fluids on the device backends (kernels/common/dr_fluid.h, docs/fluids.md) against
// the cpu reference and brute force: neighbour counts and densities on a random block,
// a short PBF, WCSPH and DFSPH dam break particle by particle, and the settled column's
// density error on the device. The cpu case of each suite checks the reference against brute
// force (the first test) or is skipped (it is what the others compare against).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <string>

#include "backend_matrix.hpp"
#include "backends/registry.hpp"
#include "cpu_reference/sph_kernel.hpp"
#include "drape/scene_io.hpp"
#include "drape/simulation.hpp"
#include "fluid_column.hpp"

using namespace drape;
using namespace drape::testing;

namespace {

// A jittered block of fluid particles (spacing s, laid `pitch` s apart, each moved by up
// to 0.35 of that per axis), one far away (a sparse extent), over a floor at y = 0 when
// `floor`.
SystemDesc random_block(Precision precision, SphKernel kernel, bool floor, std::vector<Vec3>& x, double pitch = 1.0) {
  const double s = 0.02, a = pitch * s;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> jitter(-0.35 * a, 0.35 * a);
  x.clear();
  for (int k = 0; k < 6; ++k)
    for (int j = 0; j < 9; ++j)
      for (int i = 0; i < 10; ++i)
        x.push_back({(i + 0.5) * a + jitter(rng), (j + 0.5) * a + jitter(rng), (k + 0.5) * a + jitter(rng)});
  x.push_back({40.0, 0.5, 0.0});
  const auto n = static_cast<std::int64_t>(x.size());
  SystemDesc d;
  d.precision = precision;
  d.capacity = n;
  d.radius.assign(x.size(), 0.5 * s);
  d.link_offsets.assign(x.size() + 1, 0);
  d.slot_id.resize(x.size());
  for (std::int64_t i = 0; i < n; ++i) d.slot_id[static_cast<std::size_t>(i)] = i;
  if (floor) d.planes.push_back(Plane{{0, 0, 0}, {0, 1, 0}});
  FluidDesc& f = d.fluid;
  f.end = n;
  f.spacing = s;
  f.kernel = kernel;
  f.support_radius = (kernel == SphKernel::Wendland ? 3.0 : 2.0) * s;
  f.particle_mass = f.rest_density * s * s * s;
  f.viscosity.assign(x.size(), 0.01);
  return d;
}

struct Densities {
  std::vector<double> density;
  std::vector<std::int64_t> neighbours;
};
Densities densities_on(BackendKind kind, const SystemDesc& d, const std::vector<Vec3>& x) {
  auto b = create_backend(kind, d.precision);
  b->initialize(d);
  auto state = b->allocate(2 * d.capacity);
  std::vector<Real4> init(x.size() * 2);
  for (std::size_t i = 0; i < x.size(); ++i) {
    init[i] = {x[i][0], x[i][1], x[i][2], 1.0};
    init[x.size() + i] = {0.0, 0.0, 0.0, 1.0};
  }
  b->upload(*state, init);
  Densities out;
  b->fluid_densities(*state, out.density, out.neighbours);
  return out;
}

class DeviceFluid : public BackendTest {
 protected:
  bool is_cpu() const { return GetParam().backend == BackendKind::Cpu; }
};

// Neighbour counts equal brute force (pairs within rounding of h either way), and equal
// the cpu's exactly; densities equal brute force's Σ m W (in double) to rounding without
// walls, and the cpu's with a floor (whose share the cpu tabulates and the device sums in
// closed form: they agree to the table's interpolation, ~1e-6 of the share). The last
// case lays the block at 0.45 s: about 11 times the rest neighbours, past the device's
// first rows (56 for the cubic), which must grow.
TEST_P(DeviceFluid, NeighboursAndDensitiesEqualCpuAndBruteForce) {
  struct Case {
    SphKernel kernel;
    bool floor;
    double pitch;
  };
  for (const Case& c : {Case{SphKernel::Cubic, false, 1.0}, Case{SphKernel::Cubic, true, 1.0},
                        Case{SphKernel::Wendland, false, 1.0}, Case{SphKernel::Wendland, true, 1.0},
                        Case{SphKernel::Cubic, false, 0.45}}) {
    const SphKernel kernel = c.kernel;
    const bool floor = c.floor;
    SCOPED_TRACE(std::string(kernel == SphKernel::Cubic ? "cubic" : "wendland") + (floor ? ", floor" : "") +
                 ", pitch " + std::to_string(c.pitch));
    std::vector<Vec3> x;
    const SystemDesc d = random_block(precision(), kernel, floor, x, c.pitch);
    const Densities got = densities_on(GetParam().backend, d, x);
    const Densities cpu = densities_on(BackendKind::Cpu, d, x);
    const double h = d.fluid.support_radius, rho0 = d.fluid.rest_density;
    const reference::SmoothingKernel<double> w(kernel, h);
    const double rel = is_float32() ? 1e-5 : 1e-12;
    std::int64_t pairs = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      std::int64_t surely = 0, maybe = 0;
      double brute = w.value(0.0);
      for (std::size_t j = 0; j < x.size(); ++j) {
        if (j == i) continue;
        const double r = std::sqrt((x[i][0] - x[j][0]) * (x[i][0] - x[j][0]) +
                                   (x[i][1] - x[j][1]) * (x[i][1] - x[j][1]) +
                                   (x[i][2] - x[j][2]) * (x[i][2] - x[j][2]));
        surely += r < h * (1.0 - rel) ? 1 : 0;
        maybe += r < h * (1.0 + rel) ? 1 : 0;
        brute += w.value(r);
      }
      brute *= d.fluid.particle_mass;
      pairs += surely;
      ASSERT_GE(got.neighbours[i], surely) << "particle " << i;
      ASSERT_LE(got.neighbours[i], maybe) << "particle " << i;
      ASSERT_EQ(got.neighbours[i], cpu.neighbours[i]) << "particle " << i;
      if (!floor) {
        ASSERT_NEAR(got.density[i], brute, (is_float32() ? 2e-5 : 1e-11) * rho0) << "particle " << i;
      } else {
        ASSERT_NEAR(got.density[i], cpu.density[i], (is_float32() ? 2e-5 : 2e-6) * rho0) << "particle " << i;
        if (x[i][1] < h - d.fluid.spacing) {  // within the layers' reach
          ASSERT_GT(got.density[i], brute + 1e-3 * rho0) << "the floor lends particle " << i;
        }
      }
    }
    EXPECT_GT(pairs, 10000);  // real neighbourhoods
    EXPECT_EQ(got.neighbours.back(), 0);  // the far particle
    if (c.pitch < 1.0) {
      EXPECT_GT(*std::max_element(got.neighbours.begin(), got.neighbours.end()), 200);
    }
  }
}

// A dam break (test_fluids.cpp's: 144 particles at s = 0.04 m released into a 1.2 m tank,
// its back wall here at 0.125 m instead of 0.12, so that no particle starts within an ulp
// of two walls' distance: "the nearest wall" would then be a rounding decision, and the
// cpu's tabulated share and the device's closed form make it differently) for `steps`
// steps on a backend: per id, the positions; the largest per-frame average density error
// and the total iterations.
struct FluidRun {
  std::map<std::int64_t, Vec3> at;
  double worst_error = 0.0;
  std::int64_t iterations = 0;
  double mass = 0.0;
};
FluidRun dam_break(const RunOptions& o, const std::string& fluid, double dt, int steps) {
  const std::string text = R"({"time": {"dt": )" + std::to_string(dt) + R"(, "steps": )" + std::to_string(steps) +
                           R"(, "output_every": 10},
   "fluids": [{"block": {"min": [0, 0, 0], "max": [0.24, 0.32, 0.12]}, "spacing": 0.04, "viscosity": 0.01}],
   "fluid": )" + fluid + R"(,
   "planes": [{"point": [0,0,0], "normal": [0,1,0]}, {"point": [0,0,0], "normal": [1,0,0]},
              {"point": [1.2,0,0], "normal": [-1,0,0]}, {"point": [0,0,0], "normal": [0,0,1]},
              {"point": [0,0,0.125], "normal": [0,0,-1]}]})";
  Simulation sim(parse_scene(text), o);
  FluidRun out;
  while (!sim.done()) {
    sim.advance();
    if (sim.frame_due()) {
      const SimulationStats st = sim.stats();
      out.worst_error = std::max(out.worst_error, st.density_error_average);
      out.iterations += st.pressure_iterations;
    }
  }
  const ParticleSnapshot snap = sim.particles();
  double sum_y = 0.0;
  for (std::size_t k = 0; k < snap.ids.size(); ++k) {
    out.at[snap.ids[k]] = snap.positions[k];
    sum_y += snap.positions[k][1];
  }
  out.mass = sim.stats().potential_energy / (9.81 * sum_y);  // each particle's, from Σ m g y
  return out;
}

// The device's dam break follows the cpu's particle by particle: every id there, each
// particle's mass ρ0 s³ kept, positions within `tol` of the cpu's, the same density
// error to within a tenth of the set maximum and the iterations within 10%.
void expect_agreement(const FluidRun& dev, const FluidRun& cpu, double tol, double error_tol) {
  ASSERT_EQ(cpu.at.size(), 144u);  // 6 x 8 x 3
  ASSERT_EQ(dev.at.size(), cpu.at.size());
  const double mass = 1000.0 * 0.04 * 0.04 * 0.04;
  EXPECT_NEAR(dev.mass, mass, 1e-9 * mass);
  double worst = 0.0;
  for (const auto& [id, p] : cpu.at) {
    ASSERT_TRUE(dev.at.count(id)) << "id " << id;
    const Vec3& q = dev.at.at(id);
    worst = std::max({worst, std::abs(p[0] - q[0]), std::abs(p[1] - q[1]), std::abs(p[2] - q[2])});
  }
  EXPECT_LT(worst, tol) << "largest position difference";
  EXPECT_NEAR(dev.worst_error, cpu.worst_error, error_tol);
  EXPECT_NEAR(double(dev.iterations), double(cpu.iterations), 0.1 * double(cpu.iterations) + 2.0);
  std::printf("    largest position difference %.3g m, worst average density error %.4g (cpu %.4g), "
              "iterations %lld (cpu %lld)\n",
              worst, dev.worst_error, cpu.worst_error, static_cast<long long>(dev.iterations),
              static_cast<long long>(cpu.iterations));
}

// PBF, 60 steps of 0.004 s (0.24 s: the column has fallen and runs along the floor), with
// mirror and with hydrostatic walls. In float32 the stop test's average sits within
// rounding of the tolerance now and then, so a step may take one iteration more or less
// than the cpu's.
TEST_P(DeviceFluid, PbfDamBreakAgreesWithTheCpu) {
  if (is_cpu()) GTEST_SKIP() << "the cpu backend is the reference";
  for (const char* fluid : {"{}", R"({"wall_pressure": "hydrostatic"})"}) {
    SCOPED_TRACE(fluid);
    const FluidRun dev = dam_break(options(), fluid, 0.004, 60);
    const FluidRun cpu = dam_break(RunOptions{BackendKind::Cpu, precision(), std::nullopt, true}, fluid, 0.004, 60);
    EXPECT_LE(dev.worst_error, 0.001 * 1.0001);
    // measured float64 6.3e-5 m (mirror) and 1.7e-5 m (hydrostatic); float32 2.4e-4, 1.1e-4 m
    expect_agreement(dev, cpu, is_float32() ? 4e-3 : 2e-4, 1e-4);
  }
}

// WCSPH with the Wendland kernel, 100 steps of 0.0006 s (0.06 s), hydrostatic walls.
TEST_P(DeviceFluid, WcsphDamBreakAgreesWithTheCpu) {
  if (is_cpu()) GTEST_SKIP() << "the cpu backend is the reference";
  const std::string fluid = R"({"model": "wcsph", "kernel": "wendland", "wall_pressure": "hydrostatic"})";
  const FluidRun dev = dam_break(options(), fluid, 0.0006, 100);
  const FluidRun cpu = dam_break(RunOptions{BackendKind::Cpu, precision(), std::nullopt, true}, fluid, 0.0006, 100);
  expect_agreement(dev, cpu, 5e-5, 1e-4);  // measured 4.0e-6 m (float64), 4.2e-6 m (float32)
}

// The 8 x 6 x 8 column of test_fluid_hydrostatic.cpp settles on the device with PBF and
// with DFSPH: average density error over the last 40% under the set 0.001, every
// particle kept.
TEST_P(DeviceFluid, HydrostaticColumnStaysUnderTheSetError) {
  if (is_cpu()) GTEST_SKIP() << "test_fluid_hydrostatic.cpp runs it on the cpu";
  for (const char* fluid : {"{}", R"({"model": "dfsph"})"}) {
    SCOPED_TRACE(fluid);
    fluid_test::Column c;
    c.ny = 6;
    c.duration = 0.6;
    c.fluid = fluid;
    Simulation sim(parse_scene(c.scene()), options());
    const std::int64_t check_step = std::llround(0.6 * c.duration / c.dt);
    while (!sim.done()) {
      sim.advance();
      if (sim.step_index() == check_step) sim.stats();  // the error below is over the steps after this one
    }
    EXPECT_EQ(static_cast<std::int64_t>(sim.particles().ids.size()), c.count());
    const SimulationStats last = sim.stats();
    EXPECT_LE(last.density_error_average, 0.001);
    EXPECT_GT(last.pressure_iterations, 0);
  }
}

// DFSPH with hydrostatic walls, 30 steps of 0.004 s: both solves and the warm start as
// the cpu's.
TEST_P(DeviceFluid, DfsphDamBreakAgreesWithTheCpu) {
  if (is_cpu()) GTEST_SKIP() << "the cpu backend is the reference";
  const std::string fluid = R"({"model": "dfsph", "wall_pressure": "hydrostatic"})";
  const FluidRun dev = dam_break(options(), fluid, 0.004, 30);
  const FluidRun cpu = dam_break(RunOptions{BackendKind::Cpu, precision(), std::nullopt, true}, fluid, 0.004, 30);
  EXPECT_LE(dev.worst_error, 0.001 * 1.0001);
  expect_agreement(dev, cpu, is_float32() ? 4e-3 : 5e-6, 1e-4);  // measured 9.1e-7 and 7.4e-7 m
}

INSTANTIATE_TEST_SUITE_P(AllBackends, DeviceFluid, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace
