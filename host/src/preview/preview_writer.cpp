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

namespace {

// The spool holds what rendering needs, in this process's own memory layout (it is
// written and read by the same process): per frame the particle count, then ids,
// positions and radii, then the triangle count and triangles.
template <typename T>
void put_vector(std::ofstream& out, const std::vector<T>& values) {
  const std::uint64_t n = values.size();
  out.write(reinterpret_cast<const char*>(&n), sizeof n);
  out.write(reinterpret_cast<const char*>(values.data()), static_cast<std::streamsize>(n * sizeof(T)));
}

template <typename T>
void get_vector(std::ifstream& in, std::vector<T>& values) {
  std::uint64_t n = 0;
  in.read(reinterpret_cast<char*>(&n), sizeof n);
  values.resize(in ? n : 0);
  in.read(reinterpret_cast<char*>(values.data()), static_cast<std::streamsize>(values.size() * sizeof(T)));
}

[[noreturn]] void spool_failed(const std::filesystem::path& path, const char* what) {
  throw Error(ExitCode::Failure, fmt::format("preview: cannot {} {} (is the disk full?)", what, path.string()));
}

}  // namespace

PreviewWriter::PreviewWriter(std::filesystem::path dir, const Scene& scene, PreviewOptions options)
    : dir_(std::move(dir)),
      scene_(scene),
      options_(std::move(options)),
      bounds_(initial_bounds(scene)),
      camera_(Renderer(scene_, bounds_, options_.width, options_.height).camera()),
      spool_path_(dir_ / "preview.spool") {
  spool_.open(spool_path_, std::ios::binary | std::ios::trunc);
  if (!spool_) spool_failed(spool_path_, "create");
}

void PreviewWriter::update_trails(const ParticleSnapshot& particles) {
  // Particles that died take their trails with them.
  std::unordered_map<std::int64_t, Trail> next;
  next.reserve(particles.ids.size());
  for (std::size_t i = 0; i < particles.ids.size(); ++i) {
    Trail& trail = next[particles.ids[i]];
    if (auto old = trails_.find(particles.ids[i]); old != trails_.end()) trail = std::move(old->second);
    trail.push_back(particles.positions[i]);
    if (trail.size() > static_cast<std::size_t>(options_.trail_length)) trail.erase(trail.begin());
  }
  trails_ = std::move(next);
}

void PreviewWriter::write(const ParticleSnapshot& particles, const FrameStamp& stamp) {
  if (stamp.index != static_cast<std::int64_t>(times_.size()))
    throw Error(ExitCode::Failure, fmt::format("internal: preview frame {} after {} frames", stamp.index, times_.size()));
  add_particles(bounds_, particles);
  put_vector(spool_, particles.ids);
  put_vector(spool_, particles.positions);
  put_vector(spool_, particles.radii);
  put_vector(spool_, particles.triangles);
  if (!spool_) spool_failed(spool_path_, "write");
  times_.push_back(stamp.time);
}

void PreviewWriter::finish() {
  spool_.close();
  if (!spool_) spool_failed(spool_path_, "write");
  if (times_.empty()) {
    std::filesystem::remove(spool_path_);
    return;
  }
  Bounds bounds = bounds_;
  add_floor_foot(bounds, scene_);  // of the whole run's centre
  const Renderer renderer(scene_, bounds, options_.width, options_.height);
  camera_ = renderer.camera();

  std::ifstream spool(spool_path_, std::ios::binary);
  ParticleSnapshot particles;
  for (std::size_t index = 0; index < times_.size(); ++index) {
    get_vector(spool, particles.ids);
    get_vector(spool, particles.positions);
    get_vector(spool, particles.radii);
    get_vector(spool, particles.triangles);
    if (!spool) spool_failed(spool_path_, "read back");
    std::vector<Trail> trails;
    if (options_.trail_length > 0) {
      update_trails(particles);
      trails.reserve(trails_.size());
      for (const auto& entry : trails_) trails.push_back(entry.second);
    }
    write_png(dir_ / preview_frame_name(static_cast<std::int64_t>(index)), renderer.render(particles, trails, times_[index]));
  }
  spool.close();
  std::filesystem::remove(spool_path_);

  // Read back from disk: holding every frame for the sheet would grow with the run.
  std::vector<Image> chosen;
  std::vector<std::string> labels;
  for (const std::int64_t index : contact_sheet_frames(static_cast<std::int64_t>(times_.size()))) {
    chosen.push_back(read_png(dir_ / preview_frame_name(index)));
    labels.push_back(time_label(times_[static_cast<std::size_t>(index)]));
  }
  write_png(dir_ / "preview.png", contact_sheet(chosen, labels));
  if (options_.ffmpeg) encode_video(*options_.ffmpeg, dir_, options_.frames_per_second);
}

}  // namespace drape::preview
