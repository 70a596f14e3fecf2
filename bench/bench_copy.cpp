// Google Benchmark: device-to-device copy bandwidth through Backend::copy, the ceiling
// that the grid and cloth tables quote their fraction of (issue 3: bytes moved per
// particle per step over this). bytes_per_second counts bytes read + written. 2^24
// entries (256 MiB a vector in float32) are far past every cache; CI's smoke filter
// ('/1000$', '/1024/') does not select it.
//   drape_bench --benchmark_filter='copy/'
#include <benchmark/benchmark.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "backends/registry.hpp"

namespace {

using namespace drape;

void copy_bench(benchmark::State& st, BackendKind kind, Precision p, std::int64_t entries) {
  std::unique_ptr<Backend> backend;
  std::unique_ptr<DeviceVector> a, b;
  try {
    backend = create_backend(kind, p);
    SystemDesc desc;  // an empty system: a backend allocates only once initialised
    desc.precision = p;
    desc.capacity = 1;
    desc.radius = {0.0};
    desc.link_offsets = {0, 0};
    backend->initialize(desc);
    a = backend->allocate(entries);
    b = backend->allocate(entries);
    backend->upload(*a, std::vector<Real4>(static_cast<std::size_t>(entries), Real4{1, 2, 3, 4}));
    backend->copy(*b, *a);  // first touch, warm-up
    backend->synchronize();
  } catch (const std::exception& e) {
    st.SkipWithError(e.what());
    return;
  }
  for (auto _ : st) {
    backend->copy(*b, *a);
    backend->synchronize();
  }
  const double real = p == Precision::Float32 ? 4.0 : 8.0;
  st.SetBytesProcessed(static_cast<std::int64_t>(2.0 * 4.0 * real * static_cast<double>(entries)) * st.iterations());
  st.SetLabel(backend->device());
}

const int registered = [] {
  for (const auto& probe : probe_backends()) {
    if (!probe.available || probe.name == "cpu") continue;  // the cpu's copy is in bench scaling
    const BackendKind kind = probe.name == "cuda" ? BackendKind::Cuda : BackendKind::OpenCL;
    if (probe.name != "cuda" && probe.name != "opencl") continue;
    for (Precision p : {Precision::Float32, Precision::Float64}) {
      const std::int64_t entries = std::int64_t{1} << 24;
      const std::string name = "copy/" + probe.name + "_" + to_string(p) + "/" + std::to_string(entries);
      benchmark::RegisterBenchmark(name.c_str(), copy_bench, kind, p, entries)
          ->Unit(benchmark::kMicrosecond)
          ->UseRealTime();
    }
  }
  return 0;
}();

}  // namespace
