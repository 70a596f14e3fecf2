// Divergence-free SPH (model "dfsph"; Bender & Koschier, "Divergence-free smoothed particle
// hydrodynamics", SCA 2015, and "Divergence-free SPH for incompressible and viscous
// fluids", IEEE TVCG 23(3), 2017), from the papers, for the cpu reference: two pressure
// solves a step on the velocities, one for constant density (to fluid.max_density_error /
// max_iterations, as PBF) and one for a divergence-free velocity field.
#pragma once

#include <vector>

#include "backends/backend.hpp"
#include "cpu_reference/cpu_vector.hpp"

namespace drape::reference {

// The divergence-free solve's multipliers of the last step, per fluid particle (fluid slots
// never move, and dt is fixed in fluid scenes, so last step's values start the next
// solve: the papers' warm start). Empty or of another size: a cold start.
struct DfsphWarmStart {
  std::vector<double> divergence;
};

// One DFSPH step (Backend::solve_fluid, model "dfsph"); pressure as project_fluid's (Pa per
// fluid particle, both solves summed); warm may be null (every solve starts cold).
template <typename Real>
FluidReport dfsph_step(std::vector<Vec4Of<Real>>& state, const SystemDesc& desc, const std::vector<Real>& radius,
                       double dt, std::vector<double>* pressure = nullptr, DfsphWarmStart* warm = nullptr);

}  // namespace drape::reference
