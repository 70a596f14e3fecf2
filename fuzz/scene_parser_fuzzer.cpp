// libFuzzer target: any byte string given to parse_scene either parses or is refused
// with a drape::SceneError. Anything else (a crash, a sanitizer report, another
// exception type escaping, a hang) is a bug the fuzzer reports.
#include <cstddef>
#include <cstdint>
#include <string>

#include "drape/error.hpp"
#include "drape/scene_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    // Relative "file" paths resolve against the run's scratch folder (.ci/fuzz.sh). The
    // particle limit is the caller's (SceneLimits): at the built-in 2e8 a legal lattice
    // allocates gigabytes, over libFuzzer's memory limit, and the limit checks themselves
    // are the same code at any value.
    constexpr drape::SceneLimits kFuzzLimits{1'000'000};
    const drape::Scene scene = drape::parse_scene(text, "fuzz", ".", kFuzzLimits);
    (void)scene.declared_particle_count();
    (void)drape::scene_warnings(scene, drape::Precision::Float32);
  } catch (const drape::SceneError&) {
    // The contract for bad input.
  }
  return 0;
}
