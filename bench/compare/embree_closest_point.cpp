// The mesh colliders' query, the triangle nearest to a point within a radius, on the cpu
// backend's BVH (cpu_reference/triangle_bvh.hpp: median splits, a short stack) beside
// Intel Embree 3's rtcPointQuery over its own BVH, on the same triangles and points, one
// thread each, in one run. Embree is a comparison here, never a dependency of drape.
//
//   drape_embree_compare [repeats]
//
// Meshes: closed UV spheres of 200 to 2·10^5 triangles, a random soup with degenerate and
// sliver triangles, and the shipped scenes' meshes (garment body, mesh bowl). Points:
// uniform in the mesh's bounding box grown by a tenth. Radii: the collider's case (2% of
// the bounding box's diagonal: most points find nothing) and unbounded (the nearest
// triangle anywhere). Embree culls with float bounds and a float radius; its callback
// computes the distance with drape's double-precision closest point, so the two must find
// the same distance to rounding: the run counts the queries where they do not and exits 1
// if any. Prints ns a query and the build times; the fastest of `repeats` rounds.
#include <embree3/rtcore.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "cpu_reference/triangle_bvh.hpp"
#include "drape/scene_io.hpp"
#include "scene/mesh_geometry.hpp"

namespace {

using namespace drape;
using reference::Point3;
using Clock = std::chrono::steady_clock;
using Soup = std::vector<std::array<Vec3, 3>>;

struct NamedMesh {
  std::string name;
  Soup triangles;
};

// A closed UV sphere of radius 1 with `rings` × `sectors` quads (poles as triangle fans).
Soup uv_sphere(int rings, int sectors) {
  const double pi = 3.14159265358979323846;
  auto at = [&](int i, int j) {
    const double theta = pi * i / rings, phi = 2 * pi * j / sectors;
    return Vec3{std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi)};
  };
  Soup out;
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < sectors; ++j) {
      const Vec3 a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
      if (i > 0) out.push_back({a, b, d});
      if (i + 1 < rings) out.push_back({b, c, d});
    }
  return out;
}

// Triangles of random size and orientation in the unit cube, every eighth degenerate (a
// segment or a point) or a sliver: what the BVH tests also use.
Soup random_soup(std::size_t count, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0), small(-0.05, 0.05);
  Soup soup;
  for (std::size_t i = 0; i < count; ++i) {
    const Vec3 a{u(rng), u(rng), u(rng)};
    Vec3 b{a[0] + small(rng), a[1] + small(rng), a[2] + small(rng)};
    Vec3 c{a[0] + small(rng), a[1] + small(rng), a[2] + small(rng)};
    if (i % 8 == 5) c = {0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0.5 * (a[2] + b[2])};  // a segment
    if (i % 8 == 7) c = b = a;                                                            // a point
    if (i % 8 == 3) c = {b[0] + 1e-7, b[1], b[2]};                                        // a sliver
    soup.push_back({a, b, c});
  }
  return soup;
}

Soup scene_mesh(const char* scene_file) {
  return world_triangles(load_scene_file(std::filesystem::path(DRAPE_SOURCE_DIR) / "scenes" / scene_file).meshes.at(0));
}

double diagonal(const Bounds& b) {
  return std::sqrt(std::pow(b.hi[0] - b.lo[0], 2) + std::pow(b.hi[1] - b.lo[1], 2) + std::pow(b.hi[2] - b.lo[2], 2));
}

std::vector<Point3> query_points(const Bounds& b, std::size_t count, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.05, 1.05);
  std::vector<Point3> out;
  for (std::size_t i = 0; i < count; ++i)
    out.push_back({b.lo[0] + u(rng) * (b.hi[0] - b.lo[0]), b.lo[1] + u(rng) * (b.hi[1] - b.lo[1]),
                   b.lo[2] + u(rng) * (b.hi[2] - b.lo[2])});
  return out;
}

// ---- Embree ------------------------------------------------------------------------------

struct EmbreeQuery {
  const Soup* soup = nullptr;
  Point3 p;
  double best = 0.0;  // distance so far (the radius while none is found)
  int triangle = -1;
};

bool closest_triangle_callback(RTCPointQueryFunctionArguments* args) {
  auto* q = static_cast<EmbreeQuery*>(args->userPtr);
  const auto& t = (*q->soup)[args->primID];
  const Point3 a(t[0][0], t[0][1], t[0][2]), b(t[1][0], t[1][1], t[1][2]), c(t[2][0], t[2][1], t[2][2]);
  const double d = (reference::closest_point_on_triangle(q->p, a, b, c) - q->p).norm();
  if (d > q->best || (d == q->best && q->triangle >= 0 && int(args->primID) > q->triangle)) return false;
  q->best = d;
  q->triangle = static_cast<int>(args->primID);
  // The float radius rounded up, so that Embree's culling never drops an equal distance.
  args->query->radius = std::nextafter(static_cast<float>(d), std::numeric_limits<float>::infinity());
  return true;
}

