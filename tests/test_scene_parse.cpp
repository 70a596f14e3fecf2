// The strict scene parser: malformed scenes are refused with a message that starts with
// the JSON path of the offending key (and shows the value), valid scenes get the
// documented defaults, and lattice / PLY / CSV particle sources expand as specified.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

#include "cpu_reference/rng.hpp"
#include "drape/scene_io.hpp"

namespace {

using drape::Scene;
using drape::SceneError;
using drape::Vec3;

constexpr const char* kTime = R"("time": {"dt": 0.01, "steps": 10})";
constexpr const char* kOneParticle = R"("particles": [{"positions": [[0, 0, 0]], "mass": 1, "radius": 0.1}])";
constexpr const char* kTwoParticles =
    R"("particles": [{"positions": [[0, 0, 0], [1, 0, 0]], "mass": 1, "radius": 0.1}])";

// A scene from top-level members, e.g. scene_of({kTime, kOneParticle, R"("drag": 1)"}).
std::string scene_of(std::initializer_list<std::string> members) {
  std::string text = "{";
  for (const auto& member : members) text += (text.size() > 1 ? ", " : "") + member;
  return text + "}";
}

// A scene with the standard time and one particle group `group` (a JSON object).
std::string scene_with_group(const std::string& group) {
  return scene_of({kTime, R"("particles": [)" + group + "]"});
}

std::string error_of(const std::string& text, const std::filesystem::path& base_dir = ".") {
  try {
    drape::parse_scene(text, "test", base_dir);
  } catch (const SceneError& error) {
    EXPECT_EQ(error.code(), drape::ExitCode::BadInput);
    return error.what();
  }
  return "(no error)";
}

// A fresh directory for files the scenes refer to, removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            ("drape_scene_" + std::to_string(::getpid()) + "_" + info->name());
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }
  void write(const std::string& name, const std::string& bytes) const {
    std::ofstream out(path_ / name, std::ios::binary);
    out << bytes;
  }

 private:
  std::filesystem::path path_;
};

// ---- malformed scenes -------------------------------------------------------------------

struct Malformed {
  const char* label;
  std::string text;
  std::string path;   // the message must start with "<path>: "
  std::string shown;  // and contain this (the offending value), when not empty
};

