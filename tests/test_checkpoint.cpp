// Checkpoints: drape run --checkpoint-every N / --resume DIR (issue 6, "Faults and bad
// input"): a resumed run writes the same bytes as an uninterrupted one, also after the
// writer was killed with SIGKILL; corrupt checkpoints are refused with exit 2.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "drape/scene_io.hpp"
#include "drape/simulation.hpp"

namespace fs = std::filesystem;

namespace {

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}
void write_all(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << bytes;
}

// Springs, a floor and a sphere, an emitter, adaptive dopri5 (FSAL), frames by time.
const char* kScene = R"({
  "name": "ckpt",
  "time": { "dt": 0.002, "duration": 0.5, "frame_dt": 0.025, "integrator": "dopri5",
            "adaptive": { "tolerance": 1e-8 } },
  "gravity": [0, -9.81, 0],
  "drag": 0.05,
  "particles": [ { "positions": [[0, 0.5, 0], [0.3, 0.5, 0], [0.1, 0.7, 0.1], [0.2, 0.3, -0.1]], "mass": 0.1,
                   "radius": 0.02 } ],
  "springs": [ { "a": 0, "b": 1, "stiffness": 80, "damping": 0.1 }, { "a": 1, "b": 2, "stiffness": 60 },
               { "a": 2, "b": 3, "stiffness": 40, "damping": 0.05 } ],
  "planes": [ { "point": [0, 0, 0], "normal": [0, 1, 0], "restitution": 0.5, "friction": 0.2 } ],
  "spheres": [ { "center": [0.6, 0.2, 0], "radius": 0.15, "restitution": 0.6, "friction": 0.05 } ],
  "emitters": [ { "position": [0, 0.1, 0], "direction": [0.3, 1, 0], "speed": 2, "spread_deg": 30,
                  "rate": 300, "lifetime": 0.2, "max_particles": 40, "mass": 0.001, "radius": 0.005, "seed": 3 } ]
})";

// Spheres on a jittered lattice, the lowest layer on a floor, the others falling onto it
// (contacts from about step 60 on): the broad phase reorders their slots every step; two
// spheres joined by a spring keep theirs. `model` is the contact model; `skin` > 0 keeps
// the grid over several steps (contacts.skin); `emitter`: short-lived spheres sprayed
// onto the pile (births, deaths and compactions of the sortable range).
std::string contact_scene(const std::string& model, const std::string& backend, double skin = 0.0,
                          bool emitter = false) {
  std::string positions;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 5; ++k) {
        if (!positions.empty()) positions += ", ";
        const double jx = 0.001 * ((i * 7 + j * 3 + k) % 5), jz = 0.001 * ((i + j * 5 + k * 3) % 7);
        positions += "[" + std::to_string(0.024 * i + jx) + ", " + std::to_string(0.0101 + 0.024 * j) + ", " +
                     std::to_string(0.024 * k + jz) + "]";
      }
  return R"({ "name": "ckpt_contacts", "backend": ")" + backend + R"(",
    "time": { "dt": 0.0005, "steps": 400, "output_every": 40 },
    "particles": [ { "positions": [)" + positions + R"(], "mass": 0.01, "radius": 0.01 },
                   { "positions": [[0.3, 0.2, 0], [0.34, 0.2, 0]], "mass": 0.02, "radius": 0.012 } ],
    "springs": [ { "a": 100, "b": 101, "stiffness": 50 } ],
    "planes": [ { "point": [0, 0, 0], "normal": [0, 1, 0], "restitution": 0.3, "friction": 0.2 } ],
    "contacts": { "model": ")" + model + R"(", "stiffness": 2e4, "damping": 2, "restitution": 0.5, "friction": 0.2,
                  "skin": )" + std::to_string(skin) + R"( })" +
         (emitter ? R"(, "emitters": [ { "position": [0.05, 0.15, 0.05], "direction": [0, -1, 0], "speed": 1,
                  "spread_deg": 20, "rate": 400, "lifetime": 0.05, "max_particles": 12, "mass": 0.002,
                  "radius": 0.006, "seed": 5 } ])"
                  : "") +
         " }";
}

struct Result {
  int code = -1;
  std::string output;
};

// fork/exec of the CLI, stdout+stderr into a file; returns the pid (not waited for).
pid_t spawn_cli(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> argv{DRAPE_CLI_PATH};
  argv.insert(argv.end(), args.begin(), args.end());
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    std::vector<char*> raw;
    for (auto& a : argv) raw.push_back(a.data());
    raw.push_back(nullptr);
    execv(raw[0], raw.data());
    _exit(127);
  }
  return pid;
}

