#include "bench/traffic.hpp"

#include <algorithm>
#include <chrono>

#include "backends/registry.hpp"

namespace drape::bench {

double symplectic_step_bytes_per_particle(const StepTraffic& t, Precision precision) {
  const double r = precision == Precision::Float32 ? 4.0 : 8.0;  // one real
  const double real4 = 4.0 * r;
  // dr_derivative: state[i], state[n+i] in; deriv[i], deriv[n+i] out; link_offsets[i]
  // (a long); per link: link_other's two ints (the other slot, the parameter row; the
  // few distinct rows of link_param stay in cache).
  const double derivative = 4.0 * real4 + 8.0 + t.links_per_particle * 8.0;
  // Backend::copy of the state (u1 = u0): two entries in, two out.
  const double copy = 4.0 * real4;
  // dr_kick_drift: x, v and deriv[n+i] in; x, v out.
  const double kick_drift = 5.0 * real4;
  // dr_collide: after (x, v) and before (x, v) in, radius in, after (x, v) out.
  const double collide = t.colliders ? 6.0 * real4 + r : 0.0;
  // dr_unstable_partial: x, v in (the per-group partial results are negligible).
  const double check = t.check ? 2.0 * real4 : 0.0;
  return derivative + copy + kick_drift + collide + check;
}

double copy_bandwidth(BackendKind kind, Precision precision, std::int64_t entries) {
  auto backend = create_backend(kind, precision);
  SystemDesc desc;  // an empty system: the backend needs one before it allocates
  desc.precision = precision;
  desc.capacity = 1;
  desc.radius = {0.0};
  desc.link_offsets = {0, 0};
  backend->initialize(desc);
  auto a = backend->allocate(entries), b = backend->allocate(entries);
  backend->upload(*a, std::vector<Real4>(static_cast<std::size_t>(entries), Real4{1, 2, 3, 4}));
  backend->copy(*b, *a);  // first touch of b's pages, kernel warm-up
  backend->synchronize();
  double best = 1e300;
  for (int repeat = 0; repeat < 5; ++repeat) {
    const auto start = std::chrono::steady_clock::now();
    backend->copy(*b, *a);
    backend->synchronize();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  const double bytes = 2.0 * static_cast<double>(entries) * 4.0 * (precision == Precision::Float32 ? 4.0 : 8.0);
  return bytes / best;
}

}  // namespace drape::bench
