// Step-size control of the adaptive steps (time.adaptive): given the error of a trial
// step relative to the tolerance, whether to accept it and the size of the next trial.
//
// A PI controller (Gustafsson) in Hairer & Wanner's form: on acceptance
//   h_next = h · clamp(safety · err^(−alpha) · err_prev^beta, 1/5, 10),
// alpha = 1/k − 0.75 beta, k the order of the error estimate's leading term (5 for the
// 5(4) pairs), err_prev the previous accepted step's error (at least 1e-4), safety 0.9.
// beta = 0.4/k is Gustafsson's (alpha = 0.7/k; 0.08 for k = 5): the beta term damps the
// accept/reject cycles that a pure err^(−1/k) rule falls into, and DOPRI5's lighter
// 0.04 still rejected one step in six on an undamped spring at loose tolerances.
// A rejected step retries at h · max(1/5, safety · err^(−alpha)), and the step accepted
// right after a rejection proposes no growth (growing at once is what got it rejected).
#pragma once

#include <cstdint>

#include "output/checkpoint_file.hpp"

namespace drape {

struct StepControllerSettings {
  double safety = 0.9;
  double beta_k = 0.4;      // beta · k, the previous error's weight (0: the classic I controller)
  double min_factor = 0.2;  // bounds of h_next / h
  double max_factor = 10.0;
};

class StepController {
 public:
  // `error_order`: the error estimate is O(h^(error_order + 1)) (4 for the 5(4) pairs;
  // p for step doubling of a scheme of order p).
  explicit StepController(int error_order, const StepControllerSettings& settings = {});

  struct Decision {
    bool accept = false;
    double next_h = 0.0;  // the next trial's size: the retry's, or the next step's
  };
  // `err`: the trial's error norm over the tolerance (<= 1 accepts; non-finite rejects).
  Decision judge(double err, double h);

  std::int64_t rejected_steps() const { return rejected_steps_; }

  // Checkpoints: the previous error, the rejection flag and the count.
  void save(ByteWriter& out) const;
  void restore(ByteReader& in);

 private:
  StepControllerSettings settings_;
  double alpha_, beta_;
  double previous_error_ = 1e-4;  // Hairer & Wanner's start: no history yet
  bool last_rejected_ = false;
  std::int64_t rejected_steps_ = 0;
};

}  // namespace drape
