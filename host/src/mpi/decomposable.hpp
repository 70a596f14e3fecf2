// What the first slice of the domain decomposition runs on several ranks, and the halo
// depth each integrator needs.
#pragma once

#include "drape/scene.hpp"

namespace drape::mpi {

// Throws Error(BadInput) (exit 2), naming the scene key and the fix, for a scene this
// slice cannot decompose over `ranks` > 1: cloth, springs, fluids, emitters, meshes,
// moving colliders, the impulse contact model, adaptive steps and the implicit/XPBD/VBD
// solvers. Free spheres under gravity and drag with DEM contacts (or none), against
// static planes, spheres and boxes, on the cpu backend, pass.
void refuse_undecomposable(const Scene& scene, int ranks);

// Force evaluations a step makes one after another, each reading the positions the one
// before produced (explicit/symplectic Euler 1; verlet 2, since a ghost refresh drops
// its cached acceleration; rk4 4; cash_karp 6; dopri5 7). Information travels one
// contact width per evaluation, so the halo is this many contact widths deep.
int dependency_depth(Integrator integrator);

}  // namespace drape::mpi