std::vector<Malformed> malformed_scenes() {
  const std::string particle = kOneParticle;
  const std::string time = kTime;
  const auto with_time = [&](const std::string& time_body) {
    return scene_of({R"("time": {)" + time_body + "}", particle});
  };
  const auto with = [&](const std::string& member) { return scene_of({time, particle, member}); };
  const auto with_two = [&](const std::string& member) { return scene_of({time, kTwoParticles, member}); };
  const std::string lattice_group = R"({"mass": 1, "radius": 0, "lattice": )";

  return {
      // syntax and document shape
      {"syntax error", R"({"time": {"dt": 0.01, "steps": 10,}})", "test", "line 1, column"},
      {"not an object", "[1, 2]", "test", "[1, 2]"},
      {"duplicate key", R"({"time": {"dt": 0.01, "dt": 0.02, "steps": 1}, )" + particle + "}", "time.dt",
       "duplicate key"},
      // time
      {"dt negative", with_time(R"("dt": -0.01, "steps": 10)"), "time.dt", "got -0.01"},
      {"dt zero", with_time(R"("dt": 0, "steps": 10)"), "time.dt", "got 0"},
      {"dt string", with_time(R"("dt": "fast", "steps": 10)"), "time.dt", "\"fast\""},
      {"dt overflows", with_time(R"("dt": 1e400, "steps": 10)"), "time.dt", "must be finite, got 1e400"},
      {"dt missing", with_time(R"("steps": 10)"), "time.dt", "required"},
      {"time missing", scene_of({particle}), "time", "required"},
      {"time not object", scene_of({R"("time": 5)", particle}), "time", "got 5"},
      {"time key typo", with_time(R"("dtt": 0.01, "steps": 10)"), "time.dtt", "did you mean \"dt\"?"},
      {"steps and duration", with_time(R"("dt": 0.01, "steps": 10, "duration": 1)"), "time.duration",
       "time.steps"},
      {"neither steps nor duration", with_time(R"("dt": 0.01)"), "time", "\"steps\", \"duration\""},
      {"steps fractional", with_time(R"("dt": 0.01, "steps": 10.5)"), "time.steps", "got 10.5"},
      {"steps zero", with_time(R"("dt": 0.01, "steps": 0)"), "time.steps", "got 0"},
      {"steps absurd", with_time(R"("dt": 0.01, "steps": 10000000000000)"), "time.steps", "10000000000000"},
      {"duration absurd steps", with_time(R"("dt": 1e-12, "duration": 1e6)"), "time.duration", "over the limit"},
      {"duration negative", with_time(R"("dt": 0.01, "duration": -1)"), "time.duration", "got -1"},
      {"output_every zero", with_time(R"("dt": 0.01, "steps": 10, "output_every": 0)"), "time.output_every",
       "got 0"},
      {"output_every and frame_dt", with_time(R"("dt": 0.01, "steps": 10, "output_every": 2, "frame_dt": 0.1)"),
       "time.frame_dt", "time.output_every"},
      {"frame_dt zero", with_time(R"("dt": 0.01, "steps": 10, "frame_dt": 0)"), "time.frame_dt", "got 0"},
      {"unknown integrator", with_time(R"("dt": 0.01, "steps": 10, "integrator": "rk45")"), "time.integrator",
       "\"rk45\" (did you mean \"rk4\"?)"},
      {"embedded with rk4",
       with_time(R"("dt": 0.01, "duration": 1, "integrator": "rk4", "adaptive": {"tolerance": 1e-6})"),
       "time.adaptive.method", "step_doubling"},
      {"adaptive with steps",
       with_time(R"("dt": 0.01, "steps": 10, "integrator": "dopri5", "adaptive": {})"), "time.steps",
       "time.duration"},
      {"adaptive without duration", with_time(R"("dt": 0.01, "integrator": "dopri5", "adaptive": {})"),
       "time.duration", "required"},
      {"adaptive bad method",
       with_time(R"("dt": 0.01, "duration": 1, "adaptive": {"method": "doubling"})"), "time.adaptive.method",
       "\"doubling\""},
      {"adaptive tolerance negative",
       with_time(R"("dt": 0.01, "duration": 1, "integrator": "dopri5", "adaptive": {"tolerance": -1})"),
       "time.adaptive.tolerance", "got -1"},
      {"adaptive min above max",
       with_time(R"("dt": 0.01, "duration": 1, "integrator": "dopri5", "adaptive": {"min_dt": 1, "max_dt": 0.1})"),
       "time.adaptive.min_dt", "got 1"},
      {"adaptive not an object", with_time(R"("dt": 0.01, "duration": 1, "adaptive": true)"), "time.adaptive",
       "got true"},
      {"cg tolerance too large", with_time(R"("dt": 0.01, "steps": 10, "cg_tolerance": 1.5)"), "time.cg_tolerance",
       "got 1.5"},
      {"cg iterations zero", with_time(R"("dt": 0.01, "steps": 10, "cg_max_iterations": 0)"),
       "time.cg_max_iterations", "got 0"},
      {"cg warm start not a boolean", with_time(R"("dt": 0.01, "steps": 10, "cg_warm_start": 1)"),
       "time.cg_warm_start", "must be true or false"},
      // top-level values
      {"unknown top-level key", with(R"("metaballs": {})"), "metaballs", "unknown key"},
      {"top-level typo", scene_of({time, R"("partcles": [])"}), "partcles", "did you mean \"particles\"?"},
      {"backend unknown", with(R"("backend": "gpu")"), "backend", "\"gpu\""},
      {"backend wrong case", with(R"("backend": "CPU")"), "backend", "did you mean \"cpu\"?"},
      {"precision unknown", with(R"("precision": "float16")"), "precision", "\"float16\""},
      {"gravity string", with(R"("gravity": "down")"), "gravity", "must be an array of 3 numbers, got \"down\""},
      {"gravity two numbers", with(R"("gravity": [0, -9.81])"), "gravity", "[0, -9.81]"},
      {"gravity overflow", with(R"("gravity": [0, -1e400, 0])"), "gravity[1]", "-1e400"},
      {"drag negative", with(R"("drag": -1)"), "drag", "got -1"},
      {"name not a string", with(R"("name": 5)"), "name", "got 5"},
      {"name with a slash", with(R"("name": "../up")"), "name", "\"../up\""},
      // particles
      {"no particles no emitters", scene_of({time, R"("particles": [])"}), "particles", "no emitters"},
      {"nothing at all", scene_of({time}), "particles", "no emitters"},
      {"particles not an array", scene_of({time, R"("particles": "many")"}), "particles", "\"many\""},
      {"group without source", scene_with_group(R"({"mass": 1, "radius": 0})"), "particles[0]", "\"lattice\""},
      {"group with two sources",
       scene_with_group(R"({"positions": [[0,0,0]], "lattice": {}, "mass": 1, "radius": 0})"),
       "particles[0].lattice", "particles[0].positions"},
      {"mass missing", scene_with_group(R"({"positions": [[0,0,0]], "radius": 0})"), "particles[0].mass",
       "required"},
      {"mass zero", scene_with_group(R"({"positions": [[0,0,0]], "mass": 0, "radius": 0})"), "particles[0].mass",
       "got 0"},
      {"radius negative", scene_with_group(R"({"positions": [[0,0,0]], "mass": 1, "radius": -0.5})"),
       "particles[0].radius", "got -0.5"},
      {"positions empty", scene_with_group(R"({"positions": [], "mass": 1, "radius": 0})"),
       "particles[0].positions", "empty"},
      {"position with two numbers", scene_with_group(R"({"positions": [[0,0,0], [1, 2]], "mass": 1, "radius": 0})"),
       "particles[0].positions[1]", "[1, 2]"},
      {"velocities count mismatch",
       scene_with_group(R"({"positions": [[0,0,0], [1,0,0]], "velocities": [[0,0,0]], "mass": 1, "radius": 0})"),
       "particles[0].velocities", "(2 positions), got 1"},
      {"velocity and velocities",
       scene_with_group(R"({"positions": [[0,0,0]], "velocities": [[0,0,0]], "velocity": [0,0,0], "mass": 1, "radius": 0})"),
       "particles[0].velocity", "particles[0].velocities"},
      {"pinned not boolean", scene_with_group(R"({"positions": [[0,0,0]], "mass": 1, "radius": 0, "pinned": "yes"})"),
       "particles[0].pinned", "\"yes\""},
      {"group key typo", scene_with_group(R"({"positions": [[0,0,0]], "mass": 1, "radius": 0, "veloctiy": [0,0,0]})"),
       "particles[0].veloctiy", "did you mean \"velocity\"?"},
      {"second group bad", scene_of({time, R"("particles": [{"positions": [[0,0,0]], "mass": 1, "radius": 0},
                                                           {"positions": [[0,0,0]], "mass": -2, "radius": 0}])"}),
       "particles[1].mass", "got -2"},
      // lattices
      {"lattice spacing zero", scene_with_group(lattice_group + R"({"min": [0,0,0], "max": [1,1,1], "spacing": 0}})"),
       "particles[0].lattice.spacing", "got 0"},
      {"lattice max below min",
       scene_with_group(lattice_group + R"({"min": [0,0,0], "max": [1,-1,1], "spacing": 0.1}})"),
       "particles[0].lattice.max", "[1, -1, 1]"},
      {"lattice jitter negative",
       scene_with_group(lattice_group + R"({"min": [0,0,0], "max": [1,1,1], "spacing": 0.1, "jitter": -0.1}})"),
       "particles[0].lattice.jitter", "got -0.1"},
      {"lattice seed negative",
       scene_with_group(lattice_group + R"({"min": [0,0,0], "max": [1,1,1], "spacing": 0.1, "seed": -1}})"),
       "particles[0].lattice.seed", "got -1"},
      {"lattice min missing", scene_with_group(lattice_group + R"({"max": [1,1,1], "spacing": 0.1}})"),
       "particles[0].lattice.min", "required"},
      {"lattice key typo",
       scene_with_group(lattice_group + R"({"min": [0,0,0], "max": [1,1,1], "spacng": 0.1}})"),
       "particles[0].lattice.spacng", "did you mean \"spacing\"?"},
      {"lattice too many particles",
       scene_with_group(lattice_group + R"({"min": [0,0,0], "max": [1999,1999,1999], "spacing": 1}})"),
       "particles[0].lattice", "would make 8000000000 particles, over the limit of 200000000"},
      {"lattice absurd spacing",
       scene_with_group(lattice_group + R"({"min": [0,0,0], "max": [1,1,1], "spacing": 1e-200}})"),
       "particles[0].lattice", "would make"},
      // files
      {"file missing", scene_with_group(R"({"file": "initial.ply", "mass": 1, "radius": 0})"), "particles[0].file",
       "cannot open \"initial.ply\": No such file or directory"},
      {"file type unknown", scene_with_group(R"({"file": "points.xyz", "mass": 1, "radius": 0})"),
       "particles[0].file", "\".xyz\""},
      {"file not a string", scene_with_group(R"({"file": 3, "mass": 1, "radius": 0})"), "particles[0].file",
       "got 3"},
      {"velocities on a lattice",
       scene_with_group(lattice_group + R"({"min": [0,0,0], "max": [0,0,0], "spacing": 1}, "velocities": [[0,0,0]]})"),
       "particles[0].velocities", "\"velocity\""},
      // springs
      {"spring to missing particle", with_two(R"("springs": [{"a": 0, "b": 12, "stiffness": 1}])"), "springs[0].b",
       "no particle with id 12 (the scene declares 2 particles)"},
      {"spring negative id", with_two(R"("springs": [{"a": -1, "b": 1, "stiffness": 1}])"), "springs[0].a",
       "id -1"},
      {"spring to itself", with_two(R"("springs": [{"a": 1, "b": 1, "stiffness": 1}])"), "springs[0].b", "got 1"},
      {"spring id fractional", with_two(R"("springs": [{"a": 0.5, "b": 1, "stiffness": 1}])"), "springs[0].a",
       "got 0.5"},
      {"spring stiffness negative", with_two(R"("springs": [{"a": 0, "b": 1, "stiffness": -3}])"),
       "springs[0].stiffness", "got -3"},
      {"spring damping negative", with_two(R"("springs": [{"a": 0, "b": 1, "stiffness": 3, "damping": -1}])"),
       "springs[0].damping", "got -1"},
      {"springs not an array", with_two(R"("springs": {"a": 0})"), "springs", "{...}"},
      // colliders
      {"plane zero normal", with(R"("planes": [{"point": [0,0,0], "normal": [0, 0, 0]}])"), "planes[0].normal",
       "must be a non-zero vector, got [0, 0, 0]"},
      {"plane restitution above one", with(R"("planes": [{"normal": [0,1,0], "restitution": 1.5}])"),
       "planes[0].restitution", "got 1.5"},
      {"sphere radius zero", with(R"("spheres": [{"center": [0,1,0], "radius": 0}])"), "spheres[0].radius",
       "got 0"},
      {"sphere friction negative", with(R"("spheres": [{"radius": 1, "friction": -0.1}])"), "spheres[0].friction",
       "got -0.1"},
      // contacts
      {"contacts skin negative", with(R"("contacts": {"model": "dem", "skin": -0.001})"), "contacts.skin",
       "got -0.001"},
      // emitters
      {"emitter rate zero",
       with(R"("emitters": [{"rate": 0, "max_particles": 10, "mass": 1}])"), "emitters[0].rate", "got 0"},
      {"emitter spread too wide",
       with(R"("emitters": [{"rate": 1, "max_particles": 10, "mass": 1, "spread_deg": 200}])"),
       "emitters[0].spread_deg", "got 200"},
      {"emitter max_particles zero", with(R"("emitters": [{"rate": 1, "max_particles": 0, "mass": 1}])"),
       "emitters[0].max_particles", "got 0"},
      {"emitter zero direction",
       with(R"("emitters": [{"rate": 1, "max_particles": 1, "mass": 1, "direction": [0, 0, 0]}])"),
       "emitters[0].direction", "[0, 0, 0]"},
      {"emitter lifetime zero", with(R"("emitters": [{"rate": 1, "max_particles": 1, "mass": 1, "lifetime": 0}])"),
       "emitters[0].lifetime", "got 0"},
      {"emitters over the particle limit",
       with(R"("emitters": [{"rate": 1, "max_particles": 200000000, "mass": 1}])"), "emitters",
       "over the limit of 200000000"},
  };
}

