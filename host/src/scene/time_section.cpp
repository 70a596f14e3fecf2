// "time": step size, run length, frame spacing, integrator and adaptive stepping.
#include "scene/scene_names.hpp"
#include "scene/scene_rules.hpp"
#include "scene/scene_sections.hpp"

namespace drape::scene_sections {

using scene_json::Node;
using scene_json::ObjectReader;

namespace {

AdaptiveSettings read_adaptive(const Node& node) {
  const ObjectReader adaptive(node, {"method", "tolerance", "min_dt", "max_dt"});
  AdaptiveSettings settings;
  settings.enabled = true;
  if (const auto method = adaptive.find("method")) {
    settings.method = method->enumerated(scene_names::kAdaptiveMethods);
  }
  settings.tolerance = adaptive.number_or("tolerance", settings.tolerance);
  settings.min_dt = adaptive.number_or("min_dt", settings.min_dt);
  settings.max_dt = adaptive.number_or("max_dt", settings.max_dt);
  return settings;
}

}  // namespace

// Reads the keys with their types; the values' rules are scene_rules::check_time's.
void parse_time(const Node& value, const SceneContext&, Scene& scene) {
  const ObjectReader time(value, {"dt", "steps", "duration", "output_every", "frame_dt", "integrator", "adaptive",
                                  "cg_tolerance", "cg_max_iterations", "cg_warm_start", "xpbd_iterations",
                                  "xpbd_substeps", "vbd_iterations"});
  TimeSettings& settings = scene.time;
  settings.dt = time.require("dt").number();
  if (const auto integrator = time.find("integrator")) {
    settings.integrator = integrator->enumerated(scene_names::kIntegrators);
  }
  if (const auto adaptive = time.find("adaptive")) settings.adaptive = read_adaptive(*adaptive);
  if (const auto steps = time.find("steps")) settings.steps = steps->integer();
  if (const auto duration = time.find("duration")) settings.duration = duration->number();
  time.forbid_together("output_every", "frame_dt");
  if (const auto every = time.find("output_every")) settings.output_every = every->integer();
  if (const auto frame_dt = time.find("frame_dt")) settings.frame_dt = frame_dt->number();
  settings.cg_tolerance = time.number_or("cg_tolerance", settings.cg_tolerance);
  if (const auto iterations = time.find("cg_max_iterations")) settings.cg_max_iterations = iterations->integer();
  settings.cg_warm_start = time.boolean_or("cg_warm_start", settings.cg_warm_start);
  if (const auto iterations = time.find("xpbd_iterations")) settings.xpbd_iterations = iterations->integer();
  if (const auto substeps = time.find("xpbd_substeps")) settings.xpbd_substeps = substeps->integer();
  if (const auto iterations = time.find("vbd_iterations")) settings.vbd_iterations = iterations->integer();
  scene_rules::check_time(settings, value.path(), true);
}

}  // namespace drape::scene_sections
