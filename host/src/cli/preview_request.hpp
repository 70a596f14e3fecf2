// What `drape run` was asked to preview (--preview, --video, --trails, --preview-size),
// turned into the writer's options; shared by the single-process and the decomposed run.
#pragma once

#include <optional>
#include <string>

#include "drape/scene.hpp"
#include "preview/preview_writer.hpp"

namespace drape::cli {

struct PreviewRequest {
  bool preview = false;
  bool video = false;  // implies preview
  int trails = 0;
  std::string size = "640x480";
};

// The preview writer's options when one was asked for; checks them (and that ffmpeg is
// there for --video) so that a bad request fails before the run starts.
std::optional<preview::PreviewOptions> preview_options(const PreviewRequest& request, const Scene& scene);

}  // namespace drape::cli
