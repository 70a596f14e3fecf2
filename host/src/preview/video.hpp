// MP4 from the preview frames through ffmpeg (an external program, run only for
// --video; drape does not link any codec).
#pragma once

#include <filesystem>
#include <optional>

namespace drape::preview {

// The ffmpeg executable on PATH, if any.
std::optional<std::filesystem::path> find_ffmpeg();

// Encodes DIR/preview_%06d.png into DIR/preview.mp4 (H.264, yuv420p) at `fps`,
// atomically (a temp name, then rename). Throws drape::Error(Failure) with ffmpeg's
// exit status when it fails.
void encode_video(const std::filesystem::path& ffmpeg, const std::filesystem::path& dir, double fps);

}  // namespace drape::preview