Result run_cli(const std::vector<std::string>& args, const fs::path& log) {
  const pid_t pid = spawn_cli(args, log);
  int status = 0;
  waitpid(pid, &status, 0);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, read_all(log)};
}

// Frame files by name, and stats.json's frame records without the timings.
std::map<std::string, std::string> frames_of(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("frame", 0) == 0) files[name] = read_all(e.path());
  }
  auto stats = nlohmann::json::parse(read_all(dir / "stats.json"));
  for (auto& f : stats["frames"]) f.erase("stage_seconds");
  files["stats.json(frames)"] = stats["frames"].dump();
  return files;
}

void expect_same(const fs::path& a, const fs::path& b) {
  const auto fa = frames_of(a), fb = frames_of(b);
  ASSERT_EQ(fa.size(), fb.size());
  for (const auto& [name, bytes] : fa) {
    ASSERT_TRUE(fb.count(name)) << name;
    EXPECT_TRUE(fb.at(name) == bytes) << name << " differs after resume";
  }
}

class Checkpoint : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("drape_ckpt_" + std::to_string(getpid()) + "_" +
                                          ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_);
    scene_ = root_ / "scene.json";
    write_all(scene_, kScene);
  }
  void TearDown() override { fs::remove_all(root_); }
  // An uninterrupted reference run and a checkpointed run stopped partway by hand:
  // its checkpoint is copied aside, the run completed, then frames after it are deleted
  // and the run resumed from the copy.
  fs::path reference(const std::string& format) {
    const fs::path ref = root_ / ("ref_" + format);
    const auto r = run_cli({"run", scene_.string(), "--backend", "cpu", "--format", format, "--quiet", "--out", ref.string()},
                           root_ / "ref.log");
    EXPECT_EQ(r.code, 0) << r.output;
    return ref;
  }
  // Resumes a checkpointed run `run` from its older checkpoint into a fresh folder `res`
  // (every later output absent), then takes the frames before the checkpoint from `run`:
  // the folder an uninterrupted run would have written.
  fs::path resume_from_older_checkpoint(const fs::path& run, const std::string& name) {
    const fs::path res = root_ / name;
    fs::create_directories(res);
    fs::copy_file(run / "checkpoint.prev.bin", res / "checkpoint.bin");
    const auto r = run_cli({"run", "--resume", res.string()}, root_ / "res.log");
    EXPECT_EQ(r.code, 0) << r.output;
    for (const auto& e : fs::directory_iterator(run))
      if (!fs::exists(res / e.path().filename())) fs::copy_file(e.path(), res / e.path().filename());
    return res;
  }
  // kScene on cpu, 40 steps in (the in-process round trips start from it).
  static drape::RunOptions cpu_options() {
    drape::RunOptions options;
    options.backend = drape::BackendKind::Cpu;
    return options;
  }
  static void advance_steps(drape::Simulation& sim, int steps) {
    for (int k = 0; k < steps; ++k) sim.advance();
  }
  fs::path root_, scene_;
};

TEST_F(Checkpoint, ResumeGivesByteIdenticalFrames) {
  for (const std::string format : {"ply", "vtk"}) {
    const fs::path ref = reference(format);
    const fs::path run = root_ / ("run_" + format);
    auto r = run_cli({"run", scene_.string(), "--backend", "cpu", "--format", format, "--quiet", "--out", run.string(),
                      "--checkpoint-every", "37"},
                     root_ / "run.log");
    ASSERT_EQ(r.code, 0) << r.output;
    ASSERT_TRUE(fs::exists(run / "checkpoint.bin"));
    ASSERT_TRUE(fs::exists(run / "checkpoint.prev.bin"));
    expect_same(ref, run);  // checkpointing changes nothing
    const fs::path res = resume_from_older_checkpoint(run, "res_" + format);
    expect_same(ref, res);
    if (format == "vtk") {
      EXPECT_EQ(read_all(ref / "frames.pvd"), read_all(res / "frames.pvd"));
    }
  }
}

