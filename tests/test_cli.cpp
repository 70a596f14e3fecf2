// The `drape` binary end to end (cpu backend, tiny runs): exit codes, what it writes,
// refusing to clobber output, instability reports, determinism, info/validate, SIGINT.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

namespace fs = std::filesystem;

namespace {

const std::string kDrape = DRAPE_CLI_PATH;

class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    std::random_device rd;
    path_ = fs::temp_directory_path() / ("drape_test_cli_" + std::to_string(::getpid()) + "_" +
                                         std::to_string(counter++) + "_" + std::to_string(rd()));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }
  fs::path operator/(const std::string& name) const { return path_ / name; }

 private:
  fs::path path_;
};

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void write_file(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

struct CliResult {
  int code = -1;
  std::string out, err;
};

// Runs `drape ARGS` through the shell, capturing stdout and stderr.
CliResult drape(const TempDir& dir, const std::string& args) {
  static std::atomic<int> n{0};
  const int k = n++;
  const fs::path out = dir / ("cli_stdout_" + std::to_string(k)), err = dir / ("cli_stderr_" + std::to_string(k));
  const std::string cmd = quote(kDrape) + " " + args + " >" + quote(out.string()) + " 2>" + quote(err.string());
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 1000 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  r.out = read_file(out);
  r.err = read_file(err);
  fs::remove(out);
  fs::remove(err);
  return r;
}

// Every regular file of a folder: name -> bytes.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.is_regular_file()) files[entry.path().filename().string()] = read_file(entry.path());
  return files;
}

// A small valid scene: two particles on a spring, a floor, an emitter.
const char* kSmallScene = R"({
  "name": "small",
  "time": { "dt": 0.005, "steps": 12, "output_every": 3, "integrator": "verlet" },
  "gravity": [0, -9.81, 0],
  "particles": [ { "positions": [[0, 0.5, 0], [0.3, 0.5, 0], [0.1, 0.2, 0.1]], "mass": 0.1, "radius": 0.02 } ],
  "springs": [ { "a": 0, "b": 1, "stiffness": 50, "damping": 0.1 } ],
  "planes": [ { "point": [0, 0, 0], "normal": [0, 1, 0], "restitution": 0.5, "friction": 0.2 } ],
  "emitters": [ { "position": [0, 0.1, 0], "direction": [0, 1, 0], "speed": 1, "spread_deg": 30,
                  "rate": 400, "lifetime": 1, "max_particles": 50, "mass": 0.001, "radius": 0.005, "seed": 3 } ]
})";

// Explicit Euler on a very stiff spring: |1 + h λ| > 1 for every h, here by far.
const char* kUnstableScene = R"({
  "name": "unstable",
  "time": { "dt": 0.01, "steps": 200, "integrator": "explicit_euler" },
  "gravity": [0, 0, 0],
  "particles": [ { "positions": [[0, 0, 0], [1, 0, 0]], "velocities": [[0, 0, 0], [0.1, 0, 0]],
                   "mass": 0.001, "radius": 0 } ],
  "springs": [ { "a": 0, "b": 1, "stiffness": 1e6 } ]
})";

// One PLY frame as drape writes it (binary little endian: x y z vx vy vz radius, int id).
struct PlyFrame {
  std::vector<std::array<double, 7>> values;
  std::vector<std::int32_t> ids;
};

PlyFrame read_ply(const fs::path& p) {
  const std::string bytes = read_file(p);
  PlyFrame f;
  const std::string end = "end_header\n";
  const auto header_end = bytes.find(end);
  if (header_end == std::string::npos) throw std::runtime_error("no PLY header in " + p.string());
  const std::string header = bytes.substr(0, header_end);
  if (header.find("format binary_little_endian 1.0") == std::string::npos)
    throw std::runtime_error("unexpected PLY format in " + p.string());
  const auto vpos = header.find("element vertex ");
  if (vpos == std::string::npos) throw std::runtime_error("no vertex count in " + p.string());
  const std::size_t count = std::stoul(header.substr(vpos + 15));
  std::size_t at = header_end + end.size();
  constexpr std::size_t kRecord = 7 * 8 + 4;
  if (bytes.size() < at + count * kRecord) throw std::runtime_error("truncated PLY " + p.string());
  for (std::size_t i = 0; i < count; ++i, at += kRecord) {
    std::array<double, 7> v{};
    std::memcpy(v.data(), bytes.data() + at, 7 * 8);  // the test hosts are little endian
    std::int32_t id = 0;
    std::memcpy(&id, bytes.data() + at + 56, 4);
    f.values.push_back(v);
    f.ids.push_back(id);
  }
  return f;
}

