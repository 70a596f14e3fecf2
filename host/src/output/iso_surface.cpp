#include "output/iso_surface.hpp"

#include <unordered_map>
#include <utility>

namespace drape {

namespace {

// The six tetrahedra of a cube, as corner numbers c = x + 2y + 4z: for each order of the
// three axes, the path 0 → +first → +second → +third = 7 (all share the diagonal 0–7).
constexpr int kTetrahedra[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7},
                                   {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};

Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

class Extractor {
 public:
  Extractor(const ScalarGrid& grid, double threshold) : g_(grid), t_(threshold) {}

  void cube(std::int64_t i, std::int64_t j, std::int64_t k) {
    std::int64_t id[8];
    for (int c = 0; c < 8; ++c) id[c] = g_.index(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
    for (const auto& tet : kTetrahedra) {
      std::int64_t in[4], out[4];
      int n_in = 0, n_out = 0;
      for (int c : tet) {
        if (g_.values[static_cast<std::size_t>(id[c])] > t_) in[n_in++] = id[c];
        else out[n_out++] = id[c];
      }
      if (n_in == 0 || n_out == 0) continue;
      // Outwards: from the inside samples' centroid to the outside ones'.
      Vec3 outward{0, 0, 0};
      for (int c = 0; c < 4; ++c) {
        const Vec3 p = sample_point(c < n_in ? in[c] : out[c - n_in]);
        const double w = c < n_in ? -1.0 / n_in : 1.0 / n_out;
        for (int a = 0; a < 3; ++a) outward[a] += w * p[a];
      }
      if (n_in == 1) triangle(outward, crossing(in[0], out[0]), crossing(in[0], out[1]), crossing(in[0], out[2]));
      else if (n_out == 1) triangle(outward, crossing(in[0], out[0]), crossing(in[1], out[0]), crossing(in[2], out[0]));
      else {  // two and two: the quad of the four crossings, in cyclic order, as two triangles
        const std::int64_t a = crossing(in[0], out[0]), b = crossing(in[0], out[1]), c = crossing(in[1], out[1]),
                           d = crossing(in[1], out[0]);
        triangle(outward, a, b, c);
        triangle(outward, a, c, d);
      }
    }
  }

  TriangleMesh take() { return std::move(mesh_); }

 private:
  Vec3 sample_point(std::int64_t id) const {
    const std::int64_t i = id % g_.dims[0], j = (id / g_.dims[0]) % g_.dims[1], k = id / (g_.dims[0] * g_.dims[1]);
    return g_.point(i, j, k);
  }

  // The mesh vertex where f crosses the threshold on the segment a (inside) – b (outside),
  // linearly interpolated; one vertex per segment, whichever tetrahedron asks.
  std::int64_t crossing(std::int64_t a, std::int64_t b) {
    const std::uint64_t key = std::uint64_t(a) * std::uint64_t(g_.values.size()) + std::uint64_t(b);
    const auto found = vertex_of_.find(key);
    if (found != vertex_of_.end()) return found->second;
    const double fa = g_.values[static_cast<std::size_t>(a)], fb = g_.values[static_cast<std::size_t>(b)];
    const double u = (fa - t_) / (fa - fb);  // in (0, 1]: fa > t >= fb
    const Vec3 pa = sample_point(a), pb = sample_point(b);
    mesh_.vertices.push_back({pa[0] + u * (pb[0] - pa[0]), pa[1] + u * (pb[1] - pa[1]), pa[2] + u * (pb[2] - pa[2])});
    const std::int64_t v = static_cast<std::int64_t>(mesh_.vertices.size()) - 1;
    vertex_of_.emplace(key, v);
    return v;
  }

  // Adds (a, b, c) turned so that its normal points along `outward`.
  void triangle(const Vec3& outward, std::int64_t a, std::int64_t b, std::int64_t c) {
    const Vec3& pa = mesh_.vertices[static_cast<std::size_t>(a)];
    const Vec3 n = cross(sub(mesh_.vertices[static_cast<std::size_t>(b)], pa), sub(mesh_.vertices[static_cast<std::size_t>(c)], pa));
    if (dot(n, outward) < 0.0) std::swap(b, c);
    mesh_.triangles.push_back({a, b, c});
  }

  const ScalarGrid& g_;
  double t_;
  TriangleMesh mesh_;
  std::unordered_map<std::uint64_t, std::int64_t> vertex_of_;
};

}  // namespace

TriangleMesh extract_iso_surface(const ScalarGrid& grid, double threshold) {
  Extractor extractor(grid, threshold);
  for (std::int64_t k = 0; k + 1 < grid.dims[2]; ++k)
    for (std::int64_t j = 0; j + 1 < grid.dims[1]; ++j)
      for (std::int64_t i = 0; i + 1 < grid.dims[0]; ++i) extractor.cube(i, j, k);
  return extractor.take();
}

double enclosed_volume(const TriangleMesh& mesh) {
  double six_v = 0.0;
  for (const auto& t : mesh.triangles)
    six_v += dot(mesh.vertices[static_cast<std::size_t>(t[0])],
                 cross(mesh.vertices[static_cast<std::size_t>(t[1])], mesh.vertices[static_cast<std::size_t>(t[2])]));
  return six_v / 6.0;
}

}  // namespace drape
