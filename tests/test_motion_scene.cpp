// The "motion" key on spheres, boxes and meshes and "rotation" on boxes: what is read,
// errors with their JSON paths (the same from drape::validate for a scene built in code),
// and `drape validate`'s motion lines.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "drape/scene_io.hpp"
#include "cli_runner.hpp"

using namespace drape;
namespace fs = std::filesystem;

namespace {

class MotionSceneTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("drape_motion_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    std::ofstream(dir_ / "one.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A scene with one particle and `colliders` ("spheres": [...], ...) added.
  static std::string scene_with(const std::string& colliders) {
    return R"({"time": {"dt": 0.001, "steps": 5}, "particles": [{"positions": [[0, 2, 0]], "mass": 1, "radius": 0.01}], )" +
           colliders + "}";
  }
  Scene parse(const std::string& colliders) const { return parse_scene(scene_with(colliders), "test", dir_); }
  std::string error_of(const std::string& colliders) const {
    try {
      parse(colliders);
    } catch (const SceneError& e) {
      EXPECT_EQ(e.code(), ExitCode::BadInput);
      return e.what();
    }
    return "(no error)";
  }
  fs::path dir_;
};

TEST_F(MotionSceneTest, KeysAreReadOnSpheresBoxesAndMeshes) {
  const Scene s = parse(R"("spheres": [{"center": [0, 0, 0], "radius": 0.5,
                             "motion": [{"time": 0}, {"time": 2, "translation": [1, 2, 3],
                                                      "rotation": {"axis": [0, 0, 2], "angle_deg": 90}}]}],
                           "boxes": [{"half_extents": [1, 1, 1], "rotation": [2, 0, 0, 0],
                                      "motion": [{"time": 1, "rotation": [0, 0, 3, 0]}]}],
                           "meshes": [{"file": "one.obj", "motion": [{"time": -1, "translation": [0, 1, 0]}]}])");
  ASSERT_EQ(s.spheres[0].motion.size(), 2u);
  EXPECT_EQ(s.spheres[0].motion[0].time, 0.0);
  EXPECT_EQ(s.spheres[0].motion[0].translation, (Vec3{0, 0, 0}));
  EXPECT_EQ(s.spheres[0].motion[0].rotation, (std::array<double, 4>{1, 0, 0, 0}));
  EXPECT_EQ(s.spheres[0].motion[1].translation, (Vec3{1, 2, 3}));
  const double h = std::sqrt(0.5);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(s.spheres[0].motion[1].rotation[k], (std::array<double, 4>{h, 0, 0, h})[k], 1e-15);
  EXPECT_EQ(s.boxes[0].rotation, (std::array<double, 4>{1, 0, 0, 0}));  // scaled to unit length
  EXPECT_EQ(s.boxes[0].motion[0].rotation, (std::array<double, 4>{0, 0, 1, 0}));
  EXPECT_EQ(s.meshes[0].motion[0].time, -1.0);
  EXPECT_EQ(s.meshes[0].motion[0].translation, (Vec3{0, 1, 0}));
}

