#include "backends/registry.hpp"

#include "drape/error.hpp"

namespace drape {

std::vector<BackendAvailability> probe_backends() {
  std::vector<BackendAvailability> all;
  all.push_back({"cpu", true, {make_cpu_backend(Precision::Float64)->device()}, ""});
#ifdef DRAPE_HAVE_OPENCL
  all.push_back(probe_opencl());
#else
  all.push_back({"opencl", false, {}, "not built: OpenCL headers/ICD loader were not found at configure time "
                                      "(apt-get install ocl-icd-opencl-dev opencl-headers pocl-opencl-icd)"});
#endif
#ifdef DRAPE_HAVE_CUDA
  all.push_back(probe_cuda());
#else
  all.push_back({"cuda", false, {}, "not built: nvcc was not found at configure time"});
#endif
  return all;
}

BackendKind resolve_backend(BackendKind requested) {
  if (requested != BackendKind::Auto) return requested;
#ifdef DRAPE_HAVE_CUDA
  if (probe_cuda().available) return BackendKind::Cuda;
#endif
#ifdef DRAPE_HAVE_OPENCL
  if (opencl_has_gpu()) return BackendKind::OpenCL;
#endif
  // No GPU: the cpu reference, which bench/results showed faster than PoCL on the
  // 2-core CPU for these kernels.
  return BackendKind::Cpu;
}

std::unique_ptr<Backend> create_backend(BackendKind kind, Precision precision) {
  switch (resolve_backend(kind)) {
    case BackendKind::Cpu: return make_cpu_backend(precision);
    case BackendKind::OpenCL:
#ifdef DRAPE_HAVE_OPENCL
      return make_opencl_backend(precision);
#else
      throw Error(ExitCode::Failure, "backend opencl: not built into this drape (OpenCL was not found when it was "
                                     "configured); use --backend cpu or rebuild with ocl-icd-opencl-dev installed");
#endif
    case BackendKind::Cuda:
#ifdef DRAPE_HAVE_CUDA
      return make_cuda_backend(precision);
#else
      throw Error(ExitCode::Failure, "backend cuda: not built into this drape (nvcc was not found when it was "
                                     "configured); use --backend cpu or opencl");
#endif
    case BackendKind::Auto: break;
  }
  return make_cpu_backend(precision);
}

}  // namespace drape
