// The run's clock: the size of the next step (fixed, or the adaptive controller's
// proposal), steps shortened to land exactly on a frame time or the end of the run, when
// a frame is due and when the run is over. Knows nothing of the device: the pipeline
// takes the trial steps and hands their error norms here.
#pragma once

#include <cstdint>
#include <optional>

#include "drape/scene.hpp"
#include "output/checkpoint_file.hpp"

namespace drape {

// The step being taken: its size, and whether it ends exactly on `target` (a frame time
// or the end of the run) rather than at t + h.
struct PlannedStep {
  double h = 0.0;
  bool lands = false;
  double target = 0.0;
};

// The adaptive controller's step-size factor after a trial whose error norm relative to
// the tolerance is `error` (<= 1 accepts), for an estimate of order `error_order`. One
// function, so that another controller replaces exactly this.
double step_size_factor(double error, double error_order);

class TimeControl {
 public:
  // `steps_override`: RunOptions::steps (fixed stepping; a cap on an adaptive run).
  TimeControl(const TimeSettings& settings, std::optional<std::int64_t> steps_override);

  // The next step: the nominal size, landed on the next target where it would reach it.
  PlannedStep plan() const;
  // Adaptive stepping: judges a trial of `step` (error norm `error` as above; non-finite
  // when the trial blew up). Accepting sets the next proposal and returns true;
  // rejecting shrinks `step` for the next trial and returns false. Throws UnstableError
  // once the step falls below time.adaptive.min_dt.
  bool accept(PlannedStep& step, double error, double error_order);
  // Moves the clock over the accepted step; returns the time the step started at.
  double complete(const PlannedStep& step);
  // Whether the step just completed ends on a frame (update_frame_schedule's rule,
  // without its update).
  bool frame_due_now() const;
  // After each step: whether it ends on a frame, and whether the run is over.
  void update_frame_schedule();

  bool adaptive() const { return adaptive_; }
  bool finished() const { return finished_; }
  bool frame_is_due() const { return frame_is_due_; }
  std::int64_t step() const { return step_; }
  double time() const { return t_; }
  double last_dt() const { return last_dt_; }
  double dt_nominal() const { return dt_nominal_; }

  // Checkpoints: the proposal, the last step, the counters and the frame schedule.
  void save(ByteWriter& out) const;
  void restore(ByteReader& in);

 private:
  double frame_time(std::int64_t frame) const { return static_cast<double>(frame) * *settings_.frame_dt; }
  // The time this step must not overshoot: the end of the run, or the next frame time
  // when frames are spaced in seconds (steps land on them exactly).
  std::optional<double> landing_target() const;

  TimeSettings settings_;
  bool adaptive_ = false;
  std::optional<std::int64_t> step_limit_;  // fixed-steps mode, or the --steps cap
  std::optional<double> end_time_;          // duration mode
  double dt_nominal_ = 0.0;                 // the fixed dt, or the controller's proposal
  double last_dt_ = 0.0;
  std::int64_t step_ = 0;
  double t_ = 0.0;
  std::int64_t frames_written_ = 1;  // the initial frame
  std::int64_t steps_since_frame_ = 0;
  bool frame_is_due_ = true;  // the initial state
  bool finished_ = false;
};

}  // namespace drape
