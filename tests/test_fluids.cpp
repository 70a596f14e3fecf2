// SPH fluids (docs/fluids.md) on the cpu reference: the neighbour search against brute
// force, a dam break that runs and spreads, the scene keys' errors. The column at rest:
// test_fluid_hydrostatic.cpp; the device backends: test_device_fluid.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "backends/registry.hpp"
#include "cpu_reference/fluid_neighbours.hpp"
#include "drape/scene_io.hpp"
#include "drape/simulation.hpp"
#include "fluid_column.hpp"

namespace drape {
namespace {

using V3 = Eigen::Vector3d;

TEST(Fluids, NeighbourListsEqualBruteForce) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.3, 0.5);
  std::vector<V3> x(700);
  for (auto& p : x) p = V3(u(rng), u(rng), 0.2 * u(rng));
  x.push_back(V3(40.0, 0.0, 0.0));  // far away: a sparse extent must not matter
  const double h = 0.07;
  const auto lists = reference::find_neighbours<double>(x, h);
  std::int64_t pairs = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    std::vector<std::int32_t> brute;
    for (std::size_t j = 0; j < x.size(); ++j)
      if (j != i && (x[i] - x[j]).squaredNorm() < h * h) brute.push_back(static_cast<std::int32_t>(j));
    const std::vector<std::int32_t> found(lists.index.begin() + lists.offsets[i], lists.index.begin() + lists.offsets[i + 1]);
    ASSERT_EQ(found, brute) << "particle " << i;
    pairs += static_cast<std::int64_t>(brute.size());
  }
  EXPECT_GT(pairs, 2000);  // the test sees real neighbourhoods
}

// A dam break (released 0.32 m high, it runs at about √(2 g H) ≈ 2.5 m/s): how far the
// front has moved after 0.4 s, and the largest per-frame average density error.
struct DamBreak {
  double advance = 0.0, worst_error = 0.0;
};
DamBreak dam_break(const std::string& fluid, double dt) {
  const std::string text = R"({"time": {"dt": )" + std::to_string(dt) + R"(, "duration": 0.4, "frame_dt": 0.05},
   "fluids": [{"block": {"min": [0, 0, 0], "max": [0.24, 0.32, 0.12]}, "spacing": 0.04}],
   "fluid": )" + fluid + R"(,
   "planes": [{"point": [0,0,0], "normal": [0,1,0]}, {"point": [0,0,0], "normal": [1,0,0]},
              {"point": [1.2,0,0], "normal": [-1,0,0]}, {"point": [0,0,0], "normal": [0,0,1]},
              {"point": [0,0,0.12], "normal": [0,0,-1]}]})";
  Simulation sim(parse_scene(text), RunOptions{BackendKind::Cpu, Precision::Float64, std::nullopt, true});
  const auto front = [&] {
    double x = 0.0;
    for (const auto& p : sim.particles().positions) x = std::max(x, p[0]);
    return x;
  };
  const double start = front();
  DamBreak out;
  while (!sim.done()) {
    sim.advance();
    if (sim.frame_due()) out.worst_error = std::max(out.worst_error, sim.stats().density_error_average);
  }
  out.advance = front() - start;
  return out;
}

// The dam break runs to its end (no instability) and the front moves down the tank, with
// PBF and with WCSPH (at the CFL step its default speed of sound allows: c = 25 m/s,
// 0.4 · 0.04 / 25 = 6.4e-4 s); the two models of the same flow put the front within 15%
// of each other, and WCSPH's density stays within about (u/c)² ≈ 1% of rest.
TEST(Fluids, DamBreakRunsAndTheFrontAdvancesWithBothModels) {
  const DamBreak pbf = dam_break("{}", 0.004);
  const DamBreak wcsph = dam_break(R"({"model": "wcsph"})", 0.0006);
  EXPECT_GT(pbf.advance, 0.2);
  EXPECT_GT(wcsph.advance, 0.2);
  EXPECT_NEAR(wcsph.advance, pbf.advance, 0.15 * pbf.advance);
  EXPECT_LE(pbf.worst_error, 0.001 * 1.0001);
  EXPECT_LT(wcsph.worst_error, 0.02);
}

// DFSPH's dam break (same scene and step as PBF's above) runs, the front advances as
// PBF's within 15%, and the per-frame average density error stays at PBF's tolerance.
TEST(Fluids, DfsphDamBreakRunsAndTheFrontAdvancesAsPbfs) {
  const DamBreak pbf = dam_break("{}", 0.004);
  const DamBreak dfsph = dam_break(R"({"model": "dfsph"})", 0.004);
  EXPECT_GT(dfsph.advance, 0.2);
  EXPECT_NEAR(dfsph.advance, pbf.advance, 0.15 * pbf.advance);
  EXPECT_LE(dfsph.worst_error, 0.001 * 1.0001);
}

