#!/usr/bin/env bash
# Builds the libFuzzer targets with ASan and UBSan (build-fuzz/, Clang) and runs each for
# SECONDS (default 60) over its corpus, both at once; any crash, sanitizer report or leak
# fails.
#   tests/fuzz/run.sh 3600     # an hour each
# CLOTHCMP_FUZZ_BUILD=DIR uses an already configured sanitizer build instead
# (tests/sanitizers/run.sh passes its build-asan/).
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds="${1:-60}"
build="${CLOTHCMP_FUZZ_BUILD:-build-fuzz}"
if [[ ! -f "$build/build.ninja" ]]; then
  CC=clang CXX=clang++ cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_CXX_FLAGS_RELEASE="-O2 -gline-tables-only" \
    -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined" \
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
    -DCLOTHCMP_FUZZ=ON -DCLOTHCMP_BUILD_TESTS=OFF -DCLOTHCMP_BUILD_BENCH=OFF \
    -DCLOTHCMP_FLOAT_TWIN=OFF >/dev/null
fi
cmake --build "$build" --target scene_fuzzer run_dir_fuzzer baseline_fuzzer
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
mkdir -p "$scratch/scene" "$scratch/run_dir" "$scratch/baseline"
# The three targets run side by side (on two cores); each one's output goes to its log,
# printed when it ends. OSMesa is linked into run_dir_fuzzer but never called, so no leak
# needs suppressing.
fuzz() {
  local target="$1"
  shift
  "$build/tests/fuzz/$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=3072 \
    -print_final_stats=1 "$@" >"$scratch/$target.log" 2>&1
}
fuzz scene_fuzzer "$scratch/scene" tests/fuzz/scene_corpus scenes scenes/hard scenes/cs184 &
scene_pid=$!
fuzz run_dir_fuzzer "$scratch/run_dir" tests/fuzz/run_dir_corpus &
run_dir_pid=$!
fuzz baseline_fuzzer "$scratch/baseline" tests/baselines &
baseline_pid=$!
failed=()
wait "$scene_pid" || failed+=(scene_fuzzer)
wait "$run_dir_pid" || failed+=(run_dir_fuzzer)
wait "$baseline_pid" || failed+=(baseline_fuzzer)
for target in scene_fuzzer run_dir_fuzzer baseline_fuzzer; do
  echo "== $target"
  # The whole log of a target that failed; the final statistics of one that did not.
  if [[ " ${failed[*]} " == *" $target "* ]]; then
    cat "$scratch/$target.log"
  else
    grep -E '^(stat::|Done |INFO: Loaded)' "$scratch/$target.log" || true
  fi
done
if ((${#failed[@]})); then
  echo "fuzzing: ${failed[*]} failed (the log above)" >&2
  exit 1
fi
echo "fuzzing: no crash, sanitizer report or leak in ${seconds} s per target"
