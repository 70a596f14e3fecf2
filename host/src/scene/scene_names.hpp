// The spelling of every enumerated scene value, shared by the parser (JSON -> enum) and
// by to_string (enum -> text for logs and output metadata), so the two cannot drift.
#pragma once

#include <utility>

#include "drape/scene.hpp"

namespace drape::scene_names {

inline constexpr std::pair<const char*, BackendKind> kBackends[] = {
    {"auto", BackendKind::Auto},
    {"cpu", BackendKind::Cpu},
    {"opencl", BackendKind::OpenCL},
    {"cuda", BackendKind::Cuda},
};

inline constexpr std::pair<const char*, Precision> kPrecisions[] = {
    {"float32", Precision::Float32},
    {"float64", Precision::Float64},
};

inline constexpr std::pair<const char*, Integrator> kIntegrators[] = {
    {"explicit_euler", Integrator::ExplicitEuler}, {"symplectic_euler", Integrator::SymplecticEuler},
    {"verlet", Integrator::Verlet},                {"rk4", Integrator::Rk4},
    {"dopri5", Integrator::Dopri5},                {"cash_karp", Integrator::CashKarp},
    {"implicit_euler", Integrator::ImplicitEuler}, {"xpbd", Integrator::Xpbd},
    {"vbd", Integrator::Vbd},
};

inline constexpr std::pair<const char*, AdaptiveMethod> kAdaptiveMethods[] = {
    {"embedded", AdaptiveMethod::Embedded},
    {"step_doubling", AdaptiveMethod::StepDoubling},
};

inline constexpr std::pair<const char*, SelfCollisionModel> kSelfCollisionModels[] = {
    {"spheres", SelfCollisionModel::Spheres},
    {"triangles", SelfCollisionModel::Triangles},
};

inline constexpr std::pair<const char*, ContactModel> kContactModels[] = {
    {"impulse", ContactModel::Impulse},
    {"dem", ContactModel::Dem},
};

inline constexpr std::pair<const char*, BroadPhase> kBroadPhases[] = {
    {"hashed_grid", BroadPhase::HashedGrid},
    {"grid", BroadPhase::Grid},
    {"brute_force", BroadPhase::BruteForce},
};

inline constexpr std::pair<const char*, FluidModel> kFluidModels[] = {
    {"pbf", FluidModel::Pbf},
    {"wcsph", FluidModel::Wcsph},
    {"dfsph", FluidModel::Dfsph},
};

inline constexpr std::pair<const char*, SphKernel> kSphKernels[] = {
    {"cubic", SphKernel::Cubic},
    {"wendland", SphKernel::Wendland},
};

inline constexpr std::pair<const char*, WallPressure> kWallPressures[] = {
    {"mirror", WallPressure::Mirror},
    {"hydrostatic", WallPressure::Hydrostatic},
};

}  // namespace drape::scene_names
