#include "mpi/decomposed_simulation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>

#include "mpi/captured_error.hpp"
#include "mpi/comm.hpp"
#include "mpi/contact_count.hpp"
#include "mpi/decomposable.hpp"
#include "output/checkpoint_file.hpp"
#include "pipeline/unstable_message.hpp"
#include "scene/validate_scene.hpp"

namespace drape::mpi {

namespace {

double norm(const Vec3& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }
double distance(const Vec3& a, const Vec3& b) { return norm({a[0] - b[0], a[1] - b[1], a[2] - b[2]}); }
bool finite(const Vec3& a) { return std::isfinite(a[0]) && std::isfinite(a[1]) && std::isfinite(a[2]); }

const Scene& checked(const Scene& scene, const RunOptions& options, MPI_Comm comm) {
  scene_rules::validate_scene(scene, SceneLimits{}, !options.steps);  // the single-process rules first
  refuse_undecomposable(scene, size(comm));
  if (options.backend && *options.backend != BackendKind::Cpu && *options.backend != BackendKind::Auto && size(comm) > 1)
    throw Error(ExitCode::BadInput, fmt::format("--backend {}: the domain decomposition (mpirun -np N > 1) runs the cpu "
                                                "backend only so far (docs/mpi.md); use --backend cpu",
                                                to_string(*options.backend)));
  return scene;
}

}  // namespace

DecomposedSimulation::DecomposedSimulation(const Scene& scene, const RunOptions& options, MPI_Comm comm,
                                           const DecompositionOptions& decomposition)
    : scene_(checked(scene, options, comm)),
      options_(options),
      comm_(comm),
      rank_(mpi::rank(comm)),
      ranks_(mpi::size(comm)),
      precision_(options.precision.value_or(scene.precision)),
      clock_(scene.time, options.steps),
      decomposition_(decomposition) {
  options_.backend = BackendKind::Cpu;
  depth_ = dependency_depth(scene_.time.integrator);
  // Every rank expands the same scene into the same records, ids in declaration order
  // (the single-process numbering), and cuts the same partition from them.
  std::vector<ParticleRecord> all;
  std::vector<Vec3> points;
  double max_radius = 0.0;
  for (const ParticleGroup& g : scene_.particles)
    for (std::size_t k = 0; k < g.positions.size(); ++k) {
      ParticleRecord p;
      p.id = static_cast<std::int64_t>(all.size());
      p.x = g.positions[k];
      p.v = g.velocities.empty() || g.pinned ? Vec3{0, 0, 0} : g.velocities[k];
      p.mass = g.mass;
      p.radius = g.radius;
      p.pinned = g.pinned ? 1 : 0;
      max_radius = std::max(max_radius, g.radius);
      all.push_back(p);
      points.push_back(p.x);
    }
  if (scene_.contacts.enabled) contact_width_ = 2.0 * max_radius;
  // The runaway rule of the single-process check (pipeline/simulation_impl.cpp): the
  // initial bounding box of all particles, not of this rank's.
  Vec3 lo = points.empty() ? Vec3{0, 0, 0} : points.front(), hi = lo;
  for (const Vec3& p : points)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], p[k]);
      hi[k] = std::max(hi[k], p[k]);
    }
  for (int k = 0; k < 3; ++k) box_center_[k] = 0.5 * (lo[k] + hi[k]);
  const double diag = distance(lo, hi);
  runaway_distance_ = 0.5 * diag + 1e6 * std::max(1.0, diag);

  partition_ = std::make_unique<Partition>(points, ranks_);
  for (const ParticleRecord& p : all)
    if (partition_->owner(p.x) == rank_) owned_.push_back(p);
  rebuild(clock_.plan().h);
}

DecomposedSimulation::~DecomposedSimulation() = default;

void DecomposedSimulation::migrate() {
  std::vector<std::vector<ParticleRecord>> out(static_cast<std::size_t>(ranks_));
  std::vector<ParticleRecord> kept;
  for (const ParticleRecord& p : owned_) {
    const int to = partition_->owner(p.x);
    (to == rank_ ? kept : out[static_cast<std::size_t>(to)]).push_back(p);
  }
  std::vector<ParticleRecord> arrived = exchange_records(comm_, out);
  kept.insert(kept.end(), arrived.begin(), arrived.end());
  std::sort(kept.begin(), kept.end(), [](const ParticleRecord& a, const ParticleRecord& b) { return a.id < b.id; });
  owned_ = std::move(kept);
}

