// The scene file as read, kept whole for checkpoints: a resumed run parses the same text
// even if the file changed since (single-process and decomposed runs alike).
#pragma once

#include <string>

namespace drape::cli {

// The scene's text, its source name and the folder its relative files resolve in.
struct SceneSource {
  std::string text, name, base_dir;
};

// `path` empty: the embedded default scene. Throws Error(BadInput) when it cannot be read.
SceneSource scene_source(const std::string& path);

}  // namespace drape::cli