TEST_F(MotionSceneTest, ErrorsNameTheKeyAndTheFix) {
  EXPECT_EQ(error_of(R"("spheres": [{"motion": []}])"),
            "spheres[0].motion: must hold at least one keyframe {\"time\", \"translation\", \"rotation\"} (remove "
            "\"motion\" for a static collider)");
  EXPECT_EQ(error_of(R"("boxes": [{"half_extents": [1, 1, 1], "motion": [{"time": 1}, {"time": 1}]}])"),
            "boxes[0].motion[1].time: must be greater than the previous key's time 1 (keys in strictly increasing time), "
            "got 1");
  EXPECT_EQ(error_of(R"("boxes": [{"half_extents": [1, 1, 1], "motion": [{"time": 2}, {"time": 1}]}])"),
            "boxes[0].motion[1].time: must be greater than the previous key's time 2 (keys in strictly increasing time), "
            "got 1");
  EXPECT_EQ(error_of(R"("meshes": [{"file": "one.obj", "motion": [{"translation": [0, 0, 0]}]}])"),
            "meshes[0].motion[0].time: required key is missing");
  EXPECT_EQ(error_of(R"("spheres": [{"motion": [{"time": 0, "rotation": [0, 0, 0, 0]}]}])"),
            "spheres[0].motion[0].rotation: must be a non-zero quaternion [w, x, y, z] (the identity is [1, 0, 0, 0]), "
            "got [0, 0, 0, 0]");
  EXPECT_EQ(error_of(R"("spheres": [{"motion": [{"time": 0, "rotation": {"axis": [0, 0, 0], "angle_deg": 5}}]}])"),
            "spheres[0].motion[0].rotation.axis: must be a non-zero vector, got [0, 0, 0]");
  EXPECT_EQ(error_of(R"("spheres": [{"motion": [{"time": 0, "translation": [0, 1]}]}])").rfind(
                "spheres[0].motion[0].translation: ", 0),
            0u);
  EXPECT_EQ(error_of(R"("spheres": [{"motion": [{"time": 0, "rotaton": [1, 0, 0, 0]}]}])"),
            "spheres[0].motion[0].rotaton: unknown key (did you mean \"rotation\"?)");
  EXPECT_EQ(error_of(R"("spheres": [{"motion": {"time": 0}}])").rfind("spheres[0].motion: ", 0), 0u);
  EXPECT_EQ(error_of(R"("boxes": [{"half_extents": [1, 1, 1], "rotation": [1, 0, 0]}])"),
            "boxes[0].rotation: must be [w, x, y, z] (a quaternion) or {\"axis\": [x, y, z], \"angle_deg\": a}, got [1, "
            "0, 0]");
  EXPECT_EQ(error_of(R"("spheres": [{"rotation": [1, 0, 0, 0]}])").rfind("spheres[0].rotation: unknown key", 0), 0u);
}

TEST_F(MotionSceneTest, ValidateGivesTheReadersMessages) {
  const auto validate_message = [](const Scene& s) {
    try {
      validate(s);
    } catch (const SceneError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  Scene good = parse(R"("boxes": [{"half_extents": [1, 1, 1], "motion": [{"time": 0}, {"time": 1}]}])");
  EXPECT_EQ(validate_message(good), "(no error)");
  Scene bad = good;
  bad.boxes[0].motion[1].time = 0;
  EXPECT_EQ(validate_message(bad),
            error_of(R"("boxes": [{"half_extents": [1, 1, 1], "motion": [{"time": 0}, {"time": 0}]}])"));
  bad = good;
  bad.boxes[0].rotation = {2, 0, 0, 0};
  EXPECT_EQ(validate_message(bad).rfind("boxes[0].rotation: must be a unit quaternion", 0), 0u);
  bad = good;
  bad.boxes[0].motion[0].translation[1] = NAN;
  EXPECT_EQ(validate_message(bad).rfind("boxes[0].motion[0].translation: must be", 0), 0u);
}

using drape::testing::run_cli;

TEST_F(MotionSceneTest, DrapeValidateReportsEachMotion) {
  std::ofstream(dir_ / "scene.json") << scene_with(
      R"("spheres": [{"radius": 0.5}, {"motion": [{"time": 0.5}, {"time": 1}, {"time": 2.5}]}],
         "boxes": [{"half_extents": [1, 1, 1], "motion": [{"time": 3}]}])");
  const auto r = run_cli(dir_, "validate '" + (dir_ / "scene.json").string() + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out.find("spheres[0]:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  spheres[1]: motion of 3 keys over t = 0.5 to 2.5 s (2 s)\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  boxes[0]: motion of 1 key at t = 3 s (a fixed pose)\n"), std::string::npos) << r.out;
}

TEST_F(MotionSceneTest, ABadMotionIsExit2FromTheCli) {
  std::ofstream(dir_ / "scene.json") << scene_with(R"("spheres": [{"motion": [{"time": 1}, {"time": 0}]}])");
  const auto r = run_cli(dir_, "validate '" + (dir_ / "scene.json").string() + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("spheres[0].motion[1].time: must be greater than the previous key's time 1"), std::string::npos)
      << r.err;
}

}  // namespace