DecomposedSimulation::Load DecomposedSimulation::measure_load() {
  std::vector<double> largest{static_cast<double>(owned_.size())}, total = largest;
  allreduce_max(comm_, largest);
  allreduce_sum(comm_, total);
  return {largest[0], total[0] / ranks_};
}

void DecomposedSimulation::rebalance() {
  std::vector<Vec3> mine;
  mine.reserve(owned_.size());
  for (const ParticleRecord& p : owned_) mine.push_back(p.x);
  const std::vector<Vec3> all = gather_to_root(comm_, mine);
  std::vector<double> tree;
  if (rank_ == 0) tree = Partition(all, ranks_).encode();
  broadcast_records(comm_, tree);
  partition_ = std::make_unique<Partition>(Partition::decode(tree));
  ++rebalances_;
}

void DecomposedSimulation::rebuild(double h) {
  migrate();
  Load load = measure_load();
  // No re-cut when the largest rank holds no more than an even share rounded up: no cut
  // can do better then, and a small run would re-cut at every rebuild.
  const double threshold = decomposition_.rebalance_threshold;
  if (threshold > 0.0 && load.imbalance() > threshold && load.largest > std::ceil(load.mean)) {
    rebalance();
    migrate();
    load = measure_load();
  }
  imbalance_ = load.imbalance();

  // The halo: depth_ contact widths, each widened by how far two particles can close in
  // within a step (4·h·v_max: the broad phase's own reach rule, 2·h·|v|, for each of
  // them), plus the migration margin that lets the ghost set stand for several steps.
  std::vector<double> speed{0.0};
  for (const ParticleRecord& p : owned_) speed[0] = std::max(speed[0], norm(p.v));
  allreduce_max(comm_, speed);
  const double vmax = std::isfinite(speed[0]) ? speed[0] : 0.0;
  margin_ = std::max({scene_.contacts.skin, 0.5 * contact_width_, 10.0 * h * vmax});
  halo_width_ = contact_width_ > 0.0 ? depth_ * (contact_width_ + 4.0 * h * vmax) + margin_ : 0.0;

  send_.assign(static_cast<std::size_t>(ranks_), {});
  std::vector<std::vector<ParticleRecord>> ghosts_out(static_cast<std::size_t>(ranks_));
  if (halo_width_ > 0.0)
    for (std::size_t k = 0; k < owned_.size(); ++k)
      for (int r = 0; r < ranks_; ++r)
        if (r != rank_ && partition_->box(r).distance(owned_[k].x) < halo_width_) {
          send_[static_cast<std::size_t>(r)].push_back(k);
          ghosts_out[static_cast<std::size_t>(r)].push_back(owned_[k]);
        }
  ghosts_ = exchange_records(comm_, ghosts_out);

  if (local_) force_evaluations_ += local_->simulation().stats().force_evaluations;
  local_.reset();
  if (!owned_.empty()) local_ = std::make_unique<LocalSystem>(scene_, options_, owned_, ghosts_, h);
  build_positions_.clear();
  for (const ParticleRecord& p : owned_) build_positions_.push_back(p.x);
  built_h_ = h;
  need_rebuild_ = false;
  ghosts_current_ = true;
  ++halo_.rebuilds;
  halo_.ghosts = static_cast<std::int64_t>(ghosts_.size());
  halo_.bytes_sent += take_bytes_sent();
}

void DecomposedSimulation::refresh_ghosts() {
  std::vector<std::vector<GhostState>> out(static_cast<std::size_t>(ranks_));
  for (int r = 0; r < ranks_; ++r)
    for (std::size_t k : send_[static_cast<std::size_t>(r)])
      out[static_cast<std::size_t>(r)].push_back({owned_[k].x, owned_[k].v});
  const std::vector<GhostState> in = exchange_records(comm_, out);
  for (std::size_t k = 0; k < in.size(); ++k) {
    ghosts_[k].x = in[k].x;
    ghosts_[k].v = in[k].v;
  }
  if (local_) local_->set_ghosts(in);
  ghosts_current_ = true;
  ++halo_.ghost_refreshes;
  halo_.bytes_sent += take_bytes_sent();
}

