// The contact sheet: nine frames spread evenly over a run, at half size, in a 3×3 grid
// (reading order), so one picture tells how the run went.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "preview/canvas.hpp"

namespace drape::preview {

inline constexpr int kSheetColumns = 3, kSheetRows = 3;

// Indices of the frames on the sheet: first and last included, evenly spread (repeated
// when the run has fewer than nine frames). `frame_count` >= 1.
std::vector<std::int64_t> contact_sheet_frames(std::int64_t frame_count);

// Box-filtered to width × height.
Image downscale(const Image& image, int width, int height);

// Each of the nine images (same size W × H) in a cell of W/2 × H/2, with labels[k] (when
// given: none or nine) in the top-left corner of cell k.
Image contact_sheet(const std::vector<Image>& frames, const std::vector<std::string>& labels = {});

// A panel's label: the frame's simulated time, "t = 0.25 s".
std::string time_label(double seconds);

}  // namespace drape::preview
