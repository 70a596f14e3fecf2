// Which backends exist in this build, which devices they see, and the fixed rule that
// `auto` resolves by.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "backends/backend.hpp"
#include "drape/config.hpp"
#include "drape/scene.hpp"

namespace drape {

struct BackendAvailability {
  std::string name;  // cpu | opencl | cuda
  bool available = false;
  std::vector<std::string> devices;
  std::string reason;  // why not available (empty when available)
};

std::vector<BackendAvailability> probe_backends();

// auto: a CUDA device if present, else an OpenCL GPU, else cpu.
BackendKind resolve_backend(BackendKind requested);

// Creates the backend; throws drape::Error (exit 1) naming the reason when it is not
// available on this machine or build.
std::unique_ptr<Backend> create_backend(BackendKind kind, Precision precision);

// Per-backend entry points (defined in each backend's sources).
std::unique_ptr<Backend> make_cpu_backend(Precision precision);
#ifdef DRAPE_HAVE_OPENCL
std::unique_ptr<Backend> make_opencl_backend(Precision precision);
BackendAvailability probe_opencl();
bool opencl_has_gpu();
#endif
#ifdef DRAPE_HAVE_CUDA
std::unique_ptr<Backend> make_cuda_backend(Precision precision);
BackendAvailability probe_cuda();
#endif

}  // namespace drape
