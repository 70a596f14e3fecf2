#include "mpi/decomposable.hpp"

#include <fmt/format.h>

#include <string>

#include "drape/error.hpp"

namespace drape::mpi {

namespace {
[[noreturn]] void refuse(const std::string& key, const std::string& why) {
  throw Error(ExitCode::BadInput,
              fmt::format("{}: {}; the domain decomposition (mpirun -np N > 1) runs free DEM spheres only so far "
                          "(docs/mpi.md). Run this scene as one process (without mpirun, or -np 1)",
                          key, why));
}
}  // namespace

void refuse_undecomposable(const Scene& s, int ranks) {
  if (ranks <= 1) return;
  if (s.backend != BackendKind::Cpu && s.backend != BackendKind::Auto)
    refuse("backend", fmt::format("\"{}\" is not decomposed yet, only \"cpu\"", to_string(s.backend)));
  if (!s.cloths.empty()) refuse("cloths", "cloth springs crossing a cut need their far ends as ghosts");
  if (!s.springs.empty()) refuse("springs", "springs crossing a cut need their far ends as ghosts");
  if (!s.fluids.empty()) refuse("fluids", "SPH fluids are not decomposed yet");
  if (!s.emitters.empty()) refuse("emitters", "emitted particles are not decomposed yet");
  if (!s.meshes.empty()) refuse("meshes", "mesh colliders are not decomposed yet");
  for (std::size_t k = 0; k < s.spheres.size(); ++k)
    if (!s.spheres[k].motion.empty()) refuse(fmt::format("spheres[{}].motion", k), "moving colliders are not decomposed yet");
  for (std::size_t k = 0; k < s.boxes.size(); ++k)
    if (!s.boxes[k].motion.empty()) refuse(fmt::format("boxes[{}].motion", k), "moving colliders are not decomposed yet");
  if (s.contacts.enabled && s.contacts.model != ContactModel::Dem)
    refuse("contacts.model", "the impulse model's Jacobi sweeps are not decomposed yet; use \"dem\"");
  if (s.time.adaptive.enabled) refuse("time.adaptive", "adaptive steps are not decomposed yet; use a fixed time.dt");
  switch (s.time.integrator) {
    case Integrator::ImplicitEuler:
    case Integrator::Xpbd:
    case Integrator::Vbd:
      refuse("time.integrator", fmt::format("\"{}\" is not decomposed yet; use an explicit one (symplectic_euler, "
                                            "verlet, rk4, ...)",
                                            to_string(s.time.integrator)));
    default:
      break;
  }
}

int dependency_depth(Integrator integrator) {
  switch (integrator) {
    case Integrator::ExplicitEuler:
    case Integrator::SymplecticEuler:
      return 1;
    case Integrator::Verlet:
      return 2;
    case Integrator::Rk4:
      return 4;
    case Integrator::CashKarp:
      return 6;
    case Integrator::Dopri5:
      return 7;
    default:
      return 1;  // refused above
  }
}

}  // namespace drape::mpi
