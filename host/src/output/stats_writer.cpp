#include "output/stats_writer.hpp"

#include <fmt/format.h>

#include "output/atomic_file.hpp"

namespace drape {
namespace {

// Device names come from drivers; invalid UTF-8 there must not abort a run.
std::string dump_json(const nlohmann::ordered_json& value) {
  return value.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

}  // namespace

OptionalStatsKeys optional_stats_keys(const Scene& scene) {
  OptionalStatsKeys keys;
  keys.cg = scene.time.integrator == Integrator::ImplicitEuler;
  keys.rejected_steps = scene.time.adaptive.enabled;
  keys.contacts = scene.contacts.enabled;
  keys.fluid = !scene.fluids.empty();
  return keys;
}

nlohmann::ordered_json stats_record(const SimulationStats& stats, OptionalStatsKeys keys) {
  // ordered_json keeps the keys in the order listed here, which reads better than
  // alphabetical. nlohmann writes non-finite doubles as null and finite ones in
  // shortest round-trip form.
  nlohmann::ordered_json record;
  record["step"] = stats.step;
  record["time"] = stats.time;
  record["dt"] = stats.dt;
  record["kinetic_energy"] = stats.kinetic_energy;
  record["potential_energy"] = stats.potential_energy;
  record["momentum"] = {stats.momentum[0], stats.momentum[1], stats.momentum[2]};
  record["max_speed"] = stats.max_speed;
  record["particles"] = stats.particles;
  record["force_evaluations"] = stats.force_evaluations;
  nlohmann::ordered_json stages = nlohmann::ordered_json::object();
  for (const auto& [stage, seconds] : stats.stage_seconds) {
    // A stage timed in several pieces adds up.
    stages[stage] = stages.contains(stage) ? stages[stage].get<double>() + seconds : seconds;
  }
  record["stage_seconds"] = std::move(stages);
  if (keys.cg) {  // since the last frame
    record["cg_iterations"] = stats.cg_iterations;
    record["cg_residual"] = stats.cg_residual;
    record["cg_failures"] = stats.cg_failures;
  }
  if (keys.rejected_steps) record["rejected_steps"] = stats.rejected_steps;  // cumulative
  if (keys.contacts) {
    record["contacts"] = stats.contacts;                      // pairs found by the last broad phase
    record["broad_phase_builds"] = stats.broad_phase_builds;  // since the last frame
  }
  if (keys.fluid) {  // since the last frame
    record["density_error"] = {{"average", stats.density_error_average}, {"max", stats.density_error_max}};
    record["pressure_iterations"] = stats.pressure_iterations;
  }
  return record;
}

StatsWriter::StatsWriter(std::filesystem::path dir, const RunDescription& run, OptionalStatsKeys keys)
    : path_(std::move(dir) / "stats.json"), keys_(keys) {
  header_ = fmt::format(
      "{{\n  \"version\": 1,\n  \"scene\": {},\n  \"drape_version\": {},\n  \"integrator\": {},\n"
      "  \"backend\": {},\n  \"device\": {},\n  \"precision\": {},\n",
      dump_json(run.scene), dump_json(run.drape_version), dump_json(run.integrator), dump_json(run.backend),
      dump_json(run.device), dump_json(run.precision));
}

void StatsWriter::add(const SimulationStats& stats, const nlohmann::ordered_json& extra) {
  nlohmann::ordered_json record = stats_record(stats, keys_);
  for (const auto& [key, value] : extra.items()) record[key] = value;
  records_.push_back(dump_json(record));
}

void StatsWriter::flush(double wall_seconds) const {
  // Written by hand around pre-serialised records: one frame per line stays readable
  // and a flush does not re-serialise the whole history.
  AtomicFileWriter file(path_);
  file.write(header_);
  file.write(fmt::format("  \"wall_seconds\": {},\n", dump_json(wall_seconds)));
  if (records_.empty()) {
    file.write("  \"frames\": []\n}\n");
  } else {
    file.write("  \"frames\": [\n");
    for (std::size_t i = 0; i < records_.size(); ++i) {
      file.write("    ");
      file.write(records_[i]);
      file.write(i + 1 < records_.size() ? ",\n" : "\n");
    }
    file.write("  ]\n}\n");
  }
  file.commit();
}

}  // namespace drape
