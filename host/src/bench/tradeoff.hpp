// `drape bench tradeoff`: error against cost for every integrator × dt (or tolerance) ×
// precision × backend on the reference problems (problems.hpp). Writes
// DIR/tradeoff.{csv,json}, DIR/tradeoff_<problem>.png (work-precision: error against
// wall time and against force evaluations) and prints, per problem and target error, the
// cheapest choice that reaches it.
#pragma once

#include "bench/common.hpp"

namespace drape::bench {

int run_tradeoff(const BenchOptions& options);

}  // namespace drape::bench