std::string scene_error(const std::string& fluid_keys) {
  try {
    parse_scene(R"({"time": {"dt": 0.01, "steps": 1}, )" + fluid_keys + "}");
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}

TEST(Fluids, SceneErrorsNameTheKeyPath) {
  const std::string block = R"("block": {"min": [0, 0, 0], "max": [0.1, 0.1, 0.1]})";
  EXPECT_EQ(scene_error(R"("fluids": [{)" + block + "}]"), "fluids[0].spacing: required key is missing");
  EXPECT_NE(scene_error(R"("fluids": [{)" + block + R"(, "spacing": 0.02, "surface_tension": 0.1}])")
                .find("fluids[0].surface_tension: is not supported yet"), std::string::npos);
  // WCSPH at dt = 0.01 s: c = 10 √(2 g · 0.1 m) = 14 m/s allows 0.4 · 0.02 / 14 = 5.7e-4 s.
  EXPECT_NE(scene_error(R"("fluids": [{)" + block + R"(, "spacing": 0.02}], "fluid": {"model": "wcsph"})")
                .find("time.dt: 0.01 s is above the WCSPH sound-speed (CFL) limit 0.000571"), std::string::npos);
  EXPECT_NE(scene_error(R"("fluids": [{)" + block + R"(, "spacing": 0.02}], "fluid": {"model": "wcsph", "speed_of_sound": -1})")
                .find("fluid.speed_of_sound: must be a finite number >= 0"), std::string::npos);
  EXPECT_NE(scene_error(R"("fluids": [{)" + block + R"(, "spacing": 0.02}], "gravity": [0, 0, 0], "fluid": {"model": "wcsph"})")
                .find("fluid.speed_of_sound: must be given"), std::string::npos);
  EXPECT_NE(scene_error(R"("fluids": [{)" + block + R"(, "spacing": 0.02}], "fluid": {"kernel": "quintic"})").find("fluid.kernel"),
            std::string::npos);
  EXPECT_NE(scene_error(R"("fluids": [{)" + block + R"(, "spacing": 0.02}], "fluid": {"wall_pressure": "extrapolated"})")
                .find("fluid.wall_pressure: unknown value \"extrapolated\"; expected one of mirror, hydrostatic"),
            std::string::npos);
  EXPECT_NE(scene_error(R"("fluids": [{)" + block + R"(, "spacing": 0.02}, {)" + block + R"(, "spacing": 0.03}])")
                .find("fluids[1].spacing: must equal fluids[0].spacing"), std::string::npos);
  EXPECT_NE(scene_error(R"("fluids": [{)" + block + R"(, "spacing": 0.02}], "contacts": {})").find("contacts: cannot be combined"),
            std::string::npos);
  EXPECT_NE(scene_error(R"("fluids": [{"block": {"min": [0, 0, 0], "max": [0.01, 0.1, 0.1]}, "spacing": 0.02}])")
                .find("fluids[0].block.max: must exceed min by at least the spacing"), std::string::npos);
  EXPECT_NE(scene_error(R"("particles": [{"positions": [[0, 0, 0]], "mass": 1, "radius": 0.01}], "fluid": {})").find("fluid: configures fluids"),
            std::string::npos);
  EXPECT_NE(scene_error(R"("fluids": [{)" + block + R"(, "spacing": 0.02}], "fluid": {"max_density_error": 0})")
                .find("fluid.max_density_error: must be > 0 and < 1"), std::string::npos);
}

// "model": "dfsph" reads as FluidModel::Dfsph with the tolerances it shares with PBF, its
// name writes back as "dfsph" and reads again the same; an unknown model is refused with
// the key path and the allowed values.
TEST(Fluids, DfsphModelKeyRoundTripsAndABadModelNamesTheAllowedOnes) {
  const auto text = [](const std::string& model) {
    return R"({"time": {"dt": 0.004, "steps": 1}, "fluids": [{"block": {"min": [0, 0, 0], "max": [0.1, 0.1, 0.1]},
      "spacing": 0.02}], "fluid": {"model": ")" + model + R"(", "max_density_error": 0.002, "max_iterations": 7}})";
  };
  const Scene scene = parse_scene(text("dfsph"));
  EXPECT_EQ(scene.fluid.model, FluidModel::Dfsph);
  EXPECT_EQ(scene.fluid.max_density_error, 0.002);
  EXPECT_EQ(scene.fluid.max_iterations, 7);
  const std::string name = to_string(scene.fluid.model);
  EXPECT_EQ(name, "dfsph");
  EXPECT_EQ(parse_scene(text(name)).fluid.model, FluidModel::Dfsph);
  try {
    parse_scene(text("iisph"));
    ADD_FAILURE() << "an unknown fluid.model was accepted";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("fluid.model: unknown value \"iisph\"; expected one of pbf, wcsph, dfsph"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace drape
