// Reading scenes from JSON text (strict: unknown keys, wrong types and out-of-range
// values are refused with a SceneError that names the key path and the value).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "drape/error.hpp"
#include "drape/scene.hpp"

namespace drape {

// Limits a caller may set below the built-in ones of scene.hpp: a program that embeds
// drape and must refuse scenes larger than its memory, or the fuzzer, which must not spend
// gigabytes on one legal 10^8-particle lattice. Checked before anything is allocated.
struct SceneLimits {
  // Declared particles + cloth vertices + the emitters' max_particles; 1..kMaxParticles.
  std::int64_t max_particles = kMaxParticles;
};

// Parses scene JSON. `source_name` names the scene when it has no "name" key (a file
// name without extension); relative "file" paths of particle groups resolve against
// `base_dir`. A `limits.max_particles` outside 1..kMaxParticles is std::invalid_argument
// (the caller's mistake, not the scene's).
DRAPE_API Scene parse_scene(const std::string& json_text, const std::string& source_name = "scene",
                            const std::filesystem::path& base_dir = ".", const SceneLimits& limits = {});

// Checks a Scene, whether read from JSON or built in code, against every rule the JSON
// reader enforces, with the reader's messages: a SceneError naming the field by its
// scene-file path and the value ("springs[3].b: no particle with id 100000000 (the scene
// declares 4 particles)", "time.dt: must be > 0, got 0"). Directions (plane normals,
// emitter directions, cloth grid axes) must be unit vectors, as the reader stores them;
// numbers must be finite. Simulation's constructor calls it, so a bad scene never reaches
// a backend. A `limits.max_particles` outside 1..kMaxParticles is std::invalid_argument.
DRAPE_API void validate(const Scene& scene, const SceneLimits& limits = {});

// Settings that are valid but will likely give a wrong answer at `precision` (the one the
// run will use: the scene's unless the caller overrides it), each a sentence naming the
// keys, the numbers and the remedy. `drape run` and `drape validate` print them as
// warnings; an empty list means none was found, not that the scene is sound.
DRAPE_API std::vector<std::string> scene_warnings(const Scene& scene, Precision precision);

// Reads and parses a scene file. A missing or unreadable file is a SceneError too.
DRAPE_API Scene load_scene_file(const std::filesystem::path& path, const SceneLimits& limits = {});

}  // namespace drape