TEST(SceneParse, MalformedScenesNameTheKeyAndTheValue) {
  const auto cases = malformed_scenes();
  ASSERT_GE(cases.size(), 35u);
  const TempDir dir;  // an empty base_dir, so that file rows fail to open
  for (const auto& row : cases) {
    SCOPED_TRACE(row.label);
    const std::string message = error_of(row.text, dir.path());
    EXPECT_EQ(message.rfind(row.path + ": ", 0), 0u) << "message: " << message << "\nexpected path: " << row.path;
    if (!row.shown.empty()) {
      EXPECT_NE(message.find(row.shown), std::string::npos) << "message: " << message << "\nexpected: " << row.shown;
    }
  }
}

TEST(SceneParse, ExactMessagesOfTheContract) {
  EXPECT_EQ(error_of(scene_of({R"("time": {"dt": -0.01, "steps": 1})", kOneParticle})),
            "time.dt: must be > 0, got -0.01");
  EXPECT_EQ(error_of(scene_of({R"("time": {"dtt": 0.01, "steps": 1})", kOneParticle})),
            "time.dtt: unknown key (did you mean \"dt\"?)");
  EXPECT_EQ(error_of(scene_of({kTime, kOneParticle, R"("planes": [{"normal": [0, 0, 0]}])"})),
            "planes[0].normal: must be a non-zero vector, got [0, 0, 0]");
  EXPECT_EQ(error_of(scene_of({kTime, kOneParticle, R"("gravity": "down")"})),
            "gravity: must be an array of 3 numbers, got \"down\"");
  EXPECT_EQ(error_of(scene_of({kTime, R"("particles": [])"})), "particles: the scene has no particles and no emitters");
}

