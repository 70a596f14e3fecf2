// DIR/stats.json: the run's metadata and one record per frame, for plots and for
// checking energy drift without reading the frames.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "drape/scene.hpp"
#include "drape/simulation.hpp"

namespace drape {

// What stats.json says about the run as a whole (all as printed, e.g. precision
// "float64", integrator "rk4").
struct RunDescription {
  std::string scene;  // the scene's name (its "name" key, else the file's stem)
  std::string drape_version;
  std::string integrator;
  std::string backend, device, precision;
};

// The keys a frame record has beyond the ones every record has: only those the scene
// produces (a run without contacts has no "contacts"), so a reader can tell "none
// counted" from "not counted".
struct OptionalStatsKeys {
  bool cg = false;              // cg_iterations, cg_residual, cg_failures (implicit Euler)
  bool rejected_steps = false;  // adaptive steps
  bool contacts = false;        // contacts, broad_phase_builds
  bool fluid = false;           // density_error {average, max}, pressure_iterations
};
OptionalStatsKeys optional_stats_keys(const Scene& scene);

class StatsWriter {
 public:
  StatsWriter(std::filesystem::path dir, const RunDescription& run, OptionalStatsKeys keys);

  // Records a frame (serialised now; nothing is written until flush()). `extra`: keys
  // appended to the record by a caller that knows more than SimulationStats (the
  // decomposed run's "decomposition").
  void add(const SimulationStats& stats, const nlohmann::ordered_json& extra = nlohmann::ordered_json::object());

  // Rewrites DIR/stats.json atomically with every frame added so far:
  // {"version": 1, "scene", "drape_version", "integrator", "backend", "device",
  //  "precision", "wall_seconds", "frames": [records]}, wall_seconds being the run's
  // wall-clock time so far. Non-finite numbers are written as null, so the file is
  // always valid JSON.
  void flush(double wall_seconds) const;

  const std::filesystem::path& path() const { return path_; }
  std::size_t frame_count() const { return records_.size(); }

  // Checkpoints: the serialised records so far, and putting them back on resume.
  const std::vector<std::string>& records() const { return records_; }
  void restore_records(std::vector<std::string> records) { records_ = std::move(records); }

 private:
  std::filesystem::path path_;
  OptionalStatsKeys keys_;
  std::string header_;                // everything before wall_seconds
  std::vector<std::string> records_;  // one compact JSON object per frame
};

// One frame's record as written to stats.json (exposed for tests).
nlohmann::ordered_json stats_record(const SimulationStats& stats, OptionalStatsKeys keys);

}  // namespace drape