std::vector<fs::path> frame_files(const fs::path& dir, const std::string& ext) {
  std::vector<fs::path> frames;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("frame_", 0) == 0 && entry.path().extension() == ext) frames.push_back(entry.path());
  }
  std::sort(frames.begin(), frames.end());
  return frames;
}

// ---- a valid run ------------------------------------------------------------------------

TEST(Cli, SmallSceneRunsAndWritesFramesAndStats) {
  TempDir tmp;
  write_file(tmp / "small.json", kSmallScene);
  const fs::path out = tmp / "out";
  const auto r = drape(tmp, "run " + quote((tmp / "small.json").string()) + " --backend cpu --quiet --out " +
                                quote(out.string()));
  ASSERT_EQ(r.code, 0) << r.err;
  // 12 steps, a frame every 3, plus the initial one: frames 0..4.
  const auto frames = frame_files(out, ".ply");
  ASSERT_EQ(frames.size(), 5u);
  for (int i = 0; i < 5; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06d.ply", i);
    EXPECT_EQ(frames[static_cast<std::size_t>(i)].filename().string(), name);
    const PlyFrame f = read_ply(frames[static_cast<std::size_t>(i)]);
    ASSERT_GE(f.ids.size(), 3u);
    EXPECT_TRUE(std::is_sorted(f.ids.begin(), f.ids.end()));
  }
  ASSERT_TRUE(fs::exists(out / "stats.json"));
  const auto stats = nlohmann::json::parse(read_file(out / "stats.json"));
  ASSERT_TRUE(stats.contains("frames"));
  ASSERT_EQ(stats["frames"].size(), 5u);
  EXPECT_EQ(stats["frames"].back()["step"].get<int>(), 12);
  EXPECT_EQ(stats["backend"].get<std::string>(), "cpu");
  // The run's description: the scene's "name" key, the integrator it asks for, the
  // version `drape --version` prints, and a wall time.
  EXPECT_EQ(stats["scene"].get<std::string>(), "small");
  EXPECT_EQ(stats["integrator"].get<std::string>(), "verlet");
  EXPECT_EQ(stats["precision"].get<std::string>(), "float64");
  const auto version = drape(tmp, "--version");
  ASSERT_EQ(version.code, 0);
  EXPECT_EQ("drape " + stats["drape_version"].get<std::string>() + "\n", version.out);
  ASSERT_TRUE(stats["wall_seconds"].is_number());
  EXPECT_GT(stats["wall_seconds"].get<double>(), 0.0);
  // The last frame holds the emitted particles too: 12 steps of 5 ms at 400/s = 24.
  EXPECT_EQ(stats["frames"].back()["particles"].get<int>(), 3 + 24);
  EXPECT_EQ(read_ply(frames.back()).ids.size(), 27u);
}

