#include "output/output_dir.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <system_error>
#include <vector>

#include <fcntl.h>
#include <unistd.h>

#include <fmt/format.h>

#include "drape/error.hpp"

namespace drape {
namespace fs = std::filesystem;
namespace {

bool starts_with(const std::string& text, const std::string& prefix) {
  return text.compare(0, prefix.size(), prefix) == 0;
}

bool is_digits(const std::string& text) {
  return !text.empty() && std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
}

bool is_frame_name(const std::string& name) {
  const std::string prefix = "frame_";
  const auto dot = name.rfind('.');
  if (!starts_with(name, prefix) || dot == std::string::npos) return false;
  const std::string extension = name.substr(dot + 1);
  return is_digits(name.substr(prefix.size(), dot - prefix.size())) &&
         (extension == "ply" || extension == "vtp" || extension == "csv");
}

bool is_preview_frame_name(const std::string& name) {  // preview_<digits>.png
  const std::string prefix = "preview_", suffix = ".png";
  return name.size() > prefix.size() + suffix.size() && starts_with(name, prefix) &&
         name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0 &&
         is_digits(name.substr(prefix.size(), name.size() - prefix.size() - suffix.size()));
}

bool is_surface_name(const std::string& name) {  // surface_<digits>.ply (drape run --surface)
  const std::string prefix = "surface_", suffix = ".ply";
  return name.size() > prefix.size() + suffix.size() && starts_with(name, prefix) &&
         name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0 &&
         is_digits(name.substr(prefix.size(), name.size() - prefix.size() - suffix.size()));
}

[[noreturn]] void refuse(const std::string& message) {
  throw Error(ExitCode::BadInput, "--out: " + message);
}

// Drape's files directly in dir (never recursing: subfolders are the user's), sorted
// for a stable message. Directories are left out even if their name matches.
std::vector<std::string> drape_files_in(const fs::path& dir) {
  std::error_code ec;
  fs::directory_iterator it(dir, ec);
  if (ec) refuse(fmt::format("cannot list {}: {}", dir.string(), ec.message()));
  std::vector<std::string> names;
  for (; it != fs::directory_iterator(); it.increment(ec)) {
    const std::string name = it->path().filename().string();
    std::error_code type_ec;
    if (it->is_directory(type_ec) && !it->is_symlink(type_ec)) continue;
    if (is_drape_output_name(name)) names.push_back(name);
  }
  if (ec) refuse(fmt::format("cannot list {}: {}", dir.string(), ec.message()));
  std::sort(names.begin(), names.end());
  return names;
}

std::string list_some(const std::vector<std::string>& names) {
  constexpr std::size_t kShown = 3;
  std::string text;
  for (std::size_t i = 0; i < names.size() && i < kShown; ++i) text += (i ? ", " : "") + names[i];
  if (names.size() > kShown) text += ", ...";
  return text;
}

// Asking access() is not enough (root passes it, read-only mounts may not show):
// create and remove a probe file, the same operation a frame write does.
void check_writable(const fs::path& dir) {
  const fs::path probe = dir / fmt::format(".drape-write-probe-{}", static_cast<long>(::getpid()));
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) {
    refuse(fmt::format("cannot write into {}: {}; choose another --out", dir.string(),
                       std::strerror(errno)));
  }
  ::close(fd);
  ::unlink(probe.c_str());
}

// NAME.tmp-<pid>, the temp file of an atomic write, is `name` cut to NAME.
bool strip_temp_suffix(std::string& name) {
  const auto tmp = name.rfind(".tmp-");
  if (tmp == std::string::npos || !is_digits(name.substr(tmp + 5))) return false;
  name.resize(tmp);
  return true;
}

}  // namespace

bool is_drape_output_name(const std::string& file_name) {
  std::string name = file_name;
  // An atomic write cut short leaves NAME.tmp-<pid>: it belongs to drape too.
  strip_temp_suffix(name);
  return is_frame_name(name) || name == "stats.json" || name == "frames.pvd" ||
         name == "preview.png" || name == "preview.mp4" || name == "preview.spool" || is_preview_frame_name(name) ||
         is_surface_name(name) ||
         starts_with(name, "checkpoint");
}

void prepare_output_dir(const fs::path& path, bool overwrite) {
  if (path.empty()) refuse("must not be empty");
  const std::string shown = path.string();

  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec && ec != std::errc::no_such_file_or_directory) {
    refuse(fmt::format("cannot access {}: {}", shown, ec.message()));
  }
  if (!fs::exists(status)) {
    fs::create_directories(path, ec);
    if (ec) refuse(fmt::format("cannot create directory {}: {}", shown, ec.message()));
    check_writable(path);
    return;
  }
  if (!fs::is_directory(status)) {
    refuse(fmt::format("{} is a file, not a directory; choose another --out", shown));
  }

  // Decide before changing anything, so a refused folder is left exactly as it was.
  const std::vector<std::string> ours = drape_files_in(path);
  if (!ours.empty() && !overwrite) {
    refuse(fmt::format("{} already holds drape output ({}); pass --overwrite to replace it or "
                       "choose another --out",
                       shown, list_some(ours)));
  }
  check_writable(path);
  for (const std::string& name : ours) {
    fs::remove(path / name, ec);  // a symlink is removed itself, never its target
    if (ec) refuse(fmt::format("cannot remove {}: {}", (path / name).string(), ec.message()));
  }
}

void remove_interrupted_writes(const fs::path& dir) {
  std::error_code ec;
  for (const std::string& name : drape_files_in(dir)) {
    std::string base = name;
    if (strip_temp_suffix(base)) fs::remove(dir / name, ec);  // best effort: a leftover only
  }
}

}  // namespace drape
