#!/usr/bin/env bash
# Fuzzes the scene parser (JSON text, default 60 s) and drape::validate (scenes built in
# code, default 30 s) with libFuzzer: no crash, no sanitizer report, no exception other
# than SceneError, no input slower than 5 s, and no accepted code-built scene that breaks
# what the kernels rely on.
#
#   .ci/fuzz.sh             # 60 s + 30 s
#   FUZZ_SECONDS=600 FUZZ_API_SECONDS=300 .ci/fuzz.sh
#
# Needs clang and libFuzzer (Debian: clang-14 libfuzzer-14-dev). The corpus starts from
# scenes/*.json and fuzz/seeds/*.json and is kept in build-fuzz/corpus between runs; a
# crashing input is left as build-fuzz/artifacts/crash-* (reproduce:
# build-fuzz/scene_parser_fuzzer build-fuzz/artifacts/crash-...).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
build=${DRAPE_FUZZ_BUILD_DIR:-build-fuzz}
seconds=${FUZZ_SECONDS:-60}
api_seconds=${FUZZ_API_SECONDS:-30}
cxx=${CXX_FUZZ:-$(command -v clang++ || command -v clang++-14 || true)}
if [ -z "$cxx" ]; then
  echo "fuzz: clang++ not found (apt-get install clang-14 libfuzzer-14-dev)" >&2
  exit 2
fi
start=$(date +%s)
cmake -S fuzz -B "$build" -G Ninja -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$build" -j "${JOBS:-$(nproc)}"
built=$(date +%s)

mkdir -p "$build/corpus" "$build/artifacts" "$build/scratch"
cp scenes/*.json fuzz/seeds/*.json "$build/corpus/"
# Run inside a scratch folder: relative "file" paths a mutated scene names stay there.
cd "$build/scratch"
status=0
"$root/$build/scene_parser_fuzzer" "$root/$build/corpus" -dict="$root/fuzz/scene.dict" \
  -max_total_time="$seconds" -timeout=5 -rss_limit_mb=2048 -max_len=65536 \
  -artifact_prefix="$root/$build/artifacts/" -print_final_stats=1 >"$root/$build/fuzz.log" 2>&1 || status=$?
tail -n 25 "$root/$build/fuzz.log"
# Code-built scenes: no seeds beyond libFuzzer's own; the corpus is kept between runs.
mkdir -p "$root/$build/api_corpus"
api_status=0
"$root/$build/scene_api_fuzzer" "$root/$build/api_corpus" -max_total_time="$api_seconds" -timeout=5 \
  -rss_limit_mb=2048 -artifact_prefix="$root/$build/artifacts/api-" -print_final_stats=1 \
  >"$root/$build/fuzz_api.log" 2>&1 || api_status=$?
tail -n 25 "$root/$build/fuzz_api.log"
end=$(date +%s)
echo "fuzz: build $((built - start)) s, fuzzing $((end - built)) s, exit $status (parser), $api_status (api)"
[ "$status" -eq 0 ] || exit "$status"
exit "$api_status"
