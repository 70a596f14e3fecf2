// `drape run --preview`: renders every output frame to DIR/preview_NNNNNN.png, and at
// the end the contact sheet DIR/preview.png (and DIR/preview.mp4 with --video).
// Constructed only when a preview was asked for: a run without one pays nothing.
//
// The camera frames the whole run (the flag's pins, the cradle's last ball, the
// fountain's stream), which is known only at the end: so write() keeps each frame's
// particles in a spool file, DIR/preview.spool, and finish() renders them all with one
// camera on the union of every frame's extent, then removes the spool.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "drape/scene.hpp"
#include "output/frame.hpp"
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

  // Keeps the frame for finish(). Frames must come in index order from 0.
  void write(const ParticleSnapshot& particles, const FrameStamp& stamp);
  // Renders every frame kept (DIR/preview_<index>.png), the contact sheet with each
  // panel's time, and the video. Call once, after the last frame.
  void finish();

  // The camera finish() rendered with (the initial scene's before it has run).
  const Camera& camera() const { return camera_; }

 private:
  void update_trails(const ParticleSnapshot& particles);

  std::filesystem::path dir_;
  Scene scene_;
  PreviewOptions options_;
  Bounds bounds_;  // of the scene and every frame so far
  Camera camera_;
  std::filesystem::path spool_path_;
  std::ofstream spool_;
  std::vector<double> times_;                       // of the frames kept, by index
  std::unordered_map<std::int64_t, Trail> trails_;  // by particle id (live ones only)
};

}  // namespace drape::preview