// Format 5 appends the adaptive step controller's state (its previous error, whether the
// last trial was rejected, the rejection count); a format-4 state, without it, restores
// with the controller as a run starts it and runs to the end.
TEST_F(Checkpoint, AdaptiveControllerStateIsSavedAndFormat4StillRestores) {
  const drape::Scene scene = drape::parse_scene(kScene, "ckpt");
  const drape::RunOptions options = cpu_options();
  drape::Simulation a(scene, options);
  advance_steps(a, 40);
  const std::string saved = a.save_state();
  ASSERT_EQ(saved.substr(0, 4), "6MIS");
  const std::size_t controller_bytes = sizeof(double) + 1 + sizeof(std::int64_t);
  const std::size_t guess_bytes = 1;  // format 6: no implicit solve, no guess
  std::string format4 = saved.substr(0, saved.size() - guess_bytes - controller_bytes);
  format4[0] = '4';
  drape::Simulation b(scene, options), c(scene, options);
  b.restore_state(saved);
  c.restore_state(format4);
  EXPECT_EQ(b.stats().rejected_steps, a.stats().rejected_steps);
  EXPECT_EQ(c.stats().rejected_steps, 0);
  // The saved previous error sets the next steps: without it the steps taken differ.
  bool differs = false;
  for (int k = 0; k < 10; ++k) {
    a.advance();
    b.advance();
    c.advance();
    ASSERT_EQ(b.time(), a.time());
    differs = differs || c.time() != a.time();
  }
  EXPECT_TRUE(differs);
  while (!c.done()) c.advance();
  EXPECT_EQ(c.time(), a.scene().time.duration.value());
}

TEST_F(Checkpoint, SimulationStateRoundTripInProcess) {
  const drape::Scene scene = drape::parse_scene(kScene, "ckpt");
  const drape::RunOptions options = cpu_options();
  drape::Simulation a(scene, options);
  advance_steps(a, 40);
  const std::string saved = a.save_state();
  drape::Simulation b(scene, options);
  b.restore_state(saved);
  EXPECT_EQ(b.save_state(), saved);
  while (!a.done()) {
    a.advance();
    b.advance();
    const auto pa = a.particles(), pb = b.particles();
    ASSERT_EQ(pa.ids, pb.ids);
    for (std::size_t i = 0; i < pa.positions.size(); ++i) ASSERT_EQ(pa.positions[i], pb.positions[i]);
    ASSERT_EQ(a.stats().force_evaluations, b.stats().force_evaluations);
  }
  EXPECT_TRUE(b.done());
}

// With contacts the broad phase reorders slots every step (or, with a skin, every few
// steps, the grid kept from older positions): a restored state continues bit for bit, on
// every backend built here, for both contact models.
TEST_F(Checkpoint, ContactScenesRoundTripBitwiseOnEveryBackend) {
  for (const std::string backend : {"cpu", "opencl"}) {
#ifndef DRAPE_HAVE_OPENCL
    if (backend == "opencl") continue;
#endif
    for (const std::string model : {"dem", "impulse"})
    for (const double skin : {0.0, 0.004})
    for (const bool emitter : {false, true}) {
      SCOPED_TRACE(backend + " " + model + " skin " + std::to_string(skin) + (emitter ? " with an emitter" : ""));
      const drape::Scene scene = drape::parse_scene(contact_scene(model, backend, skin, emitter), "ckpt_contacts");
      drape::RunOptions options;
      options.precision = drape::Precision::Float32;
      drape::Simulation a(scene, options);
      // Step 152: not a multiple of the emitter's 5-step period, so a kept grid (skin) is
      // saved between rebuilds with emitted spheres alive.
      for (int k = 0; k < 152; ++k) a.advance();
      const std::string saved = a.save_state();
      const auto ids_at_checkpoint = a.particles().ids;
      drape::Simulation b(scene, options);
      for (int k = 0; k < 60; ++k) b.advance();  // a different state, slot order and emitted set first
      b.restore_state(saved);
      EXPECT_EQ(b.save_state(), saved);
      std::int64_t moving = 0, builds = 0, steps = 0;
      a.stats();  // the counts since the checkpoint
      b.stats();
      while (!a.done()) {
        a.advance();
        b.advance();
        const auto pa = a.particles(), pb = b.particles();
        const auto sa = a.stats(), sb = b.stats();
        ASSERT_EQ(pa.ids, pb.ids);
        for (std::size_t i = 0; i < pa.positions.size(); ++i) {
          ASSERT_EQ(pa.positions[i], pb.positions[i]) << "particle " << pa.ids[i] << " at step " << sa.step;
          ASSERT_EQ(pa.velocities[i], pb.velocities[i]);
        }
        ASSERT_EQ(sa.contacts, sb.contacts);
        ASSERT_EQ(sa.broad_phase_builds, sb.broad_phase_builds);
        moving += sa.contacts > 0;
        builds += sa.broad_phase_builds;
        ++steps;
      }
      EXPECT_GT(moving, 0);  // the spheres did touch after the checkpoint
      if (skin > 0.0 && !emitter) {
        EXPECT_LT(builds, steps) << "the skin kept the grid over some steps";
        EXPECT_GT(builds, 0) << "and the falling spheres moved far enough to rebuild it";
      } else if (!emitter) {
        EXPECT_EQ(builds, steps);
      }
      if (emitter) {
        EXPECT_GT(ids_at_checkpoint.size(), 102u) << "emitted spheres alive at the checkpoint";
        EXPECT_NE(a.particles().ids, ids_at_checkpoint) << "births and deaths after it";
      }
      EXPECT_TRUE(b.done());
    }
  }
}