TEST(Cli, CsvRowsAreSortedById) {
  TempDir tmp;
  write_file(tmp / "small.json", kSmallScene);
  const fs::path out = tmp / "out";
  const auto r = drape(tmp, "run " + quote((tmp / "small.json").string()) + " --backend cpu --quiet --format csv --out " +
                                quote(out.string()));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto frames = frame_files(out, ".csv");
  ASSERT_EQ(frames.size(), 5u);
  for (const auto& frame : frames) {
    std::istringstream in(read_file(frame));
    std::string line;
    ASSERT_TRUE(std::getline(in, line));
    EXPECT_EQ(line, "id,x,y,z,vx,vy,vz,radius");
    std::vector<long> ids;
    while (std::getline(in, line)) {
      ASSERT_EQ(std::count(line.begin(), line.end(), ','), 7) << line;
      ids.push_back(std::stol(line.substr(0, line.find(','))));
      // The scene's two radii: its particles' and its emitter's.
      const double radius = std::stod(line.substr(line.rfind(',') + 1));
      EXPECT_TRUE(radius == 0.02 || radius == 0.005) << line;
    }
    ASSERT_GE(ids.size(), 3u) << frame;
    for (std::size_t i = 1; i < ids.size(); ++i) EXPECT_LT(ids[i - 1], ids[i]) << frame << " not sorted by id";
  }
}

TEST(Cli, SummarySaysWhatWasWritten) {
  TempDir tmp;
  write_file(tmp / "small.json", kSmallScene);
  const std::string scene = quote((tmp / "small.json").string()) + " --backend cpu --out ";
  const auto none = drape(tmp, "run " + scene + quote((tmp / "none").string()) + " --format none");
  ASSERT_EQ(none.code, 0) << none.err;
  EXPECT_EQ(none.out.find("frame"), std::string::npos) << none.out;
  EXPECT_NE(none.out.find("stats.json written to"), std::string::npos) << none.out;
  EXPECT_TRUE(frame_files(tmp / "none", ".ply").empty());

  const auto ply = drape(tmp, "run " + scene + quote((tmp / "ply").string()));
  ASSERT_EQ(ply.code, 0) << ply.err;
  const std::string count = std::to_string(frame_files(tmp / "ply", ".ply").size());
  EXPECT_NE(ply.out.find(count + " ply frame(s), stats.json written to"), std::string::npos) << ply.out;
}

TEST(Cli, PreviewOptionsWithoutPreviewAreRefused) {
  TempDir tmp;
  for (const std::string option : {"--trails 3", "--preview-size 64x48"}) {
    const fs::path out = tmp / "out";
    const auto r = drape(tmp, "run --steps 3 --quiet " + option + " --out " + quote(out.string()));
    EXPECT_EQ(r.code, 2) << option;
    const std::string name = option.substr(0, option.find(' '));
    EXPECT_NE(r.err.find(name), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("add --preview"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out)) << option;  // refused before anything was written
  }
}

// ---- malformed scenes -----------------------------------------------------------------------

