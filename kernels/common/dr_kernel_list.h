/* The one list of kernel entry points, as X-macros: X(name) once per kernel. The host
 * makes its kernel ids from it, the OpenCL side creates each kernel by name, and the CUDA
 * side builds its launch table of function addresses in the same order. Adding a kernel
 * is its body in dr_kernels.h and one line here. Plain preprocessor: included by the
 * host and by the CUDA kernels (the OpenCL program needs only the names). */
#ifndef DR_KERNEL_LIST_H
#define DR_KERNEL_LIST_H

/* In dr_kernels.h, on every API. */
#define DR_KERNELS(X)                 \
  X(dr_combine)                       \
  X(dr_dot_partial)                   \
  X(dr_scaled_error_partial)          \
  X(dr_unstable_partial)              \
  X(dr_motion_partial)                \
  X(dr_kick_drift)                    \
  X(dr_derivative)                    \
  X(dr_symplectic_euler)              \
  X(dr_symplectic_euler_measured)     \
  X(dr_collide)                       \
  X(dr_collide_posed)                 \
  X(dr_mesh_nearest_query)            \
  X(dr_mesh_contact_query)            \
  X(dr_spawn)                         \
  X(dr_kill)                          \
  X(dr_kill_ids)                      \
  X(dr_implicit_matvec)               \
  X(dr_implicit_rhs)                  \
  X(dr_implicit_diagonal)             \
  X(dr_implicit_precondition_apply)   \
  X(dr_matvec_dot_partial)            \
  X(dr_cg_advance_partial)            \
  X(dr_cg_loop_matvec_dot)            \
  X(dr_cg_loop_curvature)             \
  X(dr_cg_loop_advance)               \
  X(dr_cg_loop_residual)              \
  X(dr_cg_loop_direction)             \
  X(dr_implicit_update)               \
  X(dr_xpbd_predict)                  \
  X(dr_xpbd_sweep)                    \
  X(dr_xpbd_velocity)                 \
  X(dr_vbd_sweep)                     \
  X(dr_grid_keys)                     \
  X(dr_grid_cells)                    \
  X(dr_reorder_swap)                  \
  X(dr_neighbour_list)                \
  X(dr_contact_count)                 \
  X(dr_count_sum_partial)             \
  X(dr_contact_pairs)                 \
  X(dr_impulse_counts)                \
  X(dr_impulse_sweep)                 \
  X(dr_cross_counts)                  \
  X(dr_cross_pairs)                   \
  X(dr_cross_dem_add)                 \
  X(dr_cross_impulse)                 \
  X(dr_self_keys)                     \
  X(dr_self_counts)                   \
  X(dr_self_sweep)                    \
  X(dr_fluid_neighbours)              \
  X(dr_fluid_begin)                   \
  X(dr_fluid_density)                 \
  X(dr_fluid_error_partial)           \
  X(dr_fluid_move)                    \
  X(dr_fluid_velocity)                \
  X(dr_fluid_xsph)                    \
  X(dr_fluid_rate_error)              \
  X(dr_fluid_multiplier)              \
  X(dr_fluid_shift)                   \
  X(dr_fluid_dfsph_move)              \
  X(dr_fluid_scaled)

/* In kernels/cuda only: they use CUB's block sort, which OpenCL has no counterpart of
 * (the host asks ComputeContext::one_block_sort_limit() before launching one). */
#define DR_CUDA_ONLY_KERNELS(X) X(dr_small_broad_phase)

#endif