void DecomposedSimulation::advance() {
  if (clock_.finished()) throw Error(ExitCode::Failure, "DecomposedSimulation::advance called after the run finished");
  PlannedStep step = clock_.plan();
  // Both conditions are the same on every rank (a reduced flag, the shared clock), so
  // all ranks rebuild together: the exchanges inside are collective.
  if (need_rebuild_ || step.h != built_h_) {
    rebuild(step.h);
  } else if (!ghosts_current_) {
    refresh_ghosts();
  }
  auto [code, message] = capture_error([&] {
    if (local_) {
      local_->advance();
      local_->read_owned(owned_);
    }
  });
  ghosts_current_ = false;
  clock_.complete(step);
  clock_.update_frame_schedule();

  // The instability check on the owned particles, with the single-process rule and
  // message (pinned particles never move and are not checked, as there).
  double displacement = 0.0, vmax = 0.0;
  for (std::size_t k = 0; k < owned_.size() && code == 0; ++k) {
    const ParticleRecord& p = owned_[k];
    if (p.pinned) continue;
    const bool non_finite = !finite(p.x) || !finite(p.v);
    if (non_finite || distance(p.x, box_center_) > runaway_distance_) {
      code = static_cast<int>(ExitCode::Unstable);
      message = unstable_message_text(
          clock_.step(), clock_.time(), p.id, non_finite,
          fmt::format("went farther than {:.3g} m from the initial bounding box", runaway_distance_), clock_.last_dt());
      break;
    }
    displacement = std::max(displacement, distance(p.x, build_positions_[k]));
    vmax = std::max(vmax, norm(p.v));
  }
  // One reduction a step: any rank's failure, the largest move since the rebuild and the
  // top speed (which decide whether the ghost set still covers the reach).
  std::vector<double> r{static_cast<double>(code), displacement, vmax};
  allreduce_max(comm_, r);
  if (r[0] > 0) {
    const int bad_rank = allreduce_min(comm_, code != 0 ? rank_ : INT_MAX);
    const int bad_code = static_cast<int>(r[0]);
    stop(bad_code, bad_rank, rank_ == bad_rank ? message : std::string());
  }
  const double reach = contact_width_ > 0.0 ? depth_ * (contact_width_ + 4.0 * step.h * r[2]) : 0.0;
  const double slack = contact_width_ > 0.0 ? halo_width_ - reach : margin_;
  // A non-ghost is at least halo_width_ − 2Δ from every owned particle; it matters only
  // closer than the reach (without contacts: migrate once a particle may have left).
  need_rebuild_ = 2.0 * r[1] > slack;
}

void DecomposedSimulation::stop(int code, int bad_rank, const std::string& message) {
  failed_rank_ = bad_rank;
  const std::string text =
      rank_ == bad_rank ? message : fmt::format("rank {} stopped the run (its message says why)", bad_rank);
  if (code == static_cast<int>(ExitCode::Unstable)) throw UnstableError(text);
  throw Error(static_cast<ExitCode>(code), text);
}

namespace {
constexpr std::uint32_t kStateTag = 0x4d505331;  // "MPS1"
}  // namespace

std::string DecomposedSimulation::checkpoint_state() {
  ByteWriter w;
  w.put(kStateTag);
  w.put<std::int32_t>(ranks_);
  w.put<std::int32_t>(rank_);
  clock_.save(w);
  w.put_vector(partition_->encode());
  w.put_vector(owned_);
  for (std::int64_t c : {halo_.rebuilds, halo_.ghost_refreshes, halo_.bytes_sent, rebalances_}) w.put(c);
  w.put<std::int64_t>(force_evaluations_ + (local_ ? local_->simulation().stats().force_evaluations : 0));
  need_rebuild_ = true;
  return w.bytes();
}

