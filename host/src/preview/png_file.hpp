// PNG encoding and decoding (stb_image_write / stb_image) for the preview.
#pragma once

#include <filesystem>
#include <string>

#include "preview/canvas.hpp"

namespace drape::preview {

// The PNG file's bytes.
std::string encode_png(const Image& image);
// Written atomically (output/atomic_file.hpp). Throws drape::Error(Failure).
void write_png(const std::filesystem::path& path, const Image& image);
// Throws drape::Error(Failure) naming the path when it is not a readable PNG.
Image read_png(const std::filesystem::path& path);

}  // namespace drape::preview
