// The "meshes" scene key: defaults, both rotation forms, the transform, errors with their
// JSON paths (and the same messages from drape::validate for a scene built in code),
// `drape validate`'s mesh lines, and the shipped scene scenes/mesh_bowl.json: it runs to
// the end on cpu and the device backends refuse it with exit 2.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "backend_matrix.hpp"
#include "drape/scene_io.hpp"
#include "drape/simulation.hpp"
#include "scene/mesh_geometry.hpp"
#include "cli_runner.hpp"

using namespace drape;
namespace fs = std::filesystem;

namespace {

// A regular tetrahedron (closed) and a lone triangle (open), in a fresh folder.
class MeshSceneTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("drape_mesh_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    std::ofstream(dir_ / "tetra.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    std::ofstream(dir_ / "one.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A scene with one particle and `meshes` as the value of "meshes".
  static std::string scene_with(const std::string& meshes) {
    return R"({"time": {"dt": 0.001, "steps": 5}, "particles": [{"positions": [[0, 2, 0]], "mass": 1, "radius": 0.01}],
               "meshes": )" + meshes + "}";
  }
  Scene parse(const std::string& meshes) const { return parse_scene(scene_with(meshes), "test", dir_); }
  std::string error_of(const std::string& meshes) const {
    try {
      parse(meshes);
    } catch (const SceneError& e) {
      EXPECT_EQ(e.code(), ExitCode::BadInput);
      return e.what();
    }
    return "(no error)";
  }
  void write(const std::string& name, const std::string& text) const { std::ofstream(dir_ / name) << text; }
  fs::path dir_;
};

TEST_F(MeshSceneTest, DefaultsAndTheFileAreRead) {
  const Scene s = parse(R"([{"file": "tetra.obj"}])");
  ASSERT_EQ(s.meshes.size(), 1u);
  const MeshCollider& m = s.meshes[0];
  EXPECT_EQ(m.path, "tetra.obj");
  EXPECT_EQ(m.vertices.size(), 4u);
  EXPECT_EQ(m.triangles.size(), 4u);
  EXPECT_EQ(m.scale, 1.0);
  EXPECT_EQ(m.translation, (Vec3{0, 0, 0}));
  EXPECT_EQ(m.rotation, (std::array<double, 4>{1, 0, 0, 0}));
  EXPECT_EQ(m.restitution, 0.0);
  EXPECT_EQ(m.friction, 0.3);
  EXPECT_EQ(m.thickness, 0.002);
  EXPECT_TRUE(is_closed(m));
  EXPECT_FALSE(is_closed(parse(R"([{"file": "one.obj"}])").meshes[0]));
}

// 90° about y takes x to -z; then scale 2 and the translation: file vertex (1, 0, 0)
// lands at (0, 0, -2) + (5, 6, 7).
TEST_F(MeshSceneTest, RotationFormsAgreeAndTheTransformIsScaleRotateTranslate) {
  const double h = std::sqrt(0.5);
  const Scene a = parse(R"([{"file": "tetra.obj", "scale": 2, "translation": [5, 6, 7],
                             "rotation": {"axis": [0, 3, 0], "angle_deg": 90}}])");
  const Scene b = parse(R"([{"file": "tetra.obj", "scale": 2, "translation": [5, 6, 7], "rotation": [2, 0, 2, 0]}])");
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR(a.meshes[0].rotation[k], (std::array<double, 4>{h, 0, h, 0})[k], 1e-15);
    EXPECT_NEAR(b.meshes[0].rotation[k], (std::array<double, 4>{h, 0, h, 0})[k], 1e-15);
  }
  const auto world = world_triangles(a.meshes[0]);
  const Vec3 x = world[0][2];  // face 1 3 2: its third corner is file vertex 2, (1, 0, 0)
  EXPECT_NEAR(x[0], 5.0, 1e-12);
  EXPECT_NEAR(x[1], 6.0, 1e-12);
  EXPECT_NEAR(x[2], 5.0, 1e-12);
  const Bounds box = bounds_of(world);
  EXPECT_NEAR(box.lo[0], 5.0, 1e-12);
  EXPECT_NEAR(box.hi[0], 7.0, 1e-12);  // file z = 1 -> world x = +2
  EXPECT_NEAR(box.lo[2], 5.0, 1e-12);
  EXPECT_NEAR(box.hi[2], 7.0, 1e-12);
}

