#!/usr/bin/env bash
# Builds the libFuzzer targets with ASan and UBSan (build-fuzz/, Clang) and runs each for
# SECONDS (default 60) over its corpus; any crash, sanitizer report or leak fails.
#   tests/fuzz/run.sh 3600     # an hour each
# CLOTHCMP_FUZZ_BUILD=DIR uses an already configured sanitizer build instead
# (tests/sanitizers/run.sh passes its build-asan/).
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds="${1:-60}"
build="${CLOTHCMP_FUZZ_BUILD:-build-fuzz}"
if [[ ! -f "$build/build.ninja" ]]; then
  CC=clang CXX=clang++ cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_CXX_FLAGS_RELEASE="-O1 -gline-tables-only" \
    -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined" \
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
    -DCLOTHCMP_FUZZ=ON -DCLOTHCMP_BUILD_TESTS=OFF -DCLOTHCMP_BUILD_BENCH=OFF \
    -DCLOTHCMP_FLOAT_TWIN=OFF >/dev/null
fi
cmake --build "$build" --target scene_fuzzer run_dir_fuzzer
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
mkdir -p "$scratch/scene" "$scratch/run_dir"
# OSMesa is linked into run_dir_fuzzer but never called, so no leak needs suppressing.
"./$build/tests/fuzz/scene_fuzzer" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=3072 \
  -print_final_stats=1 "$scratch/scene" tests/fuzz/scene_corpus scenes scenes/hard scenes/cs184
"./$build/tests/fuzz/run_dir_fuzzer" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=3072 \
  -print_final_stats=1 "$scratch/run_dir" tests/fuzz/run_dir_corpus
echo "fuzzing: no crash, sanitizer report or leak in ${seconds} s per target"
