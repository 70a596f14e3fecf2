// The OpenCL devices of this machine (every platform's), the choice among them, and the
// error texts of the OpenCL adapter.
#pragma once

#include <CL/cl.h>

#include <string>
#include <vector>

#include "drape/scene.hpp"

namespace drape::opencl {

struct ClDevice {
  cl_platform_id platform = nullptr;
  cl_device_id id = nullptr;
  std::string name, platform_name, version;
  bool gpu = false;
  bool fp64 = false;
  cl_ulong max_alloc = 0, global_mem = 0;
  std::size_t max_wg = 1;
  bool fp32_correct_div_sqrt = false;

  std::string label() const { return platform_name + ": " + name + (gpu ? " (GPU)" : ""); }
};

// All devices of all platforms; `error` gets the reason when there are none.
std::vector<ClDevice> list_devices(std::string* error);
// DRAPE_OPENCL_DEVICE (substring of "platform: device", case-insensitive) if set;
// else a GPU (one with fp64 first when float64 is asked for), else the first device.
ClDevice choose_device(Precision precision);

std::string cl_error_text(cl_int e);  // "CL_..._ERROR (-n)"
bool is_out_of_memory(cl_int e);
// Throws Error (exit 1) naming `what` unless e is CL_SUCCESS; out-of-memory errors name
// the remedy.
void check(cl_int e, const char* what);

}  // namespace drape::opencl
