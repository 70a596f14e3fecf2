// scene_warnings: each warning appears where its cause is and nowhere else, the scenes
// shipped in scenes/ raise none, and the DEM step warning's threshold separates a run that
// gains energy from one that keeps it.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "backend_matrix.hpp"
#include "drape/scene_io.hpp"
#include "drape/simulation.hpp"

namespace drape::testing {
namespace {

constexpr double kPi = 3.14159265358979323846;

// n³ particles of 0.01 kg, radius 0.01 m, on a lattice of spacing 0.019 m (every
// neighbour pair overlaps by 1 mm) jittered by up to 0.5 mm, with DEM contacts of
// stiffness 1e4 N/m and no damping: a packing under pressure that the contacts release.
Scene pressed_lattice(int n, double dt, std::int64_t steps, const Vec3& centre) {
  Scene s = empty_scene(dt, steps, Integrator::SymplecticEuler);
  s.gravity = {0, 0, 0};
  s.contacts.enabled = true;
  s.contacts.model = ContactModel::Dem;
  s.contacts.stiffness = 1e4;
  s.contacts.damping = 0.0;
  s.contacts.friction = 0.0;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> jitter(-5e-4, 5e-4);
  ParticleGroup g;
  g.mass = 0.01;
  g.radius = 0.01;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        g.positions.push_back({centre[0] + 0.019 * i + jitter(rng), centre[1] + 0.019 * j + jitter(rng),
                               centre[2] + 0.019 * k + jitter(rng)});
  s.particles.push_back(g);
  return s;
}

// Two of the lightest particles: π √(m / 2k).
const double kContactDuration = kPi * std::sqrt(0.5 * 0.01 / 1e4);

bool mentions(const std::vector<std::string>& warnings, const std::string& what) {
  for (const auto& w : warnings)
    if (w.rfind(what, 0) == 0) return true;
  return false;
}

TEST(SceneWarnings, DemStepAgainstTheContactDuration) {
  const Scene coarse = pressed_lattice(3, kContactDuration / 2.0, 1, {0, 0, 0});
  const auto warnings = scene_warnings(coarse, Precision::Float64);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_TRUE(mentions(warnings, "contacts: the explicit DEM contact of two of the lightest free particles"))
      << warnings[0];
  EXPECT_NE(warnings[0].find("time.dt"), std::string::npos) << warnings[0];

  EXPECT_TRUE(scene_warnings(pressed_lattice(3, kContactDuration / 4.0, 1, {0, 0, 0}), Precision::Float64).empty());
  Scene impulse = coarse;
  impulse.contacts.model = ContactModel::Impulse;  // no stiffness, no explicit contact force
  EXPECT_TRUE(scene_warnings(impulse, Precision::Float64).empty());
  Scene heavy_free = coarse;  // the light particles pinned: the free ones are 100× heavier
  heavy_free.particles[0].pinned = true;
  heavy_free.particles.push_back(particles_at({{1, 1, 1}}, {}, 1.0, 0.01));
  EXPECT_TRUE(scene_warnings(heavy_free, Precision::Float64).empty());

  // The dashpot counts too: q = h²k/m + 2hc/m, here 0.62 + 2 h c / m.
  Scene damped = pressed_lattice(3, kContactDuration / 4.0, 1, {0, 0, 0});
  damped.contacts.damping = 2.0;  // 2 h c / m = 2 · 5.55e-4 · 2 / 0.005 = 0.44: q = 1.06
  EXPECT_TRUE(mentions(scene_warnings(damped, Precision::Float64), "contacts: the explicit DEM contact"));
  damped.contacts.damping = 1.0;  // q = 0.84
  EXPECT_TRUE(scene_warnings(damped, Precision::Float64).empty());

  // A cloth vertex is lighter than the particles it touches (contacts.cloth).
  Scene cloth = pressed_lattice(3, kContactDuration / 4.0, 1, {0, 0, 0});
  Cloth sheet;
  sheet.rows = sheet.cols = 10;
  sheet.spacing = 0.05;
  sheet.total_mass = 0.01;  // 0.1 g a vertex: q = 0.62 · 0.005 / 1e-4 · (1 + 1e-4 / 0.01) ≈ 31
  sheet.structural.stiffness = 100.0;
  cloth.cloths.push_back(sheet);
  EXPECT_TRUE(mentions(scene_warnings(cloth, Precision::Float64), "contacts: the explicit DEM contact of a cloth vertex"));
  cloth.contacts.cloth = false;
  EXPECT_TRUE(scene_warnings(cloth, Precision::Float64).empty());
}

TEST(SceneWarnings, Float32ResolutionFarFromTheOrigin) {
  const double dt = kContactDuration / 20.0;
  const Scene far = pressed_lattice(3, dt, 1, {1e4, -1e4, 1e4});  // float32 spacing there: 2^-10 m
  const auto warnings = scene_warnings(far, Precision::Float32);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_TRUE(mentions(warnings, "precision: float32")) << warnings[0];
  EXPECT_TRUE(scene_warnings(far, Precision::Float64).empty());
  EXPECT_TRUE(scene_warnings(pressed_lattice(3, dt, 1, {1, 1, 1}), Precision::Float32).empty());
  Scene no_contacts = far;
  no_contacts.contacts.enabled = false;
  EXPECT_TRUE(scene_warnings(no_contacts, Precision::Float32).empty());
}

TEST(SceneWarnings, NoneForTheShippedScenes) {
  int scenes = 0;
  for (const auto& entry : std::filesystem::directory_iterator(std::filesystem::path(DRAPE_SOURCE_DIR) / "scenes")) {
    if (entry.path().extension() != ".json") continue;
    SCOPED_TRACE(entry.path().filename().string());
    const Scene scene = load_scene_file(entry.path());
    EXPECT_TRUE(scene_warnings(scene, scene.precision).empty()) << scene_warnings(scene, scene.precision)[0];
    ++scenes;
  }
  EXPECT_GE(scenes, 10);
}

// The warning means something: released at 1.5 steps a contact duration (q = 4.4, above
// the chain's limit of 2) the packing's kinetic energy ends over 5× the elastic energy it held (at most
// 0.5 k δ² per overlapping pair: the axis neighbours, δ <= 2.05 mm with the jitter); at 20
// steps a contact (q = 0.025) it stays below that bound.
TEST(SceneWarnings, FlaggedDemStepGainsEnergyAndAFineOneDoesNot) {
  const int n = 6;
  const double pairs = 3.0 * n * n * (n - 1);  // diagonal neighbours are 26.9 mm apart: no overlap
  const double stored_bound = pairs * 0.5 * 1e4 * 2.05e-3 * 2.05e-3;
  const auto final_kinetic = [&](double dt) {
    const Scene s = pressed_lattice(n, dt, static_cast<std::int64_t>(std::ceil(0.05 / dt)), {0, 0, 0});
    RunOptions options;
    options.backend = BackendKind::Cpu;
    options.precision = Precision::Float64;
    options.stop_when_unstable = false;
    Simulation sim(s, options);
    while (!sim.done()) sim.advance();
    return sim.stats().kinetic_energy;
  };
  const Scene flagged = pressed_lattice(n, kContactDuration / 1.5, 1, {0, 0, 0});
  ASSERT_FALSE(scene_warnings(flagged, Precision::Float64).empty());
  EXPECT_GT(final_kinetic(kContactDuration / 1.5), 5.0 * stored_bound);
  EXPECT_LT(final_kinetic(kContactDuration / 20.0), stored_bound);
}

}  // namespace
}  // namespace drape::testing