TEST(Cli, MalformedScenesExitTwoNamingTheKey) {
  struct Bad {
    const char* what;
    std::string json;
    std::vector<std::string> paths;  // stderr must name one of these
  };
  const std::string p = R"("particles": [ { "positions": [[0, 1, 0], [1, 1, 0]], "mass": 1, "radius": 0.1 } ])";
  const std::vector<Bad> cases = {
      {"dt of the wrong type", R"({"time": {"dt": "0.01", "steps": 5}})", {"time.dt"}},
      {"dt = 0", R"({"time": {"dt": 0, "steps": 5}})", {"time.dt"}},
      {"dt < 0", R"({"time": {"dt": -0.01, "steps": 5}})", {"time.dt"}},
      {"dt = 1e400", R"({"time": {"dt": 1e400, "steps": 5}})", {"time.dt"}},
      {"dt missing", R"({"time": {"steps": 5}})", {"time.dt"}},
      {"time missing", R"({"gravity": [0, 0, 0]})", {"time"}},
      {"mass missing", R"({"time": {"dt": 0.01, "steps": 5}, "particles": [{"positions": [[0, 1, 0]], "radius": 0}]})",
       {"particles[0].mass"}},
      {"unknown top-level key", R"({"time": {"dt": 0.01, "steps": 5}, "gravty": [0, -9.81, 0]})", {"gravty"}},
      {"unknown nested key", R"({"time": {"dt": 0.01, "steps": 5, "stpes": 3}})", {"time.stpes"}},
      {"spring to a missing particle",
       R"({"time": {"dt": 0.01, "steps": 5}, )" + p + R"(, "springs": [{"a": 0, "b": 2, "stiffness": 1}]})",
       {"springs[0].b"}},
      {"zero plane normal", R"({"time": {"dt": 0.01, "steps": 5}, "planes": [{"point": [0, 0, 0], "normal": [0, 0, 0]}]})",
       {"planes[0].normal"}},
      {"both steps and duration", R"({"time": {"dt": 0.01, "steps": 5, "duration": 1}})",
       {"time.steps", "time.duration"}},
      {"fractional steps", R"({"time": {"dt": 0.01, "steps": 2.5}})", {"time.steps"}},
      {"2-component position", R"({"time": {"dt": 0.01, "steps": 5}, "particles": [{"positions": [[0, 1]], "mass": 1, "radius": 0}]})",
       {"particles[0].positions[0]"}},
      {"gravity of the wrong type", R"({"time": {"dt": 0.01, "steps": 5}, "gravity": "down"})", {"gravity"}},
      {"unknown integrator", R"({"time": {"dt": 0.01, "steps": 5, "integrator": "leapfrog"}})", {"time.integrator"}},
      {"restitution out of range",
       R"({"time": {"dt": 0.01, "steps": 5}, "planes": [{"point": [0, 0, 0], "normal": [0, 1, 0], "restitution": 1.5}]})",
       {"planes[0].restitution"}},
      {"negative sphere radius", R"({"time": {"dt": 0.01, "steps": 5}, "spheres": [{"center": [0, 0, 0], "radius": -1}]})",
       {"spheres[0].radius"}},
      {"max_particles 0",
       R"({"time": {"dt": 0.01, "steps": 5}, "emitters": [{"rate": 10, "max_particles": 0, "mass": 1}]})",
       {"emitters[0].max_particles"}},
      {"too many velocities",
       R"({"time": {"dt": 0.01, "steps": 5}, "particles": [{"positions": [[0, 1, 0]], "velocities": [[0, 0, 0], [1, 1, 1]], "mass": 1, "radius": 0}]})",
       {"particles[0].velocities"}},
  };
  TempDir tmp;
  int k = 0;
  for (const Bad& c : cases) {
    SCOPED_TRACE(c.what);
    const fs::path scene = tmp / ("bad_" + std::to_string(k++) + ".json");
    write_file(scene, c.json);
    const fs::path out = tmp / ("out_" + std::to_string(k));
    const auto r = drape(tmp, "run " + quote(scene.string()) + " --backend cpu --quiet --out " + quote(out.string()));
    EXPECT_EQ(r.code, 2) << r.err;
    bool named = false;
    for (const auto& path : c.paths) named = named || r.err.find(path + ":") != std::string::npos;
    EXPECT_TRUE(named) << "stderr does not name " << c.paths[0] << ": " << r.err;
    EXPECT_FALSE(fs::exists(out) && !fs::is_empty(out)) << "a refused scene wrote output";
    const auto v = drape(tmp, "validate " + quote(scene.string()));
    EXPECT_EQ(v.code, 2) << v.err;
  }
}

TEST(Cli, ValidateGoodAndBadScene) {
  TempDir tmp;
  write_file(tmp / "good.json", kSmallScene);
  write_file(tmp / "bad.json", R"({"time": {"dt": -1, "steps": 5}})");
  const auto good = drape(tmp, "validate " + quote((tmp / "good.json").string()));
  EXPECT_EQ(good.code, 0) << good.err;
  EXPECT_NE(good.out.find("3 particle(s)"), std::string::npos) << good.out;
  const auto bad = drape(tmp, "validate " + quote((tmp / "bad.json").string()));
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("time.dt"), std::string::npos) << bad.err;
  const auto missing = drape(tmp, "validate " + quote((tmp / "no_such_file.json").string()));
  EXPECT_EQ(missing.code, 2) << missing.err;
}