// ---- valid scenes -----------------------------------------------------------------------

TEST(SceneParse, DefaultsAreApplied) {
  const Scene scene = drape::parse_scene(scene_of({kTime, kOneParticle}), "free_fall");
  EXPECT_EQ(scene.name, "free_fall");
  EXPECT_EQ(scene.backend, drape::BackendKind::Auto);
  EXPECT_EQ(scene.precision, drape::Precision::Float64);
  EXPECT_EQ(scene.time.integrator, drape::Integrator::SymplecticEuler);
  EXPECT_EQ(scene.time.steps, 10);
  EXPECT_FALSE(scene.time.duration);
  EXPECT_EQ(scene.time.output_every, 1);
  EXPECT_FALSE(scene.time.frame_dt);
  EXPECT_FALSE(scene.time.adaptive.enabled);
  EXPECT_DOUBLE_EQ(scene.time.cg_tolerance, 1e-8);
  EXPECT_EQ(scene.time.cg_max_iterations, 500);
  EXPECT_TRUE(scene.time.cg_warm_start);
  EXPECT_EQ(scene.gravity, (Vec3{0, -9.81, 0}));
  EXPECT_EQ(scene.drag, 0.0);
  ASSERT_EQ(scene.particles.size(), 1u);
  EXPECT_TRUE(scene.particles[0].velocities.empty());
  EXPECT_FALSE(scene.particles[0].pinned);
  EXPECT_TRUE(scene.springs.empty() && scene.planes.empty() && scene.spheres.empty() && scene.emitters.empty());
}

TEST(SceneParse, AdaptiveDefaults) {
  const Scene scene = drape::parse_scene(
      scene_of({R"("time": {"dt": 0.01, "duration": 2, "integrator": "dopri5", "adaptive": {}})", kOneParticle}));
  EXPECT_TRUE(scene.time.adaptive.enabled);
  EXPECT_EQ(scene.time.adaptive.method, drape::AdaptiveMethod::Embedded);
  EXPECT_DOUBLE_EQ(scene.time.adaptive.tolerance, 1e-6);
  EXPECT_DOUBLE_EQ(scene.time.adaptive.min_dt, 1e-9);
  EXPECT_GE(scene.time.adaptive.max_dt, 1e300);
  EXPECT_EQ(scene.time.duration, 2.0);

  const Scene doubling = drape::parse_scene(scene_of(
      {R"("time": {"dt": 0.01, "duration": 2, "integrator": "rk4", "frame_dt": 0.1,
                   "adaptive": {"method": "step_doubling", "tolerance": 1e-4, "min_dt": 1e-6, "max_dt": 0.05}})",
       kOneParticle}));
  EXPECT_EQ(doubling.time.adaptive.method, drape::AdaptiveMethod::StepDoubling);
  EXPECT_EQ(doubling.time.adaptive.max_dt, 0.05);
  EXPECT_EQ(doubling.time.frame_dt, 0.1);
}

