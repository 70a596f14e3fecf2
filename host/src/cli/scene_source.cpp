#include "cli/scene_source.hpp"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli/commands.hpp"
#include "drape/error.hpp"

namespace drape::cli {

SceneSource scene_source(const std::string& path_text) {
  if (path_text.empty()) return {default_scene_text(), "fountain", "."};
  std::ifstream in(path_text, std::ios::binary);
  if (!in) throw Error(ExitCode::BadInput, fmt::format("cannot read scene {}", path_text));
  std::ostringstream text;
  text << in.rdbuf();
  const std::filesystem::path path(path_text);
  const std::filesystem::path base = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  return {text.str(), path.stem().string(), std::filesystem::absolute(base).string()};
}

}  // namespace drape::cli
