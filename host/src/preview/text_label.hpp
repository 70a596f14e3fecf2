// Short labels drawn into a picture ("t = 0.25 s" on the contact sheet) with a built-in
// 3×5 pixel font, so the preview needs no font file or library.
#pragma once

#include <string>

#include "preview/canvas.hpp"

namespace drape::preview {

// The characters the font has: digits, "+-.=", space and the letters of "e", "s", "t"
// (what a time printed with {:g} and its unit need). Anything else is drawn as a filled
// block, so a label that needs a missing glyph shows it rather than hiding it.
inline constexpr const char* kLabelCharacters = "0123456789+-.= est";

// Size in pixels of `text`'s label box at `scale` pixels per font pixel.
int label_width(const std::string& text, int scale);
int label_height(int scale);

// Dark text on a pale box whose top-left corner is (x, y), clipped to the image.
void draw_label(Image& image, int x, int y, const std::string& text, int scale);

}  // namespace drape::preview
