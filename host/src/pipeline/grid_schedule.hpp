// When the contacts' broad phase rebuilds its grid. Without a skin (contacts.skin 0) the
// grid is built every step. With one, the cells exceed the largest contact distance by a
// margin and the grid of the last build finds every pair exactly while no particle has
// moved more than half of it (Backend's contract), so the positions of the last build are
// kept to measure the motion against.
#pragma once

#include <cstdint>
#include <memory>

#include "backends/backend.hpp"

namespace drape {

class GridSchedule {
 public:
  // `margin`: SystemLayout::grid_margin (0: rebuild every step). `keep_reference`: keep
  // the build positions even without a margin, where a stage after the build moves
  // particles (impulse projection, self-collision), so that a checkpoint holds the
  // positions the grid was built from and a resumed run sorts the same slots.
  GridSchedule(Backend& backend, double margin, std::int64_t state_size, bool keep_reference);

  // Builds the grid over `state` (which the backend reorders into cell order).
  void build(DeviceVector& state);
  // After a step: whether the grid of the last build still finds every pair now and
  // through the next step. The next step's force evaluations may look up to about
  // dt·|v| past the state (stage states, Verlet's end of step), and 2·dt·|v| leaves room
  // for the velocity to change within that step. Exact for symplectic Euler (its forces
  // are evaluated at the checked state only); for the multi-stage integrators the reach
  // is an estimate that a stiff contact's acceleration (h²|a|/2) can exceed: a thicker
  // skin covers it.
  bool still_exact(const DeviceVector& state, double dt_nominal);
  // Emission or a host write changed the slots: the next check rebuilds.
  void mark_stale() { stale_ = true; }

  double margin() const { return margin_; }
  // The positions of the last build (same slot order), or null when none are kept.
  const DeviceVector* reference() const { return reference_.get(); }

  // Builds since the last call (what a frame's stats report).
  std::int64_t take_builds_since_report();
  // Checkpoints: the cumulative build count and the count already reported.
  struct Counters {
    std::int64_t builds = 0, reported = 0;
  };
  Counters counters() const { return {builds_, reported_}; }
  void set_counters(const Counters& c) {
    builds_ = c.builds;
    reported_ = c.reported;
  }

 private:
  Backend& backend_;
  double margin_ = 0.0;
  std::unique_ptr<DeviceVector> reference_;
  bool stale_ = false;
  std::int64_t builds_ = 0;    // cumulative
  std::int64_t reported_ = 0;  // builds already reported by take_builds_since_report
};

}  // namespace drape