TEST(SceneParse, TheContractExampleParses) {
  const TempDir dir;
  dir.write("initial.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                           "property float z\nend_header\n0 0 0\n1 1 1\n");
  const std::string text = R"({ "name": "free_fall", "backend": "auto", "precision": "float64",
    "time": { "dt": 0.01, "duration": 1, "output_every": 10, "integrator": "dopri5",
              "adaptive": { "method": "embedded", "tolerance": 1e-6, "min_dt": 1e-7, "max_dt": 0.1 } },
    "gravity": [0, -9.81, 0], "drag": 0.0,
    "particles": [ { "positions": [[0, 10, 0]], "velocities": [[1, 0, 0]], "mass": 1.0, "radius": 0.05, "pinned": false },
                   { "lattice": { "min": [-1, 0, -1], "max": [1, 2, 1], "spacing": 0.1, "jitter": 0.01, "seed": 1 },
                     "velocity": [0, 0, 0], "mass": 0.001, "radius": 0.04 },
                   { "file": "initial.ply", "mass": 0.001, "radius": 0.01 } ],
    "springs": [ { "a": 0, "b": 1, "stiffness": 100.0, "damping": 0.1, "rest_length": 1.0 } ],
    "planes":  [ { "point": [0, 0, 0], "normal": [0, 1, 0], "restitution": 0.5, "friction": 0.1 } ],
    "spheres": [ { "center": [0, 1, 0], "radius": 0.5, "restitution": 0.5, "friction": 0.1 } ],
    "emitters": [ { "position": [0, 1, 0], "direction": [0, 1, 0], "speed": 2.0, "spread_deg": 15,
                    "rate": 1000, "lifetime": 2.0, "max_particles": 100000, "mass": 0.001, "radius": 0.01, "seed": 7 } ] })";
  const Scene scene = drape::parse_scene(text, "ignored", dir.path());
  EXPECT_EQ(scene.name, "free_fall");
  ASSERT_EQ(scene.particles.size(), 3u);
  EXPECT_EQ(scene.particles[0].velocities, (std::vector<Vec3>{{1, 0, 0}}));
  EXPECT_EQ(scene.particles[1].positions.size(), 21u * 21u * 21u);
  EXPECT_TRUE(scene.particles[1].velocities.empty());  // a zero velocity is the default
  EXPECT_EQ(scene.particles[2].positions.size(), 2u);
  EXPECT_EQ(scene.declared_particle_count(), 1 + 9261 + 2);
  ASSERT_EQ(scene.springs.size(), 1u);
  EXPECT_EQ(scene.springs[0].rest_length, 1.0);
  EXPECT_EQ(scene.emitters.at(0).seed, 7u);
  EXPECT_EQ(scene.emitters.at(0).max_particles, 100000);
  EXPECT_EQ(scene.spheres.at(0).radius, 0.5);
}

TEST(SceneParse, IntegersMayBeWrittenAsIntegralFloats) {
  const Scene scene = drape::parse_scene(scene_of({R"("time": {"dt": 0.01, "steps": 1e3, "output_every": 10.0})",
                                                   kOneParticle}));
  EXPECT_EQ(scene.time.steps, 1000);
  EXPECT_EQ(scene.time.output_every, 10);
}

