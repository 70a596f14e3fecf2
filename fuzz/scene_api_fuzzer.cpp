// libFuzzer target for scenes built in code: the bytes choose every field of a
// drape::Scene (NaN, infinities, huge and negative counts, enum values outside their
// tables, ids past the end), and drape::validate must either refuse the scene with a
// SceneError or accept one that satisfies what the kernels index and divide by. The
// checks after acceptance are written here again on purpose, independently of the
// rules, so that a rule that lets something through is a reported bug.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <set>

#include "drape/error.hpp"
#include "drape/scene_io.hpp"

namespace {

using drape::Vec3;

// Each field is its typical valid value most of the time and an edge or random value
// otherwise, so that most inputs get past the first rule and every rule is reached
// (with uniform values no scene was ever accepted). Exhausted input reads as 0: the
// typical value.
bool mutate(FuzzedDataProvider& in) { return in.ConsumeIntegralInRange<int>(0, 7) >= 6; }

double any_double(FuzzedDataProvider& in, double typical) {
  constexpr double kEdges[] = {0.0, -0.0, 1.0, -1.0, 0.5, 2.0, 1e-300, 1e300, -1e300,
                               std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                               -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::denorm_min()};
  if (!mutate(in)) return typical;
  if (in.ConsumeBool()) return in.PickValueInArray(kEdges);
  return in.ConsumeFloatingPointInRange(-10.0, 10.0);
}

std::int64_t any_integer(FuzzedDataProvider& in, std::int64_t typical) {
  constexpr std::int64_t kEdges[] = {0, 1, 2, 3, -1, 1'000'000'000, std::numeric_limits<std::int64_t>::max(),
                                     std::numeric_limits<std::int64_t>::min(), 100'000, 100'001};
  if (!mutate(in)) return typical;
  if (in.ConsumeBool()) return in.PickValueInArray(kEdges);
  return in.ConsumeIntegralInRange<std::int64_t>(-4, 40);
}

Vec3 any_vec3(FuzzedDataProvider& in, const Vec3& typical) {
  return {any_double(in, typical[0]), any_double(in, typical[1]), any_double(in, typical[2])};
}

template <class E>
E any_enum(FuzzedDataProvider& in, E typical) {
  return mutate(in) ? static_cast<E>(in.ConsumeIntegralInRange<int>(-1, 8)) : typical;
}

// 0..most items, `typical` of them when the input says nothing.
std::size_t count(FuzzedDataProvider& in, std::size_t most, std::size_t typical) {
  return (in.ConsumeIntegralInRange<std::size_t>(0, most) + typical) % (most + 1);
}

// Up to three keyframes (drape::validate checks times, finite values, unit rotations).
std::vector<drape::MotionKey> any_motion(FuzzedDataProvider& in) {
  std::vector<drape::MotionKey> motion(count(in, 3, 0));
  for (std::size_t k = 0; k < motion.size(); ++k) {
    motion[k].time = any_double(in, static_cast<double>(k));
    motion[k].translation = any_vec3(in, {0, 0, 0});
    const Vec3 v = any_vec3(in, {0, 0, 0});
    motion[k].rotation = {any_double(in, 1.0), v[0], v[1], v[2]};
  }
  return motion;
}

drape::Scene any_scene(FuzzedDataProvider& in) {
  drape::Scene s;
  s.name = mutate(in) ? in.ConsumeRandomLengthString(8) : "fuzz";
  s.backend = any_enum(in, drape::BackendKind::Cpu);
  s.precision = any_enum(in, drape::Precision::Float64);
  s.time.dt = any_double(in, 0.01);
  switch (in.ConsumeIntegralInRange<int>(0, 3)) {  // steps, duration, both, neither
    case 0: s.time.steps = any_integer(in, 10); break;
    case 1: s.time.duration = any_double(in, 0.1); break;
    case 2: s.time.steps = any_integer(in, 10); s.time.duration = any_double(in, 0.1); break;
    default: break;
  }
  s.time.output_every = any_integer(in, 1);
  if (mutate(in)) s.time.frame_dt = any_double(in, 0.05);
  s.time.integrator = any_enum(in, drape::Integrator::SymplecticEuler);
  s.time.adaptive.enabled = mutate(in);
  s.time.adaptive.method = any_enum(in, drape::AdaptiveMethod::StepDoubling);
  s.time.adaptive.tolerance = any_double(in, 1e-6);
  s.time.adaptive.min_dt = any_double(in, 1e-9);
  s.time.adaptive.max_dt = any_double(in, 1e300);
  s.time.cg_tolerance = any_double(in, 1e-8);
  s.time.cg_max_iterations = any_integer(in, 500);
  s.gravity = any_vec3(in, {0, -9.81, 0});
  s.drag = any_double(in, 0.0);
  for (std::size_t g = count(in, 3, 1); g > 0; --g) {
    drape::ParticleGroup group;
    for (std::size_t i = count(in, 6, 2); i > 0; --i) group.positions.push_back(any_vec3(in, {double(i), 1, 0}));
    for (std::size_t i = count(in, 6, 0); i > 0; --i) group.velocities.push_back(any_vec3(in, {1, 0, 0}));
    group.mass = any_double(in, 1.0);
    group.radius = any_double(in, 0.05);
    group.pinned = mutate(in);
    s.particles.push_back(group);
  }
  for (std::size_t i = count(in, 4, 1); i > 0; --i) {
    drape::Spring spring;
    spring.a = any_integer(in, 0);
    spring.b = any_integer(in, 1);
    spring.stiffness = any_double(in, 10.0);
    spring.damping = any_double(in, 0.0);
    if (mutate(in)) spring.rest_length = any_double(in, 1.0);
    s.springs.push_back(spring);
  }
  for (std::size_t i = count(in, 2, 1); i > 0; --i)
    s.planes.push_back(drape::Plane{any_vec3(in, {0, 0, 0}), any_vec3(in, {0, 1, 0}), any_double(in, 0.5),
                                    any_double(in, 0.1)});
  for (std::size_t i = count(in, 2, 0); i > 0; --i)
    s.spheres.push_back(drape::Sphere{any_vec3(in, {0, 0, 0}), any_double(in, 1.0), any_double(in, 0.0),
                                      any_double(in, 0.0), any_motion(in)});
  for (std::size_t i = count(in, 2, 0); i > 0; --i)
    s.boxes.push_back(drape::Box{any_vec3(in, {0, 0, 0}), any_vec3(in, {0.5, 0.5, 0.5}), any_double(in, 0.0),
                                 any_double(in, 0.0), {any_double(in, 1.0), any_double(in, 0.0), 0.0, 0.0},
                                 any_motion(in)});
  for (std::size_t i = count(in, 2, 0); i > 0; --i) {
    drape::Emitter e;
    e.position = any_vec3(in, {0, 1, 0});
    e.direction = any_vec3(in, {0, 1, 0});
    e.speed = any_double(in, 1.0);
    e.spread_deg = any_double(in, 10.0);
    e.rate = any_double(in, 10.0);
    e.lifetime = any_double(in, 1.0);
    e.max_particles = any_integer(in, 10);
    e.mass = any_double(in, 1.0);
    e.radius = any_double(in, 0.01);
    s.emitters.push_back(e);
  }
  s.contacts.enabled = mutate(in);
  s.contacts.model = any_enum(in, drape::ContactModel::Dem);
  s.contacts.broad_phase = any_enum(in, drape::BroadPhase::HashedGrid);
  s.contacts.restitution = any_double(in, 0.9);
  s.contacts.iterations = any_integer(in, 4);
  if (mutate(in)) s.contacts.cell_size = any_double(in, 0.2);
  s.contacts.skin = any_double(in, 0.0);
  for (std::size_t i = count(in, 2, 0); i > 0; --i) {
    drape::Cloth c;
    if (!mutate(in)) {
      c.rows = any_integer(in, 3);
      c.cols = any_integer(in, 3);
      c.spacing = any_double(in, 0.1);
      c.u = any_vec3(in, {1, 0, 0});
      c.v = any_vec3(in, {0, 0, 1});
    } else {
      c.mesh_path = "fuzz.obj";
      for (std::size_t k = count(in, 5, 3); k > 0; --k) c.mesh_vertices.push_back(any_vec3(in, {double(k), 0, 0.5 * k * k}));
      for (std::size_t k = count(in, 4, 1); k > 0; --k)
        c.mesh_triangles.push_back({any_integer(in, 0), any_integer(in, 1), any_integer(in, 2)});
      if (mutate(in)) c.rows = any_integer(in, 3);
    }
    c.total_mass = any_double(in, 1.0);
    c.structural = {any_double(in, 100.0), any_double(in, 0.0)};
    c.shear = {any_double(in, 0.0), 0.0};
    c.bend_diagonal = mutate(in);
    for (std::size_t k = count(in, 3, 0); k > 0; --k) c.pins.push_back(any_integer(in, 0));
    c.thickness = any_double(in, 0.0);
    c.wind = any_vec3(in, {0, 0, 0});
    c.drag = any_double(in, 0.0);
    s.cloths.push_back(c);
  }
  return s;
}

bool finite3(const Vec3& v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }
bool unit(const Vec3& v) { return std::fabs(std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) - 1.0) < 1e-5; }

