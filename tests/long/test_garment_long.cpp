// The shipped garment scene, scenes/garment_drape.json, run to its end on every backend
// and precision with the checks of tests/garment_check.hpp (no cloth vertex inside the
// body, the poncho on the shoulders and turned with the body). Long: ~20 s a run on PoCL
// here; the fast suite runs the whole scene on cpu float64 and the device backends over
// a short horizon (tests/test_garment_scene.cpp).
#include <gtest/gtest.h>

#include "backend_matrix.hpp"
#include "garment_check.hpp"

namespace drape {
namespace {

class GarmentSceneLong : public testing::BackendTest {};

TEST_P(GarmentSceneLong, RunsToTheEndWithNoVertexInsideAndThePonchoTurnedWithTheBody) {
  RunOptions o = options();
  o.stop_when_unstable = true;
  testing::check_garment_run(load_scene_file(testing::garment_scene_path()), o);
}

INSTANTIATE_TEST_SUITE_P(AllBackends, GarmentSceneLong, ::testing::ValuesIn(testing::all_backend_cases()),
                         testing::case_name);

}  // namespace
}  // namespace drape
