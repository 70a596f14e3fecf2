// `drape run`: load the scene, prepare the output folder, step, write frames and stats.
#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>

#include "cli/cli_checks.hpp"
#include "cli/commands.hpp"
#include "cli/mpi_run.hpp"
#include "cli/preview_request.hpp"
#include "cli/progress.hpp"
#include "cli/scene_source.hpp"
#include "drape/drape_c.h"
#include "drape/scene_io.hpp"
#include "drape/simulation.hpp"
#include "output/checkpoint_file.hpp"
#include "output/rank_checkpoints.hpp"
#include "output/frame_sink.hpp"
#include "output/output_dir.hpp"
#include "output/stats_writer.hpp"
#include "output/surface_writer.hpp"
#include "preview/preview_writer.hpp"

namespace drape::cli {
namespace {

struct RunArguments {
  std::string scene_path;  // empty: the embedded default scene
  std::string backend;     // empty: the scene's
  std::string precision;   // empty: the scene's
  std::string out_dir = "drape-out";
  std::string format = "ply";
  std::optional<std::int64_t> steps;
  bool overwrite = false;
  bool quiet = false;
  bool verbose = false;
  // --preview, --video (implies --preview), --trails N, --preview-size WxH.
  bool preview = false;
  bool video = false;
  int trails = 0;
  std::string preview_size = "640x480";
  // --checkpoint-every N: DIR/checkpoint.bin every N steps (the one before it kept as
  // DIR/checkpoint.prev.bin); --resume DIR continues from DIR/checkpoint.bin.
  std::int64_t checkpoint_every = 0;
  std::string resume_dir;
  // --surface: DIR/surface_NNNNNN.ply per frame, the fluid's blob surface; --surface-cell M
  // (0: half the fluid's spacing) and --surface-threshold F (of the bulk potential).
  bool surface = false;
  SurfaceOptions surface_options;
  // --rebalance-threshold X (decomposed runs only): re-cut the boxes when max/mean owned
  // count exceeds X; 0 never.
  std::optional<double> rebalance_threshold;
};

// ---- checkpoints: the CLI's part of the payload (the simulation's is save_state) -----
// "RUN2"; "RUN1" payloads (before stats.json's wall_seconds) lack the elapsed time: a run
// resumed from one counts its wall time from the resume.
constexpr std::uint32_t kRunTag = 0x52554e32;
constexpr std::uint32_t kOldRunTag = 0x52554e31;
const char* const kCheckpointName = "checkpoint.bin";
const char* const kPreviousCheckpointName = "checkpoint.prev.bin";

void put_arguments(ByteWriter& w, const RunArguments& a) {
  w.put_string(a.scene_path);
  w.put_string(a.backend);
  w.put_string(a.precision);
  w.put_string(a.out_dir);
  w.put_string(a.format);
  w.put<std::uint8_t>(a.steps.has_value());
  w.put<std::int64_t>(a.steps.value_or(0));
  for (bool b : {a.overwrite, a.quiet, a.verbose, a.preview, a.video}) w.put<std::uint8_t>(b);
  w.put<std::int32_t>(a.trails);
  w.put_string(a.preview_size);
  w.put<std::int64_t>(a.checkpoint_every);
}

RunArguments get_arguments(ByteReader& r) {
  RunArguments a;
  a.scene_path = r.get_string();
  a.backend = r.get_string();
  a.precision = r.get_string();
  a.out_dir = r.get_string();
  a.format = r.get_string();
  const bool has_steps = r.get<std::uint8_t>() != 0;
  const auto steps = r.get<std::int64_t>();
  if (has_steps) a.steps = steps;
  for (bool* b : {&a.overwrite, &a.quiet, &a.verbose, &a.preview, &a.video}) *b = r.get<std::uint8_t>() != 0;
  a.trails = r.get<std::int32_t>();
  a.preview_size = r.get_string();
  a.checkpoint_every = r.get<std::int64_t>();
  return a;
}

// What --resume reads back.
struct ResumePoint {
  RunArguments args;
  SceneSource scene;
  std::int64_t frame_index = 0;
  std::vector<double> frame_times;
  double wall_seconds = 0.0;  // of the run up to the checkpoint
  std::vector<std::string> stats_records;
  std::string simulation;
};

ResumePoint read_resume_point(const std::string& dir) {
  std::filesystem::path path = std::filesystem::path(dir) / kCheckpointName;
  const std::filesystem::path previous = std::filesystem::path(dir) / kPreviousCheckpointName;
  std::error_code ec;
  // Killed between keeping the previous checkpoint and committing the new one.
  if (!std::filesystem::exists(path, ec) && std::filesystem::exists(previous, ec)) path = previous;
  if (!std::filesystem::exists(path, ec) && has_rank_manifest(dir)) {
    const RankManifest m = read_rank_manifest(dir);
    throw Error(ExitCode::BadInput,
                fmt::format("--resume {}: the checkpoint there is of a run over {} MPI ranks ({}); resume it as one: "
                            "mpirun -np {} drape run --resume {}",
                            dir, m.ranks, kRankManifestName, m.ranks, dir));
  }
  const std::string payload = read_checkpoint_file(path);
  ByteReader r(payload, path.string());
  const auto tag = r.get<std::uint32_t>();
  if (tag != kRunTag && tag != kOldRunTag) r.fail("not a drape run checkpoint");
  ResumePoint p;
  p.args = get_arguments(r);
  p.args.out_dir = dir;
  p.scene.text = r.get_string();
  p.scene.name = r.get_string();
  p.scene.base_dir = r.get_string();
  p.frame_index = r.get<std::int64_t>();
  p.frame_times = r.get_vector<double>();
  p.wall_seconds = tag == kRunTag ? r.get<double>() : 0.0;
  const auto records = r.get<std::uint64_t>();
  for (std::uint64_t k = 0; k < records; ++k) p.stats_records.push_back(r.get_string());
  p.simulation = r.get_string();
  if (!r.at_end()) r.fail("unexpected bytes after the payload");
  return p;
}

std::atomic<bool> g_interrupted{false};
extern "C" void on_interrupt(int) { g_interrupted.store(true); }

BackendKind backend_from(const std::string& s) {
  if (s == "cpu") return BackendKind::Cpu;
  if (s == "opencl") return BackendKind::OpenCL;
  if (s == "cuda") return BackendKind::Cuda;
  return BackendKind::Auto;
}

// What stats.json says about the run as a whole.
RunDescription describe_run(const Simulation& sim) {
  RunDescription run;
  run.scene = sim.scene().name;
  run.drape_version = drape_version();
  run.integrator = to_string(sim.scene().time.integrator);
  run.backend = sim.backend_name();
  run.device = sim.device();
  run.precision = to_string(sim.precision());
  return run;
}

// What a run wrote, for the closing and the interrupted messages: only what is really
// there ("stats.json" alone with --format none).
std::string written_files(FrameFormat format, std::int64_t frames, bool preview, bool video, bool surface) {
  std::string text;
  if (format != FrameFormat::None) text += fmt::format("{} {} frame(s), ", frames, to_string(format));
  if (surface) text += fmt::format("{} surface mesh(es), ", frames);
  if (preview) text += fmt::format("{} preview image(s), preview.png, ", frames);
  if (video) text += "preview.mp4, ";
  return text + "stats.json";
}

// Once per frame: conjugate gradients that stopped at the iteration limit.
void warn_cg_failures(const SimulationStats& s, const Scene& scene) {
  if (s.cg_failures <= 0) return;
  fmt::print(stderr,
             "drape: warning: implicit Euler: conjugate gradients did not reach time.cg_tolerance = {:g} within "
             "time.cg_max_iterations = {} in {} step(s) before t = {:g} s (largest relative residual {:.3g}); "
             "raise cg_max_iterations or lower time.dt\n",
             scene.time.cg_tolerance, scene.time.cg_max_iterations, s.cg_failures, s.time, s.cg_residual);
}

// Where the fluid particles are among the ids: after the declared particles and the cloth
// vertices (docs/fluids.md), one run of ids.
struct FluidExtent {
  std::int64_t first_id = 0, count = 0;
  double spacing = 0.0;
};
FluidExtent fluid_extent(const Scene& scene) {
  FluidExtent e;
  if (scene.fluids.empty()) return e;
  e.first_id = scene.declared_particle_count();
  for (const Cloth& cloth : scene.cloths) e.first_id += cloth.vertex_count();
  for (const FluidBody& body : scene.fluids) e.count += static_cast<std::int64_t>(body.positions.size());
  e.spacing = scene.fluids.front().spacing;
  return e;
}

Scene load(const RunArguments& args) {
  if (args.scene_path.empty()) return parse_scene(default_scene_text(), "fountain");
  return load_scene_file(args.scene_path);
}

PreviewRequest preview_request(const RunArguments& a) { return {a.preview, a.video, a.trails, a.preview_size}; }

class Run {
 public:
  explicit Run(const RunArguments& args) : args_(args) {}