TEST(SceneParse, NormalsAndDirectionsAreNormalised) {
  const Scene scene = drape::parse_scene(scene_of(
      {kTime, kOneParticle, R"("planes": [{"normal": [0, 2, 0]}, {"normal": [1, 1, 0]}])",
       R"("emitters": [{"direction": [0, 0, -5], "rate": 10, "max_particles": 5, "mass": 1}])"}));
  EXPECT_EQ(scene.planes[0].normal, (Vec3{0, 1, 0}));
  EXPECT_NEAR(scene.planes[1].normal[0], std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(scene.planes[1].normal[1], std::sqrt(0.5), 1e-15);
  EXPECT_EQ(scene.planes[1].normal[2], 0.0);
  EXPECT_EQ(scene.emitters[0].direction, (Vec3{0, 0, -1}));
}

TEST(SceneParse, EmittersAloneAreEnough) {
  const Scene scene = drape::parse_scene(
      scene_of({kTime, R"("emitters": [{"rate": 10, "max_particles": 5, "mass": 1}])"}));
  EXPECT_EQ(scene.declared_particle_count(), 0);
  EXPECT_EQ(scene.emitters.size(), 1u);
  EXPECT_EQ(scene.emitters[0].lifetime, 1.0);
}

TEST(SceneParse, CommonVelocityAppliesToEveryPoint) {
  const Scene scene =
      drape::parse_scene(scene_with_group(R"({"positions": [[0,0,0], [1,0,0]], "velocity": [0, 2, 0], "mass": 1, "radius": 0})"));
  EXPECT_EQ(scene.particles[0].velocities, (std::vector<Vec3>{{0, 2, 0}, {0, 2, 0}}));
}

TEST(SceneParse, LatticeCountAndOrderXFastest) {
  const Scene scene = drape::parse_scene(scene_with_group(
      R"({"lattice": {"min": [1, 2, 3], "max": [1.2, 2.1, 3.1], "spacing": 0.1}, "mass": 1, "radius": 0})"));
  const auto& p = scene.particles.at(0).positions;
  ASSERT_EQ(p.size(), 3u * 2u * 2u);  // max is inclusive despite 0.1 * 2 rounding
  const auto expect_point = [&](std::size_t index, double x, double y, double z) {
    EXPECT_NEAR(p[index][0], x, 1e-12) << index;
    EXPECT_NEAR(p[index][1], y, 1e-12) << index;
    EXPECT_NEAR(p[index][2], z, 1e-12) << index;
  };
  expect_point(0, 1.0, 2.0, 3.0);
  expect_point(1, 1.1, 2.0, 3.0);
  expect_point(2, 1.2, 2.0, 3.0);
  expect_point(3, 1.0, 2.1, 3.0);
  expect_point(6, 1.0, 2.0, 3.1);
  expect_point(11, 1.2, 2.1, 3.1);

  const Scene unit = drape::parse_scene(scene_with_group(
      R"({"lattice": {"min": [0, 0, 0], "max": [1, 1, 1], "spacing": 0.1}, "mass": 1, "radius": 0})"));
  EXPECT_EQ(unit.particles[0].positions.size(), 11u * 11u * 11u);

  const Scene single = drape::parse_scene(scene_with_group(
      R"({"lattice": {"min": [0, 0, 0], "max": [0, 0, 0], "spacing": 1}, "mass": 1, "radius": 0})"));
  EXPECT_EQ(single.particles[0].positions.size(), 1u);
}

TEST(SceneParse, LatticeJitterIsReproducibleAndBounded) {
  const auto group = [](int seed, double jitter) {
    return scene_with_group(R"({"lattice": {"min": [0, 0, 0], "max": [0.9, 0.9, 0.9], "spacing": 0.1, "jitter": )" +
                            std::to_string(jitter) + R"(, "seed": )" + std::to_string(seed) +
                            R"(}, "mass": 1, "radius": 0})");
  };
  const auto plain = drape::parse_scene(group(3, 0.0)).particles[0].positions;
  const auto a = drape::parse_scene(group(3, 0.25)).particles[0].positions;
  const auto b = drape::parse_scene(group(3, 0.25)).particles[0].positions;
  const auto other_seed = drape::parse_scene(group(4, 0.25)).particles[0].positions;
  ASSERT_EQ(a.size(), 1000u);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, other_seed);
  EXPECT_NE(a, plain);

  double largest = 0.0;
  for (std::size_t p = 0; p < a.size(); ++p) {
    const auto u = drape::reference::random_uniform4(3, drape::reference::kRngStreamLattice, p,
                                                     drape::reference::kRngPurposeJitter);
    for (int axis = 0; axis < 3; ++axis) {
      const double offset = a[p][axis] - plain[p][axis];
      EXPECT_LE(std::fabs(offset), 0.025 + 1e-15);
      EXPECT_NEAR(offset, 0.1 * 0.25 * (2.0 * u[axis] - 1.0), 1e-15);
      largest = std::max(largest, std::fabs(offset));
    }
  }
  EXPECT_GT(largest, 0.02);  // the jitter really spreads over its range
}

// "broad_phase" is a scene key of its own (issue 3) and a key of "contacts": one setting.
TEST(SceneParse, BroadPhaseAtTheTopLevelOrInContacts) {
  const auto broad_phase_of = [](const std::string& members) {
    return drape::parse_scene(scene_of({kTime, kTwoParticles, members})).contacts.broad_phase;
  };
  EXPECT_EQ(broad_phase_of(R"("contacts": {})"), drape::BroadPhase::HashedGrid);  // the default
  EXPECT_EQ(broad_phase_of(R"("broad_phase": "grid", "contacts": {})"), drape::BroadPhase::Grid);
  EXPECT_EQ(broad_phase_of(R"("contacts": {"broad_phase": "brute_force"})"), drape::BroadPhase::BruteForce);
  EXPECT_EQ(broad_phase_of(R"("broad_phase": "brute_force", "contacts": {"broad_phase": "brute_force"})"),
            drape::BroadPhase::BruteForce);
  EXPECT_EQ(error_of(scene_of({kTime, kTwoParticles, R"("broad_phase": "grid", "contacts": {"broad_phase": "hashed_grid"})"})),
            "broad_phase: is \"grid\" but contacts.broad_phase is \"hashed_grid\": write the broad phase in one place");
  EXPECT_NE(error_of(scene_of({kTime, kTwoParticles, R"("broad_phase": "octree", "contacts": {})"})).find("broad_phase: "),
            std::string::npos);
}

