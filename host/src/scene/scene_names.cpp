#include "scene/scene_names.hpp"

namespace drape {

namespace {

template <class E, std::size_t N>
const char* name_of(E value, const std::pair<const char*, E> (&table)[N]) {
  for (const auto& [name, v] : table) {
    if (v == value) return name;
  }
  return "unknown";  // only reachable through a cast from an out-of-range integer
}

}  // namespace

const char* to_string(BackendKind value) { return name_of(value, scene_names::kBackends); }
const char* to_string(Precision value) { return name_of(value, scene_names::kPrecisions); }
const char* to_string(Integrator value) { return name_of(value, scene_names::kIntegrators); }
const char* to_string(AdaptiveMethod value) { return name_of(value, scene_names::kAdaptiveMethods); }
const char* to_string(ContactModel value) { return name_of(value, scene_names::kContactModels); }
const char* to_string(BroadPhase value) { return name_of(value, scene_names::kBroadPhases); }
const char* to_string(FluidModel value) { return name_of(value, scene_names::kFluidModels); }
const char* to_string(SphKernel value) { return name_of(value, scene_names::kSphKernels); }

}  // namespace drape
