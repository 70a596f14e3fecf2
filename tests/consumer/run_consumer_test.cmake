# Installs a drape build into a fresh prefix, then configures, builds and runs a
# separate consumer project against the installed package only:
#   cmake -DDRAPE_BUILD_DIR=<build> -DCONSUMER=<cpp|c> -DWORK_DIR=<scratch> [-DGENERATOR=Ninja]
#         -P run_consumer_test.cmake
# The consumer sees nothing of drape's source tree or build folder: a missing install
# rule or a header that leaks a toolkit fails here.
foreach(var DRAPE_BUILD_DIR CONSUMER WORK_DIR)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "run_consumer_test.cmake: -D${var}=... is required")
  endif()
endforeach()
get_filename_component(consumer_source "${CMAKE_CURRENT_LIST_DIR}/${CONSUMER}" ABSOLUTE)
set(prefix "${WORK_DIR}/prefix")
set(build "${WORK_DIR}/build")
if(NOT GENERATOR)
  set(GENERATOR "Unix Makefiles")
endif()
file(REMOVE_RECURSE "${WORK_DIR}")

function(run_step what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${CONSUMER} consumer: ${what} failed (${rc}):\n${out}")
  endif()
  message(STATUS "${CONSUMER} consumer: ${what}: ok")
  set(step_output "${out}" PARENT_SCOPE)
endfunction()

run_step("install" ${CMAKE_COMMAND} --install "${DRAPE_BUILD_DIR}" --prefix "${prefix}")
# The consumer may only find drape through the prefix: no package registry, no
# inherited compiler flags or build type from drape's build.
run_step("configure" ${CMAKE_COMMAND} -S "${consumer_source}" -B "${build}" -G "${GENERATOR}"
         "-DCMAKE_PREFIX_PATH=${prefix}" -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF -DCMAKE_BUILD_TYPE=Release
         -DCMAKE_COMPILE_WARNING_AS_ERROR=ON)
run_step("build" ${CMAKE_COMMAND} --build "${build}")
run_step("run" "${build}/${CONSUMER}_consumer")
message(STATUS "${step_output}")
