// The shipped garment scene, scenes/garment_drape.json (docs/meshes.md, "The garment
// scene"): a poncho falls onto a closed body mesh, drapes, and the body turns 90° about
// its vertical axis under keyframes. Its meshes are what the scene relies on (the body
// closed, the poncho starting outside it); on the cpu backend the whole run ends with no
// cloth vertex inside the body and the poncho turned with it (tests/garment_check.hpp;
// the long suite runs the same on every backend); the device backends run its first
// steps with exit 0 and agree with the cpu over a short horizon in which the poncho lands
// and the body turns.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include "backend_matrix.hpp"
#include "cli_runner.hpp"
#include "garment_check.hpp"

using namespace drape;
using namespace drape::testing;
namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(GarmentScene, TheBodyIsClosedAndThePonchoStartsOutsideAboveTheShoulders) {
  const Scene s = load_scene_file(garment_scene_path());
  ASSERT_EQ(s.meshes.size(), 1u);
  ASSERT_EQ(s.cloths.size(), 1u);
  EXPECT_TRUE(is_closed(s.meshes[0])) << "the inside test needs a closed body";
  EXPECT_EQ(s.meshes[0].motion.size(), 2u) << "the body turns between two keys";
  RunOptions o;
  o.backend = BackendKind::Cpu;
  Simulation sim(s, o);
  const ParticleSnapshot p = sim.particles();
  ASSERT_GT(p.positions.size(), 1000u);
  const auto body = body_at(s.meshes[0], 0.0);
  EXPECT_EQ(vertices_inside(body, p), 0);
  // The inside test can say inside: the trunk's and the neck's centres, and the poncho
  // moved down into the body.
  EXPECT_NEAR(winding_number(body, {0, 1.2, 0}), 1.0, 1e-9);
  EXPECT_NEAR(winding_number(body, {0, 1.55, 0}), 1.0, 1e-9);
  ParticleSnapshot sunk = p;
  for (Vec3& x : sunk.positions) x[1] -= 0.2;
  EXPECT_GT(vertices_inside(body, sunk), 50);
}

// The whole run on cpu (480 implicit steps, ~4 s on 2 busy cores).
TEST(GarmentScene, RunsToTheEndOnCpuWithNoVertexInsideAndThePonchoTurnedWithTheBody) {
  RunOptions o;
  o.backend = BackendKind::Cpu;
  o.stop_when_unstable = true;
  check_garment_run(load_scene_file(garment_scene_path()), o);
}

