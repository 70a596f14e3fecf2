#include "cli/preview_request.hpp"

#include <tuple>

#include "drape/error.hpp"
#include "preview/video.hpp"

namespace drape::cli {

std::optional<preview::PreviewOptions> preview_options(const PreviewRequest& request, const Scene& scene) {
  if (!request.preview && !request.video) return std::nullopt;
  preview::PreviewOptions options;
  std::tie(options.width, options.height) = preview::parse_preview_size(request.size);
  options.trail_length = request.trails;
  if (request.video) {
    options.ffmpeg = preview::find_ffmpeg();
    if (!options.ffmpeg)
      throw Error(ExitCode::BadInput, "--video: ffmpeg is not on the PATH (apt-get install ffmpeg), so no MP4 can be written");
    options.frames_per_second = preview::video_frame_rate(scene);
  }
  return options;
}

}  // namespace drape::cli
