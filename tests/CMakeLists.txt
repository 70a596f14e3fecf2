find_package(GTest REQUIRED)
include(GoogleTest)

# Fast tests: every file tests/*.cpp. Slow ones (over a few seconds) live in tests/long/
# and carry the ctest label `long`, which CI leaves out (ctest -LE long).
file(GLOB DRAPE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(drape_tests ${DRAPE_TEST_SOURCES})
target_include_directories(drape_tests PRIVATE ${PROJECT_SOURCE_DIR}/host/src ${PROJECT_SOURCE_DIR})
target_link_libraries(drape_tests PRIVATE drape_tools drape_internal GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json fmt::fmt Eigen3::Eigen)
# The OpenMP runtime only (omp_set_num_threads: results on 1 and 2 threads), no -fopenmp.
target_link_libraries(drape_tests PRIVATE ${OpenMP_CXX_LIBRARIES})
target_compile_options(drape_tests PRIVATE ${DRAPE_WARNINGS})
target_compile_definitions(drape_tests PRIVATE
  DRAPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DRAPE_CLI_PATH="$<TARGET_FILE:drape_cli>")
add_dependencies(drape_tests drape_cli)
target_include_directories(drape_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set_property(SOURCE test_c_api.cpp APPEND PROPERTY COMPILE_DEFINITIONS DRAPE_PROJECT_VERSION="${PROJECT_VERSION}")
gtest_discover_tests(drape_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

file(GLOB DRAPE_LONG_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/long/*.cpp)
# Off in the sanitizer build, which never runs them (a minute of compiling saved there).
option(DRAPE_BUILD_LONG_TESTS "Build the tests labelled long (tests/long/)" ON)
if(DRAPE_LONG_TEST_SOURCES AND DRAPE_BUILD_LONG_TESTS)
  add_executable(drape_long_tests ${DRAPE_LONG_TEST_SOURCES})
  target_include_directories(drape_long_tests PRIVATE ${PROJECT_SOURCE_DIR}/host/src ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(drape_long_tests PRIVATE drape_tools drape_internal GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json fmt::fmt Eigen3::Eigen)
  target_compile_options(drape_long_tests PRIVATE ${DRAPE_WARNINGS})
  target_compile_definitions(drape_long_tests PRIVATE
    DRAPE_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DRAPE_CLI_PATH="$<TARGET_FILE:drape_cli>")
  gtest_discover_tests(drape_long_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS long TIMEOUT 3600)
  # Built with the fast tests, so that `ctest -LE long` after building drape_tests never
  # meets an unbuilt long-test executable (ctest would report drape_long_tests_NOT_BUILT).
  add_dependencies(drape_tests drape_long_tests)
endif()

# ---- consumer tests: the installed package, used by separate projects ------------------
# Each installs this build into a scratch prefix, then configures, builds and runs
# tests/consumer/<cpp|c> against it with find_package(drape CONFIG REQUIRED).
foreach(consumer cpp c)
  add_test(NAME consumer_${consumer}
    COMMAND ${CMAKE_COMMAND} -DDRAPE_BUILD_DIR=${PROJECT_BINARY_DIR} -DCONSUMER=${consumer}
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_${consumer} "-DGENERATOR=${CMAKE_GENERATOR}"
            -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
  set_tests_properties(consumer_${consumer} PROPERTIES TIMEOUT 120 LABELS consumer)
endforeach()

# ---- what libdrape.so exports: its API and nothing else ---------------------------------
# Label consumer: it checks the library as a program linking it sees it (a sanitizer
# build adds its own instrumentation symbols, and leaves this label out).
add_test(NAME library_exports
  COMMAND ${CMAKE_COMMAND} -DLIBRARY=$<TARGET_FILE:drape> -DNM=${CMAKE_NM} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_exports.cmake)
set_tests_properties(library_exports PROPERTIES LABELS consumer)

# ---- the scene schema: shipped scenes, broken copies, the README's key table ----------
# tests/check_scene_schema.py; exit 77 (skipped) without python3-jsonschema. Given the CLI
# it also checks that `drape validate` refuses the same broken copies (exit 2).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME scene_schema
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_scene_schema.py ${PROJECT_SOURCE_DIR} $<TARGET_FILE:drape_cli>)
  set_tests_properties(scene_schema PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77 LABELS schema
    ENVIRONMENT "OMP_WAIT_POLICY=passive")
else()
  message(STATUS "drape: scene_schema test off (no python3)")
endif()

# ---- the domain decomposition over MPI (docs/mpi.md) -----------------------------------
# tests/mpi/ runs under `mpirun -np 2` (oversubscribed: CI has 2 cores, one thread per
# rank); as root Open MPI needs the two OMPI_ALLOW_RUN_AS_ROOT variables. Without MPI
# the same test names report themselves skipped with the reason.
# btl self,vader (shared memory): no probing of network interfaces, half the start-up.
# odls_base_sigkill_timeout 0: a run whose ranks all exit non-zero (the refusals and
# failures the scripts check) ends at once, not after Open MPI's 2 s of SIGTERM grace.
set(DRAPE_MPI_TEST_ENV "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMP_NUM_THREADS=1;OMPI_MCA_btl=self,vader;OMPI_MCA_odls_base_sigkill_timeout=0")
if(DRAPE_HAVE_MPI)
  file(GLOB DRAPE_MPI_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mpi/*.cpp)
  add_executable(drape_mpi_tests ${DRAPE_MPI_TEST_SOURCES})
  target_link_libraries(drape_mpi_tests PRIVATE drape_mpi GTest::gtest fmt::fmt)
  target_compile_options(drape_mpi_tests PRIVATE ${DRAPE_WARNINGS})
  target_compile_definitions(drape_mpi_tests PRIVATE DRAPE_MPI_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}/mpi")
  add_dependencies(drape_tests drape_mpi_tests)
  add_test(NAME mpi_decomposition
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 --oversubscribe $<TARGET_FILE:drape_mpi_tests>)
  add_test(NAME mpi_cli
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_mpi_cli.py $<TARGET_FILE:drape_cli>
                   ${MPIEXEC_EXECUTABLE})
  add_test(NAME mpi_checkpoint
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_mpi_checkpoint.py $<TARGET_FILE:drape_cli>
                   ${MPIEXEC_EXECUTABLE})
  add_test(NAME mpi_preview
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_mpi_preview.py $<TARGET_FILE:drape_cli>
                   ${MPIEXEC_EXECUTABLE})
  set_tests_properties(mpi_decomposition mpi_cli mpi_checkpoint mpi_preview PROPERTIES ENVIRONMENT "${DRAPE_MPI_TEST_ENV}" TIMEOUT 120)
  # Under .ci/sanitizers.sh: Open MPI's libraries have no frame pointers, so LeakSanitizer's
  # fast unwinder cannot see that the allocations it keeps past MPI_Finalize are its own
  # (tests/sanitizers/lsan.supp names them); the DWARF unwinder can. Appended, so the
  # script's other options stay.
  set_tests_properties(mpi_decomposition mpi_cli mpi_checkpoint mpi_preview PROPERTIES
    ENVIRONMENT_MODIFICATION "ASAN_OPTIONS=string_append::fast_unwind_on_malloc=0")
else()
  foreach(name mpi_decomposition mpi_cli mpi_checkpoint mpi_preview)
    add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -E echo
             "skipped: drape was built without MPI (apt-get install libopenmpi-dev openmpi-bin, then reconfigure)")
    set_tests_properties(${name} PROPERTIES SKIP_REGULAR_EXPRESSION "skipped:")
  endforeach()
endif()
