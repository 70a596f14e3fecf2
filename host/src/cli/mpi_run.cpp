// The CLI side of a decomposed run: rank 0 prepares the output folder and writes the
// frames (gathered, in id order: the same files a single-process run writes) and
// stats.json; every rank steps its share (mpi/decomposed_simulation.hpp).
#include "cli/mpi_run.hpp"

#include <fmt/format.h>

#include "drape/error.hpp"

#ifdef DRAPE_HAVE_MPI
#include <chrono>
#include <filesystem>

#include "cli/commands.hpp"
#include "cli/mpi_checkpoint.hpp"
#include "cli/scene_source.hpp"
#include "drape/drape_c.h"
#include "drape/scene_io.hpp"
#include "mpi/captured_error.hpp"
#include "mpi/comm.hpp"
#include "mpi/decomposed_simulation.hpp"
#include "output/checkpoint_file.hpp"
#include "output/frame_sink.hpp"
#include "output/output_dir.hpp"
#include "output/rank_checkpoints.hpp"
#include "output/stats_writer.hpp"
#endif

namespace drape::cli {

#ifndef DRAPE_HAVE_MPI

int mpi_run_command(const MpiRunRequest&) {
  fmt::print(stderr,
             "drape: error: started by an MPI launcher with several ranks, but this drape was built without MPI "
             "(install libopenmpi-dev and rebuild with -DDRAPE_ENABLE_MPI=ON), so every rank would run the whole "
             "scene into the same folder; run it without mpirun\n");
  return static_cast<int>(ExitCode::BadInput);
}

#else

namespace {

BackendKind backend_from(const std::string& s) {
  if (s == "cpu") return BackendKind::Cpu;
  if (s == "opencl") return BackendKind::OpenCL;
  if (s == "cuda") return BackendKind::Cuda;
  return BackendKind::Auto;
}

// Runs `body` on every rank; an Error on any rank becomes the same exit code on all of
// them (printed once, by the lowest rank that had it), so no rank waits for one that left.
template <typename F>
int agreed(MPI_Comm comm, F&& body) {
  const auto [code, message] = mpi::capture_error(body);
  const int worst = mpi::allreduce_max(comm, code);
  if (worst == 0) return 0;
  const int first = mpi::allreduce_min(comm, code != 0 ? mpi::rank(comm) : 1 << 30);
  if (first == mpi::rank(comm)) fmt::print(stderr, "drape: error: {}\n", message);
  return worst;
}

// What stats.json's frame record says of the split: the load (the largest rank's owned
// count over the mean) and how often the boxes were cut afresh so far.
nlohmann::ordered_json decomposition_record(const mpi::DecomposedSimulation& sim) {
  nlohmann::ordered_json d;
  d["ranks"] = sim.ranks();
  d["imbalance"] = sim.imbalance();
  d["rebalances"] = sim.rebalances();
  return {{"decomposition", d}};
}

// A step or restore that threw on every rank: the rank that stopped the run prints why.
int stopped(const mpi::DecomposedSimulation& sim, const Error& e) {
  if (sim.rank() == sim.failed_rank()) fmt::print(stderr, "drape: error: {}\n", e.what());
  return static_cast<int>(e.code());
}

// --resume DIR: rank 0 reads the manifest and every rank learns the step and rank count
// from it; then each rank reads its own file. Agreed errors: no rank is left waiting.
int read_resume_point(const std::string& dir, MPI_Comm comm, std::optional<MpiResumePoint>& point) {
  std::vector<std::int64_t> manifest{0, 0};
  int code = agreed(comm, [&] {
    if (mpi::rank(comm) != 0) return;
    if (!has_rank_manifest(dir) && std::filesystem::exists(std::filesystem::path(dir) / "checkpoint.bin"))
      throw Error(ExitCode::BadInput, fmt::format("--resume {}: the checkpoint there is of a single-process run "
                                                  "(checkpoint.bin); resume it without mpirun",
                                                  dir));
    const RankManifest m = read_rank_manifest(dir);
    manifest = {m.ranks, m.step};
  });
  if (code != 0) return code;
  mpi::broadcast_records(comm, manifest);
  return agreed(comm, [&] {
    const int ranks = mpi::size(comm);
    if (manifest[0] != ranks)
      throw Error(ExitCode::BadInput,
                  fmt::format("--resume {}: the checkpoint is of a run over {} MPI ranks and this one has {}; resume "
                              "with mpirun -np {} (each rank's file holds its own particles and boxes)",
                              dir, manifest[0], ranks, manifest[0]));
    const int me = mpi::rank(comm);
    const std::filesystem::path path = rank_checkpoint_path(dir, me, manifest[1]);
    point = decode_mpi_checkpoint(read_checkpoint_file(path), path.string());
    point->request.out_dir = dir;
    point->request.resume_dir = dir;
    // A newer set a killed run left incomplete, or an older one.
    remove_other_rank_checkpoints(dir, me, manifest[1]);
  });
}

int run(MpiRunRequest req, MPI_Comm comm) {
  const auto started = std::chrono::steady_clock::now();
  const int me = mpi::rank(comm);
  std::optional<MpiResumePoint> resume;
  if (!req.resume_dir.empty()) {
    if (const int code = read_resume_point(req.resume_dir, comm, resume); code != 0) return code;
    req = resume->request;
  }
  const bool checkpoints = req.checkpoint_every > 0 || resume;
  SceneSource source;
  std::optional<Scene> scene;
  std::optional<mpi::DecomposedSimulation> sim;
  std::optional<FrameSink> frames;
  std::optional<StatsWriter> stats;
  std::optional<preview::PreviewWriter> preview;
  FrameFormat format = FrameFormat::Ply;
  // Every rank reads and checks the scene (the same rules, the same refusal); rank 0
  // alone touches the output folder.
  int code = agreed(comm, [&] {
    if (!req.unsupported.empty())
      throw Error(ExitCode::BadInput, fmt::format("{} does not combine with a decomposed run (mpirun -np {}) yet "
                                                  "(docs/mpi.md); drop it or run as one process",
                                                  req.unsupported, mpi::size(comm)));
    if (req.checkpoint_every > 0 && (req.preview.preview || req.preview.video))
      throw Error(ExitCode::BadInput, "--checkpoint-every does not combine with --preview/--video yet");
    // A checkpoint keeps the scene's text, so a resumed run reads what the run read.
    if (resume) source = resume->scene;
    else if (checkpoints) source = scene_source(req.scene_path);
    if (checkpoints) scene = parse_scene(source.text, source.name, source.base_dir);
    else scene = req.scene_path.empty() ? parse_scene(default_scene_text(), "fountain") : load_scene_file(req.scene_path);
    format = parse_frame_format(req.format);
    RunOptions options;
    if (!req.backend.empty()) options.backend = backend_from(req.backend);
    if (req.precision == "float32") options.precision = Precision::Float32;
    if (req.precision == "float64") options.precision = Precision::Float64;
    options.steps = req.steps;
    mpi::DecompositionOptions decomposition;
    if (req.rebalance_threshold) decomposition.rebalance_threshold = *req.rebalance_threshold;
    sim.emplace(*scene, options, comm, decomposition);
  });
  if (code != 0) return code;
  if (resume) {
    try {
      sim->restore_state(resume->simulation);  // collective
    } catch (const Error& e) {
      return stopped(*sim, e);
    }
  }
  code = agreed(comm, [&] {
    if (me != 0) return;
    // Rank 0 draws the preview (and finds ffmpeg for --video) from the gathered frames.
    const auto preview_opts = preview_options(req.preview, *scene);
    if (resume) remove_interrupted_writes(req.out_dir);  // a killed run may have left some
    else prepare_output_dir(req.out_dir, req.overwrite);
    frames.emplace(req.out_dir, format);
    if (preview_opts) preview.emplace(req.out_dir, *scene, *preview_opts);
    RunDescription run;
    run.scene = scene->name;
    run.drape_version = drape_version();
    run.integrator = to_string(scene->time.integrator);
    run.backend = sim->backend_name();
    run.device = fmt::format("{} MPI ranks", sim->ranks());
    run.precision = to_string(sim->precision());
    stats.emplace(req.out_dir, run, optional_stats_keys(*scene));
  });
  if (code != 0) return code;
  if (req.verbose && me == 0)
    fmt::print("scene {}: backend cpu on {} MPI ranks, precision {}, halo {:g} m\n", scene->name, sim->ranks(),
               to_string(sim->precision()), sim->halo_width());
  const double earlier_seconds = resume ? resume->wall_seconds : 0.0;
  auto wall = [&] {
    return earlier_seconds + std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  };
  std::int64_t frame_index = 0;
  std::vector<double> frame_times;
  if (resume && me == 0) {
    frame_index = resume->frame_index;
    frame_times = resume->frame_times;
    for (std::size_t k = 0; k < frame_times.size(); ++k) frames->note_existing(static_cast<std::int64_t>(k), frame_times[k]);
    stats->restore_records(resume->stats_records);
  }
  auto write_frame = [&] {
    const ParticleSnapshot particles = sim->gather();  // collective
    const SimulationStats st = sim->stats();          // collective
    ++frame_index;
    return agreed(comm, [&] {
      if (me != 0) return;
      const FrameStamp stamp{frame_index - 1, sim->step_index(), sim->time()};
      if (format != FrameFormat::None) frames->write(particles, stamp);
      if (preview) preview->write(particles, stamp);
      stats->add(st, decomposition_record(*sim));
      stats->flush(wall());
      frame_times.push_back(sim->time());
    });
  };
  // Each rank's file, then (once all are durable) the manifest that commits the set,
  // then the older sets go.
  auto write_checkpoint = [&] {
    MpiResumePoint point;
    point.request = req;
    point.scene = source;
    if (me == 0) {
      point.frame_index = frame_index;
      point.frame_times = frame_times;
      point.stats_records = stats->records();
    }
    point.wall_seconds = wall();
    point.simulation = sim->checkpoint_state();
    const std::int64_t step = sim->step_index();
    int c = agreed(comm, [&] {
      write_checkpoint_file(rank_checkpoint_path(req.out_dir, me, step), encode_mpi_checkpoint(point));
    });
    if (c == 0) c = agreed(comm, [&] {
      if (me == 0) write_rank_manifest(req.out_dir, {sim->ranks(), step});
    });
    if (c == 0) remove_other_rank_checkpoints(req.out_dir, me, step);
    return c;
  };
  if (!resume && (code = write_frame()) != 0) return code;
  while (!sim->done()) {
    try {
      sim->advance();
    } catch (const Error& e) {
      if (me == 0) {  // the frames before it
        if (preview) preview->finish();
        stats->flush(wall());
      }
      return stopped(*sim, e);
    }
    if (sim->frame_due() && (code = write_frame()) != 0) return code;
    if (req.checkpoint_every > 0 && !sim->done() && sim->step_index() % req.checkpoint_every == 0 &&
        (code = write_checkpoint()) != 0)
      return code;
  }
  code = agreed(comm, [&] {
    if (preview) preview->finish();  // rank 0's: the images, the contact sheet, the video
  });
  if (code != 0) return code;
  const std::int64_t bytes = mpi::allreduce_sum(comm, sim->halo().bytes_sent);
  const std::int64_t ghosts = mpi::allreduce_sum(comm, sim->halo().ghosts);
  // Only what is there: no frame files with --format none.
  const std::string frames_written =
      format == FrameFormat::None ? std::string() : fmt::format("{} {} frame(s), ", frame_index, to_string(format));
  if (me == 0 && !req.quiet)
    fmt::print("drape: {} steps, t = {:g} s on {} ranks ({} halo rebuilds, {} rebalances, imbalance {:.3f}, {} ghosts "
               "now, {:.3g} MB exchanged), {}stats.json written to {}\n",
               sim->step_index(), sim->time(), sim->ranks(), sim->halo().rebuilds, sim->rebalances(),
               sim->imbalance(), ghosts, bytes * 1e-6, frames_written, req.out_dir);
  return 0;
}

}  // namespace

int mpi_run_command(const MpiRunRequest& request) {
  mpi::Session session(nullptr, nullptr);
  return run(request, MPI_COMM_WORLD);
}

#endif

}  // namespace drape::cli