struct EmbreeScene {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  EmbreeScene(const Soup& soup) {
    device = rtcNewDevice("threads=1");
    scene = rtcNewScene(device);
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), 3 * soup.size()));
    auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                               3 * sizeof(unsigned), soup.size()));
    for (std::size_t i = 0; i < soup.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        idx[3 * i + k] = static_cast<unsigned>(3 * i + k);
        for (int a = 0; a < 3; ++a) v[9 * i + 3 * k + a] = static_cast<float>(soup[i][k][a]);
      }
    rtcCommitGeometry(g);
    rtcAttachGeometry(scene, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(scene);
  }
  ~EmbreeScene() {
    rtcReleaseScene(scene);
    rtcReleaseDevice(device);
  }
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;
};

// ---- the comparison ------------------------------------------------------------------------

template <typename F>
double fastest_seconds(int repeats, F&& f) {
  double best = std::numeric_limits<double>::infinity();
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = Clock::now();
    f();
    best = std::min(best, std::chrono::duration<double>(Clock::now() - t0).count());
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 3;
  std::vector<NamedMesh> meshes;
  for (int rings : {10, 32, 100, 316})
    meshes.push_back({"uv_sphere", uv_sphere(rings, rings)});
  meshes.push_back({"random_soup", random_soup(20000, 7)});
  meshes.push_back({"garment_body", scene_mesh("garment_drape.json")});
  meshes.push_back({"mesh_bowl", scene_mesh("mesh_bowl.json")});

  std::printf("%-13s %9s %10s %11s %11s %8s %12s %12s %9s\n", "mesh", "triangles", "radius", "drape ns/q",
              "embree ns/q", "ratio", "drape build", "embree build", "disagree");
  long disagreements = 0;
  const std::size_t count = 20000;
  for (const NamedMesh& m : meshes) {
    const Bounds box = bounds_of(m.triangles);
    const std::vector<Point3> points = query_points(box, count, 11);
    reference::TriangleBvh bvh;
    const double drape_build = fastest_seconds(repeats, [&] { bvh = reference::build_triangle_bvh(m.triangles); });
    double embree_build = std::numeric_limits<double>::infinity();
    for (int r = 0; r < repeats; ++r) {
      const auto t0 = Clock::now();
      EmbreeScene probe(m.triangles);
      embree_build = std::min(embree_build, std::chrono::duration<double>(Clock::now() - t0).count());
    }
    const EmbreeScene embree(m.triangles);
    for (const double radius : {0.02 * diagonal(box), 2.0 * diagonal(box)}) {
      std::vector<double> drape_d(count), embree_d(count);
      const double t_drape = fastest_seconds(repeats, [&] {
        for (std::size_t i = 0; i < count; ++i) {
          const auto hit = reference::nearest_triangle(bvh, points[i], radius);
          drape_d[i] = hit.triangle < 0 ? -1.0 : hit.distance;
        }
      });
      const double t_embree = fastest_seconds(repeats, [&] {
        for (std::size_t i = 0; i < count; ++i) {
          EmbreeQuery q{&m.triangles, points[i], radius, -1};
          RTCPointQuery query{};
          query.x = static_cast<float>(points[i][0]);
          query.y = static_cast<float>(points[i][1]);
          query.z = static_cast<float>(points[i][2]);
          query.time = 0.0f;
          query.radius = std::nextafter(static_cast<float>(radius), std::numeric_limits<float>::infinity());
          RTCPointQueryContext context;
          rtcInitPointQueryContext(&context);
          rtcPointQuery(embree.scene, &query, &context, closest_triangle_callback, &q);
          embree_d[i] = q.triangle < 0 ? -1.0 : q.best;
        }
      });
      // Equal distances to rounding; a point within float rounding of the radius may be
      // found by one and not the other (Embree's float query point and radius).
      long differ = 0;
      for (std::size_t i = 0; i < count; ++i) {
        const double a = drape_d[i], b = embree_d[i];
        const bool both = a >= 0 && b >= 0;
        const bool at_edge = std::max(a, b) > radius * (1 - 1e-6);
        if (both ? std::abs(a - b) > 1e-6 * diagonal(box) : (a >= 0) != (b >= 0) && !at_edge) ++differ;
      }
      disagreements += differ;
      std::printf("%-13s %9zu %10.3g %11.1f %11.1f %7.2fx %10.2f ms %10.2f ms %9ld\n", m.name.c_str(),
                  m.triangles.size(), radius, 1e9 * t_drape / double(count), 1e9 * t_embree / double(count),
                  t_embree / t_drape, 1e3 * drape_build, 1e3 * embree_build, differ);
    }
  }
  std::printf("ratio: Embree's time over drape's (> 1: drape faster); one thread each\n");
  if (disagreements) std::printf("%ld queries disagree\n", disagreements);
  return disagreements ? 1 : 0;
}
