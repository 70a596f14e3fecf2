#include "cli/mpi_checkpoint.hpp"

#include "output/checkpoint_file.hpp"

namespace drape::cli {

namespace {
constexpr std::uint32_t kMpiRunTag = 0x4d525531;  // "MRU1"
}

std::string encode_mpi_checkpoint(const MpiResumePoint& p) {
  ByteWriter w;
  w.put(kMpiRunTag);
  const MpiRunRequest& q = p.request;
  for (const std::string* s : {&q.scene_path, &q.backend, &q.precision, &q.out_dir, &q.format}) w.put_string(*s);
  w.put<std::uint8_t>(q.steps.has_value());
  w.put<std::int64_t>(q.steps.value_or(0));
  for (bool b : {q.overwrite, q.quiet, q.verbose}) w.put<std::uint8_t>(b);
  w.put<std::uint8_t>(q.rebalance_threshold.has_value());
  w.put<double>(q.rebalance_threshold.value_or(0.0));
  w.put<std::int64_t>(q.checkpoint_every);
  for (const std::string* s : {&p.scene.text, &p.scene.name, &p.scene.base_dir}) w.put_string(*s);
  w.put<std::int64_t>(p.frame_index);
  w.put_vector(p.frame_times);
  w.put<double>(p.wall_seconds);
  w.put<std::uint64_t>(p.stats_records.size());
  for (const std::string& r : p.stats_records) w.put_string(r);
  w.put_string(p.simulation);
  return w.bytes();
}

MpiResumePoint decode_mpi_checkpoint(const std::string& payload, const std::string& what) {
  ByteReader r(payload, what);
  if (r.get<std::uint32_t>() != kMpiRunTag) r.fail("not the checkpoint of a decomposed run (mpirun -np N drape run)");
  MpiResumePoint p;
  MpiRunRequest& q = p.request;
  for (std::string* s : {&q.scene_path, &q.backend, &q.precision, &q.out_dir, &q.format}) *s = r.get_string();
  const bool has_steps = r.get<std::uint8_t>() != 0;
  const auto steps = r.get<std::int64_t>();
  if (has_steps) q.steps = steps;
  for (bool* b : {&q.overwrite, &q.quiet, &q.verbose}) *b = r.get<std::uint8_t>() != 0;
  const bool has_threshold = r.get<std::uint8_t>() != 0;
  const auto threshold = r.get<double>();
  if (has_threshold) q.rebalance_threshold = threshold;
  q.checkpoint_every = r.get<std::int64_t>();
  for (std::string* s : {&p.scene.text, &p.scene.name, &p.scene.base_dir}) *s = r.get_string();
  p.frame_index = r.get<std::int64_t>();
  p.frame_times = r.get_vector<double>();
  p.wall_seconds = r.get<double>();
  const auto records = r.get<std::uint64_t>();
  for (std::uint64_t k = 0; k < records; ++k) p.stats_records.push_back(r.get_string());
  p.simulation = r.get_string();
  if (!r.at_end()) r.fail("unexpected bytes after the payload");
  return p;
}

}  // namespace drape::cli
