// The value rules of "fluids" and "fluid" (scene_rules.hpp), for the JSON reader and
// drape::validate alike. What is refused as "not supported yet" is part of the scene
// contract (issue 18) that this version does not implement.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "drape/error.hpp"
#include "scene/scene_names.hpp"
#include "scene/scene_rules.hpp"

namespace drape::scene_rules {

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what) { throw SceneError(path + ": " + what); }
std::string at(const std::string& parent, const char* key) { return parent + "." + key; }

void positive_finite(double x, const std::string& path) {
  if (!(std::isfinite(x) && x > 0.0)) fail(path, fmt::format("must be a finite number > 0, got {}", x));
}

}  // namespace

void check_fluid_body_properties(const FluidBody& body, const std::string& path) {
  positive_finite(body.spacing, at(path, "spacing"));
  positive_finite(body.rest_density, at(path, "rest_density"));
  if (!(body.viscosity >= 0.0 && body.viscosity <= 1.0))
    fail(at(path, "viscosity"), fmt::format("must be in [0, 1] (the XSPH blend of neighbour velocities), got {}",
                                            body.viscosity));
  for (double v : body.velocity)
    if (!std::isfinite(v)) fail(at(path, "velocity"), "must be an array of 3 finite numbers");
  if (body.surface_tension != 0.0)
    fail(at(path, "surface_tension"), fmt::format("is not supported yet (got {}); remove it or give 0",
                                                  body.surface_tension));
}

void check_fluid_body_points(const FluidBody& body, const std::string& path) {
  if (body.positions.empty())
    fail(path, "holds no particles: the block must be at least one spacing wide on every axis");
  for (std::size_t i = 0; i < body.positions.size(); ++i)
    for (double x : body.positions[i])
      if (!std::isfinite(x)) fail(fmt::format("{}.positions[{}]", path, i), "must be an array of 3 finite numbers");
}

void check_fluid_settings(const FluidSettings& fluid, const std::string& path) {
  bool known_model = false;
  for (const auto& entry : scene_names::kFluidModels) known_model = known_model || entry.second == fluid.model;
  if (!known_model) fail(at(path, "model"), fmt::format("must be a value of its enum, got {}", static_cast<int>(fluid.model)));
  bool known_kernel = false;
  for (const auto& entry : scene_names::kSphKernels) known_kernel = known_kernel || entry.second == fluid.kernel;
  if (!known_kernel)
    fail(at(path, "kernel"), fmt::format("must be a value of its enum, got {}", static_cast<int>(fluid.kernel)));
  bool known_walls = false;
  for (const auto& entry : scene_names::kWallPressures) known_walls = known_walls || entry.second == fluid.wall_pressure;
  if (!known_walls)
    fail(at(path, "wall_pressure"),
         fmt::format("must be a value of its enum, got {}", static_cast<int>(fluid.wall_pressure)));
  if (!(std::isfinite(fluid.speed_of_sound) && fluid.speed_of_sound >= 0.0))
    fail(at(path, "speed_of_sound"),
         fmt::format("must be a finite number >= 0 (m/s; 0 derives it from the fluid's height), got {}",
                     fluid.speed_of_sound));
  if (!(fluid.max_density_error > 0.0 && fluid.max_density_error < 1.0))
    fail(at(path, "max_density_error"), fmt::format("must be > 0 and < 1 (relative), got {}", fluid.max_density_error));
  if (fluid.max_iterations < 1)
    fail(at(path, "max_iterations"), fmt::format("must be an integer >= 1, got {}", fluid.max_iterations));
}

double resolved_speed_of_sound(const Scene& scene) {
  if (scene.fluid.speed_of_sound > 0.0 || scene.fluids.empty()) return scene.fluid.speed_of_sound;
  // 10 × the fastest speed the fluid can reach by falling its own height (or its initial
  // speed): Tait's law then holds the density within about 1% of rest.
  const double g = std::sqrt(scene.gravity[0] * scene.gravity[0] + scene.gravity[1] * scene.gravity[1] +
                             scene.gravity[2] * scene.gravity[2]);
  double lo = INFINITY, hi = -INFINITY, fastest = 0.0;
  for (const FluidBody& body : scene.fluids) {
    fastest = std::max(fastest, std::sqrt(body.velocity[0] * body.velocity[0] + body.velocity[1] * body.velocity[1] +
                                          body.velocity[2] * body.velocity[2]));
    if (!(g > 0.0)) continue;
    for (const Vec3& x : body.positions) {
      const double along = -(x[0] * scene.gravity[0] + x[1] * scene.gravity[1] + x[2] * scene.gravity[2]) / g;
      lo = std::min(lo, along);
      hi = std::max(hi, along);
    }
  }
  const double height = hi >= lo ? hi - lo + scene.fluids.front().spacing : 0.0;
  return 10.0 * std::max(std::sqrt(2.0 * g * height), fastest);
}

void check_wcsph_step(const Scene& scene) {
  const double c = resolved_speed_of_sound(scene);
  if (!(c > 0.0))
    fail("fluid.speed_of_sound", "must be given (> 0) for \"wcsph\" when the fluid neither falls (gravity 0) nor moves");
  if (scene.time.adaptive.enabled) return;  // refused below with its own message
  const double limit = kWcsphCourant * scene.fluids.front().spacing / c;
  if (scene.time.dt > limit)
    fail("time.dt", fmt::format("{} s is above the WCSPH sound-speed (CFL) limit {:.6g} s = {} · spacing / speed_of_sound "
                                "({} m / {:.6g} m/s); give time.dt <= {:.6g}, or a larger spacing or a lower "
                                "fluid.speed_of_sound",
                                scene.time.dt, limit, kWcsphCourant, scene.fluids.front().spacing, c, limit));
}

void check_fluid_scene(const Scene& scene) {
  if (scene.fluids.empty()) return;
  const FluidBody& first = scene.fluids.front();
  for (std::size_t i = 1; i < scene.fluids.size(); ++i) {
    const FluidBody& body = scene.fluids[i];
    const std::string path = fmt::format("fluids[{}]", i);
    if (body.spacing != first.spacing)
      fail(at(path, "spacing"), fmt::format("must equal fluids[0].spacing ({}): one fluid phase per scene for now, got {}",
                                            first.spacing, body.spacing));
    if (body.rest_density != first.rest_density)
      fail(at(path, "rest_density"),
           fmt::format("must equal fluids[0].rest_density ({}): one fluid phase per scene for now, got {}",
                       first.rest_density, body.rest_density));
  }
  if (scene.fluid.model == FluidModel::Wcsph) check_wcsph_step(scene);
  // The projection moves particles after the step: sphere contacts would reorder their
  // slots under it, and an adaptive step's error estimate would not see it.
  if (scene.contacts.enabled)
    fail("contacts", "cannot be combined with \"fluids\" yet (fluid particles take no part in sphere contacts); "
                     "remove \"contacts\" or the fluids");
  if (scene.time.adaptive.enabled)
    fail("time.adaptive", "cannot be used with \"fluids\" yet (the density projection needs fixed steps); "
                          "remove time.adaptive and give time.dt");
}

}  // namespace drape::scene_rules
