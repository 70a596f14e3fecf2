#include "cli/commands.hpp"

namespace drape::cli {

const char* default_scene_text() {
  static const char* text =
#include "default_scene.inc"
      ;
  return text;
}

}  // namespace drape::cli
