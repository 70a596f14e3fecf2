// "particles": groups of particles given as explicit points, a lattice or a file.
#include <cmath>

#include <fmt/format.h>

#include "scene/lattice.hpp"
#include "scene/point_file.hpp"
#include "scene/scene_rules.hpp"
#include "scene/scene_sections.hpp"

namespace drape::scene_sections {

using scene_json::Node;
using scene_json::ObjectReader;
using scene_json::child_path;
using scene_json::fail;

namespace {

std::string format_count(double count) {
  // Exact digits while they mean something; a spacing of 1e-100 asks for ~1e300 points.
  if (!std::isfinite(count)) return "more than 1e308";
  return count < 1e15 ? fmt::format("{:.0f}", count) : fmt::format("{:.3g}", count);
}

// How many particles a group may still add: the scene's limit (SceneLimits) less the
// particles of the groups declared before it.
struct Room {
  std::int64_t limit;
  std::int64_t declared_before;

  std::int64_t left() const { return limit - declared_before; }

  // "over the limit of 200000000", mentioning earlier groups when they use up part of it.
  std::string clause() const {
    if (declared_before == 0) return fmt::format("over the limit of {}", limit);
    return fmt::format("over the limit of {} together with the {} particles declared before", limit,
                       declared_before);
  }
};

std::vector<Vec3> read_point_list(const Node& node, const Room& room) {
  const auto& items = node.array("an array of [x, y, z] points");
  if (static_cast<std::int64_t>(items.size()) > room.left()) {
    node.fail(fmt::format("{} points, {}", items.size(), room.clause()));
  }
  std::vector<Vec3> points;
  points.reserve(items.size());
  for (std::size_t i = 0; i < items.size(); ++i) points.push_back(node.element(i).vec3());
  return points;
}

std::vector<Vec3> read_lattice(const Node& node, const Room& room) {
  const ObjectReader lattice(node, {"min", "max", "spacing", "jitter", "seed"});
  scene_sources::LatticeSpec spec;
  const Node min = lattice.require("min");
  const Node max = lattice.require("max");
  spec.min = min.vec3();
  spec.max = max.vec3();
  for (int axis = 0; axis < 3; ++axis) {
    if (spec.max[axis] < spec.min[axis]) {
      max.fail(fmt::format("must be >= min componentwise (min is {}), {}", scene_json::describe(min.json()), max.got()));
    }
  }
  spec.spacing = lattice.require("spacing").positive();
  spec.jitter = lattice.non_negative_or("jitter", 0.0);
  spec.seed = lattice.unsigned_or("seed", 0);

  // Counted before anything is allocated: a typo in spacing must not exhaust memory.
  const double count = scene_sources::lattice_point_count(spec);
  if (!(count <= static_cast<double>(room.left()))) {
    node.fail(fmt::format("would make {} particles, {}", format_count(count), room.clause()));
  }
  return scene_sources::generate_lattice(spec);
}

scene_sources::PointCloud read_file(const Node& node, const SceneContext& context, const Room& room) {
  const std::string written = node.string();
  if (written.empty()) node.fail("must name a file, got \"\"");
  std::filesystem::path file(written);
  if (file.is_relative()) file = context.base_dir / file;
  try {
    return scene_sources::read_point_file(file, written, room.left());
  } catch (const scene_sources::PointFileError& error) {
    node.fail(error.what());
  }
}

std::vector<Vec3> read_velocity_list(const Node& node) {
  const auto& items = node.array("an array of [vx, vy, vz] velocities");
  std::vector<Vec3> velocities;
  velocities.reserve(items.size());
  for (std::size_t i = 0; i < items.size(); ++i) velocities.push_back(node.element(i).vec3());
  return velocities;
}

ParticleGroup parse_group(const Node& node, const SceneContext& context, const Room& room) {
  const ObjectReader group(node, {"positions", "lattice", "file", "velocities", "velocity", "mass", "radius", "pinned"});
  const std::string source = group.require_one_of({"positions", "lattice", "file"});
  group.forbid_together("velocities", "velocity");
  if (group.has("velocities") && source != "positions") {
    fail(child_path(group.path(), "velocities"),
         fmt::format("is only for groups with \"positions\" (one per point); this group has \"{}\": "
                     "use \"velocity\" for one velocity for all",
                     source));
  }

  // The cheap checks first, so that a bad mass is reported without generating a lattice.
  // The values' rules are scene_rules'.
  ParticleGroup result;
  result.mass = group.require("mass").number();
  result.radius = group.require("radius").number();
  scene_rules::check_group_properties(result, node.path());
  result.pinned = group.boolean_or("pinned", false);
  const auto common_velocity = group.find("velocity");
  const Vec3 velocity = common_velocity ? common_velocity->vec3() : Vec3{0, 0, 0};

  if (source == "positions") {
    result.positions = read_point_list(group.require("positions"), room);
    if (const auto velocities = group.find("velocities")) {
      result.velocities = read_velocity_list(*velocities);
    }
  } else if (source == "lattice") {
    result.positions = read_lattice(group.require("lattice"), room);
  } else {
    auto cloud = read_file(group.require("file"), context, room);
    if (common_velocity && !cloud.velocities.empty()) {
      common_velocity->fail("cannot be combined with a file that has velocities (vx, vy, vz): remove one");
    }
    result.positions = std::move(cloud.positions);
    result.velocities = std::move(cloud.velocities);
  }

  // An all-zero velocity stays an empty list, which means the same (scene.hpp).
  if (velocity != Vec3{0, 0, 0}) result.velocities.assign(result.positions.size(), velocity);
  scene_rules::check_group_points(result, node.path());
  return result;
}

}  // namespace

void parse_particles(const Node& value, const SceneContext& context, Scene& scene) {
  const auto& groups = value.array("an array of particle groups");
  for (std::size_t i = 0; i < groups.size(); ++i) {
    scene.particles.push_back(parse_group(value.element(i), context, Room{context.max_particles, scene.declared_particle_count()}));
  }
}

}  // namespace drape::scene_sections
