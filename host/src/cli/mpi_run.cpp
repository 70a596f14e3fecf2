// The CLI side of a decomposed run: rank 0 prepares the output folder and writes the
// frames (gathered, in id order: the same files a single-process run writes) and
// stats.json; every rank steps its share (mpi/decomposed_simulation.hpp).
#include "cli/mpi_run.hpp"

#include <fmt/format.h>

#include "drape/error.hpp"

#ifdef DRAPE_HAVE_MPI
#include <chrono>

#include "cli/commands.hpp"
#include "drape/drape_c.h"
#include "drape/scene_io.hpp"
#include "mpi/captured_error.hpp"
#include "mpi/comm.hpp"
#include "mpi/decomposed_simulation.hpp"
#include "output/frame_sink.hpp"
#include "output/output_dir.hpp"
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

int run(const MpiRunRequest& req, MPI_Comm comm) {
  const auto started = std::chrono::steady_clock::now();
  const int me = mpi::rank(comm);
  std::optional<Scene> scene;
  std::optional<mpi::DecomposedSimulation> sim;
  std::optional<FrameSink> frames;
  std::optional<StatsWriter> stats;
  FrameFormat format = FrameFormat::Ply;
  // Every rank reads and checks the scene (the same rules, the same refusal); rank 0
  // alone touches the output folder.
  int code = agreed(comm, [&] {
    if (!req.unsupported.empty())
      throw Error(ExitCode::BadInput, fmt::format("{} does not combine with a decomposed run (mpirun -np {}) yet "
                                                  "(docs/mpi.md); drop it or run as one process",
                                                  req.unsupported, mpi::size(comm)));
    scene = req.scene_path.empty() ? parse_scene(default_scene_text(), "fountain") : load_scene_file(req.scene_path);
    format = parse_frame_format(req.format);
    RunOptions options;
    if (!req.backend.empty()) options.backend = backend_from(req.backend);
    if (req.precision == "float32") options.precision = Precision::Float32;
    if (req.precision == "float64") options.precision = Precision::Float64;
    options.steps = req.steps;
    sim.emplace(*scene, options, comm);
  });
  if (code != 0) return code;
  code = agreed(comm, [&] {
    if (me != 0) return;
    prepare_output_dir(req.out_dir, req.overwrite);
    frames.emplace(req.out_dir, format);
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
  auto wall = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count(); };
  std::int64_t frame_index = 0;
  auto write_frame = [&] {
    const ParticleSnapshot particles = sim->gather();  // collective
    const SimulationStats st = sim->stats();          // collective
    return agreed(comm, [&] {
      if (me != 0) return;
      if (format != FrameFormat::None) frames->write(particles, FrameStamp{frame_index, sim->step_index(), sim->time()});
      stats->add(st);
      stats->flush(wall());
    });
  };
  if ((code = write_frame()) != 0) return code;
  ++frame_index;
  while (!sim->done()) {
    try {
      sim->advance();
    } catch (const Error& e) {
      if (me == sim->failed_rank()) fmt::print(stderr, "drape: error: {}\n", e.what());
      if (me == 0) stats->flush(wall());  // the frames before it
      return static_cast<int>(e.code());
    }
    if (sim->frame_due()) {
      if ((code = write_frame()) != 0) return code;
      ++frame_index;
    }
  }
  const std::int64_t bytes = mpi::allreduce_sum(comm, sim->halo().bytes_sent);
  const std::int64_t ghosts = mpi::allreduce_sum(comm, sim->halo().ghosts);
  if (me == 0 && !req.quiet)
    fmt::print("drape: {} steps, t = {:g} s on {} ranks ({} halo rebuilds, {} ghosts now, {:.3g} MB exchanged), {} {} "
               "frame(s), stats.json written to {}\n",
               sim->step_index(), sim->time(), sim->ranks(), sim->halo().rebuilds, ghosts, bytes * 1e-6, frame_index,
               to_string(format), req.out_dir);
  return 0;
}

}  // namespace

int mpi_run_command(const MpiRunRequest& request) {
  mpi::Session session(nullptr, nullptr);
  return run(request, MPI_COMM_WORLD);
}

#endif

}  // namespace drape::cli
