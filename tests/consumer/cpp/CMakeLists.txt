# A program outside drape's tree that links the installed package: the way a host
# application uses drape as its physics backend. Built by run_consumer_test.cmake.
cmake_minimum_required(VERSION 3.22)
project(drape_cpp_consumer LANGUAGES CXX)
# C++14 on purpose: drape::drape requires C++17 (its headers use std::optional), and the
# package's target must raise the standard for a consumer that asks for less.
set(CMAKE_CXX_STANDARD 14)

find_package(drape CONFIG REQUIRED)
message(STATUS "drape ${drape_VERSION}: opencl=${drape_HAVE_OPENCL} cuda=${drape_HAVE_CUDA}")
add_executable(cpp_consumer main.cpp)
target_link_libraries(cpp_consumer PRIVATE drape::drape)
