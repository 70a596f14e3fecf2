# A C program linking the installed drape through its C API (drape/drape_c.h): the
# C project needs no C++ compiler of its own. Built by run_consumer_test.cmake.
cmake_minimum_required(VERSION 3.22)
project(drape_c_consumer LANGUAGES C)

find_package(drape CONFIG REQUIRED)
add_executable(c_consumer main.c)
target_link_libraries(c_consumer PRIVATE drape::drape)
