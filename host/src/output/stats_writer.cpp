#include "output/stats_writer.hpp"

#include <fmt/format.h>

#include "drape/error.hpp"
#include "output/atomic_file.hpp"

namespace drape {
namespace {

// Device names come from drivers; invalid UTF-8 there must not abort a run.
std::string dump_json(const nlohmann::ordered_json& value) {
  return value.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

}  // namespace

nlohmann::ordered_json stats_record(const FrameStats& stats) {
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

  if (stats.extra.is_null()) return record;
  if (!stats.extra.is_object()) {
    throw Error(ExitCode::Failure, fmt::format("internal: stats extra for step {} is not an object",
                                               stats.step));
  }
  for (const auto& [key, value] : stats.extra.items()) {
    if (record.contains(key)) {
      throw Error(ExitCode::Failure,
                  fmt::format("internal: stats extra key \"{}\" clashes with a standard key", key));
    }
    record[key] = value;
  }
  return record;
}

StatsWriter::StatsWriter(std::filesystem::path dir, std::string backend, std::string device,
                         std::string precision)
    : path_(std::move(dir) / "stats.json") {
  header_ = fmt::format("{{\n  \"version\": 1,\n  \"backend\": {},\n  \"device\": {},\n  \"precision\": {},\n",
                        dump_json(backend), dump_json(device), dump_json(precision));
}

void StatsWriter::add(const FrameStats& stats) { records_.push_back(dump_json(stats_record(stats))); }

void StatsWriter::flush() const {
  // Written by hand around pre-serialised records: one frame per line stays readable
  // and a flush does not re-serialise the whole history.
  AtomicFileWriter file(path_);
  file.write(header_);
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