  int execute() {
    const auto started = std::chrono::steady_clock::now();
    std::optional<ResumePoint> resume;
    if (!args_.resume_dir.empty()) {
      resume = read_resume_point(args_.resume_dir);
      args_ = resume->args;
    }
    const SceneSource source =
        resume ? resume->scene : (args_.checkpoint_every > 0 ? scene_source(args_.scene_path) : SceneSource{});
    const Scene scene = args_.checkpoint_every > 0 || resume ? parse_scene(source.text, source.name, source.base_dir)
                                                             : load(args_);
    if (args_.checkpoint_every > 0 && (args_.preview || args_.video))
      throw Error(ExitCode::BadInput, "--checkpoint-every does not combine with --preview/--video yet");
    if (args_.checkpoint_every > 0 && args_.surface)
      throw Error(ExitCode::BadInput, "--checkpoint-every does not combine with --surface yet; drop one of them");
    const FluidExtent fluid = fluid_extent(scene);
    if (args_.surface && fluid.count == 0)
      throw Error(ExitCode::BadInput, "--surface: the scene has no \"fluids\", so there is no fluid surface to write; "
                                      "remove --surface");
    RunOptions options;
    if (!args_.backend.empty()) options.backend = backend_from(args_.backend);
    if (args_.precision == "float32") options.precision = Precision::Float32;
    if (args_.precision == "float64") options.precision = Precision::Float64;
    options.steps = args_.steps;
    const FrameFormat format = parse_frame_format(args_.format);
    const auto preview_opts = preview_options(preview_request(args_), scene);
    if (!resume) prepare_output_dir(args_.out_dir, args_.overwrite);
    if (resume) remove_interrupted_writes(args_.out_dir);  // a killed run may have left some

    Simulation sim(scene, options);
    if (resume) sim.restore_state(resume->simulation);
    for (const std::string& warning : scene_warnings(scene, sim.precision()))
      fmt::print(stderr, "drape: warning: {}\n", warning);
    if (args_.verbose) {
      fmt::print("scene {}: backend {} ({}), precision {}\nstages:\n", scene.name, sim.backend_name(), sim.device(),
                 to_string(sim.precision()));
      for (const auto& s : sim.stage_list()) fmt::print("  {}\n", s);
    }
    FrameSink frames(args_.out_dir, format);
    StatsWriter stats(args_.out_dir, describe_run(sim), optional_stats_keys(scene));
    // Wall-clock seconds of the whole run, a resumed one counting its time before the
    // checkpoint too.
    const double earlier_seconds = resume ? resume->wall_seconds : 0.0;
    auto wall_seconds = [&] {
      return earlier_seconds + std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    };
    std::optional<preview::PreviewWriter> preview;
    if (preview_opts) preview.emplace(args_.out_dir, scene, *preview_opts);
    std::int64_t frame_index = 0;
    std::vector<double> frame_times;
    if (resume) {
      frame_index = resume->frame_index;
      frame_times = resume->frame_times;
      for (std::size_t k = 0; k < frame_times.size(); ++k) frames.note_existing(static_cast<std::int64_t>(k), frame_times[k]);
      stats.restore_records(resume->stats_records);
    }
    auto write_checkpoint = [&] {
      ByteWriter w;
      w.put(kRunTag);
      put_arguments(w, args_);
      w.put_string(source.text);
      w.put_string(source.name);
      w.put_string(source.base_dir);
      w.put<std::int64_t>(frame_index);
      w.put_vector(frame_times);
      w.put<double>(wall_seconds());
      w.put<std::uint64_t>(stats.records().size());
      for (const auto& rec : stats.records()) w.put_string(rec);
      w.put_string(sim.save_state());
      const std::filesystem::path dir(args_.out_dir);
      write_checkpoint_file(dir / kCheckpointName, w.bytes(), dir / kPreviousCheckpointName);
    };
    auto write_frame = [&] {
      if (format != FrameFormat::None || preview) {
        const ParticleSnapshot particles = sim.particles();
        const FrameStamp stamp{frame_index, sim.step_index(), sim.time()};
        if (format != FrameFormat::None) frames.write(particles, stamp);
        if (preview) preview->write(particles, stamp);
      }
      if (args_.surface) {
        const FrameStamp stamp{frame_index, sim.step_index(), sim.time()};
        write_surface_ply(std::filesystem::path(args_.out_dir) / surface_file_name(frame_index),
                          fluid_surface(sim.particles(), fluid.first_id, fluid.count, fluid.spacing, args_.surface_options),
                          stamp);
      }
      const SimulationStats st = sim.stats();
      warn_cg_failures(st, scene);
      stats.add(st);
      stats.flush(wall_seconds());
      frame_times.push_back(sim.time());
      ++frame_index;
    };

    std::signal(SIGINT, on_interrupt);
    ProgressBar progress(!args_.quiet);
    const double end = scene.time.duration.value_or(0.0);
    const std::int64_t total_steps = args_.steps.value_or(scene.time.steps.value_or(0));
    if (!resume) write_frame();
    try {
      while (!sim.done()) {
        if (g_interrupted.load()) {
          progress.finish();
          if (preview) preview->finish();  // the frames so far
          stats.flush(wall_seconds());
          fmt::print(stderr, "drape: interrupted at step {} (t = {:g} s); {} written to {}\n", sim.step_index(),
                     sim.time(), written_files(format, frame_index, preview.has_value(), args_.video, args_.surface), args_.out_dir);
          return static_cast<int>(ExitCode::Interrupted);
        }
        sim.advance();
        if (sim.frame_due()) write_frame();
        if (args_.checkpoint_every > 0 && !sim.done() && sim.step_index() % args_.checkpoint_every == 0)
          write_checkpoint();
        const double fraction = total_steps > 0 ? double(sim.step_index()) / double(total_steps)
                                                : (end > 0 ? sim.time() / end : 0.0);
        progress.update(fraction, fmt::format("step {}, t = {:.4g} s", sim.step_index(), sim.time()));
      }
    } catch (const UnstableError&) {
      progress.finish();
      if (preview) preview->finish();  // the frames before it went unstable
      stats.flush(wall_seconds());
      throw;
    }
    progress.finish();
    if (preview) preview->finish();
    stats.flush(wall_seconds());  // the final time, with the preview and video
    if (!args_.quiet)
      fmt::print("drape: {} steps, t = {:g} s, {} written to {}\n", sim.step_index(), sim.time(),
                 written_files(format, frame_index, preview.has_value(), args_.video, args_.surface), args_.out_dir);
    return 0;
  }

