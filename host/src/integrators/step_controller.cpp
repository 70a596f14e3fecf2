#include "integrators/step_controller.hpp"

#include <algorithm>
#include <cmath>

namespace drape {

StepController::StepController(int error_order, const StepControllerSettings& settings)
    : settings_(settings),
      alpha_((1.0 - 0.75 * settings.beta_k) / (error_order + 1.0)),
      beta_(settings.beta_k / (error_order + 1.0)) {}

StepController::Decision StepController::judge(double err, double h) {
  Decision d;
  if (!std::isfinite(err) || err > 1.0) {
    // The retry's size from this error alone: the previous error says nothing about it.
    const double factor =
        std::isfinite(err) ? std::max(settings_.min_factor, settings_.safety * std::pow(err, -alpha_))
                           : settings_.min_factor;
    d.next_h = h * std::min(factor, 1.0);
    last_rejected_ = true;
    ++rejected_steps_;
    return d;
  }
  d.accept = true;
  const double e = std::max(err, 1e-10);  // an exact step (err = 0) grows by max_factor
  double factor = settings_.safety * std::pow(e, -alpha_) * std::pow(previous_error_, beta_);
  factor = std::clamp(factor, settings_.min_factor, settings_.max_factor);
  if (last_rejected_) factor = std::min(factor, 1.0);
  d.next_h = h * factor;
  previous_error_ = std::max(err, 1e-4);
  last_rejected_ = false;
  return d;
}

void StepController::save(ByteWriter& out) const {
  out.put<double>(previous_error_);
  out.put<std::uint8_t>(last_rejected_);
  out.put<std::int64_t>(rejected_steps_);
}

void StepController::restore(ByteReader& in) {
  previous_error_ = in.get<double>();
  last_rejected_ = in.get<std::uint8_t>() != 0;
  rejected_steps_ = in.get<std::int64_t>();
  if (!(previous_error_ > 0.0) || !std::isfinite(previous_error_) || rejected_steps_ < 0)
    in.fail("the step controller's state is not valid");
}

}  // namespace drape
