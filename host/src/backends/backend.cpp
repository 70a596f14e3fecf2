// The fused steps' defaults: the compositions of single ops that a backend without a
// fused kernel runs (and that the fused kernels must equal bit for bit, which
// tests/test_fused_ops.cpp checks by calling these against the overrides).
#include "backends/backend.hpp"

#include <cmath>

#include "drape/error.hpp"

namespace drape {

void Backend::symplectic_euler_step(const DeviceVector& u0, DeviceVector& u1, DeviceVector& work, double h) {
  derivative(u0, work);
  copy(u1, u0);
  kick_drift(u1, work, h, h);
}

void Backend::symplectic_euler_collide_step(const DeviceVector& u0, DeviceVector& u1, DeviceVector& work,
                                            double h) {
  symplectic_euler_step(u0, u1, work, h);
  collide(u0, u1, h);
}

std::vector<MeshQueryHit> Backend::mesh_query(int /*mesh*/, const std::vector<Vec3>& /*points*/, double /*radius*/,
                                              bool /*segments*/) {
  throw Error(ExitCode::Failure, "backend " + name() + " has no mesh queries");
}

double Backend::implicit_matvec_dot(const DeviceVector& state, double h, const DeviceVector& p, DeviceVector& out) {
  implicit_matvec(state, h, p, out);
  return dot(p, out);
}

std::array<double, 2> Backend::implicit_cg_advance(const DeviceVector& state, double h, double alpha, DeviceVector& x,
                                                   DeviceVector& r, DeviceVector& z, const DeviceVector& p,
                                                   const DeviceVector& ap) {
  combine(x, x, {alpha}, {&p});
  combine(r, r, {-alpha}, {&ap});
  implicit_precondition(state, h, r, z);
  return {dot(r, r), dot(r, z)};
}

void Backend::cg_start(const CgLoop& loop) {
  cg_loop_ = loop;
  cg_host_ = cg_start_outcome(loop);
}

void Backend::cg_iterate(const DeviceVector& state, double h, DeviceVector& x, DeviceVector& r, DeviceVector& z,
                         DeviceVector& p, DeviceVector& ap, std::int64_t count) {
  for (std::int64_t k = 0; k < count && cg_host_.stop == CgStop::Running; ++k) {
    const double pap = implicit_matvec_dot(state, h, p, ap);
    if (!std::isfinite(pap)) {
      cg_host_.stop = CgStop::NonFiniteCurvature;
      return;
    }
    if (!(pap > 0.0)) {
      cg_host_.stop = CgStop::NonPositiveCurvature;
      return;
    }
    const double alpha = cg_loop_.rz / pap;
    const std::array<double, 2> sums = implicit_cg_advance(state, h, alpha, x, r, z, p, ap);
    cg_host_.r_norm = std::sqrt(sums[0]);
    ++cg_host_.iterations;
    if (!std::isfinite(cg_host_.r_norm)) {
      cg_host_.stop = CgStop::NonFiniteResidual;
      return;
    }
    if (cg_host_.r_norm <= cg_loop_.tolerance * cg_loop_.b_norm) {
      cg_host_.stop = CgStop::Converged;
      return;
    }
    const double beta = sums[1] / cg_loop_.rz;
    cg_loop_.rz = sums[1];
    if (cg_host_.iterations >= cg_loop_.max_iterations) {
      cg_host_.stop = CgStop::MaxIterations;
      return;
    }
    combine(p, z, {beta}, {&p});
  }
}

}  // namespace drape
