// The OpenCL devices of this machine and the adapter's error texts.
#include "backends/opencl/opencl_devices.hpp"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <string>
#include <vector>

#include "backends/device_errors.hpp"
#include "drape/error.hpp"

namespace drape::opencl {
namespace {

const char* cl_error_name(cl_int e) {
  switch (e) {
#define DR_CASE(x) \
  case x:          \
    return #x;
    DR_CASE(CL_SUCCESS)
    DR_CASE(CL_DEVICE_NOT_FOUND)
    DR_CASE(CL_DEVICE_NOT_AVAILABLE)
    DR_CASE(CL_COMPILER_NOT_AVAILABLE)
    DR_CASE(CL_MEM_OBJECT_ALLOCATION_FAILURE)
    DR_CASE(CL_OUT_OF_RESOURCES)
    DR_CASE(CL_OUT_OF_HOST_MEMORY)
    DR_CASE(CL_BUILD_PROGRAM_FAILURE)
    DR_CASE(CL_INVALID_VALUE)
    DR_CASE(CL_INVALID_DEVICE)
    DR_CASE(CL_INVALID_CONTEXT)
    DR_CASE(CL_INVALID_COMMAND_QUEUE)
    DR_CASE(CL_INVALID_MEM_OBJECT)
    DR_CASE(CL_INVALID_BUILD_OPTIONS)
    DR_CASE(CL_INVALID_PROGRAM)
    DR_CASE(CL_INVALID_PROGRAM_EXECUTABLE)
    DR_CASE(CL_INVALID_KERNEL_NAME)
    DR_CASE(CL_INVALID_KERNEL)
    DR_CASE(CL_INVALID_ARG_INDEX)
    DR_CASE(CL_INVALID_ARG_VALUE)
    DR_CASE(CL_INVALID_ARG_SIZE)
    DR_CASE(CL_INVALID_KERNEL_ARGS)
    DR_CASE(CL_INVALID_WORK_GROUP_SIZE)
    DR_CASE(CL_INVALID_WORK_ITEM_SIZE)
    DR_CASE(CL_INVALID_GLOBAL_WORK_SIZE)
    DR_CASE(CL_INVALID_BUFFER_SIZE)
    DR_CASE(CL_INVALID_PLATFORM)
#undef DR_CASE
    case -1001:
      return "CL_PLATFORM_NOT_FOUND_KHR";
    default:
      return "unknown OpenCL error";
  }
}

std::string device_string(cl_device_id d, cl_device_info what) {
  std::size_t size = 0;
  if (clGetDeviceInfo(d, what, 0, nullptr, &size) != CL_SUCCESS || size == 0) return {};
  std::string s(size, '\0');
  clGetDeviceInfo(d, what, size, s.data(), nullptr);
  while (!s.empty() && (s.back() == '\0' || s.back() == ' ')) s.pop_back();
  return s;
}

std::string platform_string(cl_platform_id p, cl_platform_info what) {
  std::size_t size = 0;
  if (clGetPlatformInfo(p, what, 0, nullptr, &size) != CL_SUCCESS || size == 0) return {};
  std::string s(size, '\0');
  clGetPlatformInfo(p, what, size, s.data(), nullptr);
  while (!s.empty() && (s.back() == '\0' || s.back() == ' ')) s.pop_back();
  return s;
}

template <typename T>
T device_value(cl_device_id d, cl_device_info what) {
  T v{};
  if (clGetDeviceInfo(d, what, sizeof(T), &v, nullptr) != CL_SUCCESS) return T{};
  return v;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

std::string cl_error_text(cl_int e) { return std::string(cl_error_name(e)) + " (" + std::to_string(e) + ")"; }

bool is_out_of_memory(cl_int e) {
  return e == CL_MEM_OBJECT_ALLOCATION_FAILURE || e == CL_OUT_OF_RESOURCES || e == CL_OUT_OF_HOST_MEMORY ||
         e == CL_INVALID_BUFFER_SIZE;
}

void check(cl_int e, const char* what) {
  if (e == CL_SUCCESS) return;
  // A lazily allocating driver reports memory at the first use of a buffer, not at its creation.
  if (e == CL_OUT_OF_HOST_MEMORY)
    throw Error(ExitCode::Failure, std::string("opencl: out of host memory in ") + what + " (" + cl_error_text(e) +
                                       "). " + kOutOfHostMemoryRemedy);
  if (e == CL_MEM_OBJECT_ALLOCATION_FAILURE || e == CL_OUT_OF_RESOURCES)
    throw Error(ExitCode::Failure, std::string("opencl: out of device memory or resources in ") + what + " (" +
                                       cl_error_text(e) + "). " + kOutOfDeviceMemoryRemedy);
  throw Error(ExitCode::Failure, std::string("opencl: ") + what + " failed: " + cl_error_text(e));
}

std::vector<ClDevice> list_devices(std::string* error) {
  std::vector<ClDevice> out;
  cl_uint np = 0;
  cl_int e = clGetPlatformIDs(0, nullptr, &np);
  if (e != CL_SUCCESS || np == 0) {
    if (error) *error = e != CL_SUCCESS ? "no OpenCL platform (clGetPlatformIDs: " + cl_error_text(e) + ")" : "no OpenCL platform installed";
    return out;
  }
  std::vector<cl_platform_id> platforms(np);
  clGetPlatformIDs(np, platforms.data(), nullptr);
  for (cl_platform_id p : platforms) {
    cl_uint nd = 0;
    if (clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, 0, nullptr, &nd) != CL_SUCCESS || nd == 0) continue;
    std::vector<cl_device_id> ids(nd);
    clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, nd, ids.data(), nullptr);
    for (cl_device_id id : ids) {
      ClDevice d;
      d.platform = p;
      d.id = id;
      d.name = device_string(id, CL_DEVICE_NAME);
      d.version = device_string(id, CL_DEVICE_VERSION);
      d.platform_name = platform_string(p, CL_PLATFORM_NAME);
      d.gpu = (device_value<cl_device_type>(id, CL_DEVICE_TYPE) & CL_DEVICE_TYPE_GPU) != 0;
      const std::string ext = device_string(id, CL_DEVICE_EXTENSIONS);
      d.fp64 = ext.find("cl_khr_fp64") != std::string::npos ||
               device_value<cl_device_fp_config>(id, CL_DEVICE_DOUBLE_FP_CONFIG) != 0;
      d.fp32_correct_div_sqrt =
          (device_value<cl_device_fp_config>(id, CL_DEVICE_SINGLE_FP_CONFIG) & CL_FP_CORRECTLY_ROUNDED_DIVIDE_SQRT) != 0;
      d.max_alloc = device_value<cl_ulong>(id, CL_DEVICE_MAX_MEM_ALLOC_SIZE);
      d.global_mem = device_value<cl_ulong>(id, CL_DEVICE_GLOBAL_MEM_SIZE);
      d.max_wg = std::max<std::size_t>(1, device_value<std::size_t>(id, CL_DEVICE_MAX_WORK_GROUP_SIZE));
      out.push_back(d);
    }
  }
  if (out.empty() && error) *error = "no OpenCL device found on " + std::to_string(np) + " platform(s)";
  return out;
}

ClDevice choose_device(Precision precision) {
  std::string why;
  std::vector<ClDevice> all = list_devices(&why);
  if (all.empty()) throw Error(ExitCode::Failure, "opencl: " + why);
  const char* env = std::getenv("DRAPE_OPENCL_DEVICE");
  if (env && *env) {
    const std::string want = lower(env);
    for (const ClDevice& d : all)
      if (lower(d.label()).find(want) != std::string::npos) return d;
    std::string names;
    for (const ClDevice& d : all) names += "\n  " + d.label();
    throw Error(ExitCode::Failure, std::string("opencl: DRAPE_OPENCL_DEVICE=\"") + env +
                                       "\" matches no device; devices found:" + names);
  }
  const bool need64 = precision == Precision::Float64;
  auto rank = [&](const ClDevice& d) { return (d.gpu ? 2 : 0) + ((!need64 || d.fp64) ? 1 : 0); };
  std::stable_sort(all.begin(), all.end(), [&](const ClDevice& a, const ClDevice& b) { return rank(a) > rank(b); });
  return all.front();
}

}  // namespace drape::opencl