// External forces (set_external_forces) are part of the saved state, by particle id: a
// run restored from a state saved with forces continues bit for bit, and restoring
// replaces whatever forces the restoring simulation had set, also with none. A state of
// format 3 (before external forces were saved) still restores, with none.
TEST_F(Checkpoint, ExternalForcesAreSavedAndReplacedOnRestore) {
  for (const std::string backend : {"cpu", "opencl"}) {
#ifndef DRAPE_HAVE_OPENCL
    if (backend == "opencl") continue;
#endif
    SCOPED_TRACE(backend);
    const drape::Scene scene = drape::parse_scene(contact_scene("dem", backend, 0.004, true), "ckpt_forces");
    drape::RunOptions options;
    options.precision = drape::Precision::Float32;
    const auto run_to_end_together = [](drape::Simulation& a, drape::Simulation& b) {
      while (!a.done()) {
        a.advance();
        b.advance();
        const auto pa = a.particles(), pb = b.particles();
        ASSERT_EQ(pa.ids, pb.ids);
        for (std::size_t i = 0; i < pa.positions.size(); ++i) {
          ASSERT_EQ(pa.positions[i], pb.positions[i]) << "particle " << pa.ids[i] << " at step " << a.stats().step;
          ASSERT_EQ(pa.velocities[i], pb.velocities[i]);
        }
      }
      EXPECT_TRUE(b.done());
    };
    // Sideways pushes on a lattice sphere and on a sphere of the spring pair.
    const std::vector<std::int64_t> pushed{7, 100};
    const std::vector<drape::Vec3> push{{0.05, 0, 0}, {0, 0, -0.1}};
    {
      drape::Simulation a(scene, options);
      for (int k = 0; k < 100; ++k) a.advance();
      // And on the oldest emitted sphere (ids from 102 on), which dies (lifetime 100
      // steps) before the checkpoint: its force is saved and must not stop the restore.
      const auto ids = a.particles().ids;
      const std::int64_t oldest_emitted = *std::find_if(ids.begin(), ids.end(), [](auto id) { return id >= 102; });
      a.set_external_forces({7, 100, oldest_emitted}, {push[0], push[1], {0, 0.2, 0}});
      for (int k = 0; k < 52; ++k) a.advance();
      const auto live = a.particles().ids;
      ASSERT_EQ(std::find(live.begin(), live.end(), oldest_emitted), live.end()) << "it died before the checkpoint";
      const std::string saved = a.save_state();
      drape::Simulation b(scene, options);
      b.restore_state(saved);
      EXPECT_TRUE(b.save_state() == saved) << "the restored state saves the same bytes";
      run_to_end_together(a, b);
      // Without the forces the same checkpoint would not give the same end.
      drape::Simulation c(scene, options);
      c.restore_state(saved);
      c.set_external_forces({}, {});
      while (!c.done()) c.advance();
      EXPECT_NE(c.particles().positions, a.particles().positions) << "the forces did change the run";
    }
    {
      drape::Simulation a(scene, options);  // no forces
      for (int k = 0; k < 152; ++k) a.advance();
      const std::string saved = a.save_state();
      drape::Simulation b(scene, options);
      for (int k = 0; k < 30; ++k) b.advance();
      b.set_external_forces(pushed, push);  // replaced by the saved none
      b.restore_state(saved);
      EXPECT_TRUE(b.save_state() == saved) << "the restored state saves the same bytes";
      // Format 3: tag "SIM3" (a little-endian u32, so "3MIS" in bytes), without the two
      // empty vectors (ids, forces) at the end (fixed steps: format 5 adds nothing here,
      // format 6 its "no guess" byte).
      ASSERT_EQ(saved.substr(0, 4), "6MIS");
      std::string format3 = saved.substr(0, saved.size() - 2 * sizeof(std::uint64_t) - sizeof(std::uint8_t));
      format3[0] = '3';
      drape::Simulation c(scene, options);
      c.set_external_forces(pushed, push);
      c.restore_state(format3);
      EXPECT_TRUE(c.save_state() == saved) << "the format-3 state restores with no forces";
      run_to_end_together(a, b);
      while (!c.done()) c.advance();
      EXPECT_TRUE(c.particles().positions == a.particles().positions) << "the format-3 restore ends where a does";
    }
  }
}

