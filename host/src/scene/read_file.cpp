#include "scene/read_file.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

namespace drape::scene_io_detail {

std::optional<std::string> read_file_bytes(const std::filesystem::path& path, std::string& reason) {
  // fopen succeeds on a directory on Linux; fread then fails with a less clear message.
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    reason = std::strerror(EISDIR);
    return std::nullopt;
  }
  // A device or pipe ("/dev/zero", a FIFO) could be read forever: only regular files.
  if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec)) {
    reason = "not a regular file";
    return std::nullopt;
  }
  // stdio rather than iostreams: errno after fopen/fread says why it failed.
  errno = 0;
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!file) {
    reason = std::strerror(errno);
    return std::nullopt;
  }
  std::string bytes;
  char buffer[1 << 16];
  std::size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, file.get())) > 0) bytes.append(buffer, n);
  if (std::ferror(file.get())) {
    reason = std::strerror(errno);
    return std::nullopt;
  }
  return bytes;
}

}  // namespace drape::scene_io_detail