TEST_F(MeshSceneTest, ErrorsNameTheKeyAndTheFix) {
  EXPECT_EQ(error_of(R"([{"file": "tetra.obj", "thicknes": 0.01}])"),
            "meshes[0].thicknes: unknown key (did you mean \"thickness\"?)");
  EXPECT_EQ(error_of(R"([{"file": "tetra.obj", "rotation": [1, 0, 0]}])"),
            "meshes[0].rotation: must be [w, x, y, z] (a quaternion) or {\"axis\": [x, y, z], \"angle_deg\": a}, got [1, 0, 0]");
  EXPECT_EQ(error_of(R"([{"file": "tetra.obj", "rotation": [0, 0, 0, 0]}])"),
            "meshes[0].rotation: must be a non-zero quaternion [w, x, y, z] (the identity is [1, 0, 0, 0]), got [0, 0, 0, "
            "0]");
  EXPECT_EQ(error_of(R"([{"file": "tetra.obj", "rotation": {"axis": [0, 0, 0], "angle_deg": 30}}])"),
            "meshes[0].rotation.axis: must be a non-zero vector, got [0, 0, 0]");
  EXPECT_EQ(error_of(R"([{"file": "tetra.obj", "rotation": {"axis": [0, 1, 0], "angle": 30}}])")
                .rfind("meshes[0].rotation.angle: unknown key", 0),
            0u);
  const std::string missing = error_of(R"([{"file": "tetra.obj"}, {"file": "nowhere.obj"}])");
  EXPECT_EQ(missing.rfind("meshes[1].file: cannot open mesh file \"", 0), 0u) << missing;
  EXPECT_NE(missing.find("nowhere.obj\": No such file or directory"), std::string::npos) << missing;
  EXPECT_EQ(error_of(R"([{"thickness": 0.01}])"), "meshes[0].file: required key is missing");
  EXPECT_EQ(error_of(R"([{"file": "tetra.obj", "thickness": 0}])").rfind("meshes[0].thickness: must be > 0", 0), 0u);
  EXPECT_EQ(error_of(R"([{"file": "tetra.obj", "motion": [{"time": 0, "translaton": [0, 0, 0]}]}])"),
            "meshes[0].motion[0].translaton: unknown key (did you mean \"translation\"?)");
  write("empty.obj", "v 0 0 0\n");
  EXPECT_EQ(error_of(R"([{"file": "empty.obj"}])"),
            "meshes[0].file: \"empty.obj\" has no faces (a mesh collider needs triangles)");
}

// The same mistake in a scene built in code gets the reader's message.
TEST_F(MeshSceneTest, ValidateGivesTheReadersMessages) {
  const auto validate_message = [](const Scene& s) {
    try {
      validate(s);
    } catch (const SceneError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  Scene good = parse(R"([{"file": "tetra.obj"}])");
  EXPECT_EQ(validate_message(good), "(no error)");
  Scene bad = good;
  bad.meshes[0].restitution = 1.5;
  EXPECT_EQ(validate_message(bad), error_of(R"([{"file": "tetra.obj", "restitution": 1.5}])"));
  bad = good;
  bad.meshes[0].thickness = -1;
  EXPECT_EQ(validate_message(bad), error_of(R"([{"file": "tetra.obj", "thickness": -1}])"));
  bad = good;
  bad.meshes[0].rotation = {2, 0, 0, 0};
  EXPECT_EQ(validate_message(bad),
            "meshes[0].rotation: must be a unit quaternion, got [2, 0, 0, 0] of length 2: divide it by its length (a "
            "scene file's rotations are scaled so on reading)");
  bad = good;
  bad.meshes[0].triangles[2][1] = 4;
  EXPECT_EQ(validate_message(bad), "meshes[0].file: \"tetra.obj\": a face refers to vertex 5, but the file has 4");
}

using drape::testing::run_cli;

TEST_F(MeshSceneTest, DrapeValidateReportsEachMesh) {
  write("scene.json", scene_with(R"([{"file": "tetra.obj", "translation": [1, 0, 0]}, {"file": "one.obj"}])"));
  const auto r = run_cli(dir_, "validate '" + (dir_ / "scene.json").string() + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("2 mesh(es)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  meshes[0] \"tetra.obj\": 4 triangle(s), bounding box [1, 0, 0] to [2, 1, 1] m (world), closed\n"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("  meshes[1] \"one.obj\": 1 triangle(s), bounding box [0, 0, 0] to [1, 1, 0] m (world), open (some "
                       "edge is not shared by exactly two triangles)\n"),
            std::string::npos)
      << r.out;
}

const fs::path kBowlScene = fs::path(DRAPE_SOURCE_DIR) / "scenes" / "mesh_bowl.json";

TEST(MeshBowlScene, RunsToTheEndOnCpuWithEveryParticleAboveTheBowl) {
  Scene s = load_scene_file(kBowlScene);
  ASSERT_EQ(s.meshes.size(), 1u);
  RunOptions o;
  o.backend = BackendKind::Cpu;
  o.stop_when_unstable = true;
  Simulation sim(s, o);
  const auto p = drape::testing::run_to_end(sim);
  EXPECT_TRUE(sim.done());
  // The bowl's rim is at y = 0.3 and its floor at 0: particles rest inside it or above.
  for (const Vec3& x : p.positions) EXPECT_GT(x[1], -0.05);
}

// The device backends run it too (they have the mesh tree walk): exit 0 from the CLI.
TEST(MeshBowlScene, DeviceBackendsRunItWithExit0) {
  const fs::path dir = fs::temp_directory_path() / ("drape_bowl_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  int tried = 0;
  for (BackendKind kind : {BackendKind::OpenCL, BackendKind::Cuda}) {
    if (!drape::testing::unavailable_reason(kind).empty()) continue;
    ++tried;
    const auto r = run_cli(dir, "run '" + kBowlScene.string() + "' --backend " + to_string(kind) + " --steps 50 --quiet --out '" +
                                   (dir / "out").string() + "' --overwrite");
    EXPECT_EQ(r.code, 0) << r.err;
  }
  fs::remove_all(dir);
  if (tried == 0) GTEST_SKIP() << "no device backend available here";
}

}  // namespace
