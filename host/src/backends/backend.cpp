// The fused steps' defaults: the compositions of single ops that a backend without a
// fused kernel runs (and that the fused kernels must equal bit for bit, which
// tests/test_fused_ops.cpp checks by calling these against the overrides).
#include "backends/backend.hpp"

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

}  // namespace drape
