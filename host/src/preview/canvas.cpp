#include "preview/canvas.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "preview/vec3_ops.hpp"

namespace drape::preview {

Image::Image(int w, int h, Rgb fill) : width(w), height(h), rgb(static_cast<std::size_t>(w) * h * 3) {
  for (std::size_t i = 0; i < rgb.size(); i += 3) std::copy(fill.begin(), fill.end(), rgb.begin() + static_cast<long>(i));
}

Rgb Image::at(int x, int y) const {
  const std::size_t i = (static_cast<std::size_t>(y) * width + x) * 3;
  return {rgb[i], rgb[i + 1], rgb[i + 2]};
}

void Image::set(int x, int y, Rgb c) {
  const std::size_t i = (static_cast<std::size_t>(y) * width + x) * 3;
  std::copy(c.begin(), c.end(), rgb.begin() + static_cast<long>(i));
}

Canvas::Canvas(const Camera& camera)
    : camera_(camera),
      // From above, a little left and behind the camera: the near sides are lit.
      light_(normalized({-0.35, 0.8, -0.5})),
      image_(camera.width, camera.height, kBackground),
      depth_(static_cast<std::size_t>(camera.width) * camera.height, std::numeric_limits<double>::infinity()) {}

void Canvas::plot(int x, int y, double depth, Rgb color) {
  if (x < 0 || y < 0 || x >= image_.width || y >= image_.height) return;
  double& d = depth_[static_cast<std::size_t>(y) * image_.width + x];
  if (depth >= d) return;
  d = depth;
  image_.set(x, y, color);
}

Rgb Canvas::shade(Rgb color, const Vec3& view_normal) const {
  const double intensity = 0.3 + 0.7 * std::max(0.0, dot(view_normal, light_));
  Rgb out;
  for (std::size_t k = 0; k < 3; ++k) out[k] = static_cast<std::uint8_t>(std::min(255.0, color[k] * intensity));
  return out;
}

void Canvas::sphere(const Vec3& center, double r, Rgb color) {
  const Projected c = camera_.project(center);
  if (c.depth <= camera_.near) return;
  // A splat: the sphere's silhouette disc, with each pixel's depth and normal taken
  // from the sphere seen straight on (exact for small spheres, close for large ones).
  const double pr = std::max(0.75, camera_.focal * r / c.depth);
  const int x0 = static_cast<int>(std::floor(c.x - pr)), x1 = static_cast<int>(std::ceil(c.x + pr));
  const int y0 = static_cast<int>(std::floor(c.y - pr)), y1 = static_cast<int>(std::ceil(c.y + pr));
  if (x1 < 0 || y1 < 0 || x0 >= image_.width || y0 >= image_.height) return;
  for (int y = std::max(y0, 0); y <= std::min(y1, image_.height - 1); ++y)
    for (int x = std::max(x0, 0); x <= std::min(x1, image_.width - 1); ++x) {
      const double dx = (x + 0.5 - c.x) / pr, dy = (c.y - (y + 0.5)) / pr;
      const double q = 1.0 - dx * dx - dy * dy;
      if (q < 0.0) continue;
      const double dz = std::sqrt(q);
      plot(x, y, c.depth - r * dz, shade(color, {dx, dy, -dz}));
    }
}

void Canvas::triangle(const Vec3& a, const Vec3& b, const Vec3& c, Rgb color) {
  const Projected pa = camera_.project(a), pb = camera_.project(b), pc = camera_.project(c);
  if (pa.depth <= camera_.near || pb.depth <= camera_.near || pc.depth <= camera_.near) return;
  const double area = (pb.x - pa.x) * (pc.y - pa.y) - (pb.y - pa.y) * (pc.x - pa.x);
  if (std::abs(area) < 1e-12) return;
  Vec3 n = camera_.to_view(normalized(cross(b - a, c - a)));
  if (n[2] > 0) n = -1.0 * n;  // the side facing the camera
  const Rgb lit = shade(color, n);
  const int x0 = std::max(0, static_cast<int>(std::floor(std::min({pa.x, pb.x, pc.x}))));
  const int x1 = std::min(image_.width - 1, static_cast<int>(std::ceil(std::max({pa.x, pb.x, pc.x}))));
  const int y0 = std::max(0, static_cast<int>(std::floor(std::min({pa.y, pb.y, pc.y}))));
  const int y1 = std::min(image_.height - 1, static_cast<int>(std::ceil(std::max({pa.y, pb.y, pc.y}))));
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const double px = x + 0.5, py = y + 0.5;
      const double wa = ((pb.x - px) * (pc.y - py) - (pb.y - py) * (pc.x - px)) / area;
      const double wb = ((pc.x - px) * (pa.y - py) - (pc.y - py) * (pa.x - px)) / area;
      const double wc = 1.0 - wa - wb;
      if (wa < 0 || wb < 0 || wc < 0) continue;
      // Screen-space interpolation of depth: fine for a preview's small triangles.
      plot(x, y, wa * pa.depth + wb * pb.depth + wc * pc.depth, lit);
    }
}

void Canvas::line(const Vec3& a, const Vec3& b, Rgb color) {
  const Projected pa = camera_.project(a), pb = camera_.project(b);
  if (pa.depth <= camera_.near || pb.depth <= camera_.near) return;
  const double length = std::max(std::abs(pb.x - pa.x), std::abs(pb.y - pa.y));
  if (length > 4.0 * (image_.width + image_.height)) return;  // absurdly long: off screen anyway
  const int n = std::max(1, static_cast<int>(std::ceil(length)));
  for (int i = 0; i <= n; ++i) {
    const double s = static_cast<double>(i) / n;
    plot(static_cast<int>(std::floor(pa.x + s * (pb.x - pa.x))), static_cast<int>(std::floor(pa.y + s * (pb.y - pa.y))),
         pa.depth + s * (pb.depth - pa.depth), color);
  }
}

void Canvas::floor(const Plane& plane, const Vec3& center, double extent, double square) {
  const Vec3 n = normalized(plane.normal);
  const Vec3 u = normalized(cross(n, std::abs(n[0]) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 0, 1}));
  const Vec3 w = cross(n, u);
  const double eye_side = dot(camera_.eye - plane.point, n);
  if (eye_side <= 0.0) return;  // looking at it from below: leave it out
  const Rgb lit = shade({255, 255, 255}, camera_.to_view(n));
  for (int y = 0; y < image_.height; ++y)
    for (int x = 0; x < image_.width; ++x) {
      const Vec3 dir = camera_.ray(x + 0.5, y + 0.5);
      const double denom = dot(dir, n);
      if (denom >= 0.0) continue;
      const double t = -eye_side / denom;  // depth of the hit (ray has unit forward part)
      const Vec3 hit = camera_.eye + t * dir;
      const Vec3 offset = hit - center;
      const double a = dot(offset, u), b = dot(offset, w);
      if (a * a + b * b > extent * extent) continue;
      const bool dark = (static_cast<long long>(std::floor(a / square)) + static_cast<long long>(std::floor(b / square))) % 2 != 0;
      const double tone = dark ? 0.62 : 0.82;
      plot(x, y, t,
           {static_cast<std::uint8_t>(lit[0] * tone), static_cast<std::uint8_t>(lit[1] * tone),
            static_cast<std::uint8_t>(lit[2] * tone * 0.95)});
    }
}

}  // namespace drape::preview
