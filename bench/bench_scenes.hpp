// The scenes the benchmarks time (bench_grid.cpp, bench_cloth.cpp) and the committed
// timing harnesses in bench/results/ build, defined once so that every number is about
// the same system.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

#include "drape/scene.hpp"

namespace drape::bench_scenes {

// n spheres of radius 1 cm on a jittered cubic lattice at about 50% packing, in a box of
// five planes; DEM contacts over the given broad phase; skin > 0 keeps the grid over
// steps (contacts.skin).
// An endless run at dt = 0.1 ms with DEM contacts (k = 1e4 N/m, dashpot 1 N·s/m).
inline Scene dem_run(const char* name, BroadPhase broad, double skin) {
  Scene s;
  s.name = name;
  s.time.dt = 1e-4;
  s.time.steps = 1'000'000'000;
  s.time.output_every = 1'000'000'000;
  s.contacts.enabled = true;
  s.contacts.model = ContactModel::Dem;
  s.contacts.stiffness = 1e4;
  s.contacts.damping = 1.0;
  s.contacts.broad_phase = broad;
  s.contacts.skin = skin;
  return s;
}

inline Scene lattice_scene(std::int64_t n, BroadPhase broad = BroadPhase::HashedGrid, double skin = 0.0) {
  Scene s = dem_run("bench_grid", broad, skin);
  const double r = 0.01, a = 2.0 * r * std::cbrt(3.14159265358979 / 3.0);  // packing π/6 (2r/a)³ = 0.5
  const auto side = static_cast<std::int64_t>(std::ceil(std::cbrt(static_cast<double>(n))));
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> jitter(-0.03 * r, 0.03 * r);
  ParticleGroup g;
  g.mass = 0.004;
  g.radius = r;
  for (std::int64_t k = 0; k < n; ++k) {
    const std::int64_t i = k % side, j = (k / side) % side, l = k / (side * side);
    g.positions.push_back({a * i + jitter(rng), r + a * l + jitter(rng), a * j + jitter(rng)});
  }
  s.particles.push_back(g);
  const double w = a * side;
  s.planes.push_back({{0, 0, 0}, {0, 1, 0}, 0.3, 0.2});
  s.planes.push_back({{-r, 0, 0}, {1, 0, 0}, 0.3, 0.2});
  s.planes.push_back({{w, 0, 0}, {-1, 0, 0}, 0.3, 0.2});
  s.planes.push_back({{0, 0, -r}, {0, 0, 1}, 0.3, 0.2});
  s.planes.push_back({{0, 0, w}, {0, 0, -1}, 0.3, 0.2});
  return s;
}

// The DEM lattice that bench/lammps/run_lattice.py runs on drape and LAMMPS alike: side³
// spheres of radius 1 cm, density 1000 kg/m³, 2.05 r apart with ±0.02 r of jitter, a floor
// and four side walls, k = 1e4 N/m, dashpot 1 N·s/m, no friction, dt = 0.1 ms, the bounded
// grid with a skin of 2 mm (the LAMMPS run's neighbor skin).
inline Scene dem_lattice_scene(std::int64_t side) {
  Scene s = dem_run("dem_lattice", BroadPhase::Grid, 0.002);
  s.contacts.friction = 0.0;
  const double r = 0.01, a = 2.05 * r, w = a * static_cast<double>(side);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> jitter(-0.02 * r, 0.02 * r);
  ParticleGroup g;
  g.mass = 1000.0 * 4.0 / 3.0 * 3.14159265358979 * r * r * r;
  g.radius = r;
  for (std::int64_t k = 0; k < side * side * side; ++k) {
    const double i = static_cast<double>(k % side), j = static_cast<double>((k / side) % side),
                 l = static_cast<double>(k / (side * side));
    g.positions.push_back({a * (i + 0.5) + jitter(rng), a * (j + 0.5) + jitter(rng), a * (l + 0.5) + jitter(rng)});
  }
  s.particles.push_back(g);
  s.planes.push_back({{0, 0, 0}, {0, 1, 0}, 0.3, 0.0});
  s.planes.push_back({{0, 0, 0}, {1, 0, 0}, 0.3, 0.0});
  s.planes.push_back({{w, 0, 0}, {-1, 0, 0}, 0.3, 0.0});
  s.planes.push_back({{0, 0, 0}, {0, 0, 1}, 0.3, 0.0});
  s.planes.push_back({{0, 0, w}, {0, 0, -1}, 0.3, 0.0});
  return s;
}

// A side × side cloth (structural + shear + bend springs: 12 per interior vertex), two
// corner pins, 1 g a vertex; dt suits the integrator (the explicit step stays stable at
// every size).
inline Scene cloth_scene(std::int64_t side, Integrator integrator) {
  Scene s;
  s.name = "bench_cloth";
  s.time.dt = integrator == Integrator::ImplicitEuler ? 1.0 / 240 : 2e-5;
  s.time.steps = drape::kMaxSteps;  // never done (the most validate accepts)
  s.time.output_every = *s.time.steps;
  s.time.integrator = integrator;
  s.time.cg_tolerance = 1e-6;
  s.time.cg_max_iterations = 200;
  Cloth c;
  c.rows = c.cols = side;
  c.spacing = 2.0 / double(side);
  c.origin = {-1, 2, -1};
  c.total_mass = 1e-3 * double(side * side);  // 1 g a vertex: the explicit step stays stable at every size
  c.structural = {2000, 0.01};
  c.shear = {500, 0.005};
  c.bend = {50, 0.001};
  c.pins = {0, side - 1};
  c.thickness = 0.001;
  s.cloths.push_back(c);
  return s;
}

// Issue 16 part 2's cloth: 100 × 100 vertices over 1 m², 1 kg, structural and shear
// springs k = 2000 N/m, bend 200 (no spring damping), hanging from two corners,
// implicit Euler at dt = 1/600 s for 300 steps.
inline Scene issue16_cloth_scene(double cg_tolerance = 1e-8) {
  Scene s;
  s.name = "issue16_cloth";
  s.time.dt = 1.0 / 600;
  s.time.steps = 300;
  s.time.output_every = 300;
  s.time.integrator = Integrator::ImplicitEuler;
  s.time.cg_tolerance = cg_tolerance;
  s.time.cg_max_iterations = 2000;
  Cloth c;
  c.rows = c.cols = 100;
  c.spacing = 1.0 / 99;
  c.origin = {-0.5, 1, -0.5};
  c.total_mass = 1.0;
  c.structural = {2000, 0.0};
  c.shear = {2000, 0.0};
  c.bend = {200, 0.0};
  c.pins = {0, 99};
  s.cloths.push_back(c);
  return s;
}

}  // namespace drape::bench_scenes