// A fluid block holds one particle per spacing³ cell: 0.3 x 0.2 x 0.2 m at 0.1 m is 3 x 2 x 2.
TEST(Cli, ValidateCountsFluidParticles) {
  TempDir tmp;
  write_file(tmp / "fluid.json", R"({"time": {"dt": 0.001, "steps": 5}, "planes": [{"point": [0, 0, 0], "normal": [0, 1, 0]}],
    "fluids": [{"block": {"min": [0, 0, 0], "max": [0.3, 0.2, 0.2]}, "spacing": 0.1}]})");
  const auto r = drape(tmp, "validate " + quote((tmp / "fluid.json").string()));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("1 fluid(s) of 12 particles"), std::string::npos) << r.out;
}

TEST(Cli, BogusBackendIsBadUsage) {
  TempDir tmp;
  write_file(tmp / "small.json", kSmallScene);
  const fs::path out = tmp / "out";
  const auto r = drape(tmp, "run " + quote((tmp / "small.json").string()) + " --backend bogus --out " + quote(out.string()));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("backend"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out / "stats.json"));
}

// Counts and lengths out of range are bad usage, and the message says what to give.
TEST(Cli, NumbersOutOfRangeNameTheOptionAndWhatItTakes) {
  TempDir tmp;
  write_file(tmp / "small.json", kSmallScene);
  const fs::path out = tmp / "out";
  const std::string run = "run " + quote((tmp / "small.json").string()) + " --out " + quote(out.string()) + " ";
  struct Row {
    const char* args;
    const char* shown;
  };
  for (const Row& row : {Row{"--steps 0", "--steps: must be >= 1, got 0"}, Row{"--steps -5", "--steps: must be >= 1, got -5"},
                         Row{"--steps 2.5", "--steps: must be a whole number >= 1, got 2.5"},
                         Row{"--checkpoint-every 0", "--checkpoint-every: must be >= 1, got 0"},
                         Row{"--surface-cell 0", "--surface-cell: must be a finite number > 0, got 0"},
                         Row{"--surface-cell nan", "--surface-cell: must be a finite number > 0, got nan"}}) {
    SCOPED_TRACE(row.args);
    const auto r = drape(tmp, run + row.args);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find(row.shown), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out / "stats.json"));
  }
}

// ---- output folder --------------------------------------------------------------------------

TEST(Cli, RefusesToOverwriteDrapeOutputUnlessAsked) {
  TempDir tmp;
  write_file(tmp / "small.json", kSmallScene);
  const fs::path out = tmp / "out";
  const std::string run = "run " + quote((tmp / "small.json").string()) + " --backend cpu --quiet --out " + quote(out.string());
  ASSERT_EQ(drape(tmp, run).code, 0);
  write_file(out / "notes.txt", "the user's own file\n");
  fs::create_directories(out / "mine");
  write_file(out / "mine" / "frame_000000.ply", "not drape's: inside a subfolder\n");
  const auto before = snapshot(out);
  ASSERT_GE(before.size(), 7u);

  const auto refused = drape(tmp, run);
  EXPECT_EQ(refused.code, 2);
  EXPECT_NE(refused.err.find("--overwrite"), std::string::npos) << refused.err;
  EXPECT_EQ(snapshot(out), before) << "a refused run changed the folder";

  // --overwrite with a shorter run: the old frames past its end must not linger.
  write_file(tmp / "short.json", std::string(kSmallScene).replace(std::string(kSmallScene).find("\"steps\": 12"), 11,
                                                                   "\"steps\": 3"));
  const auto again = drape(tmp, "run " + quote((tmp / "short.json").string()) +
                                    " --backend cpu --quiet --overwrite --out " + quote(out.string()));
  EXPECT_EQ(again.code, 0) << again.err;
  const auto after = snapshot(out);
  EXPECT_EQ(after.at("notes.txt"), "the user's own file\n");
  EXPECT_EQ(read_file(out / "mine" / "frame_000000.ply"), "not drape's: inside a subfolder\n");
  EXPECT_EQ(frame_files(out, ".ply").size(), 2u) << "stale frames of the earlier run are left";
  EXPECT_EQ(nlohmann::json::parse(after.at("stats.json"))["frames"].size(), 2u);
}

// ---- instability --------------------------------------------------------------------------

