// Wall-clock seconds per pipeline stage since the last take(), in first-use order.
//
// Asynchronous devices must be charged to the stage that queued the work. Where the
// backend has device timestamps (Backend::record_mark: cuda), a stage is the device time
// between the previous stage's end mark (or a mark queued at its start, for the first
// stage after a fold) and one queued at its end, and the device is only
// waited for when the marks are read: at take() (once a frame) or when kMaxPendingStages
// stages are waiting. Otherwise (cpu, opencl) the backend is synchronised at the end of
// each stage and the host clock is read.
#pragma once

#include <chrono>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "backends/backend.hpp"

namespace drape {

class StageTimer {
 public:
  class Scope {
   public:
    Scope(StageTimer& timer, std::size_t stage) : timer_(timer), stage_(stage) {
      if (timer_.device_marks_)
        begin_mark_ = timer_.begin_mark();
      else
        start_ = Clock::now();
    }
    // Never throws: a Scope also ends while an exception (an unstable step, a device
    // error) unwinds the stage, and a second exception there would terminate.
    ~Scope() {
      if (timer_.device_marks_) {
        timer_.last_end_ = timer_.record();
        timer_.pending_.push_back({stage_, begin_mark_, *timer_.last_end_});
        if (timer_.pending_.size() >= kMaxPendingStages) timer_.fold_noexcept();
        return;
      }
      try {
        timer_.backend_.synchronize();
      } catch (...) {  // the error shows again at the next call that needs the device
      }
      timer_.seconds_[stage_].second += std::chrono::duration<double>(Clock::now() - start_).count();
    }
    Scope(const Scope&) = delete;
    Scope& operator=(const Scope&) = delete;

   private:
    StageTimer& timer_;
    std::size_t stage_;
    std::size_t begin_mark_ = 0;
    std::chrono::steady_clock::time_point start_{};
  };

  explicit StageTimer(Backend& backend) : backend_(backend), device_marks_(backend.record_mark(0)) {}
  std::size_t add(const std::string& name) {
    seconds_.emplace_back(name, 0.0);
    return seconds_.size() - 1;
  }
  Scope time(std::size_t stage) { return Scope(*this, stage); }
  // Returns the totals and starts again from zero (waits for the device first when
  // device marks are pending).
  std::vector<std::pair<std::string, double>> take() {
    fold();
    auto out = seconds_;
    for (auto& s : seconds_) s.second = 0.0;
    return out;
  }
  bool uses_device_marks() const { return device_marks_; }

 private:
  using Clock = std::chrono::steady_clock;
  // A few hundred marks a frame cost one wait for the device per kMaxPendingStages
  // stages (about every 50 steps of a 5-stage pipeline): nothing next to the step.
  static constexpr std::size_t kMaxPendingStages = 256;
  struct Pending {
    std::size_t stage, begin, end;
  };

  std::size_t record() {
    const std::size_t index = next_mark_++;
    backend_.record_mark(index);
    return index;
  }
  // A stage starts where the one before it ended (one timestamp per stage, not two: at
  // 10^3 spheres each is a visible part of the step). Device work queued between two
  // stages, outside any, is then charged to the later one.
  std::size_t begin_mark() { return last_end_ ? *last_end_ : record(); }
  void fold() {
    if (pending_.empty()) return;
    backend_.synchronize();
    for (const Pending& p : pending_) seconds_[p.stage].second += backend_.mark_seconds(p.begin, p.end);
    pending_.clear();
    next_mark_ = 0;
    last_end_.reset();
  }
  void fold_noexcept() noexcept {
    try {
      fold();
    } catch (...) {  // as in ~Scope: the device error shows at its next use
      pending_.clear();
      next_mark_ = 0;
      last_end_.reset();
    }
  }

  Backend& backend_;
  bool device_marks_;
  std::vector<std::pair<std::string, double>> seconds_;
  std::vector<Pending> pending_;
  std::size_t next_mark_ = 0;
  std::optional<std::size_t> last_end_;  // the last stage's end mark since the last fold
};

}  // namespace drape
