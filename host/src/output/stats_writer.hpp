// DIR/stats.json: the run's metadata and one record per frame, for plots and for
// checking energy drift without reading the frames.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "output/frame_data.hpp"

namespace drape {

class StatsWriter {
 public:
  // precision as printed, e.g. "float64".
  StatsWriter(std::filesystem::path dir, std::string backend, std::string device,
              std::string precision);

  // Records a frame (serialised now; nothing is written until flush()). Throws
  // drape::Error(Failure) if stats.extra is not an object or reuses a standard key.
  void add(const FrameStats& stats);

  // Rewrites DIR/stats.json atomically with every frame added so far:
  // {"version": 1, "backend", "device", "precision", "frames": [records]}.
  // Non-finite numbers are written as null, so the file is always valid JSON.
  void flush() const;

  const std::filesystem::path& path() const { return path_; }
  std::size_t frame_count() const { return records_.size(); }

  // Checkpoints: the serialised records so far, and putting them back on resume.
  const std::vector<std::string>& records() const { return records_; }
  void restore_records(std::vector<std::string> records) { records_ = std::move(records); }

 private:
  std::filesystem::path path_;
  std::string header_;                // everything before the frame records
  std::vector<std::string> records_;  // one compact JSON object per frame
};

// One frame's record as written to stats.json (exposed for tests).
nlohmann::ordered_json stats_record(const FrameStats& stats);

}  // namespace drape
