// Position-based fluids on the cpu reference: Backend::solve_fluid's contract
// (backends/backend.hpp) over the fluid slots of a state vector, step by step as written
// there, from the paper (Macklin & Müller 2013), not from any other code.
#pragma once

#include <vector>

#include "backends/backend.hpp"
#include "cpu_reference/cpu_vector.hpp"

namespace drape::reference {

template <typename Real>
FluidReport project_fluid(std::vector<Vec4Of<Real>>& state, const SystemDesc& desc, const std::vector<Real>& radius,
                          double dt);

}  // namespace drape::reference