TEST(Cli, UnstableRunExitsThreeNamingStepParticleAndRemedy) {
  TempDir tmp;
  write_file(tmp / "unstable.json", kUnstableScene);
  const fs::path out = tmp / "out";
  const auto r = drape(tmp, "run " + quote((tmp / "unstable.json").string()) + " --backend cpu --quiet --out " +
                                quote(out.string()));
  ASSERT_EQ(r.code, 3) << r.err;
  const auto step_at = r.err.find("step ");
  ASSERT_NE(step_at, std::string::npos) << r.err;
  const long bad_step = std::stol(r.err.substr(step_at + 5));
  EXPECT_GT(bad_step, 0);
  EXPECT_LT(bad_step, 200) << "it should blow up long before the end";
  EXPECT_TRUE(r.err.find("particle 0") != std::string::npos || r.err.find("particle 1") != std::string::npos) << r.err;
  EXPECT_NE(r.err.find("time.dt"), std::string::npos) << "no remedy suggested: " << r.err;
  EXPECT_NE(r.err.find("implicit_euler"), std::string::npos) << r.err;

  // Frames up to the blow-up only, all finite; stats.json parses and stops there too.
  const auto frames = frame_files(out, ".ply");
  ASSERT_FALSE(frames.empty());
  EXPECT_LE(static_cast<long>(frames.size()), bad_step) << "a frame was written at or after step " << bad_step;
  for (const auto& f : frames)
    for (const auto& v : read_ply(f).values)
      for (double x : v) ASSERT_TRUE(std::isfinite(x)) << f;
  const auto stats = nlohmann::json::parse(read_file(out / "stats.json"));
  ASSERT_EQ(stats["frames"].size(), frames.size());
  EXPECT_LT(stats["frames"].back()["step"].get<long>(), bad_step);
}

TEST(Cli, HugeStepIsUnstableToo) {
  TempDir tmp;
  // A pendulum-like spring at dt = 10 s with explicit Euler: runs away at once.
  std::string scene = kUnstableScene;
  scene.replace(scene.find("\"stiffness\": 1e6"), 16, "\"stiffness\": 1");
  scene.replace(scene.find("\"dt\": 0.01"), 10, "\"dt\": 1e4");
  write_file(tmp / "huge.json", scene);
  const fs::path out = tmp / "out";
  const auto r = drape(tmp, "run " + quote((tmp / "huge.json").string()) + " --backend cpu --quiet --out " +
                                quote(out.string()));
  ASSERT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("unstable"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("time.dt"), std::string::npos) << r.err;
  const auto step_at = r.err.find("step ");
  ASSERT_NE(step_at, std::string::npos) << r.err;
  const long bad_step = std::stol(r.err.substr(step_at + 5));
  const auto frames = frame_files(out, ".ply");
  EXPECT_LE(static_cast<long>(frames.size()), bad_step);
  for (const auto& f : frames)
    for (const auto& v : read_ply(f).values)
      for (double x : v) ASSERT_TRUE(std::isfinite(x)) << f;
}

// ---- determinism ----------------------------------------------------------------------------

// stats.json without what a clock measured: the stage times and the run's wall time.
nlohmann::json without_timings(nlohmann::json stats) {
  for (auto& frame : stats["frames"]) frame.erase("stage_seconds");
  stats.erase("wall_seconds");
  return stats;
}

