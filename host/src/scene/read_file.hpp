// Whole-file reads that can say why they failed ("No such file or directory"), for
// error messages that name both the file and the reason.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

namespace drape::scene_io_detail {

// The file's bytes, or nullopt with `reason` set to the system's explanation.
std::optional<std::string> read_file_bytes(const std::filesystem::path& path, std::string& reason);

}  // namespace drape::scene_io_detail
