// "fluids": bodies of SPH fluid, and "fluid": how they are solved (docs/fluids.md).
//   "fluids": [{ "block": {"min": [...], "max": [...]} | "positions": [[x, y, z], ...],
//                "spacing": 0.02, "rest_density": 1000, "viscosity": 0.01, "velocity": [0, 0, 0] }]
//   "fluid": { "model": "dfsph" | "pbf" | "wcsph", "kernel": "cubic" | "wendland", "max_density_error": 0.001,
//              "max_iterations": 100, "speed_of_sound": 0, "wall_pressure": "mirror" | "hydrostatic" }
#include <cmath>

#include <fmt/format.h>

#include "scene/lattice.hpp"
#include "scene/scene_names.hpp"
#include "scene/scene_rules.hpp"
#include "scene/scene_sections.hpp"

namespace drape::scene_sections {

using scene_json::Node;
using scene_json::ObjectReader;

namespace {

// The block filled with one particle per spacing³ cell, at the cell centres, so that the
// particles' volume count · spacing³ is the block's volume (to a spacing on each side).
std::vector<Vec3> block_points(const Node& node, double spacing, std::int64_t room) {
  const ObjectReader block(node, {"min", "max"});
  const Node min = block.require("min");
  const Node max = block.require("max");
  scene_sources::LatticeSpec spec;
  spec.spacing = spacing;
  for (int axis = 0; axis < 3; ++axis) {
    const double lo = min.vec3()[axis], hi = max.vec3()[axis];
    if (!(hi - lo >= spacing * (1.0 - 1e-9)))
      max.fail(fmt::format("must exceed min by at least the spacing ({}) on every axis (min is {}), {}", spacing,
                           scene_json::describe(min.json()), max.got()));
    spec.min[axis] = lo + 0.5 * spacing;
    spec.max[axis] = hi - 0.5 * spacing;
  }
  const double count = scene_sources::lattice_point_count(spec);
  if (!(count <= static_cast<double>(room)))
    node.fail(fmt::format("would make {:.0f} particles, over the {} the scene has room for", count, room));
  return scene_sources::generate_lattice(spec);
}

FluidBody parse_body(const Node& node, std::int64_t room) {
  const ObjectReader body(node, {"block", "positions", "spacing", "rest_density", "viscosity", "velocity",
                                 "surface_tension"});
  const std::string source = body.require_one_of({"block", "positions"});
  FluidBody result;
  result.spacing = body.require("spacing").positive();
  result.rest_density = body.number_or("rest_density", result.rest_density);
  result.viscosity = body.number_or("viscosity", result.viscosity);
  result.velocity = body.vec3_or("velocity", result.velocity);
  result.surface_tension = body.number_or("surface_tension", result.surface_tension);
  scene_rules::check_fluid_body_properties(result, node.path());
  const Node points = body.require(source);
  if (source == "block") {
    result.positions = block_points(points, result.spacing, room);
  } else {
    const auto& items = points.array("an array of [x, y, z] points");
    if (static_cast<std::int64_t>(items.size()) > room)
      points.fail(fmt::format("{} points, over the {} the scene has room for", items.size(), room));
    for (std::size_t i = 0; i < items.size(); ++i) result.positions.push_back(points.element(i).vec3());
  }
  scene_rules::check_fluid_body_points(result, node.path());
  return result;
}

}  // namespace

void parse_fluids(const Node& value, const SceneContext& context, Scene& scene) {
  const auto& items = value.array("an array of fluid bodies");
  std::int64_t used = scene.declared_particle_count();
  for (const Cloth& cloth : scene.cloths) used += cloth.vertex_count();
  for (std::size_t i = 0; i < items.size(); ++i) {
    scene.fluids.push_back(parse_body(value.element(i), context.max_particles - used));
    used += static_cast<std::int64_t>(scene.fluids.back().positions.size());
  }
}

void parse_fluid(const Node& value, const SceneContext&, Scene& scene) {
  const ObjectReader fluid(value, {"model", "kernel", "max_density_error", "max_iterations", "speed_of_sound",
                                   "wall_pressure"});
  FluidSettings& settings = scene.fluid;
  if (const auto model = fluid.find("model")) settings.model = model->enumerated(scene_names::kFluidModels);
  if (const auto kernel = fluid.find("kernel")) settings.kernel = kernel->enumerated(scene_names::kSphKernels);
  settings.max_density_error = fluid.number_or("max_density_error", settings.max_density_error);
  if (const auto iterations = fluid.find("max_iterations")) settings.max_iterations = iterations->integer();
  settings.speed_of_sound = fluid.number_or("speed_of_sound", settings.speed_of_sound);
  if (const auto walls = fluid.find("wall_pressure")) settings.wall_pressure = walls->enumerated(scene_names::kWallPressures);
  scene_rules::check_fluid_settings(settings, value.path());
}

}  // namespace drape::scene_sections
