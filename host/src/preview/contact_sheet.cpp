#include "preview/contact_sheet.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "drape/error.hpp"
#include "preview/text_label.hpp"

namespace drape::preview {

std::vector<std::int64_t> contact_sheet_frames(std::int64_t frame_count) {
  const int cells = kSheetColumns * kSheetRows;
  std::vector<std::int64_t> indices;
  for (int k = 0; k < cells; ++k)
    indices.push_back(std::llround(static_cast<double>(k) * static_cast<double>(frame_count - 1) / (cells - 1)));
  return indices;
}

Image downscale(const Image& image, int width, int height) {
  Image out(width, height, kBackground);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      // The source pixels this one covers (at least one).
      const int sx0 = x * image.width / width, sx1 = std::max(sx0 + 1, (x + 1) * image.width / width);
      const int sy0 = y * image.height / height, sy1 = std::max(sy0 + 1, (y + 1) * image.height / height);
      std::array<int, 3> sum{0, 0, 0};
      for (int sy = sy0; sy < sy1; ++sy)
        for (int sx = sx0; sx < sx1; ++sx) {
          const Rgb c = image.at(sx, sy);
          for (std::size_t k = 0; k < 3; ++k) sum[k] += c[k];
        }
      const int n = (sx1 - sx0) * (sy1 - sy0);
      out.set(x, y, {static_cast<std::uint8_t>(sum[0] / n), static_cast<std::uint8_t>(sum[1] / n),
                     static_cast<std::uint8_t>(sum[2] / n)});
    }
  return out;
}

std::string time_label(double seconds) { return fmt::format("t = {:.4g} s", seconds); }

Image contact_sheet(const std::vector<Image>& frames, const std::vector<std::string>& labels) {
  const auto cells = static_cast<std::size_t>(kSheetColumns * kSheetRows);
  if (frames.size() != cells || frames[0].width < 2 || frames[0].height < 2 || (!labels.empty() && labels.size() != cells))
    throw Error(ExitCode::Failure, "preview: a contact sheet needs nine frames of at least 2x2 pixels and none or nine labels");
  const int cw = frames[0].width / 2, ch = frames[0].height / 2;
  Image sheet(kSheetColumns * cw, kSheetRows * ch, kBackground);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    Image cell = downscale(frames[k], cw, ch);
    // Drawn into the cell, so a label wider than a small cell is cut at its edge. The
    // scale keeps it readable on a 320x240 panel without covering a small one.
    const int scale = std::max(1, ch / 100);
    if (!labels.empty()) draw_label(cell, 2 * scale, 2 * scale, labels[k], scale);
    const int ox = static_cast<int>(k % kSheetColumns) * cw, oy = static_cast<int>(k / kSheetColumns) * ch;
    for (int y = 0; y < ch; ++y)
      for (int x = 0; x < cw; ++x) sheet.set(ox + x, oy + y, cell.at(x, y));
  }
  return sheet;
}

}  // namespace drape::preview
