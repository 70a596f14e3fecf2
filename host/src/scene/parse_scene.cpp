// parse_scene / load_scene_file: strict JSON in, a validated Scene out. The scene's
// top-level keys are a table (kTopLevelKeys) of key -> section parser; adding a key is
// one function and one row.
#include <stdexcept>

#include <fmt/format.h>

#include "drape/scene_io.hpp"
#include "scene/json_reader.hpp"
#include "scene/read_file.hpp"
#include "scene/scene_names.hpp"
#include "scene/scene_rules.hpp"
#include "scene/scene_sections.hpp"

namespace drape {

namespace {

using scene_json::Json;
using scene_json::Node;
using scene_json::ObjectReader;
using scene_sections::SceneContext;
using scene_sections::SectionParser;

// ---- the small sections ---------------------------------------------------------------

void parse_name(const Node& value, const SceneContext&, Scene& scene) {
  scene.name = value.string();
  scene_rules::check_name(scene.name, value.path());
}

void parse_backend(const Node& value, const SceneContext&, Scene& scene) {
  scene.backend = value.enumerated(scene_names::kBackends);
}

void parse_precision(const Node& value, const SceneContext&, Scene& scene) {
  scene.precision = value.enumerated(scene_names::kPrecisions);
}

void parse_gravity(const Node& value, const SceneContext&, Scene& scene) { scene.gravity = value.vec3(); }

void parse_drag(const Node& value, const SceneContext&, Scene& scene) {
  scene.drag = value.number();
  scene_rules::check_drag(scene.drag, value.path());
}

// "broad_phase" at the top level (issue 3 names it a scene key of its own) is the same
// setting as "contacts": {"broad_phase": ...}; check_one_broad_phase refuses the two when
// they disagree.
void parse_broad_phase(const Node& value, const SceneContext&, Scene& scene) {
  scene.contacts.broad_phase = value.enumerated(scene_names::kBroadPhases);
}

// ---- the table ------------------------------------------------------------------------

struct TopLevelKey {
  const char* key;
  bool required;
  SectionParser parse;
};

// Parsed in this order, whatever the order in the file: springs come after particles
// because they refer to particle ids.
constexpr TopLevelKey kTopLevelKeys[] = {
    {"name", false, parse_name},
    {"backend", false, parse_backend},
    {"precision", false, parse_precision},
    {"time", true, scene_sections::parse_time},
    {"gravity", false, parse_gravity},
    {"drag", false, parse_drag},
    {"particles", false, scene_sections::parse_particles},
    {"springs", false, scene_sections::parse_springs},
    {"planes", false, scene_sections::parse_planes},
    {"spheres", false, scene_sections::parse_spheres},
    {"emitters", false, scene_sections::parse_emitters},
    {"contacts", false, scene_sections::parse_contacts},
    {"broad_phase", false, parse_broad_phase},  // after contacts: it names the same setting
    {"boxes", false, scene_sections::parse_boxes},
    {"meshes", false, scene_sections::parse_meshes},
    {"cloth", false, scene_sections::parse_cloth},
    {"fluids", false, scene_sections::parse_fluids},
    {"fluid", false, scene_sections::parse_fluid},
};

std::vector<std::string> top_level_key_names() {
  std::vector<std::string> names;
  for (const auto& entry : kTopLevelKeys) names.emplace_back(entry.key);
  return names;
}

// ---- checks across sections -----------------------------------------------------------

void check_one_broad_phase(const ObjectReader& scene_keys) {
  const auto top = scene_keys.find("broad_phase");
  const auto contacts = scene_keys.find("contacts");
  if (!top || !contacts) return;
  const Json& inner = contacts->json();  // an object: parse_contacts has read it
  const auto written = inner.find("broad_phase");
  if (written != inner.end() && *written != top->json()) {
    top->fail(fmt::format("is {} but contacts.broad_phase is {}: write the broad phase in one place",
                          scene_json::describe(top->json()), scene_json::describe(*written)));
  }
}

}  // namespace

Scene parse_scene(const std::string& json_text, const std::string& source_name,
                  const std::filesystem::path& base_dir, const SceneLimits& limits) {
  if (limits.max_particles < 1 || limits.max_particles > kMaxParticles) {
    throw std::invalid_argument(fmt::format("parse_scene: SceneLimits::max_particles must be in 1..{}, got {}",
                                            kMaxParticles, limits.max_particles));
  }
  const SceneContext context{source_name.empty() ? std::string("scene") : source_name,
                             base_dir.empty() ? std::filesystem::path(".") : base_dir, limits.max_particles};
  const Json root = scene_json::parse_strict(json_text, context.source_name);
  if (!root.is_object()) {
    scene_json::fail(context.source_name, "the scene must be a JSON object, got " + scene_json::describe(root));
  }

  const ObjectReader scene_keys(Node(root, ""), top_level_key_names());
  Scene scene;
  scene.name = context.source_name;
  for (const auto& entry : kTopLevelKeys) {
    if (const auto value = scene_keys.find(entry.key)) {
      entry.parse(*value, context, scene);
    } else if (entry.required) {
      scene_keys.require(entry.key);  // throws "time: required key is missing"
    }
  }
  check_one_broad_phase(scene_keys);
  if (scene_keys.find("fluid") && scene.fluids.empty())
    scene_json::fail("fluid", "configures fluids, but the scene has no \"fluids\": add them or remove \"fluid\"");
  scene_rules::check_fluid_scene(scene);
  scene_rules::check_totals(scene, limits.max_particles);
  scene_rules::check_integrator_forces(scene);
  return scene;
}

Scene load_scene_file(const std::filesystem::path& path, const SceneLimits& limits) {
  std::string reason;
  const auto text = scene_io_detail::read_file_bytes(path, reason);
  if (!text) throw SceneError(fmt::format("cannot open scene file \"{}\": {}", path.string(), reason));
  const std::filesystem::path base_dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  return parse_scene(*text, path.stem().string(), base_dir, limits);
}

}  // namespace drape
