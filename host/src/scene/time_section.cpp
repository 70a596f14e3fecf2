// "time": step size, run length, frame spacing, integrator and adaptive stepping.
#include <cmath>

#include <fmt/format.h>

#include "scene/scene_names.hpp"
#include "scene/scene_sections.hpp"

namespace drape::scene_sections {

using scene_json::Node;
using scene_json::ObjectReader;
using scene_json::child_path;
using scene_json::fail;

namespace {

bool has_embedded_error_estimate(Integrator integrator) {
  return integrator == Integrator::Dopri5 || integrator == Integrator::CashKarp;
}

AdaptiveSettings parse_adaptive(const Node& node, Integrator integrator) {
  const ObjectReader adaptive(node, {"method", "tolerance", "min_dt", "max_dt"});
  AdaptiveSettings settings;
  settings.enabled = true;
  if (const auto method = adaptive.find("method")) {
    settings.method = method->enumerated(scene_names::kAdaptiveMethods);
  }
  if (settings.method == AdaptiveMethod::Embedded && !has_embedded_error_estimate(integrator)) {
    fail(child_path(adaptive.path(), "method"),
         fmt::format("\"embedded\" needs an integrator with an embedded error estimate (dopri5 or cash_karp), "
                     "got integrator \"{}\"; use \"step_doubling\" or an embedded integrator",
                     to_string(integrator)));
  }
  settings.tolerance = adaptive.positive_or("tolerance", settings.tolerance);
  settings.min_dt = adaptive.positive_or("min_dt", settings.min_dt);
  settings.max_dt = adaptive.positive_or("max_dt", settings.max_dt);
  if (settings.min_dt > settings.max_dt) {
    fail(child_path(adaptive.path(), "min_dt"),
         fmt::format("must be <= max_dt ({}), got {}", settings.max_dt, settings.min_dt));
  }
  return settings;
}

void parse_run_length(const ObjectReader& time, TimeSettings& settings) {
  if (settings.adaptive.enabled) {
    // The number of adaptive steps is not known in advance: only a duration makes sense.
    if (time.has("steps")) {
      fail(child_path(time.path(), "steps"),
           "cannot be used with adaptive stepping (time.adaptive is given); give time.duration instead");
    }
    settings.duration = time.require("duration").positive();
    return;
  }
  if (time.require_one_of({"steps", "duration"}) == "steps") {
    const Node steps = time.require("steps");
    settings.steps = steps.integer_at_least(1);
    if (*settings.steps > kMaxSteps) steps.fail(fmt::format("over the limit of {} steps, {}", kMaxSteps, steps.got()));
  } else {
    const Node duration = time.require("duration");
    settings.duration = duration.positive();
    const double steps = std::ceil(*settings.duration / settings.dt);
    if (!(steps <= static_cast<double>(kMaxSteps))) {
      duration.fail(fmt::format("would take {:.3g} steps of dt {}, over the limit of {} steps, {}", steps,
                                settings.dt, kMaxSteps, duration.got()));
    }
  }
}

void parse_frame_spacing(const ObjectReader& time, TimeSettings& settings) {
  time.forbid_together("output_every", "frame_dt");
  if (const auto every = time.find("output_every")) settings.output_every = every->integer_at_least(1);
  if (const auto frame_dt = time.find("frame_dt")) settings.frame_dt = frame_dt->positive();
}

void parse_implicit_solver(const ObjectReader& time, TimeSettings& settings) {
  if (const auto tolerance = time.find("cg_tolerance")) {
    settings.cg_tolerance = tolerance->number();
    if (!(settings.cg_tolerance > 0.0 && settings.cg_tolerance < 1.0)) {
      tolerance->fail("must be > 0 and < 1, " + tolerance->got());
    }
  }
  if (const auto iterations = time.find("cg_max_iterations")) {
    settings.cg_max_iterations = iterations->integer_at_least(1);
  }
}

}  // namespace

void parse_time(const Node& value, const SceneContext&, Scene& scene) {
  const ObjectReader time(value, {"dt", "steps", "duration", "output_every", "frame_dt", "integrator", "adaptive",
                                  "cg_tolerance", "cg_max_iterations"});
  TimeSettings& settings = scene.time;
  settings.dt = time.require("dt").positive();
  if (const auto integrator = time.find("integrator")) {
    settings.integrator = integrator->enumerated(scene_names::kIntegrators);
  }
  if (const auto adaptive = time.find("adaptive")) settings.adaptive = parse_adaptive(*adaptive, settings.integrator);
  parse_run_length(time, settings);
  parse_frame_spacing(time, settings);
  parse_implicit_solver(time, settings);
}

}  // namespace drape::scene_sections