 private:
  RunArguments args_;  // from the checkpoint when resuming
};

// Several ranks of an MPI launcher: the decomposed run (cli/mpi_run.cpp). One process,
// mpirun -np 1 included, never starts MPI.
int decomposed_run_command(const RunArguments& a) {
  MpiRunRequest r;
  r.scene_path = a.scene_path;
  r.backend = a.backend;
  r.precision = a.precision;
  r.out_dir = a.out_dir;
  r.format = a.format;
  r.steps = a.steps;
  r.overwrite = a.overwrite;
  r.quiet = a.quiet;
  r.verbose = a.verbose;
  r.rebalance_threshold = a.rebalance_threshold;
  r.checkpoint_every = a.checkpoint_every;
  r.resume_dir = a.resume_dir;
  r.preview = preview_request(a);
  if (a.surface) r.unsupported = "--surface";
  return mpi_run_command(r);
}

int run_command(const RunArguments& args) {
  if (launcher_world_size() > 1) return decomposed_run_command(args);
  if (args.rebalance_threshold) {
    fmt::print(stderr, "drape: error: --rebalance-threshold only applies to a run over several MPI ranks (mpirun -np N "
                       "drape run, N > 1); drop it for a single process\n");
    return static_cast<int>(ExitCode::BadInput);
  }
  try {
    return Run(args).execute();
  } catch (const Error& e) {
    fmt::print(stderr, "drape: error: {}\n", e.what());
    return static_cast<int>(e.code());
  } catch (const std::bad_alloc&) {
    fmt::print(stderr, "drape: error: out of host memory; try a smaller scene\n");
    return static_cast<int>(ExitCode::Failure);
  } catch (const std::exception& e) {
    fmt::print(stderr, "drape: error: {}\n", e.what());
    return static_cast<int>(ExitCode::Failure);
  }
}

}  // namespace

Subcommand add_run_command(CLI::App& app) {
  auto args = std::make_shared<RunArguments>();
  auto* cmd = app.add_subcommand("run", "Run a scene (the embedded default scene when SCENE is omitted)");
  cmd->add_option("SCENE", args->scene_path, "Scene file (JSON)");
  cmd->add_option("--backend", args->backend, "Backend: auto, cpu, opencl, cuda (default: the scene's)")
      ->check(CLI::IsMember({"auto", "cpu", "opencl", "cuda"}));
  cmd->add_option("--precision", args->precision, "float32 or float64 (default: the scene's)")
      ->check(CLI::IsMember({"float32", "float64"}));
  cmd->add_option("--out", args->out_dir, "Output folder")->capture_default_str();
  cmd->add_option("--format", args->format,
                  "Frame format: ply, vtk (VTK XML .vtp, binary), vtk-ascii (the same as text), csv, none")
      ->check(CLI::IsMember({"ply", "vtk", "vtk-ascii", "csv", "none"}))
      ->capture_default_str();
  cmd->add_option("--steps", args->steps, "Number of steps (overrides the scene's steps/duration)")
      ->check(positive_integer());
  cmd->add_flag("--overwrite", args->overwrite, "Replace drape output already in the output folder");
  auto* quiet = cmd->add_flag("--quiet", args->quiet, "Print only errors");
  cmd->add_flag("--verbose", args->verbose, "Print the backend, device and stage list")->excludes(quiet);
  cmd->add_flag("--preview", args->preview, "Also render each frame to OUT/preview_NNNNNN.png and a contact sheet OUT/preview.png");
  cmd->add_flag("--video", args->video, "With --preview: also OUT/preview.mp4 (needs ffmpeg on the PATH; implies --preview)");
  auto* trails = cmd->add_option("--trails", args->trails,
                                 "With --preview: draw each particle's last N frame positions as a line")
                     ->check(CLI::Range(0, 1000));
  auto* preview_size =
      cmd->add_option("--preview-size", args->preview_size, "With --preview: image size WIDTHxHEIGHT")
          ->capture_default_str();
  cmd->add_option("--checkpoint-every", args->checkpoint_every,
                  "Write OUT/checkpoint.bin every N steps (durably; the previous one is kept as OUT/checkpoint.prev.bin); "
                  "under mpirun -np N > 1 one file a rank and OUT/checkpoint.ranks.json")
      ->check(positive_integer());
  cmd->add_option("--resume", args->resume_dir,
                  "Continue the run whose checkpoint is in DIR (takes no other argument: the checkpoint holds the scene "
                  "and every option)");
  cmd->add_flag("--surface", args->surface,
                "Also write the fluid's surface per frame as a triangle mesh, OUT/surface_NNNNNN.ply (fluid scenes)");
  auto* surface_cell = cmd->add_option("--surface-cell", args->surface_options.cell,
                                       "With --surface: grid spacing of the marching cubes, m (default: half the "
                                       "fluid's spacing)")
                           ->check(positive_length());
  auto* surface_threshold =
      cmd->add_option("--surface-threshold", args->surface_options.threshold,
                      "With --surface: the level of the blob potential, as a fraction of its value inside the fluid")
          ->check(CLI::Range(0.01, 0.99))
          ->capture_default_str();
  cmd->add_option("--rebalance-threshold", args->rebalance_threshold,
                  "Under mpirun -np N > 1: cut the boxes afresh at a rebuild when the largest rank's particle count "
                  "exceeds X times the mean (default 1.1; 0: never)")
      ->check(CLI::Validator(
          [](std::string& text) {
            char* end = nullptr;
            const double x = std::strtod(text.c_str(), &end);
            const bool number = end != text.c_str() && *end == '\0';
            return number && (x == 0.0 || x >= 1.0) ? std::string()
                                                     : std::string("must be 0 (never) or a number of at least 1 "
                                                                   "(the largest rank's count over the mean)");
          },
          "0 or >= 1"));
  return {cmd, [args, cmd, trails, preview_size, surface_cell, surface_threshold] {
            for (const CLI::Option* opt : {surface_cell, surface_threshold})
              if (opt->count() > 0 && !args->surface) {
                fmt::print(stderr, "drape: error: {} only applies to a fluid surface: add --surface\n", opt->get_name());
                return static_cast<int>(ExitCode::BadInput);
              }
            // Options of a preview that was not asked for would be ignored: say so instead.
            for (const CLI::Option* opt : {trails, preview_size})
              if (opt->count() > 0 && !args->preview && !args->video) {
                fmt::print(stderr, "drape: error: {} only applies to a preview: add --preview (or --video)\n",
                           opt->get_name());
                return static_cast<int>(ExitCode::BadInput);
              }
            if (!args->resume_dir.empty())
              for (const CLI::Option* opt : cmd->get_options())
                if (opt->count() > 0 && opt->get_name() != "--resume" && opt->get_name() != "--help") {
                  fmt::print(stderr, "drape: error: --resume DIR takes no other argument (got {}): the checkpoint "
                                     "holds the scene and every run option\n",
                             opt->get_name());
                  return static_cast<int>(ExitCode::BadInput);
                }
            return run_command(*args);
          }};
}

}  // namespace drape::cli
