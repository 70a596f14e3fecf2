# Fails unless libdrape.so exports its API and nothing else: the C API (drape_*) and the
# public C++ API in namespace drape, none of the tools (drape::bench, drape::preview)
# and none of the internals (backends, stepper, writers, the standard library's
# instantiations).
#   cmake -DLIBRARY=<libdrape.so> -DNM=<nm> -P check_exports.cmake
execute_process(COMMAND ${NM} -D --defined-only -C ${LIBRARY} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${NM} failed (${rc}): ${err}")
endif()
string(REPLACE "\n" ";" lines "${out}")
set(count 0)
set(bad "")
foreach(line IN LISTS lines)
  if(line STREQUAL "")
    continue()
  endif()
  math(EXPR count "${count} + 1")
  # "<address> <type> <name>": the name is everything after the type letter.
  string(REGEX REPLACE "^[0-9a-fA-F]* *[A-Za-z] " "" name "${line}")
  # The API: the C functions, the classes and free functions of drape/*.hpp (a new public
  # name belongs here too), and the type information of the exported classes.
  if(name MATCHES "^drape::Simulation::Impl" OR NOT name MATCHES
     "^(drape_[a-z_]+|drape::(Simulation|Error|SceneError|UnstableError)::.*|drape::(to_string|parse_scene|load_scene_file|scene_warnings|validate)[[(].*|(typeinfo|typeinfo name|vtable) for drape::(Simulation|Error|SceneError|UnstableError))$")
    string(APPEND bad "\n  ${name}")
  endif()
endforeach()
message(STATUS "libdrape.so exports ${count} symbols")
if(NOT bad STREQUAL "")
  message(FATAL_ERROR "libdrape.so exports symbols outside its API:${bad}")
endif()