// What an accepted scene must be, checked without the rules' code.
void require(bool condition) {
  if (!condition) std::abort();  // libFuzzer reports the input
}

void check_accepted(const drape::Scene& s) {
  require(s.time.dt > 0.0 && std::isfinite(s.time.dt));
  require(s.time.steps.has_value() != s.time.duration.has_value());
  require(!s.time.steps || *s.time.steps >= 1);
  require(!s.time.duration || (*s.time.duration > 0.0 && std::isfinite(*s.time.duration)));
  require(s.time.output_every >= 1);
  require(finite3(s.gravity) && s.drag >= 0.0);
  const std::int64_t declared = s.declared_particle_count();
  for (const auto& g : s.particles) {
    require(!g.positions.empty() && g.mass > 0.0 && std::isfinite(g.mass) && g.radius >= 0.0);
    require(g.velocities.empty() || g.velocities.size() == g.positions.size());
    for (const auto& p : g.positions) require(finite3(p));
    for (const auto& v : g.velocities) require(finite3(v));
  }
  for (const auto& sp : s.springs) require(sp.a >= 0 && sp.a < declared && sp.b >= 0 && sp.b < declared && sp.a != sp.b);
  for (const auto& p : s.planes) require(finite3(p.point) && unit(p.normal));
  for (const auto& sp : s.spheres) require(finite3(sp.center) && sp.radius > 0.0 && std::isfinite(sp.radius));
  for (const auto& b : s.boxes) require(b.half_extents[0] > 0 && b.half_extents[1] > 0 && b.half_extents[2] > 0);
  for (const auto& e : s.emitters) require(unit(e.direction) && e.rate > 0.0 && e.max_particles >= 1 && e.mass > 0.0);
  for (const auto& c : s.cloths) {
    const std::int64_t n = c.vertex_count();
    if (c.mesh_path.empty()) {
      require(c.rows >= 2 && c.cols >= 2 && c.spacing > 0.0 && unit(c.u) && unit(c.v));
    } else {
      require(!c.mesh_triangles.empty());
      for (const auto& t : c.mesh_triangles)
        for (auto v : t) require(v >= 0 && v < n);
    }
    require(c.total_mass > 0.0);
    std::set<std::int64_t> pins(c.pins.begin(), c.pins.end());
    require(pins.size() == c.pins.size());
    for (auto p : c.pins) require(p >= 0 && p < n);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  const drape::Scene scene = any_scene(in);
  try {
    drape::validate(scene, drape::SceneLimits{1'000'000});
  } catch (const drape::SceneError&) {
    return 0;  // the contract for bad input
  }
  check_accepted(scene);
  (void)drape::scene_warnings(scene, drape::Precision::Float32);
  return 0;
}
