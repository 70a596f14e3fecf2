#include "preview/video.hpp"

#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <string>
#include <system_error>
#include <vector>

#include "drape/error.hpp"

namespace drape::preview {

std::optional<std::filesystem::path> find_ffmpeg() {
  const char* path = std::getenv("PATH");
  if (!path) return std::nullopt;
  const std::string dirs = path;
  std::size_t start = 0;
  while (start <= dirs.size()) {
    const std::size_t end = std::min(dirs.find(':', start), dirs.size());
    const std::filesystem::path candidate = std::filesystem::path(dirs.substr(start, end - start)) / "ffmpeg";
    if (end > start && ::access(candidate.c_str(), X_OK) == 0) return candidate;
    start = end + 1;
  }
  return std::nullopt;
}

void encode_video(const std::filesystem::path& ffmpeg, const std::filesystem::path& dir, double fps) {
  const std::filesystem::path target = dir / "preview.mp4";
  const std::filesystem::path temp = dir / fmt::format("preview.mp4.tmp-{}", ::getpid());
  // No shell: paths with spaces or quotes need no escaping.
  std::vector<std::string> args = {ffmpeg.string(), "-hide_banner", "-loglevel", "error", "-y",
                                   "-framerate", fmt::format("{:g}", fps), "-i", (dir / "preview_%06d.png").string(),
                                   // yuv420p (what players accept) needs even dimensions.
                                   "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264", "-pix_fmt", "yuv420p",
                                   "-f", "mp4", temp.string()};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) throw Error(ExitCode::Failure, "preview: cannot start ffmpeg: fork failed");
  if (pid == 0) {
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::error_code ignored;
    std::filesystem::remove(temp, ignored);
    throw Error(ExitCode::Failure, fmt::format("preview: ffmpeg failed (status {}) encoding {}", status, target.string()));
  }
  std::filesystem::rename(temp, target);
}

}  // namespace drape::preview
