#!/usr/bin/env bash
# Builds the libFuzzer targets with ASan and UBSan (build-fuzz/, Clang) and runs each for
# SECONDS (default 60) over its corpus; any crash, sanitizer report or leak fails.
#   tests/fuzz/run.sh 3600     # an hour each
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds="${1:-60}"
if [[ ! -f build-fuzz/build.ninja ]]; then
  CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_CXX_FLAGS_RELEASE="-O1 -g" \
    -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fsanitize=fuzzer-no-link" \
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
    -DCLOTHCMP_FUZZ=ON -DCLOTHCMP_BUILD_TESTS=OFF -DCLOTHCMP_BUILD_BENCH=OFF \
    -DCLOTHCMP_FLOAT_TWIN=OFF >/dev/null
fi
cmake --build build-fuzz --target scene_fuzzer run_dir_fuzzer
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
mkdir -p "$scratch/scene" "$scratch/run_dir"
# OSMesa is linked into run_dir_fuzzer but never called, so no leak needs suppressing.
./build-fuzz/tests/fuzz/scene_fuzzer -max_total_time="$seconds" -timeout=10 -rss_limit_mb=3072 \
  -print_final_stats=1 "$scratch/scene" tests/fuzz/scene_corpus scenes scenes/hard scenes/cs184
./build-fuzz/tests/fuzz/run_dir_fuzzer -max_total_time="$seconds" -timeout=10 -rss_limit_mb=3072 \
  -print_final_stats=1 "$scratch/run_dir" tests/fuzz/run_dir_corpus
echo "fuzzing: no crash, sanitizer report or leak in ${seconds} s per target"
