#!/usr/bin/env bash
# The test suite under AddressSanitizer + UndefinedBehaviorSanitizer, without CUDA (no
# GPU on CI; the CUDA backend gets compute-sanitizer on the GPU machine instead).
#
#   .ci/sanitizers.sh            # build-asan/, then ctest
#   JOBS=4 .ci/sanitizers.sh     # parallelism (default: nproc)
#   DRAPE_SANITIZER_CMAKE_ARGS="-DDRAPE_ENABLE_OPENCL=OFF" .ci/sanitizers.sh
#
# Left out of the run, and why:
#   - label `long`: minutes each even unsanitised (CI leaves them out everywhere);
#   - label `consumer`: those build a separate, uninstrumented program against the
#     installed libdrape.so, which cannot load an ASan-instrumented library (ASan's
#     runtime must come first); the C API they use runs in-tree in CApi.* instead;
#   - the Python module (DRAPE_BUILD_PYTHON=OFF, so no python_tests): the same reason,
#     the interpreter is not instrumented; the C++ API it wraps is what the suite runs;
#   - label `long` is not even built (DRAPE_BUILD_LONG_TESTS=OFF);
#   - Stability.ExplicitLimitsMatchTheory and BenchSmoke.StabilityLimitsMatchTheory…: bisect each scheme's stability limit over
#     thousands of short runs of the same few code paths the other tests cover; under
#     ASan they take 100–300 s (DRAPE_SANITIZER_SKIP: a ctest -E regex);
#   - MeshBowlScene.RunsToTheEnd…: 400 particles for 2 s in a 736-triangle bowl, ~70 s
#     under ASan, through the same BVH and mesh-contact code MeshColliders.* runs;
#   - GarmentScene.RunsToTheEnd…: 480 implicit cloth steps against the turning body mesh,
#     the slowest test of the suite under ASan, through the mesh-contact, posed-collider
#     and implicit-cloth code that MeshColliderTest.*, MotionSceneTest.*, TurningMesh.* and
#     ClothBackend.* run;
#   - five cloth runs of thousands of steps (hanging cloth at rest, no vertex into a box /
#     through a plane or sphere, the crumpling sheet and its rerun with self-collision):
#     20–150 s each under ASan, and the code they run is the same gather, collide and
#     self-collision pass the faster cloth tests already cover under ASan.
# Any sanitizer report fails the test it occurs in (halt_on_error, no recovery).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
build=${DRAPE_SANITIZER_BUILD_DIR:-build-asan}
jobs=${JOBS:-$(nproc)}
start=$(date +%s)

# -g1: line tables for the reports, without the full debug info that doubles compile time.
flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g1 -O1"
# shellcheck disable=SC2086  # DRAPE_SANITIZER_CMAKE_ARGS is a list of arguments
# CMAKE_*_FLAGS_DEBUG emptied: Debug's own -g would come after -g1 and undo it.
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_C_FLAGS_DEBUG="" -DCMAKE_CXX_FLAGS_DEBUG="" \
  -DDRAPE_CLI_COMPILE_OPTIONS=-O0 \
  -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DDRAPE_ENABLE_CUDA=OFF -DDRAPE_BUILD_BENCH=OFF -DDRAPE_BUILD_PYTHON=OFF -DDRAPE_BUILD_LONG_TESTS=OFF ${DRAPE_SANITIZER_CMAKE_ARGS:-}
cmake --build "$build" -j "$jobs"
built=$(date +%s)

# detect_leaks: LeakSanitizer runs with ASan; PoCL and the OpenCL ICD loader keep some
# allocations until exit on purpose (tests/sanitizers/lsan.supp lists them).
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$root/tests/sanitizers/lsan.supp:print_suppressions=0"
skip=${DRAPE_SANITIZER_SKIP:-'Stability\.ExplicitLimitsMatchTheory|BenchSmoke\.StabilityLimitsMatchTheory|MeshBowlScene\.RunsToTheEnd|GarmentScene\.RunsToTheEnd|ClothBackend\.(HangingClothComesToRest|NoVertexEntersABox|NoVertexCrossesAPlaneOrSphere)|ClothSelfCollision\.(FoldedCloth.*|RerunIsBitwiseIdentical)'}
status=0
ctest --test-dir "$build" -LE 'long|consumer' -E "$skip" --output-on-failure -j "$jobs" --timeout 900 || status=$?
end=$(date +%s)
echo "sanitizers: build $((built - start)) s, tests $((end - built)) s, exit $status"
exit "$status"
