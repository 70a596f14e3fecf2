// What DeviceBackend keeps for an SPH fluid (device_fluid.cpp, kernels/common/dr_fluid.h):
// the fluid's own hashed grid over the fluid slots, the neighbour rows built from it once
// a step, and the per-particle arrays of the passes, all allocated at initialize().
#pragma once

#include <cstdint>

#include "backends/backend.hpp"
#include "backends/device/compute_context.hpp"

namespace drape::device {

// dr_fluid_density's modes: the density only, or beside it PBF's λ, WCSPH's P/ρ², or the
// Jacobi diagonal D_i of DFSPH's solves.
inline constexpr std::int32_t kFluidDensityOnly = 0, kFluidPbf = 1, kFluidWcsph = 2, kFluidDfsph = 3;

struct DeviceFluid {
  FluidDesc desc;            // count() == 0: no fluid
  std::int64_t cap = 0;      // neighbour row length (grows when a row overflows)
  std::int64_t table = 1;    // hashed grid keys (a power of two); the sentinel key
  int end_bit = 0;           // bits of the key sort (the sentinel included)
  Buffer keys[2], index[2];  // the key sort's ping-pong pairs
  Buffer cells, start, end;  // cell coordinates per fluid particle, sorted range per key
  Buffer nbr, count;         // rows (column-major, cap a row) and their true lengths
  Buffer pos[2], vel;        // Jacobi positions (ping-pong), velocities before XSPH
  Buffer rho, err, aux;      // density, error, λ (PBF) or P/ρ² (WCSPH)
  Buffer viscosity, partial;  // XSPH coefficient per particle; the error reduction's partials
  // DFSPH (device_dfsph.cpp): the density solve's velocity change, a solve's errors and
  // multipliers, their sums over the step's iterations (the divergence solve's kept as
  // the next step's warm start, `warm` once a step has run).
  Buffer dv, error, lambda, total, divergence, last_divergence;
  bool warm = false;
};

}  // namespace drape::device