// The device backends through the CLI: the landing (60 steps, 0.3 s) with exit 0, not 3
// (unstable). The whole run takes ~20 s on PoCL here (tests/long/test_garment_long.cpp).
TEST(GarmentScene, DeviceBackendsRunItWithExit0) {
  const fs::path dir = fs::temp_directory_path() / ("drape_garment_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  int tried = 0;
  for (BackendKind kind : {BackendKind::OpenCL, BackendKind::Cuda}) {
    if (!unavailable_reason(kind).empty()) continue;
    ++tried;
    const auto r = run_cli(dir, "run '" + garment_scene_path().string() + "' --backend " + to_string(kind) +
                                    " --steps 60 --quiet --format none --out '" + (dir / "out").string() + "' --overwrite");
    EXPECT_EQ(r.code, 0) << r.err;
  }
  fs::remove_all(dir);
  if (tried == 0) GTEST_SKIP() << "no device backend available here";
}

class GarmentAgreement : public BackendTest {};

// 60 steps (0.3 s) with the turn brought forward: the body turns 45° from t = 0.1 s to
// 0.24 s while the poncho lands on the shoulders (first contacts from step ~15), so the
// comparison covers landing, resting contacts and the moving mesh. Reference: the cpu in
// float64 at the scene's CG tolerance (1e-6; float32 gets 1e-5, what it can reach).
//
// Vertex by vertex the backends agree as closely as cloth does until the contacts begin
// (measured at step 12: 4e-22 m float64, 1.3e-7 m float32); from then on no two runs
// agree vertex by vertex, cpu with cpu included: a contact decides "resting" (slide along
// the surface) or not by comparing two velocities, and a vertex at that threshold ends a
// step's travel (~0.5 mm) apart for a rounding difference, which the implicit solve
// spreads over the sheet. Measured at step 60: the cpu against itself with gravity scaled
// by 1 + 1e-15 differs by 1.2e-2 m, PoCL float64 against the cpu by 1.3e-2 m (float32
// 1.5e-2 m). What must agree is the motion of the garment as a whole, at step 60: its
// centroid (PoCL float64 3.4e-4 m, float32 1.2e-3 m; the perturbed cpu 2.2e-4 m), how far
// it turned (7.756° against the cpu's 7.754° in float64, the perturbed cpu 7.821°;
// float32 6.88°: float32 lags, the cpu's float32 too, 7.34°) and its kinetic energy
// (0.64% float64, 0.06% float32, the perturbed cpu 0.37%).
TEST_P(GarmentAgreement, AgreesWithTheCpuOverTheLandingAndATurn) {
  if (GetParam().backend == BackendKind::Cpu) GTEST_SKIP() << "the cpu backend is the reference";
  Scene s = load_scene_file(garment_scene_path());
  ASSERT_EQ(s.meshes[0].motion.size(), 2u);
  s.meshes[0].motion[0].time = 0.1;
  s.meshes[0].motion[1].time = 0.24;
  s.meshes[0].motion[1].rotation = {std::cos(kPi / 8), 0, std::sin(kPi / 8), 0};
  s.time.steps = 60;
  s.time.duration.reset();
  RunOptions c;
  c.backend = BackendKind::Cpu;
  c.precision = Precision::Float64;
  Simulation ref(s, c);
  if (is_float32()) s.time.cg_tolerance = 1e-5;
  Simulation sim(s, options());
  const ParticleSnapshot start = ref.particles();
  const auto centroid_and_energy = [](const ParticleSnapshot& p) {
    std::array<double, 4> m{0, 0, 0, 0};
    for (std::size_t i = 0; i < p.positions.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        m[k] += p.positions[i][k] / static_cast<double>(p.positions.size());
        m[3] += p.velocities[i][k] * p.velocities[i][k];
      }
    return m;
  };
  for (int step = 1; step <= 60; ++step) {
    sim.advance();
    ref.advance();
    if (step != 12 && step != 60) continue;
    SCOPED_TRACE(step);
    const ParticleSnapshot a = sim.particles(), b = ref.particles();
    ASSERT_EQ(a.ids, b.ids);
    double worst = 0;
    for (std::size_t i = 0; i < a.positions.size(); ++i)
      for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(a.positions[i][k] - b.positions[i][k]));
    std::printf("step %d: largest position difference %.2g m\n", step, worst);
    if (step == 12) {  // falling, before the first contacts: vertex by vertex
      EXPECT_LT(worst, is_float32() ? 5e-5 : 1e-12);
      continue;
    }
    const auto ma = centroid_and_energy(a), mb = centroid_and_energy(b);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(ma[k], mb[k], is_float32() ? 3e-3 : 1e-3) << "centroid axis " << k;
    EXPECT_NEAR(ma[3], mb[3], (is_float32() ? 0.03 : 0.02) * mb[3]) << "kinetic energy (times 2/m)";
    const double turned = turn_about_y(start, b);
    std::printf("step 60: centroid differs by %.2g %.2g %.2g m, turn %.4f against %.4f deg, energy by %.2g\n",
                ma[0] - mb[0], ma[1] - mb[1], ma[2] - mb[2], turn_about_y(start, a), turned, ma[3] / mb[3] - 1);
    EXPECT_GT(turned, 2.0) << "the turning body should have moved the poncho";
    EXPECT_NEAR(turn_about_y(start, a), turned, (is_float32() ? 0.2 : 0.03) * turned);
    // The body was met: the vertices over the shoulders are held up (free fall would have
    // taken them 0.44 m down by now).
    int held = 0;
    for (const Vec3& x : b.positions) held += x[1] > 1.4;
    EXPECT_GT(held, 200);
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, GarmentAgreement, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace
