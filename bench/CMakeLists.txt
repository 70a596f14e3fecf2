# A side-by-side comparison with Boost.Odeint's adaptive Dormand-Prince (headers only,
# Debian libboost-dev), built where Boost is found: a comparison, not a drape dependency.
find_package(Boost 1.66 QUIET)
if(Boost_FOUND)
  add_executable(drape_odeint_compare compare/odeint_oscillator.cpp)
  target_link_libraries(drape_odeint_compare PRIVATE drape Boost::headers)
  target_compile_options(drape_odeint_compare PRIVATE ${DRAPE_WARNINGS})
endif()

# The same beside Bullet's btSoftBody cloth (Debian libbullet-dev, through pkg-config), built
# where Bullet is found: bench/compare/bullet_cloth.cpp, never a drape dependency.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(DRAPE_BULLET QUIET IMPORTED_TARGET bullet)
endif()
if(DRAPE_BULLET_FOUND)
  add_executable(drape_bullet_compare compare/bullet_cloth.cpp)
  target_include_directories(drape_bullet_compare PRIVATE ${PROJECT_SOURCE_DIR}/host/src ${PROJECT_SOURCE_DIR})
  target_link_libraries(drape_bullet_compare PRIVATE drape_internal PkgConfig::DRAPE_BULLET)
  target_compile_options(drape_bullet_compare PRIVATE ${DRAPE_WARNINGS})
endif()

# The mesh colliders' nearest-triangle query beside Intel Embree 3's rtcPointQuery (Debian
# libembree-dev), built where Embree is found: bench/compare/embree_closest_point.cpp.
find_package(embree 3 QUIET)
if(embree_FOUND)
  add_executable(drape_embree_compare compare/embree_closest_point.cpp)
  target_include_directories(drape_embree_compare PRIVATE ${PROJECT_SOURCE_DIR}/host/src ${PROJECT_SOURCE_DIR})
  target_link_libraries(drape_embree_compare PRIVATE drape_internal embree Eigen3::Eigen)
  target_compile_definitions(drape_embree_compare PRIVATE DRAPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_options(drape_embree_compare PRIVATE ${DRAPE_WARNINGS})
endif()

# XPBD beside implicit Euler on issue 16's cloth (drape alone: always built).
add_executable(drape_xpbd_compare compare/xpbd_cloth.cpp)
target_include_directories(drape_xpbd_compare PRIVATE ${PROJECT_SOURCE_DIR}/host/src ${PROJECT_SOURCE_DIR})
target_link_libraries(drape_xpbd_compare PRIVATE drape_internal)
target_compile_options(drape_xpbd_compare PRIVATE ${DRAPE_WARNINGS})

find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(STATUS "drape: Google Benchmark not found (apt-get install libbenchmark-dev): benchmarks off")
  return()
endif()
file(GLOB DRAPE_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(DRAPE_BENCH_SOURCES)
  add_executable(drape_bench ${DRAPE_BENCH_SOURCES})
  target_include_directories(drape_bench PRIVATE ${PROJECT_SOURCE_DIR}/host/src ${PROJECT_SOURCE_DIR})
  # Eigen: bench_cloth_collision.cpp reads the cpu backend's triangle-collision report.
  target_link_libraries(drape_bench PRIVATE drape_tools drape_internal benchmark::benchmark Eigen3::Eigen)
  # The garment rows (bench_mesh.cpp) run the shipped scenes/garment_drape.json.
  target_compile_definitions(drape_bench PRIVATE DRAPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_options(drape_bench PRIVATE ${DRAPE_WARNINGS})
endif()
