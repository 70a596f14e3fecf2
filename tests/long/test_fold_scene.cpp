// The example scene scenes/fold.json (a 20 × 31 sheet folded at column 16, the upper
// part rising 45° over the lower one: scenes/fold.obj, scripts/make-fold-mesh.py) folds
// onto itself on every backend: the checks of tests/fold_check.hpp on the full scene.
// Long (tens of seconds per backend); the fast suite runs a 10 × 21 version of it.
#include <gtest/gtest.h>

#include <filesystem>

#include "backend_matrix.hpp"
#include "drape/scene_io.hpp"
#include "fold_check.hpp"

namespace drape {
namespace {

constexpr std::int64_t kCols = 31, kHinge = 16;  // scripts/make-fold-mesh.py

Scene fold_json(bool self_collision) {
  Scene s = load_scene_file(std::filesystem::path(DRAPE_SOURCE_DIR) / "scenes" / "fold.json");
  s.cloths.at(0).self_collision = self_collision;
  return s;
}

class FoldScene : public testing::BackendTest {};

TEST_P(FoldScene, FoldsOntoItselfAndKeepsHalfAThicknessApart) {
  const Scene on = fold_json(true);
  ASSERT_TRUE(on.cloths[0].self_collision) << "scenes/fold.json has self-collision on";
  ASSERT_EQ(on.cloths[0].vertex_count() % kCols, 0);
  testing::check_fold(on, fold_json(false), options(), kCols, kHinge);
}

INSTANTIATE_TEST_SUITE_P(AllBackends, FoldScene, ::testing::ValuesIn(testing::all_backend_cases()),
                         testing::case_name);

}  // namespace
}  // namespace drape
