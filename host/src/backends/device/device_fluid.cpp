// DeviceBackend: SPH fluids (Backend::solve_fluid: PBF and WCSPH here, DFSPH in
// device_dfsph.cpp; the passes are kernels/common/dr_fluid.h). Once a step the fluid
// slots get their own hashed grid of cell size h (the broad phase's key kernels and sort
// over the fluid range: fluid scenes have no sphere contacts, so that grid is free) and
// from it a row of neighbours per particle, ascending, which every pass of the step then
// reads. PBF's stop test needs the average error on the host, so each iteration ends with
// one small read (the error reduction's partials); WCSPH reads once a step.
#include <algorithm>
#include <cmath>
#include <string>

#include "backends/device/device_backend.hpp"
#include "drape/error.hpp"

namespace drape::device {

using K = KernelId;

namespace {

constexpr double kTaitExponent = 7.0;

std::int64_t round_up_8(double v) { return (static_cast<std::int64_t>(std::ceil(v)) + 7) / 8 * 8; }

// Rows for a fluid 60% denser than its rest lattice: (4/3)π (h/s)³ lattice points lie
// within h (26 for the cubic at h = 2s, 113 for Wendland at 3s); a row that still
// overflows is seen at the step's first reduction and the rows are rebuilt longer.
std::int64_t initial_row_length(double h, double s) {
  const double ratio = h / s;
  return round_up_8(1.6 * 4.0 / 3.0 * M_PI * ratio * ratio * ratio);
}

double spacing_of(const FluidDesc& f) { return f.spacing > 0.0 ? f.spacing : 0.5 * f.support_radius; }

}  // namespace

void DeviceBackend::init_fluid(const SystemDesc& desc) {
  fl_ = DeviceFluid{};
  const FluidDesc& f = desc.fluid;
  if (f.count() == 0) return;
  fl_.desc = f;
  const std::int64_t m = f.count();
  const auto mz = static_cast<std::size_t>(m);
  fl_.table = 64;
  while (fl_.table < 2 * m) fl_.table *= 2;
  fl_.end_bit = devpack::bit_width(static_cast<std::uint64_t>(fl_.table));  // the sentinel key is `table`
  for (int q = 0; q < 2; ++q) {
    fl_.keys[q] = buffer(mz * sizeof(std::uint32_t), "fluid cell keys");
    fl_.index[q] = buffer(mz * sizeof(std::int32_t), "fluid cell key indices");
    fl_.pos[q] = buffer(bytes_of(m), "fluid positions");
  }
  fl_.cells = buffer(mz * 4 * sizeof(std::int32_t), "fluid cell coordinates");
  fl_.start = buffer(static_cast<std::size_t>(fl_.table) * sizeof(std::int32_t), "fluid cell starts");
  fl_.end = buffer(static_cast<std::size_t>(fl_.table) * sizeof(std::int32_t), "fluid cell ends");
  fl_.vel = buffer(bytes_of(m), "fluid velocities");
  fl_.rho = buffer(mz * real_size_, "fluid densities");
  fl_.err = buffer(mz * real_size_, "fluid density errors");
  fl_.aux = buffer(mz * real_size_, "fluid multipliers");
  fl_.viscosity = reals_of(f.viscosity, "fluid viscosities");
  fl_.partial = buffer(3 * devpack::kReduceMaxGroups * sizeof(double), "fluid error partials");
  fl_.count = buffer(mz * sizeof(std::int32_t), "fluid neighbour counts");
  if (f.model == FluidModel::Dfsph) {
    fl_.dv = buffer(bytes_of(m), "fluid velocity changes");
    for (Buffer* b : {&fl_.error, &fl_.lambda, &fl_.total, &fl_.divergence, &fl_.last_divergence})
      *b = buffer(mz * real_size_, "fluid multipliers");
  }
  fl_.cap = initial_row_length(f.support_radius, spacing_of(f));
  allocate_fluid_rows();
  ctx_->reserve_sort(m, fl_.end_bit);
}

void DeviceBackend::allocate_fluid_rows() {
  fl_.nbr = buffer(static_cast<std::size_t>(fl_.cap * fl_.desc.count()) * sizeof(std::int32_t), "fluid neighbour rows");
}

SphArgs DeviceBackend::sph_args() const {
  const FluidDesc& f = fl_.desc;
  return SphArgs{f.kernel == SphKernel::Wendland ? 1 : 0, f.support_radius, spacing_of(f)};
}
RowsArgs DeviceBackend::rows_args() const { return RowsArgs{fl_.nbr.get(), fl_.count.get(), fl_.cap}; }

// The fluid grid at the state's positions, then every particle's row.
void DeviceBackend::build_fluid_rows(const DeviceArray& s) {
  const FluidDesc& f = fl_.desc;
  const std::int64_t m = f.count();
  const GridArgs g{DR_BROAD_HASHED, 1, 1, 1, UIntArg{static_cast<std::uint32_t>(fl_.table - 1)}, f.begin, m};
  const UIntArg sentinel{static_cast<std::uint32_t>(fl_.table)};
  int cur = 0;
  launch(K::dr_grid_keys, m, n_, s.buf, g, Real4Arg{0.0, 0.0, 0.0, 0.0},
         RealArg{devpack::inverse_cell(f.support_radius, dbl_)}, sentinel, fl_.keys[0], fl_.index[0], fl_.cells);
  void* k[2] = {fl_.keys[0].get(), fl_.keys[1].get()};
  void* v[2] = {fl_.index[0].get(), fl_.index[1].get()};
  ctx_->sort_pairs(k, v, cur, m, fl_.end_bit);
  cell_ranges(k[cur], m, fl_.table, fl_.start, fl_.end);
  // h² in the state's precision, as the reference squares its h.
  const double h = f.support_radius;
  const double h2 = dbl_ ? h * h : static_cast<double>(static_cast<float>(h) * static_cast<float>(h));
  launch(K::dr_fluid_neighbours, m, s.buf, g, fl_.cells, fl_.start, fl_.end, v[cur], RealArg{h2}, fl_.cap, fl_.nbr,
         fl_.count);
}

// Density (and per mode λ or P/ρ²) at positions pos[from], and the errors' summary.
DeviceBackend::FluidErrors DeviceBackend::fluid_density(int mode, int from) {
  const FluidDesc& f = fl_.desc;
  const std::int64_t m = f.count();
  const double stiffness = f.rest_density * f.speed_of_sound * f.speed_of_sound / kTaitExponent;
  launch(K::dr_fluid_density, m, m, fl_.pos[from], rows_args(), sph_args(), RealArg{f.particle_mass},
         RealArg{f.rest_density}, RealArg{stiffness}, static_cast<std::int32_t>(mode), planes_, n_planes_, fl_.rho,
         fl_.err, fl_.aux);
  return fluid_errors(fl_.err);
}

// The average and largest of `of` (m reals), and the longest neighbour row.
DeviceBackend::FluidErrors DeviceBackend::fluid_errors(const Buffer& of) {
  const std::int64_t m = fl_.desc.count();
  const std::int64_t groups = devpack::reduce_groups(m, reduce_wg_);
  launch_groups(K::dr_fluid_error_partial, groups, m, of, fl_.count, fl_.partial);
  const std::vector<double> part = read_partials(fl_.partial, 3 * groups);
  FluidErrors e;
  double sum = 0.0;
  for (std::int64_t g = 0; g < groups; ++g) {
    sum += part[static_cast<std::size_t>(g)];
    e.max = std::max(e.max, part[static_cast<std::size_t>(groups + g)]);
    e.longest_row = std::max(e.longest_row, static_cast<std::int64_t>(part[static_cast<std::size_t>(2 * groups + g)]));
  }
  e.average = sum / static_cast<double>(m);
  return e;
}

// The step's first density: a row that overflowed is rebuilt longer, and the density
// taken again (nothing has moved yet).
DeviceBackend::FluidErrors DeviceBackend::fluid_density_checked(const DeviceArray& s, int mode, int from) {
  FluidErrors e = fluid_density(mode, from);
  if (e.longest_row <= fl_.cap) return e;
  fl_.cap = round_up_8(1.25 * static_cast<double>(e.longest_row));
  allocate_fluid_rows();
  build_fluid_rows(s);
  return fluid_density(mode, from);
}

FluidReport DeviceBackend::solve_fluid(DeviceVector& state, double dt) {
  DeviceArray& s = state_of(state);
  const FluidDesc& f = fl_.desc;
  const std::int64_t m = f.count(), b = f.begin;
  FluidReport report;
  if (m == 0) return report;
  if (f.model == FluidModel::Dfsph) return solve_dfsph(s, dt);
  const bool wcsph = f.model == FluidModel::Wcsph;
  const std::int32_t hydro = f.hydrostatic_walls ? 1 : 0;
  const RealArg dt2{dt * dt};
  build_fluid_rows(s);
  // PBF's wall depth term moves the predicted positions once; WCSPH adds it to a.
  launch(K::dr_fluid_begin, m, m, s.buf, n_, b, sph_args(), wcsph ? 0 : hydro, RealArg{dt}, dt2, gravity_arg(), planes_,
         n_planes_, fl_.pos[0], fl_.vel);
  int cur = 0;
  const auto move = [&] {
    launch(K::dr_fluid_move, m, m, radius_, b, fl_.pos[cur], rows_args(), sph_args(), RealArg{f.particle_mass},
           RealArg{f.rest_density}, static_cast<std::int32_t>(wcsph ? 1 : 0), dt2, wcsph ? hydro : 0, gravity_arg(),
           fl_.aux, planes_, n_planes_, spheres_, n_spheres_, boxes_, n_boxes_, fl_.pos[1 - cur]);
    cur = 1 - cur;
  };
  FluidErrors e = fluid_density_checked(s, wcsph ? kFluidWcsph : kFluidPbf, cur);
  if (wcsph) {
    report.iterations = 1;
    move();  // XSPH then uses this pass's densities, as the reference does
  } else {
    while (!(e.average <= f.max_density_error) && report.iterations < f.max_iterations) {
      ++report.iterations;
      move();
      e = fluid_density(kFluidPbf, cur);
    }
  }
  report.average_error = e.average;
  report.max_error = e.max;
  launch(K::dr_fluid_velocity, m, m, s.buf, n_, b, fl_.pos[cur], RealArg{1.0 / dt}, fl_.vel);
  launch(K::dr_fluid_xsph, m, m, s.buf, n_, b, fl_.pos[cur], fl_.vel, fl_.rho, fl_.viscosity, rows_args(), sph_args(),
         RealArg{f.particle_mass});
  return report;
}

void DeviceBackend::fluid_densities(const DeviceVector& state, std::vector<double>& density,
                                    std::vector<std::int64_t>& neighbours) {
  const DeviceArray& s = state_of(state);
  const std::int64_t m = fl_.desc.count();
  density.assign(static_cast<std::size_t>(m), 0.0);
  neighbours.assign(static_cast<std::size_t>(m), 0);
  if (m == 0) return;
  build_fluid_rows(s);
  launch(K::dr_fluid_begin, m, m, s.buf, n_, fl_.desc.begin, sph_args(), static_cast<std::int32_t>(0), RealArg{0.0},
         RealArg{0.0}, gravity_arg(), planes_, n_planes_, fl_.pos[0], fl_.vel);
  fluid_density_checked(s, kFluidDensityOnly, 0);
  if (dbl_) {
    ctx_->read(density.data(), fl_.rho.get(), density.size() * sizeof(double), "fluid densities");
  } else {
    std::vector<float> f(density.size());
    ctx_->read(f.data(), fl_.rho.get(), f.size() * sizeof(float), "fluid densities");
    std::copy(f.begin(), f.end(), density.begin());
  }
  std::vector<std::int32_t> count(neighbours.size());
  ctx_->read(count.data(), fl_.count.get(), count.size() * sizeof(std::int32_t), "fluid neighbour counts");
  std::copy(count.begin(), count.end(), neighbours.begin());
}

}  // namespace drape::device
