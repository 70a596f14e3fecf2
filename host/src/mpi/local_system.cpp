#include "mpi/local_system.hpp"

#include <algorithm>
#include <map>
#include <tuple>

namespace drape::mpi {

LocalSystem::LocalSystem(const Scene& base, const RunOptions& options, const std::vector<ParticleRecord>& owned,
                         const std::vector<ParticleRecord>& ghosts, double h)
    : dt_(h), owned_count_(owned.size()), ghost_count_(ghosts.size()) {
  Scene scene = base;
  scene.particles.clear();
  // One group per (mass, radius, pinned): the local ids run group by group.
  using Key = std::tuple<double, double, std::int64_t>;
  std::map<Key, std::size_t> group_of;
  std::vector<std::vector<std::size_t>> members;
  auto add = [&](const ParticleRecord& p, std::size_t k) {
    const Key key{p.mass, p.radius, p.pinned};
    auto it = group_of.find(key);
    if (it == group_of.end()) {
      it = group_of.emplace(key, scene.particles.size()).first;
      ParticleGroup g;
      g.mass = p.mass;
      g.radius = p.radius;
      g.pinned = p.pinned != 0;
      scene.particles.push_back(g);
      members.emplace_back();
    }
    ParticleGroup& g = scene.particles[it->second];
    g.positions.push_back(p.x);
    g.velocities.push_back(p.v);
    members[it->second].push_back(k);
  };
  for (std::size_t k = 0; k < owned.size(); ++k) add(owned[k], k);
  for (std::size_t k = 0; k < ghosts.size(); ++k) add(ghosts[k], owned.size() + k);
  local_of_.assign(owned.size() + ghosts.size(), -1);
  std::int64_t next = 0;
  for (const auto& m : members)
    for (std::size_t k : m) local_of_[k] = next++;
  ghost_local_ids_.assign(local_of_.begin() + static_cast<std::ptrdiff_t>(owned.size()), local_of_.end());

  scene.time.dt = h;
  scene.time.duration.reset();
  scene.time.steps.reset();
  scene.time.frame_dt.reset();
  scene.time.output_every = 1'000'000'000;  // the local run writes no frames
  scene.time.adaptive.enabled = false;
  RunOptions local = options;
  local.steps = 1'000'000'000;  // never done: the decomposition's clock ends the run
  local.stop_when_unstable = false;
  sim_ = std::make_unique<Simulation>(scene, local);
}

void LocalSystem::set_ghosts(const std::vector<GhostState>& states) {
  if (ghost_count_ == 0) return;
  std::vector<Vec3> x(states.size()), v(states.size());
  for (std::size_t k = 0; k < states.size(); ++k) {
    x[k] = states[k].x;
    v[k] = states[k].v;
  }
  sim_->set_states(ghost_local_ids_, x, v);
}

void LocalSystem::read_owned(std::vector<ParticleRecord>& owned) const {
  const ParticleSnapshot snap = sim_->particles();  // ascending local id = index
  for (std::size_t k = 0; k < owned_count_; ++k) {
    const auto i = static_cast<std::size_t>(local_of_[k]);
    owned[k].x = snap.positions[i];
    owned[k].v = snap.velocities[i];
  }
}

std::vector<GhostState> LocalSystem::read_ghosts() const {
  const ParticleSnapshot snap = sim_->particles();
  std::vector<GhostState> out(ghost_count_);
  for (std::size_t k = 0; k < ghost_count_; ++k) {
    const auto i = static_cast<std::size_t>(ghost_local_ids_[k]);
    out[k] = {snap.positions[i], snap.velocities[i]};
  }
  return out;
}

}  // namespace drape::mpi
