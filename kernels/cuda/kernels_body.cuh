// The CUDA kernels for one precision: included by kernels_f32.cu and kernels_f64.cu inside
// their own namespace (DR_REAL_IS_DOUBLE set or not), so the shared entry points
// (kernels/common/dr_kernels.h) compile twice without templates, and the launch table of
// their addresses in the kernel list's order (dr_kernel_list.h), which the CUDA adapter
// launches through.
#include "kernels/common/dr_constants.h"
#include "kernels/common/dr_kernel_list.h"
#include "kernels/cuda/prelude.cuh"
// Dependency order, the same as the OpenCL embedding (CMakeLists.txt).
#include "kernels/common/dr_rng.h"
#include "kernels/common/dr_vec.h"
#include "kernels/common/dr_cloth.h"
#include "kernels/common/dr_contacts.h"
#include "kernels/common/dr_self_collision.h"
#include "kernels/common/dr_cloth_contacts.h"
#include "kernels/common/dr_springs.h"
#include "kernels/common/dr_xpbd.h"
#include "kernels/common/dr_vbd.h"
#include "kernels/common/dr_particles.h"
#include "kernels/common/dr_colliders.h"
#include "kernels/common/dr_mesh.h"
#include "kernels/common/dr_posed.h"
#include "kernels/common/dr_step.h"
#include "kernels/common/dr_reduce.h"
#include "kernels/common/dr_fluid.h"
#include "kernels/common/dr_cg.h"
#include "kernels/common/dr_kernels.h"
#include "kernels/cuda/small_broad_phase.cuh"

static const void* const* table() {
#define DR_KERNEL_ADDRESS(name) reinterpret_cast<const void*>(&name),
  static const void* const kernels[] = {DR_KERNELS(DR_KERNEL_ADDRESS) DR_CUDA_ONLY_KERNELS(DR_KERNEL_ADDRESS)};
#undef DR_KERNEL_ADDRESS
  return kernels;
}