// A caller's SceneLimits::max_particles holds for every source of particles, and the
// message names the caller's limit, not the built-in one.
TEST(SceneParse, CallerParticleLimitHoldsForEverySource) {
  const drape::SceneLimits limits{1000};
  const auto error_under_limit = [&](const std::string& text) -> std::string {
    try {
      drape::parse_scene(text, "test", ".", limits);
    } catch (const SceneError& error) {
      return error.what();
    }
    return "(no error)";
  };
  const std::string lattice_10 =
      R"({"lattice": {"min": [0, 0, 0], "max": [9, 9, 9], "spacing": 1}, "mass": 1, "radius": 0})";
  const std::string lattice_11 =
      R"({"lattice": {"min": [0, 0, 0], "max": [10, 10, 10], "spacing": 1}, "mass": 1, "radius": 0})";
  // Exactly at the limit parses; one more lattice layer does not.
  EXPECT_EQ(drape::parse_scene(scene_with_group(lattice_10), "test", ".", limits).declared_particle_count(), 1000);
  EXPECT_EQ(error_under_limit(scene_with_group(lattice_11)),
            "particles[0].lattice: would make 1331 particles, over the limit of 1000");
  // Earlier groups use up part of it.
  EXPECT_EQ(error_under_limit(scene_of({kTime, R"("particles": [)" + lattice_10 + ", " +
                                                   R"({"positions": [[0, 0, 0]], "mass": 1, "radius": 0}])"})),
            "particles[1].positions: 1 points, over the limit of 1000 together with the 1000 particles declared "
            "before");
  // Cloth vertices and emitters count against it too.
  EXPECT_NE(error_under_limit(scene_of({kTime, R"("cloth": [{"grid": {"rows": 40, "cols": 40, "spacing": 0.1},
                                                  "total_mass": 1, "structural": {"stiffness": 10}}])"}))
                .find("1600 vertices, over the limit of 1000 particles"),
            std::string::npos);
  EXPECT_EQ(error_under_limit(scene_of({kTime, R"("emitters": [{"rate": 1, "max_particles": 1001, "mass": 1}])"})),
            "emitters[0].max_particles: over the limit of 1000 particles, got 1001");
  EXPECT_NE(error_under_limit(scene_of({kTime, kTwoParticles,
                                        R"("emitters": [{"rate": 1, "max_particles": 999, "mass": 1}])"}))
                .find("up to 1001 particles (2 declared + 999 from emitters' max_particles), over the limit of 1000"),
            std::string::npos);
  // load_scene_file passes the limit on.
  const TempDir dir;
  dir.write("big.json", scene_with_group(lattice_11));
  EXPECT_THROW(drape::load_scene_file(dir.path() / "big.json", limits), SceneError);
  EXPECT_EQ(drape::load_scene_file(dir.path() / "big.json").declared_particle_count(), 1331);
  // The default is the built-in limit; a limit outside 1..kMaxParticles is the caller's error.
  EXPECT_EQ(drape::SceneLimits{}.max_particles, drape::kMaxParticles);
  EXPECT_THROW(drape::parse_scene(scene_of({kTime, kOneParticle}), "test", ".", drape::SceneLimits{0}),
               std::invalid_argument);
  EXPECT_THROW(drape::parse_scene(scene_of({kTime, kOneParticle}), "test", ".",
                                  drape::SceneLimits{drape::kMaxParticles + 1}),
               std::invalid_argument);
}

TEST(SceneParse, AsciiPlyWithExtraPropertiesAndElements) {
  const TempDir dir;
  dir.write("cloud.ply",
            "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\nelement vertex 3\r\nproperty int id\r\n"
            "property double x\r\nproperty double y\r\nproperty double z\r\nproperty float vx\r\n"
            "property float vy\r\nproperty float vz\r\nproperty uchar red\r\n"
            "element face 1\r\nproperty list uchar int vertex_indices\r\nend_header\r\n"
            "0 1.5 2 3 0.5 0 0 255\r\n1 -1 -2 -3 0 0.25 0 0\r\n2 4 5 6e-1 0 0 -1 7\r\n3 0 1 2\r\n");
  const Scene scene =
      drape::parse_scene(scene_with_group(R"({"file": "cloud.ply", "mass": 1, "radius": 0})"), "t", dir.path());
  const auto& g = scene.particles.at(0);
  EXPECT_EQ(g.positions, (std::vector<Vec3>{{1.5, 2, 3}, {-1, -2, -3}, {4, 5, 0.6}}));
  EXPECT_EQ(g.velocities, (std::vector<Vec3>{{0.5, 0, 0}, {0, 0.25, 0}, {0, 0, -1}}));
}

template <class T>
void append_le(std::string& bytes, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));  // the test host is little-endian (x86-64, arm64)
  bytes.append(raw, sizeof(T));
}

TEST(SceneParse, BinaryLittleEndianPly) {
  std::string bytes =
      "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
      "property float z\nproperty short tag\nproperty list uchar int neighbours\nend_header\n";
  append_le<float>(bytes, 1.0f);
  append_le<float>(bytes, 2.5f);
  append_le<float>(bytes, -3.0f);
  append_le<std::int16_t>(bytes, -7);
  append_le<std::uint8_t>(bytes, 2);
  append_le<std::int32_t>(bytes, 1);
  append_le<std::int32_t>(bytes, 5);
  append_le<float>(bytes, 0.5f);
  append_le<float>(bytes, 0.25f);
  append_le<float>(bytes, 0.125f);
  append_le<std::int16_t>(bytes, 3);
  append_le<std::uint8_t>(bytes, 0);
  const TempDir dir;
  dir.write("points.PLY", bytes);
  const Scene scene =
      drape::parse_scene(scene_with_group(R"({"file": "points.PLY", "mass": 1, "radius": 0, "velocity": [0, 1, 0]})"),
                         "t", dir.path());
  const auto& g = scene.particles.at(0);
  EXPECT_EQ(g.positions, (std::vector<Vec3>{{1.0, 2.5, -3.0}, {0.5, 0.25, 0.125}}));
  EXPECT_EQ(g.velocities, (std::vector<Vec3>{{0, 1, 0}, {0, 1, 0}}));

  dir.write("short.ply", bytes.substr(0, bytes.size() - 5));
  const std::string message =
      error_of(scene_with_group(R"({"file": "short.ply", "mass": 1, "radius": 0})"), dir.path());
  EXPECT_EQ(message.rfind("particles[0].file: \"short.ply\": invalid PLY", 0), 0u) << message;

  // A header that claims far more vertices than the file holds is refused before allocating.
  dir.write("liar.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 100000000\nproperty double x\n"
                        "property double y\nproperty double z\nend_header\n" + std::string(48, '\0'));
  const std::string liar = error_of(scene_with_group(R"({"file": "liar.ply", "mass": 1, "radius": 0})"), dir.path());
  EXPECT_NE(liar.find("more than the file holds"), std::string::npos) << liar;
}

