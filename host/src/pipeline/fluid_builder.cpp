#include "pipeline/fluid_builder.hpp"

#include <fmt/format.h>

#include "scene/scene_rules.hpp"

namespace drape {

namespace {

// Each kernel's support in particle spacings: the lattice sum Σ W s³ is then 0.99997
// (cubic, 2s) and 1.0031 (Wendland, 3s; 1.034 at 2s), so a block starts at rest density.
double support_in_spacings(SphKernel kernel) { return kernel == SphKernel::Wendland ? 3.0 : 2.0; }

}  // namespace

FluidParticles expand_fluids(Scene& scene) {
  FluidParticles out;
  if (scene.fluids.empty()) return out;
  out.first_id = scene.declared_particle_count();
  out.settings = scene.fluid;
  out.settings.speed_of_sound = scene_rules::resolved_speed_of_sound(scene);
  out.spacing = scene.fluids.front().spacing;
  out.rest_density = scene.fluids.front().rest_density;
  for (const FluidBody& body : scene.fluids) {
    ParticleGroup g;
    g.positions = body.positions;
    g.velocities.assign(body.positions.size(), body.velocity);
    g.mass = body.rest_density * body.spacing * body.spacing * body.spacing;
    g.radius = 0.5 * body.spacing;
    out.viscosity.insert(out.viscosity.end(), body.positions.size(), body.viscosity);
    out.count += static_cast<std::int64_t>(body.positions.size());
    scene.particles.push_back(std::move(g));
  }
  scene.fluids.clear();
  return out;
}

void attach_fluid(const FluidParticles& fluid, const std::vector<std::int64_t>& slot_of_id, SystemDesc& desc) {
  desc.fluid = FluidDesc{};
  if (fluid.empty()) return;
  FluidDesc& f = desc.fluid;
  f.begin = slot_of_id[static_cast<std::size_t>(fluid.first_id)];
  f.end = f.begin + fluid.count;
  for (std::int64_t k = 0; k < fluid.count; ++k)
    if (slot_of_id[static_cast<std::size_t>(fluid.first_id + k)] != f.begin + k)
      throw Error(ExitCode::Failure, fmt::format("internal: fluid particle {} is not in slot order", fluid.first_id + k));
  f.rest_density = fluid.rest_density;
  f.particle_mass = fluid.rest_density * fluid.spacing * fluid.spacing * fluid.spacing;
  f.spacing = fluid.spacing;
  f.support_radius = support_in_spacings(fluid.settings.kernel) * fluid.spacing;
  f.model = fluid.settings.model;
  f.kernel = fluid.settings.kernel;
  f.speed_of_sound = fluid.settings.speed_of_sound;
  f.hydrostatic_walls = fluid.settings.wall_pressure == WallPressure::Hydrostatic;
  f.viscosity = fluid.viscosity;
  f.max_density_error = fluid.settings.max_density_error;
  f.max_iterations = fluid.settings.max_iterations;
}

}  // namespace drape
