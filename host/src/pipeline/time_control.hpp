// The run's clock: the size of the next step (fixed, or the adaptive controller's
// proposal), steps shortened to land exactly on a frame time or the end of the run, when
// a frame is due and when the run is over. Knows nothing of the device: the pipeline
// takes the trial steps and hands their error norms here.
#pragma once

#include <cstdint>
#include <optional>

#include "drape/scene.hpp"
#include "integrators/step_controller.hpp"
#include "output/checkpoint_file.hpp"

namespace drape {

// The step being taken: its size, and whether it ends exactly on `target` (a frame time
// or the end of the run) rather than at t + h.
struct PlannedStep {
  double h = 0.0;
  bool lands = false;
  double target = 0.0;
  double h_free = 0.0;  // the controller's size, before a landing shortened it
};

class TimeControl {
 public:
  // `steps_override`: RunOptions::steps (fixed stepping; a cap on an adaptive run).
  TimeControl(const TimeSettings& settings, std::optional<std::int64_t> steps_override);

  // Adaptive stepping: the step controller, for an error estimate of order `error_order`
  // (known once the stepper is built).
  void start_controller(int error_order);

  // The next step: the nominal size, landed on the next target where it would reach it.
  PlannedStep plan() const;
  // Adaptive stepping: judges a trial of `step` whose error norm relative to the
  // tolerance is `error` (<= 1 accepts; non-finite when the trial blew up). Accepting
  // sets the next proposal and returns true; rejecting shrinks `step` for the next trial
  // and returns false. Throws UnstableError once the step falls below
  // time.adaptive.min_dt.
  bool accept(PlannedStep& step, double error);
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
  std::int64_t rejected_steps() const { return controller_ ? controller_->rejected_steps() : 0; }

  // Checkpoints: the proposal, the last step, the counters and the frame schedule.
  void save(ByteWriter& out) const;
  void restore(ByteReader& in);
  // The step controller's history, kept apart so that a state saved before the
  // controller had one (format 4) restores: `restart` starts it afresh instead.
  void save_controller(ByteWriter& out) const;
  void restore_controller(ByteReader& in);
  void restart_controller();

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
  int error_order_ = 0;
  std::optional<StepController> controller_;  // adaptive steps only
};

}  // namespace drape
