// Fluid particles against the colliders inside the density projection: each position is
// moved out of every plane, sphere and box (inflated by the particle's radius) along the
// surface's normal, the shortest way out. The velocity then follows from the projected
// positions, so a wall takes the normal motion into it and nothing else.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "drape/scene.hpp"

namespace drape::reference {

template <typename Real>
void push_out_of_colliders(Eigen::Matrix<Real, 3, 1>& p, Real radius, const std::vector<Plane>& planes,
                           const std::vector<Sphere>& spheres, const std::vector<Box>& boxes);

}  // namespace drape::reference
