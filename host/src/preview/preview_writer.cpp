#include "preview/preview_writer.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <utility>
#include <vector>

#include "drape/error.hpp"
#include "preview/contact_sheet.hpp"
#include "preview/png_file.hpp"
#include "preview/video.hpp"

namespace drape::preview {

std::pair<int, int> parse_preview_size(const std::string& text) {
  const auto x = text.find('x');
  const auto digits = [](const std::string& s) {
    return !s.empty() && s.size() <= 5 && std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); });
  };
  if (x != std::string::npos && digits(text.substr(0, x)) && digits(text.substr(x + 1))) {
    const int w = std::stoi(text.substr(0, x)), h = std::stoi(text.substr(x + 1));
    if (w >= 16 && h >= 16 && w <= 8192 && h <= 8192) return {w, h};
  }
  throw SceneError(fmt::format("--preview-size: expected WIDTHxHEIGHT with each side 16..8192 (e.g. 640x480), got \"{}\"", text));
}

std::string preview_frame_name(std::int64_t index) { return fmt::format("preview_{:06d}.png", index); }

double video_frame_rate(const Scene& scene) {
  if (!scene.time.frame_dt) return 25.0;
  return std::clamp(1.0 / *scene.time.frame_dt, 1.0, 60.0);
}

PreviewWriter::PreviewWriter(std::filesystem::path dir, const Scene& scene, PreviewOptions options)
    : dir_(std::move(dir)), options_(std::move(options)), renderer_(scene, options_.width, options_.height) {}

void PreviewWriter::update_trails(const FrameData& frame) {
  // Particles that died take their trails with them.
  std::unordered_map<std::int64_t, Trail> next;
  next.reserve(frame.ids.size());
  for (std::size_t i = 0; i < frame.ids.size(); ++i) {
    Trail& trail = next[frame.ids[i]];
    if (auto old = trails_.find(frame.ids[i]); old != trails_.end()) trail = std::move(old->second);
    trail.push_back(frame.positions[i]);
    if (trail.size() > static_cast<std::size_t>(options_.trail_length)) trail.erase(trail.begin());
  }
  trails_ = std::move(next);
}

void PreviewWriter::write(const FrameData& frame) {
  std::vector<Trail> trails;
  if (options_.trail_length > 0) {
    update_trails(frame);
    trails.reserve(trails_.size());
    for (const auto& entry : trails_) trails.push_back(entry.second);
  }
  write_png(dir_ / preview_frame_name(frame.index), renderer_.render(frame, trails));
  frames_ = frame.index + 1;
}

void PreviewWriter::finish() {
  if (frames_ == 0) return;
  // Read back from disk: holding every frame for the sheet would grow with the run.
  std::vector<Image> chosen;
  for (const std::int64_t index : contact_sheet_frames(frames_)) chosen.push_back(read_png(dir_ / preview_frame_name(index)));
  write_png(dir_ / "preview.png", contact_sheet(chosen));
  if (options_.ffmpeg) encode_video(*options_.ffmpeg, dir_, options_.frames_per_second);
}

}  // namespace drape::preview
