// scene_warnings: settings that are valid but will likely give a wrong answer, found
// before a run (the CLI prints them; `validate` too). Two so far, both from runs that
// gained energy without ever leaving the bounds that the instability check watches:
//   - DEM contacts are explicit in every integrator: a step that is not small against the
//     contact's duration pumps energy into dense packings;
//   - float32 far from the origin quantises positions coarser than contact overlaps.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include <fmt/format.h>

#include "drape/scene_io.hpp"

namespace drape {

namespace {

// The explicit spring–dashpot of one contact, x'' = −(k/m) x − (c/m) x' with m the pair's
// reduced mass, under symplectic Euler is stable iff q = h²k/m + 2hc/m < 4 (Jury's test on
// its 2×2 step matrix); a chain of contacts has twice the stiffness and damping in its
// highest mode, so q < 2. Warn above half that. Undamped, q = 1 is π steps a contact
// duration π √(m/k). Measured: a 16³ lattice pressed 1 mm (0.01 kg, stiffness 1e4, no
// damping, dt 1 ms: q = 2) gained 10^5 J in 0.05 s in float32; a jittered 8³ one released
// 10.7 J at q = 2, 8.33 J at q = 1.1, 7.90 J at q = 0.27 and 7.82 J at q = 0.1. The cloth
// vertices of balls_on_cloth.json (0.48 g against 50 g balls, k 2e4, c 5, dt 0.2 ms: q = 5.9)
// were kicked to 16 m/s until the scene was mended. scenes/*.json now stay below 0.85.
constexpr double kMaxContactStepMeasure = 1.0;
// Position resolution, as a fraction of the smallest contact radius, above which contact
// overlaps (typically ~1% of a radius) are no longer resolved.
constexpr double kMaxResolutionPerRadius = 0.01;

// The lightest pair that can touch: two free particles, a free particle and a pinned one,
// a cloth vertex (contacts.cloth) and a free or pinned particle. Cloth vertices never touch
// one another through the contacts.
struct LightestPair {
  double reduced_mass = std::numeric_limits<double>::infinity();
  const char* what = "";
};

LightestPair lightest_pair(const Scene& scene) {
  double free_mass = std::numeric_limits<double>::infinity(), vertex_mass = free_mass;
  std::int64_t free_count = 0;
  bool pinned = false;
  for (const auto& g : scene.particles) {
    if (g.positions.empty()) continue;
    if (g.pinned) {
      pinned = true;
      continue;
    }
    free_mass = std::min(free_mass, g.mass);
    free_count += static_cast<std::int64_t>(g.positions.size());
  }
  for (const auto& e : scene.emitters) {
    free_mass = std::min(free_mass, e.mass);
    free_count += e.max_particles;
  }
  if (scene.contacts.cloth)
    for (const auto& c : scene.cloths)
      if (c.vertex_count() > 0) vertex_mass = std::min(vertex_mass, c.total_mass / static_cast<double>(c.vertex_count()));
  LightestPair best;
  const auto consider = [&](double a, double b, const char* what) {  // b infinite: a pinned partner
    if (!std::isfinite(a)) return;
    const double m = std::isfinite(b) ? a * b / (a + b) : a;
    if (m < best.reduced_mass) best = {m, what};
  };
  const double inf = std::numeric_limits<double>::infinity();
  if (free_count >= 2) consider(free_mass, free_mass, "two of the lightest free particles");
  if (free_count >= 1 && pinned) consider(free_mass, inf, "the lightest free particle against a pinned one");
  if (free_count >= 1) consider(vertex_mass, free_mass, "a cloth vertex against the lightest free particle");
  if (pinned) consider(vertex_mass, inf, "a cloth vertex against a pinned particle");
  return best;
}

void check_dem_step(const Scene& scene, std::vector<std::string>& out) {
  const ContactSettings& c = scene.contacts;
  if (!c.enabled || c.model != ContactModel::Dem) return;
  const LightestPair pair = lightest_pair(scene);
  const double m = pair.reduced_mass, k = c.stiffness, d = c.damping, h = scene.time.dt;
  if (!std::isfinite(m) || !(k > 0.0 || d > 0.0)) return;
  const double q = h * h * k / m + 2.0 * h * d / m;
  if (q <= kMaxContactStepMeasure) return;
  // The dt at which q = 1: h² k + 2 h c − m = 0.
  const double h_max = k > 0.0 ? (std::sqrt(d * d + k * m) - d) / k : 0.5 * m / d;
  out.push_back(fmt::format(
      "contacts: the explicit DEM contact of {} (reduced mass {:.3g} kg) at contacts.stiffness {:g} N/m and "
      "contacts.damping {:g} N·s/m has h²k/m + 2hc/m = {:.2g} at time.dt = {:g} s: the step is unstable above 2 "
      "for a chain of contacts and 4 for one (energy grows) and inaccurate near them; keep it below 1: time.dt "
      "<= {:.2g} s, or a lower stiffness or damping",
      pair.what, m, k, d, q, h, h_max));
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
