cmake_minimum_required(VERSION 3.22)
project(drape VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DRAPE_ENABLE_CUDA "Build the cuda backend when nvcc is found" ON)
option(DRAPE_ENABLE_OPENCL "Build the opencl backend when OpenCL is found" ON)
option(DRAPE_BUILD_TESTS "Build the tests" ON)
option(DRAPE_BUILD_BENCH "Build the benchmarks" ON)
option(DRAPE_ENABLE_MPI "Build the domain-decomposed run (mpirun -np N drape run) when MPI is found" ON)
option(DRAPE_BUILD_PYTHON "Build the Python module when pybind11 and Python's headers are found" ON)

include(GNUInstallDirs)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 CONFIG QUIET)

# ---- optional backends -------------------------------------------------------------
set(DRAPE_HAVE_OPENCL OFF)
if(DRAPE_ENABLE_OPENCL)
  find_package(OpenCL QUIET)
  if(OpenCL_FOUND)
    set(DRAPE_HAVE_OPENCL ON)
  else()
    message(STATUS "drape: OpenCL not found (apt-get install ocl-icd-opencl-dev opencl-headers pocl-opencl-icd): opencl backend off")
  endif()
endif()

set(DRAPE_HAVE_CUDA OFF)
if(DRAPE_ENABLE_CUDA)
  include(CheckLanguage)
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
      set(CMAKE_CUDA_ARCHITECTURES 90)
    endif()
    enable_language(CUDA)
    find_package(CUDAToolkit REQUIRED)
    set(DRAPE_HAVE_CUDA ON)
  else()
    message(STATUS "drape: nvcc not found: cuda backend off")
  endif()
endif()
message(STATUS "drape: backends cpu=ON opencl=${DRAPE_HAVE_OPENCL} cuda=${DRAPE_HAVE_CUDA}")
set(DRAPE_BUILT_WITH_OPENCL ${DRAPE_HAVE_OPENCL})
set(DRAPE_BUILT_WITH_CUDA ${DRAPE_HAVE_CUDA})
configure_file(${PROJECT_SOURCE_DIR}/cmake/config.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/drape/config.hpp)

set(DRAPE_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wno-unknown-pragmas)

