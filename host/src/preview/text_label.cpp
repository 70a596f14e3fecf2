#include "preview/text_label.hpp"

#include <algorithm>
#include <array>
#include <cstdint>

namespace drape::preview {
namespace {

constexpr int kGlyphWidth = 3, kGlyphHeight = 5;
constexpr int kPadding = 1;  // font pixels of box around the text, and between glyphs
constexpr Rgb kInk{30, 34, 40};
constexpr Rgb kBox{250, 250, 250};

// Rows top to bottom, each the three columns as bits (4 = left, 1 = right).
using Glyph = std::array<std::uint8_t, kGlyphHeight>;

Glyph glyph(char c) {
  switch (c) {
    case '0': return {7, 5, 5, 5, 7};
    case '1': return {2, 6, 2, 2, 7};
    case '2': return {7, 1, 7, 4, 7};
    case '3': return {7, 1, 7, 1, 7};
    case '4': return {5, 5, 7, 1, 1};
    case '5': return {7, 4, 7, 1, 7};
    case '6': return {7, 4, 7, 5, 7};
    case '7': return {7, 1, 1, 1, 1};
    case '8': return {7, 5, 7, 5, 7};
    case '9': return {7, 5, 7, 1, 7};
    case '+': return {0, 2, 7, 2, 0};
    case '-': return {0, 0, 7, 0, 0};
    case '.': return {0, 0, 0, 0, 2};
    case '=': return {0, 7, 0, 7, 0};
    case ' ': return {0, 0, 0, 0, 0};
    case 'e': return {2, 5, 7, 4, 3};
    case 's': return {3, 4, 2, 1, 6};
    case 't': return {2, 7, 2, 2, 3};
    default: return {7, 7, 7, 7, 7};
  }
}

void fill(Image& image, int x0, int y0, int w, int h, Rgb color) {
  for (int y = std::max(y0, 0); y < std::min(y0 + h, image.height); ++y)
    for (int x = std::max(x0, 0); x < std::min(x0 + w, image.width); ++x) image.set(x, y, color);
}

}  // namespace

int label_width(const std::string& text, int scale) {
  const int glyphs = static_cast<int>(text.size());
  return scale * (2 * kPadding + glyphs * kGlyphWidth + (glyphs > 0 ? glyphs - 1 : 0) * kPadding);
}

int label_height(int scale) { return scale * (2 * kPadding + kGlyphHeight); }

void draw_label(Image& image, int x, int y, const std::string& text, int scale) {
  fill(image, x, y, label_width(text, scale), label_height(scale), kBox);
  int pen = x + scale * kPadding;
  for (const char c : text) {
    const Glyph g = glyph(c);
    for (int row = 0; row < kGlyphHeight; ++row)
      for (int col = 0; col < kGlyphWidth; ++col)
        if (g[static_cast<std::size_t>(row)] & (4 >> col))
          fill(image, pen + scale * col, y + scale * (kPadding + row), scale, scale, kInk);
    pen += scale * (kGlyphWidth + kPadding);
  }
}

}  // namespace drape::preview