TEST_F(Checkpoint, ContactSceneResumesByteIdenticallyFromTheCli) {
  write_all(scene_, contact_scene("dem", "cpu"));
  const fs::path ref = reference("ply");
  const fs::path run = root_ / "run";
  const auto r = run_cli({"run", scene_.string(), "--backend", "cpu", "--quiet", "--out", run.string(),
                          "--checkpoint-every", "130"},
                   root_ / "run.log");
  ASSERT_EQ(r.code, 0) << r.output;
  expect_same(ref, resume_from_older_checkpoint(run, "res"));
}

TEST_F(Checkpoint, ContactSceneWithEmittersAndSkinResumesByteIdenticallyFromTheCli) {
  write_all(scene_, contact_scene("dem", "cpu", 0.004, true));
  const fs::path ref = reference("ply");
  const fs::path run = root_ / "run";
  const auto r = run_cli({"run", scene_.string(), "--backend", "cpu", "--quiet", "--out", run.string(),
                          "--checkpoint-every", "130"},
                   root_ / "run.log");
  ASSERT_EQ(r.code, 0) << r.output;
  expect_same(ref, resume_from_older_checkpoint(run, "res"));
}

// A hanging cloth under implicit Euler, each solve warm-started from the last one's Δv.
const char* kImplicitClothScene = R"({
  "name": "ckpt_cloth",
  "time": { "dt": 0.004, "steps": 60, "output_every": 10, "integrator": "implicit_euler", "cg_tolerance": 1e-6 },
  "gravity": [0, -9.81, 0],
  "cloth": [ { "grid": { "rows": 12, "cols": 12, "spacing": 0.05, "origin": [-0.3, 1, -0.3], "u": [1, 0, 0], "v": [0, 0, 1] },
               "total_mass": 0.2, "structural": { "stiffness": 800, "damping": 0.1 },
               "shear": { "stiffness": 200 }, "bend": { "stiffness": 20 }, "pins": [0, 11] } ]
})";

// Format 6 saves the warm start's guess: a resumed run starts its next solve from the
// same Δv and writes the same bytes. Without the guess (a format-5 state: the same bytes
// less the guess) the next solves start from zero and the run differs in rounding, which
// shows that the guess is what the resume depends on.
TEST_F(Checkpoint, ImplicitClothWithWarmStartResumesByteIdentically) {
  write_all(scene_, kImplicitClothScene);
  const fs::path ref = reference("ply");
  const fs::path run = root_ / "run";
  const auto r = run_cli({"run", scene_.string(), "--backend", "cpu", "--format", "ply", "--quiet", "--out",
                          run.string(), "--checkpoint-every", "17"},
                         root_ / "run.log");
  ASSERT_EQ(r.code, 0) << r.output;
  expect_same(ref, resume_from_older_checkpoint(run, "res"));

  const drape::Scene scene = drape::parse_scene(kImplicitClothScene, "ckpt_cloth");
  drape::Simulation a(scene, cpu_options());
  advance_steps(a, 20);
  const std::string saved = a.save_state();
  const std::size_t n = a.particles().ids.size();
  const std::size_t guess_bytes = 1 + sizeof(double) + sizeof(std::uint64_t) + n * 4 * sizeof(double);
  ASSERT_GT(saved.size(), guess_bytes);
  std::string format5 = saved.substr(0, saved.size() - guess_bytes);
  format5[0] = '5';
  drape::Simulation b(scene, cpu_options()), c(scene, cpu_options());
  b.restore_state(saved);
  c.restore_state(format5);
  bool cold_differs = false;
  for (int k = 0; k < 10; ++k) {
    a.advance();
    b.advance();
    c.advance();
    const auto pa = a.particles(), pb = b.particles(), pc = c.particles();
    for (std::size_t i = 0; i < pa.positions.size(); ++i) {
      ASSERT_EQ(pa.positions[i], pb.positions[i]) << "step " << k << ", vertex " << i;
      cold_differs = cold_differs || pa.positions[i] != pc.positions[i];
    }
  }
  EXPECT_TRUE(cold_differs);
}

