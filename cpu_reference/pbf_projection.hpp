// The cpu reference's fluid step: Backend::solve_fluid's contract (backends/backend.hpp)
// over the fluid slots of a state vector, step by step as written there. PBF from the
// paper (Macklin & Müller 2013), WCSPH from Monaghan's weakly compressible SPH with the
// Tait equation of state (Becker & Teschner 2007), DFSPH from Bender & Koschier (2015,
// 2017; dfsph_step.hpp), not from any other code.
#pragma once

#include <vector>

#include "backends/backend.hpp"
#include "cpu_reference/cpu_vector.hpp"
#include "cpu_reference/dfsph_step.hpp"

namespace drape::reference {

// pressure, if given, receives each fluid particle's pressure in Pa (count() entries): for
// PBF the multipliers summed over the iterations, P_i = −ρ0 Σ λ_i / dt² (the pressure
// whose SPH force moves the particles as the projection does, docs/fluids.md).
template <typename Real>
FluidReport project_fluid(std::vector<Vec4Of<Real>>& state, const SystemDesc& desc, const std::vector<Real>& radius,
                          double dt, std::vector<double>* pressure = nullptr);

// One explicit WCSPH pass (model "wcsph"); pressure as above, from the equation of state.
template <typename Real>
FluidReport wcsph_step(std::vector<Vec4Of<Real>>& state, const SystemDesc& desc, const std::vector<Real>& radius,
                       double dt, std::vector<double>* pressure = nullptr);

// The model the desc names (warm: DFSPH's warm start, kept by the caller between steps).
template <typename Real>
FluidReport solve_fluid_model(std::vector<Vec4Of<Real>>& state, const SystemDesc& desc, const std::vector<Real>& radius,
                              double dt, std::vector<double>* pressure = nullptr, DfsphWarmStart* warm = nullptr) {
  switch (desc.fluid.model) {
    case FluidModel::Wcsph: return wcsph_step<Real>(state, desc, radius, dt, pressure);
    case FluidModel::Dfsph: return dfsph_step<Real>(state, desc, radius, dt, pressure, warm);
    case FluidModel::Pbf: break;
  }
  return project_fluid<Real>(state, desc, radius, dt, pressure);
}

}  // namespace drape::reference
