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
file(GLOB_RECURSE DRAPE_HOST_SOURCES CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/host/src/*.cpp ${PROJECT_SOURCE_DIR}/cpu_reference/*.cpp)
list(FILTER DRAPE_HOST_SOURCES EXCLUDE REGEX "/host/src/cli/")
list(FILTER DRAPE_HOST_SOURCES EXCLUDE REGEX "/host/src/omp_defaults/")
list(FILTER DRAPE_HOST_SOURCES EXCLUDE REGEX "/host/src/backends/opencl/")
list(FILTER DRAPE_HOST_SOURCES EXCLUDE REGEX "/host/src/backends/cuda/")

add_library(drape SHARED ${DRAPE_HOST_SOURCES})
add_library(drape::drape ALIAS drape)
target_include_directories(drape
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/host/include> $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${PROJECT_SOURCE_DIR}/host/src ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(drape PRIVATE Eigen3::Eigen OpenMP::OpenMP_CXX nlohmann_json::nlohmann_json fmt::fmt)
# libgomp's spin default for programs that link libdrape (host/src/omp_defaults/): it
# must be needed after libgomp, so that its initializer runs before libgomp's.
add_library(drape_omp_defaults SHARED ${PROJECT_SOURCE_DIR}/host/src/omp_defaults/omp_defaults.cpp)
set_target_properties(drape_omp_defaults PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION 0)
target_include_directories(drape_omp_defaults PRIVATE ${PROJECT_SOURCE_DIR}/host/src)
target_compile_options(drape_omp_defaults PRIVATE ${DRAPE_WARNINGS})
target_link_libraries(drape PRIVATE "-Wl,--push-state,--no-as-needed" gomp drape_omp_defaults "-Wl,--pop-state")
set_target_properties(drape PROPERTIES INSTALL_RPATH "$ORIGIN")
target_compile_options(drape PRIVATE $<$<COMPILE_LANGUAGE:CXX>:${DRAPE_WARNINGS}>)
set_target_properties(drape PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION 0)

if(DRAPE_HAVE_OPENCL)
  # Kernel sources are embedded as strings and compiled at run time (with the precision
  # defines), so the binary needs no kernel files beside it. The common headers are
  # concatenated in dependency order (vec before springs before particles ...), which is
  # also the order kernels/cuda includes them in.
  set(DRAPE_OPENCL_KERNEL_FILES
    ${PROJECT_SOURCE_DIR}/kernels/opencl/prelude.cl
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_rng.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_vec.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_cloth.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_contacts.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_self_collision.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_cloth_contacts.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_springs.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_particles.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_colliders.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_step.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_reduce.h
    ${PROJECT_SOURCE_DIR}/kernels/common/dr_cg.h
    ${PROJECT_SOURCE_DIR}/kernels/opencl/kernels.cl
    ${PROJECT_SOURCE_DIR}/kernels/opencl/radix_sort.cl
    ${PROJECT_SOURCE_DIR}/kernels/opencl/self_collision.cl)
  set(DRAPE_EMBEDDED_CL ${CMAKE_CURRENT_BINARY_DIR}/generated/drape_opencl_source.inc)
  add_custom_command(OUTPUT ${DRAPE_EMBEDDED_CL}
    COMMAND ${CMAKE_COMMAND} -DOUTPUT=${DRAPE_EMBEDDED_CL} -DLABEL_FILES=ON "-DINPUTS=${DRAPE_OPENCL_KERNEL_FILES}"
            -P ${PROJECT_SOURCE_DIR}/cmake/EmbedSources.cmake
    DEPENDS ${DRAPE_OPENCL_KERNEL_FILES} ${PROJECT_SOURCE_DIR}/cmake/EmbedSources.cmake
    COMMENT "Embedding OpenCL kernel sources"
    VERBATIM)  # keeps the ;-list INPUTS one argument (else the shell splits it at ';')
  file(GLOB DRAPE_OPENCL_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/host/src/backends/opencl/*.cpp)
  target_sources(drape PRIVATE ${DRAPE_OPENCL_SOURCES} ${DRAPE_EMBEDDED_CL})
  target_compile_definitions(drape PRIVATE DRAPE_HAVE_OPENCL=1 CL_TARGET_OPENCL_VERSION=120)
  target_link_libraries(drape PRIVATE OpenCL::OpenCL)
endif()

if(DRAPE_HAVE_CUDA)
  file(GLOB DRAPE_CUDA_SOURCES CONFIGURE_DEPENDS
    ${PROJECT_SOURCE_DIR}/kernels/cuda/*.cu ${PROJECT_SOURCE_DIR}/host/src/backends/cuda/*.cpp)
  target_sources(drape PRIVATE ${DRAPE_CUDA_SOURCES})
  target_compile_definitions(drape PRIVATE DRAPE_HAVE_CUDA=1)
  # Static runtime, no libcuda link: the binary starts on machines without a driver and
  # reports "no CUDA device" at run time.
  set_target_properties(drape PROPERTIES CUDA_RUNTIME_LIBRARY Static CUDA_SEPARABLE_COMPILATION OFF)
  target_link_libraries(drape PRIVATE CUDA::cudart_static)
  set_target_properties(drape PROPERTIES CUDA_STANDARD 17 CUDA_STANDARD_REQUIRED ON)
  # --fmad=false: no contraction into fused multiply-add, as the cpu oracle and the OpenCL
  # prelude (FP_CONTRACT OFF) have none, so float64 agrees with the oracle to the ulp. The
  # kernels are memory bound; the cost is small.
  target_compile_options(drape PRIVATE
    $<$<COMPILE_LANGUAGE:CUDA>:--expt-relaxed-constexpr --fmad=false -Xcompiler=-Wall,-Wextra>)
endif()

# ---- the CLI --------------------------------------------------------------------------
file(GLOB DRAPE_CLI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/host/src/cli/*.cpp)
add_executable(drape_cli ${DRAPE_CLI_SOURCES})
set_target_properties(drape_cli PROPERTIES OUTPUT_NAME drape)
target_include_directories(drape_cli PRIVATE ${PROJECT_SOURCE_DIR}/host/src ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(drape_cli PRIVATE drape nlohmann_json::nlohmann_json fmt::fmt)
if(TARGET CLI11::CLI11)
  target_link_libraries(drape_cli PRIVATE CLI11::CLI11)
endif()
target_compile_options(drape_cli PRIVATE ${DRAPE_WARNINGS})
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