TEST_F(Checkpoint, SigkillMidRunThenResume) {
  std::string longer = kScene;
  longer.replace(longer.find("\"duration\": 0.5"), 15, "\"duration\": 2.0");
  write_all(scene_, longer);
  const fs::path ref = reference("ply");
  const fs::path run = root_ / "killed";
  // A checkpoint every step (fsync each) keeps the run busy long enough to be killed.
  const pid_t pid = spawn_cli({"run", scene_.string(), "--backend", "cpu", "--quiet", "--out", run.string(),
                               "--checkpoint-every", "1"},
                              root_ / "killed.log");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!fs::exists(run / "checkpoint.prev.bin") && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFSIGNALED(status)) << "the run ended before it could be killed";
  ASSERT_TRUE(fs::exists(run / "checkpoint.bin") || fs::exists(run / "checkpoint.prev.bin"));
  const auto r = run_cli({"run", "--resume", run.string()}, root_ / "resume.log");
  ASSERT_EQ(r.code, 0) << r.output;
  expect_same(ref, run);
}

TEST_F(Checkpoint, ResumeRemovesTheTempFilesOfAKilledRunAndNothingElse) {
  const fs::path run = root_ / "run";
  auto r = run_cli({"run", scene_.string(), "--backend", "cpu", "--quiet", "--out", run.string(), "--checkpoint-every",
                    "50"},
                   root_ / "run.log");
  ASSERT_EQ(r.code, 0) << r.output;
  // What a SIGKILL during a frame's atomic write leaves, and a file of the user's.
  write_all(run / "frame_000003.ply.tmp-4242", "half a frame");
  write_all(run / "notes.tmp-7", "the user's");
  r = run_cli({"run", "--resume", run.string()}, root_ / "resume.log");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_FALSE(fs::exists(run / "frame_000003.ply.tmp-4242"));
  EXPECT_TRUE(fs::exists(run / "notes.tmp-7"));
  EXPECT_TRUE(fs::exists(run / "frame_000003.ply"));
}

TEST_F(Checkpoint, CorruptTruncatedOrForeignCheckpointsAreRefused) {
  const fs::path run = root_ / "run";
  auto r = run_cli({"run", scene_.string(), "--backend", "cpu", "--quiet", "--out", run.string(), "--checkpoint-every",
                    "50"},
                   root_ / "run.log");
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string good = read_all(run / "checkpoint.bin");
  ASSERT_GT(good.size(), 64u);
  struct Case {
    const char* name;
    std::string bytes;
    const char* expect;
  };
  std::string flipped = good, magic = good, version = good;
  flipped[good.size() / 2] = static_cast<char>(flipped[good.size() / 2] ^ 0x10);
  magic[0] = 'X';
  version[8] = 99;
  const std::vector<Case> cases{{"flipped", flipped, "checksum mismatch"},
                                {"truncated", good.substr(0, good.size() - 100), "truncated"},
                                {"header", good.substr(0, 20), "truncated"},
                                {"magic", magic, "bad magic"},
                                {"version", version, "version 99"},
                                {"empty", "", "bad magic"}};
  for (const auto& c : cases) {
    const fs::path dir = root_ / c.name;
    fs::create_directories(dir);
    write_all(dir / "checkpoint.bin", c.bytes);
    r = run_cli({"run", "--resume", dir.string()}, root_ / "bad.log");
    EXPECT_EQ(r.code, 2) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find((dir / "checkpoint.bin").string()), std::string::npos) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << c.name << ": " << r.output;
  }
  // A missing checkpoint, and --resume with anything else.
  r = run_cli({"run", "--resume", (root_ / "nothing").string()}, root_ / "bad.log");
  EXPECT_EQ(r.code, 2) << r.output;
  r = run_cli({"run", "--resume", run.string(), scene_.string()}, root_ / "bad.log");
  EXPECT_EQ(r.code, 2) << r.output;
  r = run_cli({"run", "--resume", run.string(), "--backend", "cpu"}, root_ / "bad.log");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--backend"), std::string::npos) << r.output;
}

}  // namespace
