// A column of fluid at rest in a closed tank (five planes, open at the top): the scene,
// the settled top layer, and the pressure per particle from the cpu reference's fluid step
// (cpu_reference/pbf_projection.hpp), for the hydrostatic tests.
#pragma once

#include <algorithm>
#include <numeric>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "backends/backend.hpp"
#include "cpu_reference/fluid_boundary.hpp"
#include "cpu_reference/pbf_projection.hpp"
#include "drape/scene_io.hpp"
#include "drape/simulation.hpp"
#include "scene/scene_rules.hpp"

namespace drape::fluid_test {

struct Column {
  int nx = 8, ny = 12, nz = 8;  // particles per axis
  double spacing = 0.04, dt = 0.004, duration = 1.4, viscosity = 0.02;
  std::string fluid = "{}";  // the "fluid" section
  double width() const { return nx * spacing; }
  double depth() const { return nz * spacing; }
  std::int64_t count() const { return std::int64_t(nx) * ny * nz; }
  double rest_height() const { return double(count()) * spacing * spacing * spacing / (width() * depth()); }

  std::string scene() const {
    return fmt::format(R"({{"time": {{"dt": {}, "duration": {}, "output_every": 25}},
     "fluids": [{{"block": {{"min": [0, 0, 0], "max": [{}, {}, {}]}}, "spacing": {}, "viscosity": {}}}],
     "fluid": {},
     "planes": [{{"point": [0,0,0], "normal": [0,1,0]}}, {{"point": [0,0,0], "normal": [1,0,0]}},
                {{"point": [{},0,0], "normal": [-1,0,0]}}, {{"point": [0,0,0], "normal": [0,0,1]}},
                {{"point": [0,0,{}], "normal": [0,0,-1]}}]}})",
                       dt, duration, width(), ny * spacing, depth(), spacing, viscosity, fluid, width(), depth());
  }
};

// Mean height of the top layer (the nx · nz highest particles).
inline double top_layer(const std::vector<Vec3>& positions, std::size_t layer) {
  std::vector<double> y;
  for (const auto& p : positions) y.push_back(p[1]);
  std::sort(y.begin(), y.end());
  double sum = 0.0;
  for (std::size_t k = y.size() - layer; k < y.size(); ++k) sum += y[k];
  return sum / double(layer);
}

// Each particle's pressure (Pa) averaged over `steps` further steps of the cpu reference
// from the settled state: gravity, the move, the planes, then the fluid model (PBF: from
// its multipliers; WCSPH: its equation of state). Ends with the state of the last step.
struct Pressures {
  std::vector<double> pressure;
  std::vector<Vec3> positions;
  double average_error = 0.0;
};
inline Pressures pressures_after(const Scene& scene, const ParticleSnapshot& settled, int steps) {
  const std::int64_t n = static_cast<std::int64_t>(settled.positions.size());
  const double s = scene.fluids.front().spacing, dt = scene.time.dt;
  SystemDesc desc;
  desc.capacity = n;
  desc.planes = scene.planes;
  FluidDesc& f = desc.fluid;
  f.begin = 0;
  f.end = n;
  f.rest_density = scene.fluids.front().rest_density;
  f.particle_mass = f.rest_density * s * s * s;
  f.spacing = s;
  f.support_radius = (scene.fluid.kernel == SphKernel::Wendland ? 3.0 : 2.0) * s;
  f.viscosity.assign(static_cast<std::size_t>(n), scene.fluids.front().viscosity);
  f.max_density_error = scene.fluid.max_density_error;
  f.max_iterations = scene.fluid.max_iterations;
  f.model = scene.fluid.model;
  f.kernel = scene.fluid.kernel;
  f.speed_of_sound = scene_rules::resolved_speed_of_sound(scene);
  f.hydrostatic_walls = scene.fluid.wall_pressure == WallPressure::Hydrostatic;
  std::vector<reference::Vec4Of<double>> state(static_cast<std::size_t>(2 * n));
  std::vector<double> radius(static_cast<std::size_t>(n), 0.5 * s);
  for (std::int64_t i = 0; i < n; ++i) {
    const Vec3& x = settled.positions[static_cast<std::size_t>(i)];
    const Vec3& v = settled.velocities[static_cast<std::size_t>(i)];
    state[static_cast<std::size_t>(i)] = {x[0], x[1], x[2], 1.0 / f.particle_mass};
    state[static_cast<std::size_t>(n + i)] = {v[0], v[1], v[2], 0.0};
  }
  Pressures out;
  out.pressure.assign(static_cast<std::size_t>(n), 0.0);
  std::vector<double> step_pressure;
  for (int k = 0; k < steps; ++k) {
    for (std::int64_t i = 0; i < n; ++i) {
      auto& x = state[static_cast<std::size_t>(i)];
      auto& v = state[static_cast<std::size_t>(n + i)];
      for (int a = 0; a < 3; ++a) v[static_cast<std::size_t>(a)] += dt * scene.gravity[static_cast<std::size_t>(a)];
      Eigen::Vector3d p(x[0] + dt * v[0], x[1] + dt * v[1], x[2] + dt * v[2]);
      reference::push_out_of_colliders<double>(p, 0.5 * s, desc.planes, desc.spheres, desc.boxes);
      for (int a = 0; a < 3; ++a) {  // the planes take the motion into them
        v[static_cast<std::size_t>(a)] = (p[a] - x[static_cast<std::size_t>(a)]) / dt;
        x[static_cast<std::size_t>(a)] = p[a];
      }
    }
    const FluidReport report = reference::solve_fluid_model<double>(state, desc, radius, dt, &step_pressure);
    out.average_error = std::max(out.average_error, report.average_error);
    for (std::int64_t i = 0; i < n; ++i) out.pressure[static_cast<std::size_t>(i)] += step_pressure[static_cast<std::size_t>(i)] / steps;
  }
  for (std::int64_t i = 0; i < n; ++i) {
    const auto& x = state[static_cast<std::size_t>(i)];
    out.positions.push_back(Vec3{x[0], x[1], x[2]});
  }
  return out;
}

// The particles sorted by height into layers of `layer` each (the settled column's
// lattice layers), bottom first: each layer's mean height and mean pressure.
struct Layer {
  double y = 0.0, pressure = 0.0;
};
inline std::vector<Layer> layer_means(const Pressures& p, std::size_t layer) {
  std::vector<std::size_t> order(p.positions.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.positions[a][1] < p.positions[b][1]; });
  std::vector<Layer> out(order.size() / layer);
  for (std::size_t k = 0; k < out.size() * layer; ++k) {
    out[k / layer].y += p.positions[order[k]][1] / double(layer);
    out[k / layer].pressure += p.pressure[order[k]] / double(layer);
  }
  return out;
}

// The least-squares line P = slope · (zero − y) through layers first .. last: the pressure
// per metre of depth, and the height where it reaches 0.
struct PressureLine {
  double slope = 0.0, zero = 0.0;
};
inline PressureLine fit_pressure(const std::vector<Layer>& layers, std::size_t first, std::size_t last) {
  double sy = 0.0, sp = 0.0, syy = 0.0, syp = 0.0, m = 0.0;
  for (std::size_t k = first; k <= last; ++k) {
    sy += layers[k].y, sp += layers[k].pressure, syy += layers[k].y * layers[k].y, syp += layers[k].y * layers[k].pressure;
    m += 1.0;
  }
  PressureLine line;
  line.slope = -(m * syp - sy * sp) / (m * syy - sy * sy);
  line.zero = (sp + line.slope * sy) / (m * line.slope);
  return line;
}

}  // namespace drape::fluid_test
