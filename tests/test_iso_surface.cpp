// The fluid surface (output/iso_surface.hpp, blob_field.hpp): the mesh of one blob and of
// a ball of particles is closed and consistently turned, and encloses the volume of the
// analytic level set within the grid's resolution.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <utility>

#include "output/blob_field.hpp"
#include "output/iso_surface.hpp"
#include "output/surface_writer.hpp"

namespace drape {
namespace {

// Every edge in exactly two triangles, once in each direction (outward normals agree).
void expect_closed(const TriangleMesh& mesh) {
  std::map<std::pair<std::int64_t, std::int64_t>, int> directed;
  for (const auto& t : mesh.triangles)
    for (int e = 0; e < 3; ++e) ++directed[{t[e], t[(e + 1) % 3]}];
  int open = 0, doubled = 0;
  for (const auto& [edge, n] : directed) {
    if (n != 1) ++doubled;
    const auto back = directed.find({edge.second, edge.first});
    if (back == directed.end()) ++open;
  }
  EXPECT_EQ(open, 0) << "edges with no partner";
  EXPECT_EQ(doubled, 0) << "edges used twice the same way";
  EXPECT_GT(mesh.triangles.size(), 100u);
}

double radius_of(const TriangleMesh& mesh) { return std::cbrt(3.0 * enclosed_volume(mesh) / (4.0 * M_PI)); }

// f = exp(−a r²) at level T is the sphere r = √(ln(1/T) / a).
TEST(FluidSurface, OneBlobIsAClosedSphereOfTheLevelSetRadius) {
  const double s = 0.1, level = 0.3, exact = s * std::sqrt(std::log(1.0 / level));
  const BlobField field = fluid_blob_field(s);
  double previous_error = 1.0;
  for (double cell : {0.02, 0.01}) {
    const TriangleMesh mesh = extract_iso_surface(sample_blobs({Vec3{0.013, -0.02, 0.007}}, field, cell), level);
    expect_closed(mesh);
    const double error = std::abs(radius_of(mesh) - exact);
    EXPECT_LT(error, 0.1 * cell) << "cell " << cell;
    for (const Vec3& v : mesh.vertices)
      EXPECT_NEAR(std::hypot(v[0] - 0.013, v[1] + 0.02, v[2] - 0.007), exact, cell) << "a vertex off the sphere";
    EXPECT_LT(error, 0.5 * previous_error) << "no convergence with the grid";
    previous_error = error;
  }
}

// Two blobs far apart: two closed spheres, twice the volume.
TEST(FluidSurface, SeparateBlobsGiveSeparateClosedSurfaces) {
  const double s = 0.1, level = 0.3, exact = s * std::sqrt(std::log(1.0 / level));
  const TriangleMesh mesh =
      extract_iso_surface(sample_blobs({Vec3{0, 0, 0}, Vec3{0.6, 0.1, 0}}, fluid_blob_field(s), 0.01), level);
  expect_closed(mesh);
  EXPECT_NEAR(enclosed_volume(mesh), 2.0 * 4.0 / 3.0 * M_PI * exact * exact * exact,
              2.0 * 4.0 * M_PI * exact * exact * 0.001);
}

// A ball of particles on the lattice of spacing s: the sum of exp(−|x − x_i|²/s²) is the
// ball's indicator smoothed by that Gaussian, whose radial profile is closed-form; at half
// the bulk value (the default) the level set is the sphere r* solving it, near the ball's
// own radius R (N s³ = 4/3 π R³).
TEST(FluidSurface, BallOfParticlesEnclosesTheSmoothedBallsLevelSet) {
  const double s = 0.02, R_lattice = 0.1;
  std::vector<Vec3> centres;
  for (int i = -6; i <= 6; ++i)
    for (int j = -6; j <= 6; ++j)
      for (int k = -6; k <= 6; ++k)
        if (s * std::sqrt(double(i * i + j * j + k * k)) <= R_lattice) centres.push_back({i * s, j * s, k * s});
  const double R = std::cbrt(3.0 * double(centres.size()) / (4.0 * M_PI)) * s;
  // The fraction of the bulk value at radius r: ½[erf((R−r)/s) + erf((R+r)/s)] −
  // s/(2√π r) [exp(−(R−r)²/s²) − exp(−(R+r)²/s²)].
  const auto profile = [&](double r) {
    return 0.5 * (std::erf((R - r) / s) + std::erf((R + r) / s)) -
           s / (2.0 * std::sqrt(M_PI) * r) * (std::exp(-(R - r) * (R - r) / (s * s)) - std::exp(-(R + r) * (R + r) / (s * s)));
  };
  double lo = 0.5 * R, hi = 1.5 * R;
  for (int k = 0; k < 60; ++k) (profile(0.5 * (lo + hi)) > 0.5 ? lo : hi) = 0.5 * (lo + hi);
  const double exact = 0.5 * (lo + hi);
  const SurfaceOptions options{0.25 * s, 0.5};
  ParticleSnapshot snap;
  for (std::size_t i = 0; i < centres.size(); ++i) {
    snap.ids.push_back(static_cast<std::int64_t>(i) + 5);
    snap.positions.push_back(centres[i]);
  }
  snap.ids.push_back(999);  // not a fluid particle: left out
  snap.positions.push_back({0.5, 0.0, 0.0});
  const TriangleMesh mesh = fluid_surface(snap, 5, static_cast<std::int64_t>(centres.size()), s, options);
  expect_closed(mesh);
  EXPECT_NEAR(radius_of(mesh), exact, options.cell);
}

}  // namespace
}  // namespace drape
