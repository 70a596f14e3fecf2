// An RGB picture with a depth buffer, and the primitives the preview draws into it:
// Lambert-shaded sphere splats, flat-shaded triangles, depth-tested lines and a
// checkerboard floor. Everything is drawn through the depth test, so order does not
// matter.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "drape/scene.hpp"
#include "preview/camera.hpp"

namespace drape::preview {

using Rgb = std::array<std::uint8_t, 3>;

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // row-major, 3 bytes per pixel, top row first

  Image() = default;
  Image(int w, int h, Rgb fill);
  Rgb at(int x, int y) const;
  void set(int x, int y, Rgb c);
};

inline constexpr Rgb kBackground{236, 239, 244};

class Canvas {
 public:
  explicit Canvas(const Camera& camera);

  // Shaded sphere of world radius r (drawn at least one pixel wide) at its depth.
  void sphere(const Vec3& center, double r, Rgb color);
  // Flat-shaded, lit from either side (cloth has no inside).
  void triangle(const Vec3& a, const Vec3& b, const Vec3& c, Rgb color);
  // One pixel wide, unshaded.
  void line(const Vec3& a, const Vec3& b, Rgb color);
  // The plane as a checkerboard of `square`-sized tiles, out to `extent` from `center`.
  void floor(const Plane& plane, const Vec3& center, double extent, double square);

  const Image& image() const { return image_; }

 private:
  // Writes the pixel when `depth` is nearer than what is there.
  void plot(int x, int y, double depth, Rgb color);
  Rgb shade(Rgb color, const Vec3& view_normal) const;

  Camera camera_;
  Vec3 light_;  // towards the light, in view axes
  Image image_;
  std::vector<double> depth_;
};

}  // namespace drape::preview
