// `drape bench tradeoff --quick` on the cpu backend (a `long` test: about 15 s on 2 quiet
// cores, 4 min at load 17), its table checked for what a work-precision sweep must show: at fixed dt the
// error of the 4th- and 5th-order schemes falls as the force evaluations rise (until
// float64's floor), a tighter tolerance costs more and gives less error, float32 levels
// off far above float64, and rejected_steps is 0 at fixed dt and fewer than the steps
// in adaptive runs.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "bench/tradeoff.hpp"

namespace drape::bench {
namespace {

TEST(TradeoffSmoke, ErrorFallsAsCostRisesAndFloat32LevelsOff) {
  const auto dir = std::filesystem::temp_directory_path() / ("drape_tradeoff_smoke_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  BenchOptions o;
  o.out = dir;
  o.backends = {BackendKind::Cpu};
  o.progress = false;
  o.plots = false;
  o.quick = true;
  ASSERT_EQ(run_tradeoff(o), 0);
  std::ifstream in(dir / "tradeoff.json");
  const auto rows = nlohmann::json::parse(in)["rows"];
  ASSERT_FALSE(rows.empty());

  // (problem, precision, method) -> rows in sweep order (coarse to fine, loose to tight).
  std::map<std::string, std::vector<nlohmann::json>> sweeps;
  std::map<std::string, double> best;  // (problem, precision) -> smallest error
  for (const auto& r : rows) {
    sweeps[r["problem"].get<std::string>() + " " + r["precision"].get<std::string>() + " " +
           r["method"].get<std::string>()]
        .push_back(r);
    if (r["completed"].get<int>() == 1 && r["error"].is_number()) {
      const std::string key = r["problem"].get<std::string>() + " " + r["precision"].get<std::string>();
      best[key] = std::min(best.count(key) ? best[key] : 1e300, r["error"].get<double>());
    }
  }
  int adaptive_sweeps = 0, fixed_sweeps = 0;
  for (const auto& [name, sweep] : sweeps) {
    SCOPED_TRACE(name);
    const std::string method = sweep.front()["method"].get<std::string>();
    const bool adaptive = sweep.front()["adaptive"].get<std::string>() != "none";
    const bool float64 = sweep.front()["precision"].get<std::string>() == "float64";
    std::vector<std::pair<double, double>> points;  // (evaluations, error) of finite runs
    for (const auto& r : sweep) {
      const auto rejected = r["rejected_steps"].get<std::int64_t>();
      if (!adaptive) {
        EXPECT_EQ(rejected, 0);
      }
      if (r["completed"].get<int>() != 1 || !r["error"].is_number() || !std::isfinite(r["error"].get<double>()))
        continue;
      if (adaptive) {
        EXPECT_LT(rejected, r["steps"].get<std::int64_t>()) << r.dump();
      }
      points.emplace_back(r["force_evaluations"].get<double>(), r["error"].get<double>());
    }
    // The schemes of order 4 and 5, and every adaptive sweep, in float64: more work, less
    // error at every point (until the error reaches float64's floor). (The low-order schemes' sweeps stop early where the error
    // stalls, and implicit Euler's damping error can grow before it falls.)
    const bool high_order = method == "rk4" || method == "dopri5" || method == "cash_karp" || adaptive;
    if (!float64 || !high_order || points.size() < 2) continue;
    for (std::size_t k = 0; k + 1 < points.size(); ++k) {
      EXPECT_GT(points[k + 1].first, points[k].first);
      if (points[k].second > 1e-11) {
        EXPECT_LT(points[k + 1].second, points[k].second) << "point " << k + 1;
      }
    }
    // Over the sweep the error falls faster than 1/work, as for any order above 1. (How
    // many points a sweep has depends on its wall-time budget, so on the machine's load.)
    if (points.front().second > 1e-9) {
      EXPECT_LT(points.back().second, points.front().second * points.front().first / points.back().first);
    }
    ++(adaptive ? adaptive_sweeps : fixed_sweeps);
  }
  EXPECT_GE(fixed_sweeps, 3);
  EXPECT_GE(adaptive_sweeps, 3);
  // float32 levels off: on the oscillators (closed-form answers, float64 reaching 1e-10
  // and below) its best error stays above 1e-9 and a hundred times float64's best.
  for (const char* problem : {"oscillator", "damped_oscillator"}) {
    SCOPED_TRACE(problem);
    const double f32 = best.at(std::string(problem) + " float32"), f64 = best.at(std::string(problem) + " float64");
    EXPECT_GT(f32, 1e-9) << "float32 cannot resolve below its rounding";
    EXPECT_GT(f32, 100.0 * f64) << "float32 levels off far above float64";
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace drape::bench
