# libFuzzer targets for the scene parser (JSON text) and for drape::validate (scenes built
# in code): a standalone project (clang only), built and run by .ci/fuzz.sh. Each compiles
# just the parser's sources (host/src/scene) with
# -fsanitize=fuzzer,address,undefined (plus the header-only generator in cpu_reference/),
# so it builds in seconds and needs no backend.
cmake_minimum_required(VERSION 3.22)
project(drape_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "drape fuzz: libFuzzer needs clang (CXX=clang++), got ${CMAKE_CXX_COMPILER_ID}")
endif()

get_filename_component(DRAPE_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)

file(GLOB DRAPE_SCENE_SOURCES CONFIGURE_DEPENDS ${DRAPE_ROOT}/host/src/scene/*.cpp)
set(DRAPE_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -O1)
# The scene sources compiled once for both targets.
add_library(drape_fuzz_scene OBJECT ${DRAPE_SCENE_SOURCES})
# The parser shares the counter-based generator (lattice jitter) with cpu_reference.
target_include_directories(drape_fuzz_scene PUBLIC ${DRAPE_ROOT}/host/include ${DRAPE_ROOT}/host/src ${DRAPE_ROOT})
target_link_libraries(drape_fuzz_scene PUBLIC nlohmann_json::nlohmann_json fmt::fmt)
target_compile_options(drape_fuzz_scene PUBLIC ${DRAPE_FUZZ_FLAGS})
target_link_options(drape_fuzz_scene PUBLIC ${DRAPE_FUZZ_FLAGS})
foreach(target scene_parser_fuzzer scene_api_fuzzer)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE drape_fuzz_scene)
endforeach()
