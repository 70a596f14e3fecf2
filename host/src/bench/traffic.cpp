#include "bench/traffic.hpp"

#include <algorithm>
#include <chrono>

#include "backends/registry.hpp"

namespace drape::bench {

double symplectic_step_bytes_per_particle(const StepTraffic& t, Precision precision) {
  const double r = precision == Precision::Float32 ? 4.0 : 8.0;  // one real
  const double real4 = 4.0 * r;
  // The fused pass (kernels/common/dr_step.h, opencl and cuda): x, v in; link_offsets[i]
  // (a long); per link: link_other's two ints (the other slot, the parameter row; the
  // few distinct rows of link_param stay in cache); with colliders the radius; x, v out.
  // (The composed ops — derivative, copy, kick_drift, collide — move 13 real4 more, 17
  // with colliders; the cpu backend's step skips the copy.)
  const double step = 4.0 * real4 + 8.0 + t.links_per_particle * 8.0 + (t.colliders ? r : 0.0);
  // dr_unstable_partial: x, v in (the per-group partial results are negligible).
  const double check = t.check ? 2.0 * real4 : 0.0;
  return step + check;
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
