#include "output/rank_checkpoints.hpp"

#include <fmt/format.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "drape/error.hpp"
#include "output/atomic_file.hpp"

namespace drape {

namespace fs = std::filesystem;

fs::path rank_checkpoint_path(const fs::path& dir, int rank, std::int64_t step) {
  return dir / fmt::format("checkpoint.rank{}.step{}.bin", rank, step);
}

void write_rank_manifest(const fs::path& dir, const RankManifest& m) {
  nlohmann::ordered_json j;
  j["format"] = "drape decomposed checkpoint";
  j["version"] = 1;
  j["ranks"] = m.ranks;
  j["step"] = m.step;
  write_file_atomically(dir / kRankManifestName, j.dump(2) + "\n", Durability::Durable);
}

bool has_rank_manifest(const fs::path& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir / kRankManifestName, ec);
}

RankManifest read_rank_manifest(const fs::path& dir) {
  const fs::path path = dir / kRankManifestName;
  auto fail = [&](const std::string& why) -> void {
    throw Error(ExitCode::BadInput, fmt::format("checkpoint {}: {}", path.string(), why));
  };
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("no such file (not the folder of a checkpointed run over several MPI ranks)");
  std::ostringstream text;
  text << in.rdbuf();
  const nlohmann::json j = nlohmann::json::parse(text.str(), nullptr, false);
  if (j.is_discarded() || !j.is_object()) fail("not valid JSON");
  RankManifest m;
  if (!j.contains("ranks") || !j["ranks"].is_number_integer() || j["ranks"].get<int>() < 2)
    fail("\"ranks\" must be an integer >= 2");
  if (!j.contains("step") || !j["step"].is_number_integer() || j["step"].get<std::int64_t>() < 0)
    fail("\"step\" must be an integer >= 0");
  m.ranks = j["ranks"].get<int>();
  m.step = j["step"].get<std::int64_t>();
  return m;
}

void remove_other_rank_checkpoints(const fs::path& dir, int rank, std::int64_t keep_step) {
  const std::string prefix = fmt::format("checkpoint.rank{}.step", rank);
  const std::string keep = rank_checkpoint_path(dir, rank, keep_step).filename().string();
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) == 0 && name.size() > 4 && name.compare(name.size() - 4, 4, ".bin") == 0 && name != keep)
      fs::remove(entry.path(), ec);
  }
}

}  // namespace drape
