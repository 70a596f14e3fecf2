// drape::validate: a scene built in code meets the JSON reader's rules with the reader's
// messages, and Simulation's constructor refuses what would otherwise reach a kernel
// (each case below ran, crashed or gave a wrong answer before validate existed).
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "drape/scene_io.hpp"
#include "drape/simulation.hpp"

namespace drape {
namespace {

// One ball above a floor, 10 steps: valid as it stands.
Scene ball_scene() {
  Scene s;
  s.name = "ball";
  s.time.dt = 0.01;
  s.time.steps = 10;
  ParticleGroup g;
  g.positions = {{0, 1, 0}, {1, 1, 0}};
  g.mass = 1.0;
  g.radius = 0.05;
  s.particles.push_back(g);
  s.planes.push_back(Plane{});
  return s;
}

RunOptions on_cpu() {
  RunOptions o;
  o.backend = BackendKind::Cpu;
  return o;
}

// The message Simulation's constructor refuses `scene` with ("" when it is accepted).
std::string refusal(const Scene& scene, const RunOptions& options = on_cpu()) {
  try {
    Simulation sim(scene, options);
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}

std::string validate_message(const Scene& scene) {
  try {
    validate(scene);
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}

TEST(Validate, TheBaseSceneIsAccepted) {
  EXPECT_EQ(validate_message(ball_scene()), "");
  EXPECT_EQ(refusal(ball_scene()), "");
}

TEST(Validate, SpringToAMissingParticleIsRefusedNotACrash) {
  Scene s = ball_scene();
  Spring spring;
  spring.a = 0;
  spring.b = 100'000'000;
  spring.stiffness = 10.0;
  s.springs = {Spring{0, 1, 1.0, 0.0, std::nullopt}, Spring{0, 1, 1.0, 0.0, std::nullopt}, spring};
  EXPECT_EQ(refusal(s), "springs[2].b: no particle with id 100000000 (the scene declares 2 particles)");
}

TEST(Validate, UnnormalisedAndZeroPlaneNormalsAreRefused) {
  Scene s = ball_scene();
  s.planes[0].normal = {0, 2, 0};
  EXPECT_NE(refusal(s).find("planes[0].normal: must be a unit vector, got [0, 2, 0] of length 2"), std::string::npos)
      << refusal(s);
  s.planes[0].normal = {0, 0, 0};
  EXPECT_EQ(refusal(s), "planes[0].normal: must be a non-zero vector, got [0, 0, 0]");
  s.planes[0].normal = {0, 0.6, 0.8};  // unit, not axis-aligned
  EXPECT_EQ(refusal(s), "");
}

TEST(Validate, ZeroAndNegativeTimeStepsAreRefused) {
  Scene s = ball_scene();
  s.time.dt = 0.0;
  EXPECT_EQ(refusal(s), "time.dt: must be > 0, got 0");
  s.time.dt = -0.01;
  EXPECT_EQ(refusal(s), "time.dt: must be > 0, got -0.01");
  s.time.dt = std::nan("");
  EXPECT_EQ(refusal(s), "time.dt: must be finite, got nan");
}

TEST(Validate, VelocitiesOfTheWrongLengthAreRefused) {
  Scene s = ball_scene();
  s.particles[0].velocities = {{1, 0, 0}};
  EXPECT_EQ(refusal(s), "particles[0].velocities: must have one entry per position (2 positions), got 1");
}

TEST(Validate, ARunNeedsStepsOrADurationUnlessTheCallerFixesTheSteps) {
  Scene s = ball_scene();
  s.time.steps.reset();
  EXPECT_EQ(refusal(s), "time: needs one of \"steps\", \"duration\", got none");
  RunOptions fixed = on_cpu();
  fixed.steps = 3;
  EXPECT_EQ(refusal(s, fixed), "");
  s.time.steps = 10;
  s.time.duration = 1.0;
  EXPECT_EQ(refusal(s),
            "time.duration: cannot be given together with time.steps; give exactly one of \"steps\", \"duration\"");
}

TEST(Validate, NonFiniteNumbersThatJsonCannotHoldAreRefused) {
  Scene s = ball_scene();
  s.particles[0].positions[1][2] = std::nan("");
  EXPECT_EQ(validate_message(s), "particles[0].positions[1]: must be an array of 3 finite numbers, got [1, 1, nan]");
  s = ball_scene();
  s.particles[0].mass = 1.0 / 0.0;
  EXPECT_EQ(validate_message(s), "particles[0].mass: must be finite, got inf");
  s = ball_scene();
  s.gravity[1] = -1.0 / 0.0;
  EXPECT_EQ(validate_message(s), "gravity: must be an array of 3 finite numbers, got [0, -inf, 0]");
}

TEST(Validate, EnumValuesOutsideTheirTablesAreRefused) {
  Scene s = ball_scene();
  s.time.integrator = static_cast<Integrator>(99);
  EXPECT_NE(validate_message(s).find("time.integrator: must be one of explicit_euler"), std::string::npos);
}

TEST(Validate, CodeBuiltClothGetsTheReadersPaths) {
  Scene s = ball_scene();
  Cloth c;
  c.rows = 1;
  c.cols = 4;
  c.spacing = 0.1;
  c.total_mass = 1.0;
  s.cloths.push_back(c);
  EXPECT_EQ(validate_message(s), "cloth[0].grid.rows: must be an integer >= 2, got 1");
  s.cloths[0].rows = 3;
  s.cloths[0].pins = {0, 12};
  EXPECT_EQ(validate_message(s), "cloth[0].pins[1]: no vertex 12 (the cloth has 12 vertices), got 12");
  s.cloths[0].pins = {2, 2};
  EXPECT_EQ(validate_message(s), "cloth[0].pins[1]: vertex 2 is pinned twice");
}

// A code-built mesh may name any index: the message's 1-based number must not overflow
// at the largest one (found by the scene_api fuzzer; UBSan runs this in CI).
TEST(Validate, AFaceIndexAtTheInt64LimitIsRefusedWithoutOverflow) {
  Scene s = ball_scene();
  Cloth c;
  c.mesh_path = "sheet.obj";
  c.mesh_vertices = {{0, 0, 0}, {1, 0, 0}, {0, 0, 1}};
  c.mesh_triangles = {{0, 1, std::numeric_limits<std::int64_t>::max()}};
  c.total_mass = 1.0;
  s.cloths.push_back(c);
  EXPECT_NE(validate_message(s).find("a face refers to vertex 9223372036854775808, but the file has 3"),
            std::string::npos)
      << validate_message(s);
}

// The rules are written once: the reader and validate give the same message for the
// same mistake.
TEST(Validate, TheJsonReaderGivesTheSameMessages) {
  const auto parse_message = [](const std::string& json) {
    try {
      parse_scene(json);
    } catch (const SceneError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string particles = R"("particles": [{"positions": [[0, 1, 0], [1, 1, 0]], "mass": 1, "radius": 0.05}])";
  Scene s = ball_scene();
  s.time.dt = -0.01;
  EXPECT_EQ(parse_message(R"({"time": {"dt": -0.01, "steps": 10}, )" + particles + "}"), validate_message(s));
  s = ball_scene();
  s.springs = {Spring{0, 7, 1.0, 0.0, std::nullopt}};
  EXPECT_EQ(parse_message(R"({"time": {"dt": 0.01, "steps": 10}, )" + particles +
                          R"(, "springs": [{"a": 0, "b": 7, "stiffness": 1}]})"),
            validate_message(s));
  s = ball_scene();
  s.planes[0].restitution = 1.5;
  EXPECT_EQ(parse_message(R"({"time": {"dt": 0.01, "steps": 10}, )" + particles +
                          R"(, "planes": [{"restitution": 1.5}]})"),
            validate_message(s));
}

// Whatever the reader accepts, validate accepts: a parsed scene's directions are unit.
TEST(Validate, EveryShippedSceneParsesAndValidates) {
  int scenes = 0;
  for (const auto& entry : std::filesystem::directory_iterator(std::filesystem::path(DRAPE_SOURCE_DIR) / "scenes")) {
    if (entry.path().extension() != ".json") continue;
    SCOPED_TRACE(entry.path().string());
    const Scene scene = load_scene_file(entry.path());
    EXPECT_EQ(validate_message(scene), "");
    ++scenes;
  }
  EXPECT_GE(scenes, 10);
}

TEST(Validate, ABadLimitIsTheCallersMistake) {
  SceneLimits limits;
  limits.max_particles = 0;
  EXPECT_THROW(validate(ball_scene(), limits), std::invalid_argument);
}

}  // namespace
}  // namespace drape