TEST(Cli, SameRunTwiceIsByteIdentical) {
  TempDir tmp;
  // The default scene (emitters, drag, a plane and a sphere), 60 steps = 4 frames.
  const fs::path a = tmp / "a", b = tmp / "b";
  const std::string common = "run --backend cpu --quiet --steps 60 --out ";
  ASSERT_EQ(drape(tmp, common + quote(a.string())).code, 0);
  ASSERT_EQ(drape(tmp, common + quote(b.string())).code, 0);
  const auto fa = snapshot(a), fb = snapshot(b);
  ASSERT_EQ(fa.size(), fb.size());
  ASSERT_GE(fa.size(), 3u);
  for (const auto& [name, bytes] : fa) {
    ASSERT_TRUE(fb.count(name)) << name;
    if (name == "stats.json") {
      const auto sa = nlohmann::json::parse(bytes), sb = nlohmann::json::parse(fb.at(name));
      EXPECT_EQ(without_timings(sa), without_timings(sb));
      EXPECT_TRUE(sa["frames"][0].contains("stage_seconds"));
      EXPECT_TRUE(sa["wall_seconds"].is_number());
    } else {
      EXPECT_TRUE(bytes == fb.at(name)) << name << " differs between two identical runs";
    }
  }
  // Not trivially identical: particles were emitted and moved.
  EXPECT_GT(read_ply(a / "frame_000001.ply").ids.size(), 10u);
}

// ---- info -------------------------------------------------------------------------------------

TEST(Cli, InfoJsonListsEveryBackend) {
  TempDir tmp;
  const auto r = drape(tmp, "info --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto info = nlohmann::json::parse(r.out);
  ASSERT_TRUE(info["backends"].is_array());
  std::set<std::string> names;
  for (const auto& b : info["backends"]) {
    const std::string name = b.at("name").get<std::string>();
    names.insert(name);
    ASSERT_TRUE(b.at("available").is_boolean()) << name;
    ASSERT_TRUE(b.at("devices").is_array()) << name;
    ASSERT_TRUE(b.at("reason").is_string()) << name;
    if (b["available"].get<bool>()) EXPECT_FALSE(b["devices"].empty()) << name << " available without a device";
    else EXPECT_FALSE(b["reason"].get<std::string>().empty()) << name << " unavailable without a reason";
  }
  EXPECT_EQ(names, (std::set<std::string>{"cpu", "opencl", "cuda"}));
  EXPECT_TRUE(info["backends"][0]["available"].get<bool>()) << "the cpu backend is always there";
}

// ---- SIGINT -----------------------------------------------------------------------------------

TEST(Cli, SigintStopsWithExit130AndValidStats) {
  TempDir tmp;
  const fs::path out = tmp / "out";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    if (devnull >= 0) {
      ::dup2(devnull, 1);
      ::dup2(devnull, 2);
    }
    ::execl(kDrape.c_str(), kDrape.c_str(), "run", "--backend", "cpu", "--quiet", "--steps", "10000000", "--format",
            "none", "--out", out.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // stats.json is first written after the handler is installed: wait for it, then a bit.
  const auto start = std::chrono::steady_clock::now();
  while (!fs::exists(out / "stats.json") && std::chrono::steady_clock::now() - start < std::chrono::seconds(10))
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, WNOHANG), 0) << "drape ended before SIGINT";
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  EXPECT_EQ(WEXITSTATUS(status), 130);
  nlohmann::json stats;
  ASSERT_NO_THROW(stats = nlohmann::json::parse(read_file(out / "stats.json")));
  ASSERT_TRUE(stats["frames"].is_array());
  EXPECT_GE(stats["frames"].size(), 1u);
}

}  // namespace

// ---- --surface (fluid scenes) ---------------------------------------------------------------

namespace {

// A surface PLY as drape writes it: float64 vertices, uchar-counted int32 triangles.
struct SurfacePly {
  std::vector<std::array<double, 3>> vertices;
  std::vector<std::array<std::int32_t, 3>> triangles;
};
SurfacePly read_surface(const fs::path& p) {
  const std::string bytes = read_file(p), end = "end_header\n";
  const auto header_end = bytes.find(end);
  if (header_end == std::string::npos) throw std::runtime_error("no PLY header in " + p.string());
  const std::string header = bytes.substr(0, header_end);
  const std::size_t nv = std::stoul(header.substr(header.find("element vertex ") + 15));
  const std::size_t nf = std::stoul(header.substr(header.find("element face ") + 13));
  std::size_t at = header_end + end.size();
  if (bytes.size() != at + nv * 24 + nf * 13) throw std::runtime_error("wrong size " + p.string());
  SurfacePly s;
  s.vertices.resize(nv);
  s.triangles.resize(nf);
  for (auto& v : s.vertices) std::memcpy(v.data(), bytes.data() + at, 24), at += 24;
  for (auto& t : s.triangles) {
    if (bytes[at] != 3) throw std::runtime_error("not a triangle in " + p.string());
    std::memcpy(t.data(), bytes.data() + at + 1, 12), at += 13;
  }
  return s;
}

}  // namespace

