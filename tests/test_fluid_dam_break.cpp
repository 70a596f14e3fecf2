// The dam break against experiment (docs/fluids.md, "Dam break against Martin & Moyce"):
// scenes/fluid_dam_break_martin_moyce.json releases a column of width a = 0.2 m and
// height 2a (Martin & Moyce's n² = 2) into a 3.2 m channel; the surge front's Z = x/a
// against T = t √(2g/a) is compared with the measured points of Martin & Moyce (1952),
// Fig. 3, a = 2.25 in. In these variables the collapse is Froude-similar (viscosity and
// surface tension aside), so the experiment's 57 mm column and the scene's 0.2 m one
// follow the same curve.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "drape/scene_io.hpp"
#include "drape/simulation.hpp"

namespace drape {
namespace {

struct Measured {
  double t, z;  // T = t √(2g/a), Z = x/a
};
// Martin & Moyce (1952), Fig. 3, n² = 2, a = 2.25 in (digitised; docs/fluids.md).
const std::vector<Measured> kMartinMoyce = {
    {0.832, 1.217}, {1.219, 1.474}, {1.997, 2.292}, {2.547, 2.995}, {3.345, 4.134},
    {4.034, 4.944}, {4.418, 5.881}, {5.091, 6.980}, {5.685, 7.945}, {6.306, 8.966},
    {6.822, 9.986}, {7.439, 10.963}, {8.031, 11.977}, {8.633, 13.005}, {9.237, 13.970}};

// The front: the leading particle's centre plus half a spacing (its cell's edge), so the
// column's face is at Z = 1 at the release, as the experiment's is.
double front(const Simulation& sim, double spacing) {
  double x = 0.0;
  for (const auto& p : sim.particles().positions) x = std::max(x, p[0]);
  return x + 0.5 * spacing;
}

// Z at each measured T, linearly interpolated between the two steps around it; the scene
// file as shipped, or with its fluid.model replaced. Mass: every particle is still there
// with its mass (Σ m g y read back from the potential energy) at the end.
std::vector<double> front_at_measured_times(const std::string& scene_file, std::optional<FluidModel> model = std::nullopt) {
  Scene scene = load_scene_file(std::string(DRAPE_SOURCE_DIR) + "/scenes/" + scene_file);
  if (model) scene.fluid.model = *model;
  const FluidBody& body = scene.fluids.front();
  const double s = body.spacing;
  double lo = body.positions.front()[0], hi = lo;  // the block's particle centres
  for (const auto& p : body.positions) lo = std::min(lo, p[0]), hi = std::max(hi, p[0]);
  const double a = hi - lo + s, to_t = std::sqrt(2.0 * 9.81 / a);
  Simulation sim(scene, RunOptions{BackendKind::Cpu, Precision::Float64, std::nullopt, true});
  EXPECT_NEAR(front(sim, s) / a, 1.0, 1e-12);  // the column's face starts at x = a
  std::vector<double> z;
  double t0 = 0.0, z0 = front(sim, s) / a;
  while (!sim.done() && z.size() < kMartinMoyce.size()) {
    sim.advance();
    const double t1 = sim.time() * to_t, z1 = front(sim, s) / a;
    while (z.size() < kMartinMoyce.size() && kMartinMoyce[z.size()].t <= t1) {
      const double w = (kMartinMoyce[z.size()].t - t0) / (t1 - t0);
      z.push_back(z0 + w * (z1 - z0));
    }
    t0 = t1, z0 = z1;
  }
  const ParticleSnapshot end = sim.particles();
  EXPECT_EQ(end.positions.size(), body.positions.size());
  double sum_y = 0.0;
  for (const auto& p : end.positions) sum_y += p[1];
  const double mass = body.rest_density * s * s * s;
  EXPECT_NEAR(sim.stats().potential_energy / (9.81 * sum_y) / mass, 1.0, 1e-12);
  return z;
}

// PBF at a/10 spacing, a slab two particles thick between two walls (a 2-D flow):
// the front within 10% of the experiment at every measured point, T 0.83 to 9.24.
// Measured: +7% at the first points (T < 2), −4% to −5% from T = 6.8 on.
TEST(FluidDamBreak, PbfFrontFollowsMartinAndMoyceWithinTenPercent) {
  const std::vector<double> z = front_at_measured_times("fluid_dam_break_martin_moyce.json");
  ASSERT_EQ(z.size(), kMartinMoyce.size()) << "the run ended before the last measured time";
  for (std::size_t k = 0; k < z.size(); ++k)
    EXPECT_NEAR(z[k] / kMartinMoyce[k].z, 1.0, 0.10) << "T = " << kMartinMoyce[k].t << ": Z = " << z[k]
                                                     << ", measured " << kMartinMoyce[k].z;
}

// DFSPH on the same scene (same spacing, step and tolerance, fluid.model replaced): the
// same bound against the experiment, not loosened for the model.
TEST(FluidDamBreak, DfsphFrontFollowsMartinAndMoyceWithinTenPercent) {
  const std::vector<double> z = front_at_measured_times("fluid_dam_break_martin_moyce.json", FluidModel::Dfsph);
  ASSERT_EQ(z.size(), kMartinMoyce.size()) << "the run ended before the last measured time";
  for (std::size_t k = 0; k < z.size(); ++k)
    EXPECT_NEAR(z[k] / kMartinMoyce[k].z, 1.0, 0.10) << "T = " << kMartinMoyce[k].t << ": Z = " << z[k]
                                                     << ", measured " << kMartinMoyce[k].z;
}

}  // namespace
}  // namespace drape