void DecomposedSimulation::restore_state(const std::string& bytes) {
  auto [code, message] = capture_error([&] {
    ByteReader r(bytes, fmt::format("of rank {}", rank_));
    if (r.get<std::uint32_t>() != kStateTag) r.fail("not a decomposed run's state");
    const auto ranks = r.get<std::int32_t>();
    const auto rank = r.get<std::int32_t>();
    if (ranks != ranks_ || rank != rank_)
      r.fail(fmt::format("saved by rank {} of {}, read by rank {} of {}", rank, ranks, rank_, ranks_));
    TimeControl clock = clock_;
    clock.restore(r);
    Partition partition = Partition::decode(r.get_vector<double>());
    if (partition.parts() != ranks_) r.fail("the partition has another number of boxes");
    std::vector<ParticleRecord> owned = r.get_vector<ParticleRecord>();
    HaloCounters halo;
    std::int64_t rebalances = 0;
    for (std::int64_t* c : {&halo.rebuilds, &halo.ghost_refreshes, &halo.bytes_sent, &rebalances}) *c = r.get<std::int64_t>();
    const auto force_evaluations = r.get<std::int64_t>();
    if (!r.at_end()) r.fail("unexpected bytes after the state");
    // Nothing changes until every part has been read.
    clock_ = clock;
    *partition_ = std::move(partition);
    owned_ = std::move(owned);
    halo_ = halo;
    rebalances_ = rebalances;
    force_evaluations_ = force_evaluations;
  });
  const int worst = allreduce_max(comm_, code);
  if (worst != 0) {
    const int bad_rank = allreduce_min(comm_, code != 0 ? rank_ : INT_MAX);
    stop(worst, bad_rank, message);
  }
  // The rebuild the checkpointed run makes at its next step; the constructor's local
  // system (from the scene's initial state) goes without counting.
  local_.reset();
  take_bytes_sent();
  rebuild(clock_.plan().h);
}

std::vector<std::int64_t> DecomposedSimulation::owned_ids() const {
  std::vector<std::int64_t> ids;
  for (const ParticleRecord& p : owned_) ids.push_back(p.id);
  return ids;
}

ParticleSnapshot DecomposedSimulation::gather() {
  std::vector<ParticleRecord> all = gather_to_root(comm_, owned_);
  std::sort(all.begin(), all.end(), [](const ParticleRecord& a, const ParticleRecord& b) { return a.id < b.id; });
  ParticleSnapshot snap;
  for (const ParticleRecord& p : all) {
    snap.ids.push_back(p.id);
    snap.positions.push_back(p.x);
    snap.velocities.push_back(p.v);
    snap.radii.push_back(p.radius);
  }
  return snap;
}

std::int64_t DecomposedSimulation::count_contacts() const {
  return contact_width_ > 0.0 ? count_owned_contacts(owned_, ghosts_, contact_width_) : 0;
}

SimulationStats DecomposedSimulation::stats() {
  if (!ghosts_current_) refresh_ghosts();  // the contact count reads the ghosts
  SimulationStats st;
  st.step = clock_.step();
  st.time = clock_.time();
  st.dt = clock_.last_dt();
  const Vec3 g = scene_.gravity;
  std::vector<double> sums(7, 0.0);  // kinetic, potential, momentum xyz, particles, contacts
  double max_speed = 0.0;
  for (const ParticleRecord& p : owned_) {
    const double v2 = p.v[0] * p.v[0] + p.v[1] * p.v[1] + p.v[2] * p.v[2];
    max_speed = std::max(max_speed, std::sqrt(v2));
    sums[1] -= p.mass * (g[0] * p.x[0] + g[1] * p.x[1] + g[2] * p.x[2]);
    sums[5] += 1.0;
    if (p.pinned) continue;
    sums[0] += 0.5 * p.mass * v2;
    for (int k = 0; k < 3; ++k) sums[2 + static_cast<std::size_t>(k)] += p.mass * p.v[k];
  }
  sums[6] = static_cast<double>(count_contacts());
  allreduce_sum(comm_, sums);
  SimulationStats local;
  if (local_) local = local_->simulation().stats();
  std::vector<double> maxima{max_speed, static_cast<double>(force_evaluations_ + local.force_evaluations),
                             static_cast<double>(local.broad_phase_builds)};
  allreduce_max(comm_, maxima);
  st.kinetic_energy = sums[0];
  st.potential_energy = sums[1];
  st.momentum = {sums[2], sums[3], sums[4]};
  st.particles = static_cast<std::int64_t>(sums[5]);
  st.contacts = static_cast<std::int64_t>(sums[6]);
  st.max_speed = maxima[0];
  st.force_evaluations = static_cast<std::int64_t>(maxima[1]);
  st.broad_phase_builds = static_cast<std::int64_t>(maxima[2]);
  st.stage_seconds = local.stage_seconds;
  return st;
}

}  // namespace drape::mpi
