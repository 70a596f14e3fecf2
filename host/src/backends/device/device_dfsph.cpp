// DeviceBackend: DFSPH (Backend::solve_fluid, model "dfsph"; Bender & Koschier 2015,
// 2017), over the step's neighbour rows (device_fluid.cpp) with the passes of
// kernels/common/dr_fluid.h: a constant-density solve on the velocity change dv,
// re-linearised at the moved positions while their measured error misses the tolerance,
// then a divergence-free solve on v warm-started with half of last step's multipliers,
// then XSPH. Each iteration is one rate pass, one small read (the stop test is on the
// host), and the multiplier and shift passes, as backend.hpp's contract has them.
#include "backends/device/device_backend.hpp"

namespace drape::device {

using K = KernelId;

namespace {

constexpr double kWarmStartShare = 0.5;  // of last step's divergence-free multipliers (docs/fluids.md)

}  // namespace

FluidReport DeviceBackend::solve_dfsph(const DeviceArray& s, double dt) {
  const FluidDesc& f = fl_.desc;
  const std::int64_t m = f.count(), b = f.begin;
  // The tolerance in the state's precision, as the reference compares it.
  const double tolerance = dbl_ ? f.max_density_error : static_cast<double>(static_cast<float>(f.max_density_error));
  const RealArg mass{f.particle_mass}, rho0{f.rest_density};
  build_fluid_rows(s);
  launch(K::dr_fluid_begin, m, m, s.buf, n_, b, sph_args(), static_cast<std::int32_t>(f.hydrostatic_walls ? 1 : 0),
         RealArg{dt}, RealArg{dt * dt}, gravity_arg(), planes_, n_planes_, fl_.pos[0], fl_.vel);
  const auto rate_error = [&](const Buffer& u, int divergence) {
    launch(K::dr_fluid_rate_error, m, m, fl_.pos[0], u, rows_args(), sph_args(), mass, rho0, RealArg{dt}, static_cast<std::int32_t>(divergence), planes_, n_planes_, fl_.rho,
           fl_.err, fl_.error);
    return fluid_errors(fl_.error);
  };
  const auto iterate = [&](Buffer& u, double scale, Buffer& sum) {
    launch(K::dr_fluid_multiplier, m, m, fl_.error, fl_.aux, RealArg{scale}, fl_.lambda, sum);
    launch(K::dr_fluid_shift, m, m, fl_.pos[0], rows_args(), sph_args(), mass, rho0, fl_.lambda, planes_, n_planes_,
           u);
  };

  // Constant density, from dv = 0 at each measurement (dr_fluid_dfsph_move zeroes it).
  FluidErrors measured = fluid_density_checked(s, kFluidDfsph, 0);
  ctx_->fill_zero(fl_.dv.get(), bytes_of(m), "fluid velocity changes");
  ctx_->fill_zero(fl_.total.get(), static_cast<std::size_t>(m) * real_size_, "fluid multipliers");
  std::int64_t density_iterations = 0;
  for (;;) {
    for (;;) {
      const FluidErrors predicted = rate_error(fl_.dv, 0);
      if (predicted.average <= tolerance || density_iterations >= f.max_iterations) break;
      ++density_iterations;
      iterate(fl_.dv, dt, fl_.total);
    }
    launch(K::dr_fluid_dfsph_move, m, m, radius_, b, RealArg{dt}, fl_.pos[0], fl_.vel, fl_.dv, planes_, n_planes_,
           spheres_, n_spheres_, boxes_, n_boxes_);
    measured = fluid_density(kFluidDfsph, 0);
    if (measured.average <= tolerance || density_iterations >= f.max_iterations) break;
  }

  // Divergence-free, warm-started with half of last step's sum.
  if (fl_.warm) {
    launch(K::dr_fluid_scaled, m, m, fl_.last_divergence, RealArg{kWarmStartShare}, fl_.divergence);
    launch(K::dr_fluid_shift, m, m, fl_.pos[0], rows_args(), sph_args(), mass, rho0, fl_.divergence, planes_,
           n_planes_, fl_.vel);
  } else {
    ctx_->fill_zero(fl_.divergence.get(), static_cast<std::size_t>(m) * real_size_, "fluid multipliers");
  }
  std::int64_t divergence_iterations = 0;
  while (!(rate_error(fl_.vel, 1).average <= tolerance) && divergence_iterations < f.max_iterations) {
    ++divergence_iterations;
    iterate(fl_.vel, 1.0, fl_.divergence);
  }
  ctx_->copy(fl_.last_divergence.get(), fl_.divergence.get(), static_cast<std::size_t>(m) * real_size_,
             "fluid multipliers");
  fl_.warm = true;

  launch(K::dr_fluid_xsph, m, m, s.buf, n_, b, fl_.pos[0], fl_.vel, fl_.rho, fl_.viscosity, rows_args(), sph_args(),
         mass);
  FluidReport report;
  report.iterations = density_iterations + divergence_iterations;
  report.average_error = measured.average;
  report.max_error = measured.max;
  return report;
}

}  // namespace drape::device