// A 5³ block on a floor: a surface mesh beside every frame, closed (each edge of two
// triangles, once each way), enclosing the volume of the smoothed block's level set (it
// sits at the block's faces and rounds its edges; the block barely moves in 4 steps).
TEST(Cli, SurfaceWritesAClosedMeshBesideEachFrame) {
  TempDir tmp;
  write_file(tmp / "fluid.json", R"({"time": {"dt": 0.004, "steps": 4, "output_every": 2},
    "fluids": [{"block": {"min": [0, 0, 0], "max": [0.2, 0.2, 0.2]}, "spacing": 0.04}],
    "planes": [{"point": [0, 0, 0], "normal": [0, 1, 0]}]})");
  // The level set of the block's particles smoothed by exp(−r²/s²), per unit bulk value
  // Π_a ½ [erf((0.2 − x_a)/s) + erf(x_a/s)], at its default level ½: its volume by a fine
  // midpoint sum (the lattice of Gaussians equals this smoothed block to ~1e-4).
  const double s = 0.04, step = 0.0025;
  double level_set = 0.0;
  std::vector<double> g;
  for (double x = -0.1 + 0.5 * step; x < 0.3; x += step) g.push_back(0.5 * (std::erf((0.2 - x) / s) + std::erf(x / s)));
  for (double gx : g)
    for (double gy : g)
      for (double gz : g)
        if (gx * gy * gz > 0.5) level_set += step * step * step;
  const fs::path out = tmp / "out";
  const auto r = drape(tmp, "run " + quote((tmp / "fluid.json").string()) + " --quiet --surface --out " + quote(out.string()));
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* name : {"surface_000000.ply", "surface_000001.ply", "surface_000002.ply"}) {
    ASSERT_TRUE(fs::exists(out / name)) << name;
    const SurfacePly mesh = read_surface(out / name);
    std::map<std::pair<std::int32_t, std::int32_t>, int> edges;
    double six_volume = 0.0;
    for (const auto& t : mesh.triangles) {
      for (int e = 0; e < 3; ++e) ++edges[{t[e], t[(e + 1) % 3]}];
      const auto &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
      six_volume += a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
    }
    for (const auto& [edge, n] : edges) {
      EXPECT_EQ(n, 1) << name;
      EXPECT_EQ(edges.count({edge.second, edge.first}), 1u) << name << ": an open edge";
    }
    EXPECT_NEAR(six_volume / 6.0, level_set, 0.03 * level_set) << name;
  }
  // Refused before anything is written: an option without --surface, a scene with no fluid.
  const auto lone = drape(tmp, "run --steps 3 --quiet --surface-cell 0.01 --out " + quote((tmp / "a").string()));
  EXPECT_EQ(lone.code, 2);
  EXPECT_NE(lone.err.find("--surface-cell only applies to a fluid surface: add --surface"), std::string::npos) << lone.err;
  const auto dry = drape(tmp, "run --steps 3 --quiet --surface --out " + quote((tmp / "b").string()));
  EXPECT_EQ(dry.code, 2);
  EXPECT_NE(dry.err.find("--surface: the scene has no \"fluids\""), std::string::npos) << dry.err;
  EXPECT_FALSE(fs::exists(tmp / "a"));
  EXPECT_FALSE(fs::exists(tmp / "b"));
  // Surfaces are drape's output: a second run into the folder is refused, --overwrite replaces them.
  const std::string again = "run " + quote((tmp / "fluid.json").string()) + " --quiet --surface --out " + quote(out.string());
  EXPECT_EQ(drape(tmp, again).code, 2);
  EXPECT_EQ(drape(tmp, again + " --overwrite").code, 0);
}
