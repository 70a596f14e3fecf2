// scene_warnings: settings that are valid but will likely give a wrong answer, found
// before a run (the CLI prints them; `validate` too). Two so far, both from runs that
// gained energy without ever leaving the bounds that the instability check watches:
//   - DEM contacts are explicit in every integrator: a step that is not small against the
//     contact's duration pumps energy into dense packings;
//   - float32 far from the origin quantises positions coarser than contact overlaps.
#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "drape/scene_io.hpp"

namespace drape {

namespace {

// Steps per contact duration T = π √(m / 2k) below which the explicit spring–dashpot is
// likely unstable or far off. Symplectic Euler needs ω_max dt < 2, and a chain of
// contacts has ω_max = 2 √(k/m): dt < √(m/k) = T / 2.2. A 16³ lattice pressed 1 mm
// (spacing 0.019 m, radius 0.01 m, 0.01 kg, stiffness 1e4, dt 1 ms = T / 2.2) gained 10^5 J
// in 0.05 s in float32; a jittered 8³ one released 10.7 J at T / 2.2, 8.33 J at T / 3,
// 7.90 J at T / 6 and 7.82 J at T / 10 (float64 and float32 alike). 3 flags none of
// scenes/*.json (6.3 steps and more).
constexpr double kMinStepsPerContact = 3.0;
// Position resolution, as a fraction of the smallest contact radius, above which contact
// overlaps (typically ~1% of a radius) are no longer resolved.
constexpr double kMaxResolutionPerRadius = 0.01;
constexpr double kPi = 3.14159265358979323846;

void check_dem_step(const Scene& scene, std::vector<std::string>& out) {
  const ContactSettings& c = scene.contacts;
  if (!c.enabled || c.model != ContactModel::Dem || !(c.stiffness > 0.0)) return;
  double lightest = std::numeric_limits<double>::infinity();
  for (const auto& g : scene.particles)
    if (!g.pinned && !g.positions.empty()) lightest = std::min(lightest, g.mass);
  for (const auto& e : scene.emitters) lightest = std::min(lightest, e.mass);
  if (!std::isfinite(lightest)) return;
  // Two of the lightest free particles: reduced mass m/2, undamped half period π √(m_red / k).
  const double duration = kPi * std::sqrt(0.5 * lightest / c.stiffness);
  const double dt = scene.time.dt;
  if (dt * kMinStepsPerContact <= duration) return;
  out.push_back(fmt::format(
      "contacts: a DEM contact of two of the lightest particles ({:g} kg) at contacts.stiffness {:g} N/m lasts "
      "{:.3g} s, only {:.2g} step(s) of time.dt = {:g} s: the explicit contact force is unstable (energy grows) "
      "below ~2.2 steps a contact and inaccurate below ~10; use time.dt <= {:.2g} s or a lower stiffness",
      lightest, c.stiffness, duration, duration / dt, dt, duration / 10.0));
}

void check_float32_resolution(const Scene& scene, Precision precision, std::vector<std::string>& out) {
  if (precision != Precision::Float32 || !scene.contacts.enabled) return;
  double smallest_radius = std::numeric_limits<double>::infinity(), extent = 0.0;
  const auto reach = [&](const Vec3& p) {
    for (double x : p) extent = std::max(extent, std::abs(x));
  };
  for (const auto& g : scene.particles) {
    if (g.positions.empty()) continue;
    if (g.radius > 0.0) smallest_radius = std::min(smallest_radius, g.radius);
    for (const auto& p : g.positions) reach(p);
  }
  for (const auto& e : scene.emitters) {
    if (e.radius > 0.0) smallest_radius = std::min(smallest_radius, e.radius);
    reach(e.position);
  }
  if (!std::isfinite(smallest_radius) || !(extent > 0.0) || !std::isfinite(extent)) return;
  // The spacing of float32 values near `extent`: 2^(exponent − 23).
  const double resolution = std::ldexp(1.0, std::ilogb(extent) - 23);
  if (resolution <= kMaxResolutionPerRadius * smallest_radius) return;
  out.push_back(fmt::format(
      "precision: float32 resolves positions near {:g} m only to {:.2g} m, {:.2g}% of the smallest particle radius "
      "{:g} m: contact overlaps are quantised there and the contacts can gain energy; use precision float64 or "
      "move the scene nearer the origin",
      extent, resolution, 100.0 * resolution / smallest_radius, smallest_radius));
}

}  // namespace

std::vector<std::string> scene_warnings(const Scene& scene, Precision precision) {
  std::vector<std::string> out;
  check_dem_step(scene, out);
  check_float32_resolution(scene, precision, out);
  return out;
}

}  // namespace drape
