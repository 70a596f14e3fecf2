// `drape run --preview`: renders every output frame to DIR/preview_NNNNNN.png, and at
// the end the contact sheet DIR/preview.png (and DIR/preview.mp4 with --video).
// Constructed only when a preview was asked for: a run without one pays nothing.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <unordered_map>

#include "drape/scene.hpp"
#include "output/frame_data.hpp"
#include "preview/renderer.hpp"

namespace drape::preview {

struct PreviewOptions {
  int width = 640, height = 480;
  int trail_length = 0;  // positions per trail (0: no trails)
  std::optional<std::filesystem::path> ffmpeg;  // set: also encode preview.mp4
  double frames_per_second = 25.0;              // of the video
};

// "640x480" → {640, 480}; throws SceneError naming --preview-size otherwise (each side
// 16 .. 8192).
std::pair<int, int> parse_preview_size(const std::string& text);

// "preview_000042.png".
std::string preview_frame_name(std::int64_t index);

// A video's frame rate for a scene: one second of video per second simulated when
// frames are spaced in time (1 .. 60 fps), else 25.
double video_frame_rate(const Scene& scene);

class PreviewWriter {
 public:
  // `dir` must exist (see prepare_output_dir).
  PreviewWriter(std::filesystem::path dir, const Scene& scene, PreviewOptions options);

  // Renders DIR/preview_<frame.index>.png. Frames must come in index order from 0.
  void write(const FrameData& frame);
  // Writes the contact sheet (and the video). Call once, after the last frame.
  void finish();

 private:
  void update_trails(const FrameData& frame);

  std::filesystem::path dir_;
  PreviewOptions options_;
  Renderer renderer_;
  std::int64_t frames_ = 0;
  std::unordered_map<std::int64_t, Trail> trails_;  // by particle id (live ones only)
};

}  // namespace drape::preview
