// `drape bench` smoke test: the stability and scaling code paths on a tiny configuration
// write tables that parse, and the measured stability limits are the physics (within 2%
// of docs/numerics.md, correction 5). No timing is checked: timings are never a pass/fail condition.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bench/plot.hpp"
#include "bench/scaling.hpp"
#include "bench/stability.hpp"
#include "bench/table.hpp"

namespace drape::bench {
namespace {

std::filesystem::path fresh_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("drape_bench_smoke_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir;
}

nlohmann::json read_json(const std::filesystem::path& p) {
  std::ifstream in(p);
  EXPECT_TRUE(in.good()) << p;
  return nlohmann::json::parse(in);
}

std::size_t csv_lines(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

BenchOptions cpu_options(const std::filesystem::path& dir) {
  BenchOptions o;
  o.out = dir;
  o.backends = {BackendKind::Cpu};
  o.progress = false;
  std::filesystem::create_directories(dir);
  return o;
}

TEST(BenchSmoke, StabilityLimitsMatchTheoryAndTablesParse) {
  const auto dir = fresh_dir("stability");
  StabilityConfig tiny;
  tiny.rates = {1.0, 1e4};  // K = 1 and 1e8 N/m
  tiny.steps = 1500;
  tiny.members = 120;
  tiny.float32 = false;
  ASSERT_EQ(run_stability(cpu_options(dir), tiny), 0);

  const auto doc = read_json(dir / "stability.json");
  ASSERT_TRUE(doc["meta"].contains("devices"));
  const auto& rows = doc["rows"];
  ASSERT_FALSE(rows.empty());
  EXPECT_EQ(csv_lines(dir / "stability.csv"), rows.size() + 1);
  int with_theory = 0;
  for (const auto& r : rows) {
    if (r["theory_h_lambda"].is_null()) continue;  // the 5th-order pairs on the imaginary axis
    ++with_theory;
    SCOPED_TRACE(r.dump());
    ASSERT_TRUE(r["h_lambda_max"].is_number());
    EXPECT_NEAR(r["h_lambda_max"].get<double>() / r["theory_h_lambda"].get<double>(), 1.0, 0.02);
    EXPECT_NEAR(r["dt_max"].get<double>() * r["rate_per_s"].get<double>(), r["h_lambda_max"].get<double>(), 1e-9);
  }
  EXPECT_EQ(with_theory, 11 * 2);

  // Explicit Euler gains and implicit Euler loses exactly √(1 + (hω)²) per step.
  const auto amplification = read_json(dir / "amplification.json");  // keep it alive over the loop
  for (const auto& r : amplification["rows"])
    EXPECT_NEAR(r["amplification"].get<double>() / r["theory"].get<double>(), 1.0, 1e-6) << r.dump();

  EXPECT_TRUE(std::filesystem::exists(dir / "stability.gp"));
  if (gnuplot_available()) {
    EXPECT_TRUE(std::filesystem::exists(dir / "stability.png"));
  }
  std::filesystem::remove_all(dir);
}

TEST(BenchSmoke, ScalingWritesOneRowPerPoint) {
  const auto dir = fresh_dir("scaling");
  ScalingConfig tiny;
  tiny.sizes = {1000};
  tiny.seconds_per_point = 0.01;
  tiny.max_steps = 5;
  tiny.copy_entries = 1 << 16;
  ASSERT_EQ(run_scaling(cpu_options(dir), tiny), 0);
  const auto rows = read_json(dir / "scaling.json")["rows"];
  ASSERT_EQ(rows.size(), 2u * 2u);  // {particles, springs} × {float64, float32}
  for (const auto& r : rows) {
    EXPECT_GE(r["particles"].get<std::int64_t>(), 1000);
    EXPECT_GT(r["particle_steps_per_second"].get<double>(), 0.0);
    EXPECT_GT(r["bytes_per_particle_step"].get<double>(), 0.0);
  }
  EXPECT_EQ(csv_lines(dir / "scaling.csv"), rows.size() + 1);
  std::filesystem::remove_all(dir);
}

TEST(BenchSmoke, TableWritesMatchingCsvAndJson) {
  Table t({"name", "value", "count"});
  t.add({std::string("a,b"), 1.5, std::int64_t{3}});
  t.add({std::string("inf"), std::numeric_limits<double>::infinity(), std::int64_t{0}});
  EXPECT_EQ(t.csv(), "name,value,count\n\"a,b\",1.5,3\ninf,inf,0\n");
  const auto doc = nlohmann::json::parse(t.json("{\"device\":\"x\"}"));
  EXPECT_EQ(doc["meta"]["device"], "x");
  EXPECT_TRUE(doc["rows"][1]["value"].is_null());  // JSON has no inf
  EXPECT_THROW(t.add({1.0}), std::logic_error);
}

}  // namespace
}  // namespace drape::bench
