#include "pipeline/time_control.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "drape/error.hpp"

namespace drape {

TimeControl::TimeControl(const TimeSettings& settings, std::optional<std::int64_t> steps_override)
    : settings_(settings), adaptive_(settings.adaptive.enabled), dt_nominal_(settings.dt), last_dt_(settings.dt) {
  if (steps_override) {
    step_limit_ = *steps_override;
    if (adaptive_) end_time_ = settings.duration;
  } else if (settings.steps) {
    step_limit_ = *settings.steps;
  } else {
    end_time_ = settings.duration;
  }
}

std::optional<double> TimeControl::landing_target() const {
  std::optional<double> target = end_time_;
  if (settings_.frame_dt && (end_time_ || adaptive_)) {
    const double f = frame_time(frames_written_);
    if (!target || f < *target) target = f;
  }
  return target;
}

void TimeControl::start_controller(int error_order) {
  error_order_ = error_order;
  controller_.emplace(error_order);
}

PlannedStep TimeControl::plan() const {
  PlannedStep step;
  step.h = dt_nominal_;
  if (adaptive_) step.h = std::min(step.h, settings_.adaptive.max_dt);
  step.h_free = step.h;
  if (const auto target = landing_target()) {
    const double remaining = *target - t_;
    // Land when the step would reach or pass the target, or stop a hair short of it.
    if (step.h >= remaining * (1.0 - 1e-9)) {
      step.h = remaining;
      step.lands = true;
      step.target = *target;
    }
  }
  return step;
}

bool TimeControl::accept(PlannedStep& step, double error) {
  if (!controller_) throw Error(ExitCode::Failure, "TimeControl::accept before start_controller");
  const StepController::Decision d = controller_->judge(error, step.h);
  if (d.accept) {
    // A step shortened to land on a frame says nothing against the size it was cut from.
    dt_nominal_ = step.lands ? std::max(d.next_h, step.h_free) : d.next_h;
    return true;
  }
  step.h = step.h_free = d.next_h;
  step.lands = false;
  if (step.h < settings_.adaptive.min_dt)
    throw UnstableError(fmt::format(
        "the run became unstable at step {} (t = {:.9g} s): the adaptive step fell to {:.3g} s, below "
        "time.adaptive.min_dt = {:g} s. Remedy: loosen time.adaptive.tolerance (now {:g}), lower min_dt, or "
        "use time.integrator \"implicit_euler\" for stiff springs.",
        step_, t_, step.h, settings_.adaptive.min_dt, settings_.adaptive.tolerance));
  if (const auto target = landing_target(); target && step.h >= (*target - t_) * (1.0 - 1e-9)) {
    step.h = *target - t_;
    step.lands = true;
    step.target = *target;
  }
  return false;
}

double TimeControl::complete(const PlannedStep& step) {
  const double t0 = t_;
  t_ = step.lands ? step.target : t_ + step.h;
  last_dt_ = step.h;
  ++step_;
  ++steps_since_frame_;
  return t0;
}

bool TimeControl::frame_due_now() const {
  if ((step_limit_ && step_ >= *step_limit_) || (end_time_ && t_ >= *end_time_)) return true;
  if (settings_.frame_dt) return t_ >= frame_time(frames_written_) * (1.0 - 1e-12);
  return steps_since_frame_ >= settings_.output_every;
}

void TimeControl::update_frame_schedule() {
  finished_ = (step_limit_ && step_ >= *step_limit_) || (end_time_ && t_ >= *end_time_);
  bool due = false;
  if (settings_.frame_dt) {
    const double f = frame_time(frames_written_);
    if (t_ >= f * (1.0 - 1e-12)) due = true;
  } else if (steps_since_frame_ >= settings_.output_every) {
    due = true;
  }
  frame_is_due_ = due || finished_;
  if (frame_is_due_) {
    ++frames_written_;
    steps_since_frame_ = 0;
  }
}

void TimeControl::save(ByteWriter& out) const {
  out.put<double>(dt_nominal_);
  out.put<double>(last_dt_);
  out.put<std::int64_t>(step_);
  out.put<double>(t_);
  out.put<std::int64_t>(frames_written_);
  out.put<std::int64_t>(steps_since_frame_);
  out.put<std::uint8_t>(frame_is_due_);
  out.put<std::uint8_t>(finished_);
}

void TimeControl::save_controller(ByteWriter& out) const {
  if (controller_) controller_->save(out);
}

void TimeControl::restore_controller(ByteReader& in) {
  if (controller_) controller_->restore(in);
}

void TimeControl::restart_controller() {
  if (controller_) controller_.emplace(error_order_);
}

void TimeControl::restore(ByteReader& in) {
  dt_nominal_ = in.get<double>();
  last_dt_ = in.get<double>();
  step_ = in.get<std::int64_t>();
  t_ = in.get<double>();
  frames_written_ = in.get<std::int64_t>();
  steps_since_frame_ = in.get<std::int64_t>();
  frame_is_due_ = in.get<std::uint8_t>() != 0;
  finished_ = in.get<std::uint8_t>() != 0;
}

}  // namespace drape