TEST(SceneParse, CsvWithIdsAndVelocities) {
  const TempDir dir;
  dir.write("points.csv", "id, x, y, z, vx, vy, vz\n7, 0, 0, 1, 1, 0, 0\n3, 1e-3, +2, -1.5, 0, 0, 2\n\n");
  dir.write("plain.csv", "\"x\",\"y\",\"z\"\r\n1,2,3\r\n4,5,6\r\n");
  const Scene scene = drape::parse_scene(
      scene_of({kTime, R"("particles": [{"file": "points.csv", "mass": 1, "radius": 0},
                                        {"file": "plain.csv", "mass": 2, "radius": 0}])"}),
      "t", dir.path());
  EXPECT_EQ(scene.particles[0].positions, (std::vector<Vec3>{{0, 0, 1}, {1e-3, 2, -1.5}}));
  EXPECT_EQ(scene.particles[0].velocities, (std::vector<Vec3>{{1, 0, 0}, {0, 0, 2}}));
  EXPECT_EQ(scene.particles[1].positions, (std::vector<Vec3>{{1, 2, 3}, {4, 5, 6}}));
  EXPECT_TRUE(scene.particles[1].velocities.empty());
}

TEST(SceneParse, BadCsvNamesTheKeyTheFileAndTheLine) {
  const TempDir dir;
  dir.write("bad.csv", "x,y,z\n1,2,3\n4,five,6\n");
  dir.write("nox.csv", "a,y,z\n1,2,3\n");
  const std::string bad = error_of(scene_with_group(R"({"file": "bad.csv", "mass": 1, "radius": 0})"), dir.path());
  EXPECT_EQ(bad.rfind("particles[0].file: \"bad.csv\": invalid CSV: line 3", 0), 0u) << bad;
  EXPECT_NE(bad.find("\"five\""), std::string::npos) << bad;
  const std::string nox = error_of(scene_with_group(R"({"file": "nox.csv", "mass": 1, "radius": 0})"), dir.path());
  EXPECT_EQ(nox.rfind("particles[0].file: ", 0), 0u) << nox;
  EXPECT_NE(nox.find("x, y and z"), std::string::npos) << nox;
}

TEST(SceneParse, LoadSceneFileResolvesFilesBesideTheScene) {
  const TempDir dir;
  dir.write("points.csv", "x,y,z\n0,1,0\n");
  dir.write("drop.json", scene_of({kTime, R"("particles": [{"file": "points.csv", "mass": 1, "radius": 0.1}])"}));
  const Scene scene = drape::load_scene_file(dir.path() / "drop.json");
  EXPECT_EQ(scene.name, "drop");
  EXPECT_EQ(scene.particles.at(0).positions, (std::vector<Vec3>{{0, 1, 0}}));

  try {
    drape::load_scene_file(dir.path() / "absent.json");
    FAIL() << "expected a SceneError";
  } catch (const SceneError& error) {
    EXPECT_NE(std::string(error.what()).find("No such file or directory"), std::string::npos) << error.what();
  }
}

TEST(SceneParse, SpringsReferToParticlesAcrossGroups) {
  const Scene scene = drape::parse_scene(scene_of(
      {kTime, R"("particles": [{"positions": [[0,0,0]], "mass": 1, "radius": 0},
                               {"lattice": {"min": [0,0,0], "max": [1,0,0], "spacing": 1}, "mass": 1, "radius": 0}])",
       R"("springs": [{"a": 0, "b": 2, "stiffness": 5}])"}));
  ASSERT_EQ(scene.springs.size(), 1u);
  EXPECT_EQ(scene.springs[0].b, 2);
  EXPECT_EQ(scene.springs[0].damping, 0.0);
  EXPECT_FALSE(scene.springs[0].rest_length);
}

TEST(SceneNames, ToStringMatchesTheJsonSpelling) {
  EXPECT_STREQ(drape::to_string(drape::BackendKind::OpenCL), "opencl");
  EXPECT_STREQ(drape::to_string(drape::Precision::Float32), "float32");
  EXPECT_STREQ(drape::to_string(drape::Integrator::CashKarp), "cash_karp");
  EXPECT_STREQ(drape::to_string(drape::Integrator::ImplicitEuler), "implicit_euler");
  EXPECT_STREQ(drape::to_string(drape::AdaptiveMethod::StepDoubling), "step_doubling");
}

}  // namespace