# ---- the library --------------------------------------------------------------------
# Three targets share one compilation of the simulator's sources:
#   drape_objects   the sources, compiled once, with hidden visibility;
#   drape           libdrape.so, made of those objects: it exports what the public
#                   headers mark DRAPE_API (drape/export.h) and nothing else;
#   drape_internal  a static library of the same objects, for the CLI, the tests and the
#                   benchmarks, which also reach internals (backends, stepper, output
#                   writers, the checkpoint format) that the .so no longer exports.
# Linking the internals statically keeps them out of the .so's ABI without compiling
# anything twice; no program links both, so there is one copy of each symbol in each.
file(GLOB_RECURSE DRAPE_HOST_SOURCES CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/host/src/*.cpp ${PROJECT_SOURCE_DIR}/cpu_reference/*.cpp)
list(FILTER DRAPE_HOST_SOURCES EXCLUDE REGEX "/host/src/(cli|bench|preview)/")
list(FILTER DRAPE_HOST_SOURCES EXCLUDE REGEX "/host/src/omp_defaults/")
list(FILTER DRAPE_HOST_SOURCES EXCLUDE REGEX "/host/src/mpi/")
list(FILTER DRAPE_HOST_SOURCES EXCLUDE REGEX "/host/src/backends/opencl/")
list(FILTER DRAPE_HOST_SOURCES EXCLUDE REGEX "/host/src/backends/cuda/")

add_library(drape_objects OBJECT ${DRAPE_HOST_SOURCES})
target_include_directories(drape_objects
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/host/include> $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
  PRIVATE ${PROJECT_SOURCE_DIR}/host/src ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(drape_objects PRIVATE Eigen3::Eigen OpenMP::OpenMP_CXX nlohmann_json::nlohmann_json fmt::fmt)
target_compile_options(drape_objects PRIVATE $<$<COMPILE_LANGUAGE:CXX>:${DRAPE_WARNINGS}>)
set_target_properties(drape_objects PROPERTIES
  CXX_VISIBILITY_PRESET hidden CUDA_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

add_library(drape SHARED)
add_library(drape::drape ALIAS drape)
target_link_libraries(drape PRIVATE drape_objects)
target_include_directories(drape INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/host/include> $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The public headers use std::optional: a consumer compiles them as C++17 at least.
target_compile_features(drape INTERFACE cxx_std_17)
# Hidden visibility leaves out the library's own internals; the version script also
# keeps out the template instantiations of the standard library (declared with default
# visibility in its headers) and whatever the static CUDA runtime exports.
set(DRAPE_EXPORT_MAP ${PROJECT_SOURCE_DIR}/cmake/libdrape.map)
target_link_options(drape PRIVATE "LINKER:--version-script=${DRAPE_EXPORT_MAP}")
set_target_properties(drape PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION 0 LINK_DEPENDS ${DRAPE_EXPORT_MAP})

add_library(drape_internal STATIC)
target_link_libraries(drape_internal PUBLIC drape_objects)
target_include_directories(drape_internal INTERFACE ${PROJECT_SOURCE_DIR}/host/src ${PROJECT_SOURCE_DIR})
# The cpu backend's DEM pair loop vectorises only without errno from sqrt and without
# assuming that floating-point arithmetic may trap (its masked lanes compute values they
# discard); neither option changes a result.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(${PROJECT_SOURCE_DIR}/cpu_reference/dem_list.cpp PROPERTIES
    COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
endif()
# drape_version() of the C API; on that one file, so that a version bump rebuilds nothing else.
set_property(SOURCE host/src/c_api/drape_c.cpp APPEND PROPERTY COMPILE_DEFINITIONS DRAPE_VERSION_STRING="${PROJECT_VERSION}")
# libgomp's spin default for programs that link drape (host/src/omp_defaults/): it must
# be needed after libgomp, so that its initializer runs before libgomp's. Both the .so and
# the static internals carry it, so the CLI, the tests and the benchmarks get it too.
add_library(drape_omp_defaults SHARED ${PROJECT_SOURCE_DIR}/host/src/omp_defaults/omp_defaults.cpp)
set_target_properties(drape_omp_defaults PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION 0)
target_include_directories(drape_omp_defaults PRIVATE ${PROJECT_SOURCE_DIR}/host/src)
target_compile_options(drape_omp_defaults PRIVATE ${DRAPE_WARNINGS})
target_link_libraries(drape PRIVATE "-Wl,--push-state,--no-as-needed" gomp drape_omp_defaults "-Wl,--pop-state")
set_target_properties(drape PROPERTIES INSTALL_RPATH "$ORIGIN")
target_link_libraries(drape_internal INTERFACE "-Wl,--push-state,--no-as-needed" gomp drape_omp_defaults "-Wl,--pop-state")

if(DRAPE_HAVE_OPENCL)
  # Kernel sources are embedded as strings and compiled at run time (with the precision
  # defines), so the binary needs no kernel files beside it. The common headers are
  # concatenated in dependency order (vec before springs before particles ...), which is
  # also the order kernels/cuda includes them in.
  set(DRAPE_OPENCL_KERNEL_FILES
    ${PROJECT_SOURCE_DIR}/kernels/opencl/prelude.cl
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_constants.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_rng.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_vec.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_cloth.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_contacts.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_self_collision.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_cloth_contacts.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_springs.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_xpbd.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_vbd.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_particles.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_colliders.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_mesh.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_posed.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_step.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_reduce.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_fluid.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_cg.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_kernels.h
    ${PROJECT_SOURCE_DIR}/kernels/opencl/radix_sort.h
    ${PROJECT_SOURCE_DIR}/kernels/opencl/radix_sort.cl)
  set(DRAPE_EMBEDDED_CL ${CMAKE_CURRENT_BINARY_DIR}/generated/drape_opencl_source.inc)
  add_custom_command(OUTPUT ${DRAPE_EMBEDDED_CL}
    COMMAND ${CMAKE_COMMAND} -DOUTPUT=${DRAPE_EMBEDDED_CL} -DLABEL_FILES=ON "-DINPUTS=${DRAPE_OPENCL_KERNEL_FILES}"
            -P ${PROJECT_SOURCE_DIR}/cmake/EmbedSources.cmake
    DEPENDS ${DRAPE_OPENCL_KERNEL_FILES} ${PROJECT_SOURCE_DIR}/cmake/EmbedSources.cmake
    COMMENT "Embedding OpenCL kernel sources"
    VERBATIM)  # keeps the ;-list INPUTS one argument (else the shell splits it at ';')
  file(GLOB DRAPE_OPENCL_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/host/src/backends/opencl/*.cpp)
  target_sources(drape_objects PRIVATE ${DRAPE_OPENCL_SOURCES} ${DRAPE_EMBEDDED_CL})
  target_compile_definitions(drape_objects PRIVATE DRAPE_HAVE_OPENCL=1 CL_TARGET_OPENCL_VERSION=120)
  target_link_libraries(drape_objects PRIVATE OpenCL::OpenCL)
endif()

if(DRAPE_HAVE_CUDA)
  file(GLOB DRAPE_CUDA_SOURCES CONFIGURE_DEPENDS
    ${PROJECT_SOURCE_DIR}/kernels/cuda/*.cu ${PROJECT_SOURCE_DIR}/host/src/backends/cuda/*.cpp)
  target_sources(drape_objects PRIVATE ${DRAPE_CUDA_SOURCES})
  target_compile_definitions(drape_objects PRIVATE DRAPE_HAVE_CUDA=1)
  # Static runtime, no libcuda link: the binary starts on machines without a driver and
  # reports "no CUDA device" at run time.
  set_target_properties(drape_objects PROPERTIES CUDA_RUNTIME_LIBRARY Static CUDA_SEPARABLE_COMPILATION OFF
                                                 CUDA_STANDARD 17 CUDA_STANDARD_REQUIRED ON)
  target_link_libraries(drape_objects PRIVATE CUDA::cudart_static)
  # --fmad=false: no contraction into fused multiply-add, as the cpu oracle and the OpenCL
  # prelude (FP_CONTRACT OFF) have none, so float64 agrees with the oracle to the ulp. The
  # kernels are memory bound; the cost is small.
  target_compile_options(drape_objects PRIVATE
    $<$<COMPILE_LANGUAGE:CUDA>:--expt-relaxed-constexpr --fmad=false -Xcompiler=-Wall,-Wextra>)
endif()

# ---- the tools: the benchmark driver and the preview renderer ------------------------
# What `drape bench` and `drape run --preview` need, and no library user does: linked by
# the CLI and the tests, never part of libdrape.so.
file(GLOB DRAPE_TOOLS_SOURCES CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/host/src/bench/*.cpp ${PROJECT_SOURCE_DIR}/host/src/preview/*.cpp)
add_library(drape_tools STATIC ${DRAPE_TOOLS_SOURCES})
# Eigen: the preview poses mesh colliders with the cpu backend's rigid motion
# (cpu_reference/rigid_motion.hpp), so a drawn body is where the simulation has it.
target_link_libraries(drape_tools PUBLIC drape_internal PRIVATE nlohmann_json::nlohmann_json fmt::fmt Eigen3::Eigen)
target_compile_options(drape_tools PRIVATE ${DRAPE_WARNINGS})

# ---- the domain decomposition over MPI (host/src/mpi/, docs/mpi.md) --------------------
# A static library of its own, linked by the CLI and the MPI tests only: libdrape.so and
# every single-process path stay free of MPI. Optional: without MPI, `drape run` under
# an MPI launcher with several ranks refuses (exit 2) instead.
set(DRAPE_HAVE_MPI OFF)
if(DRAPE_ENABLE_MPI)
  find_package(MPI COMPONENTS CXX QUIET)
  if(MPI_CXX_FOUND)
    set(DRAPE_HAVE_MPI ON)
    file(GLOB DRAPE_MPI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/host/src/mpi/*.cpp)
    add_library(drape_mpi STATIC ${DRAPE_MPI_SOURCES})
    target_link_libraries(drape_mpi PUBLIC drape_internal MPI::MPI_CXX PRIVATE fmt::fmt)
    target_compile_options(drape_mpi PRIVATE ${DRAPE_WARNINGS})
    # The C API only: no MPI C++ bindings (deprecated, and they drag in <map> etc.).
    target_compile_definitions(drape_mpi PUBLIC DRAPE_HAVE_MPI=1 OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
    message(STATUS "drape: MPI found (${MPI_CXX_LIBRARIES}): building the decomposed run")
  else()
    message(STATUS "drape: MPI not found: no decomposed run (apt-get install libopenmpi-dev openmpi-bin)")
  endif()
endif()

# ---- the CLI --------------------------------------------------------------------------
file(GLOB DRAPE_CLI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/host/src/cli/*.cpp)
add_executable(drape_cli ${DRAPE_CLI_SOURCES})
set_target_properties(drape_cli PROPERTIES OUTPUT_NAME drape)
target_include_directories(drape_cli PRIVATE ${PROJECT_SOURCE_DIR}/host/src ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(drape_cli PRIVATE drape_tools drape_internal nlohmann_json::nlohmann_json fmt::fmt)
if(DRAPE_HAVE_MPI)
  target_link_libraries(drape_cli PRIVATE drape_mpi)
endif()
if(TARGET CLI11::CLI11)
  target_link_libraries(drape_cli PRIVATE CLI11::CLI11)
endif()
# Extra options for the CLI's own sources (argument parsing and reporting; the physics is
# in the libraries): .ci/sanitizers.sh passes -O0, which halves their compile under ASan.
set(DRAPE_CLI_COMPILE_OPTIONS "" CACHE STRING "extra compile options for the drape CLI's own sources")
target_compile_options(drape_cli PRIVATE ${DRAPE_WARNINGS} ${DRAPE_CLI_COMPILE_OPTIONS})
# The default scene is compiled into the binary.
set(DRAPE_DEFAULT_SCENE_INC ${CMAKE_CURRENT_BINARY_DIR}/generated/default_scene.inc)
add_custom_command(OUTPUT ${DRAPE_DEFAULT_SCENE_INC}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${DRAPE_DEFAULT_SCENE_INC} "-DINPUTS=${PROJECT_SOURCE_DIR}/scenes/fountain.json"
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedSources.cmake
  DEPENDS ${PROJECT_SOURCE_DIR}/scenes/fountain.json ${PROJECT_SOURCE_DIR}/cmake/EmbedSources.cmake)
target_sources(drape_cli PRIVATE ${DRAPE_DEFAULT_SCENE_INC})

install(TARGETS drape_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# ---- tests and benchmarks -------------------------------------------------------------
if(DRAPE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DRAPE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(DRAPE_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# ---- install: headers, libdrape.so and the CMake package ------------------------------
# A consumer does find_package(drape CONFIG) and links drape::drape. Every toolkit
# (Eigen, OpenMP, fmt, nlohmann_json, OpenCL, the static CUDA runtime) is a PRIVATE
# dependency of the shared library and no public header includes one, so the package
# needs none of them (drapeConfig.cmake has no find_dependency).
include(CMakePackageConfigHelpers)
set(DRAPE_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/drape)
set_target_properties(drape PROPERTIES EXPORT_NAME drape)
set_target_properties(drape_cli PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS drape drape_omp_defaults EXPORT drapeTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
file(GLOB DRAPE_PUBLIC_HEADERS CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/host/include/drape/*.hpp ${PROJECT_SOURCE_DIR}/host/include/drape/*.h)
install(FILES ${DRAPE_PUBLIC_HEADERS} ${CMAKE_CURRENT_BINARY_DIR}/generated/drape/config.hpp
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/drape)
install(EXPORT drapeTargets NAMESPACE drape:: DESTINATION ${DRAPE_INSTALL_CMAKEDIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/drapeConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/drapeConfig.cmake INSTALL_DESTINATION ${DRAPE_INSTALL_CMAKEDIR})
# 0.x: a minor version may break the API.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/drapeConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/drapeConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/drapeConfigVersion.cmake
  DESTINATION ${DRAPE_INSTALL_CMAKEDIR})
