// Fluid bodies as particles: each body becomes one particle group (mass rest_density ·
// spacing³, radius spacing / 2, the body's velocity), with ids after the declared
// particles and the cloth vertices; the backend's FluidDesc names their slots.
#pragma once

#include <cstdint>
#include <vector>

#include "backends/backend.hpp"
#include "drape/scene.hpp"

namespace drape {

struct FluidParticles {
  std::int64_t first_id = 0, count = 0;
  std::vector<double> viscosity;  // per fluid particle
  double spacing = 0.0, rest_density = 0.0;
  FluidSettings settings;
  bool empty() const { return count == 0; }
};

// Call after expand_cloths. Moves scene.fluids into scene.particles (and clears it).
FluidParticles expand_fluids(Scene& scene);

// Fills desc.fluid; the fluid ids' slots must be one ascending run (they are: fluid
// scenes have no contacts, so slot = id).
void attach_fluid(const FluidParticles& fluid, const std::vector<std::int64_t>& slot_of_id, SystemDesc& desc);

}  // namespace drape
