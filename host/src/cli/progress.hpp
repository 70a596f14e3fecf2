// A one-line progress bar on stderr, shown only on a terminal and only once a run has
// lasted a second (short runs print nothing).
#pragma once

#include <chrono>
#include <string>

namespace drape::cli {

class ProgressBar {
 public:
  explicit ProgressBar(bool enabled);
  ~ProgressBar();
  // fraction in [0, 1]; label: e.g. "step 120, t = 0.5 s".
  void update(double fraction, const std::string& label);
  void finish();

 private:
  using Clock = std::chrono::steady_clock;
  bool enabled_;
  bool shown_ = false;
  Clock::time_point start_ = Clock::now();
  Clock::time_point last_ = start_;
};

}  // namespace drape::cli
