// Wall-clock seconds per pipeline stage since the last reset, in first-use order. The
// backend is synchronised at the end of each stage so that asynchronous devices are
// charged to the stage that queued the work.
#pragma once

#include <chrono>
#include <string>
#include <utility>
#include <vector>

#include "backends/backend.hpp"

namespace drape {

class StageTimer {
 public:
  class Scope {
   public:
    Scope(StageTimer& timer, std::size_t stage) : timer_(timer), stage_(stage), start_(Clock::now()) {}
    ~Scope() {
      timer_.backend_.synchronize();
      timer_.seconds_[stage_].second += std::chrono::duration<double>(Clock::now() - start_).count();
    }
    Scope(const Scope&) = delete;
    Scope& operator=(const Scope&) = delete;

   private:
    StageTimer& timer_;
    std::size_t stage_;
    std::chrono::steady_clock::time_point start_;
  };

  explicit StageTimer(Backend& backend) : backend_(backend) {}
  std::size_t add(const std::string& name) {
    seconds_.emplace_back(name, 0.0);
    return seconds_.size() - 1;
  }
  Scope time(std::size_t stage) { return Scope(*this, stage); }
  // Returns the totals and starts again from zero.
  std::vector<std::pair<std::string, double>> take() {
    auto out = seconds_;
    for (auto& s : seconds_) s.second = 0.0;
    return out;
  }

 private:
  using Clock = std::chrono::steady_clock;
  Backend& backend_;
  std::vector<std::pair<std::string, double>> seconds_;
};

}  // namespace drape
