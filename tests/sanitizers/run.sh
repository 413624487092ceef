#!/usr/bin/env bash
# The sanitizer stage of .ci/run (docs/hardening.md): the whole test suite under ASan and UBSan,
# the fuzz targets from the same build, then the tests that use threads under TSan.
#   tests/sanitizers/run.sh [FUZZ_SECONDS]    # default 60 per fuzz target
# Builds with Clang 14 in build-asan/ and build-tsan/; any sanitizer report, leak or
# failing test fails the stage.
# - ASan at -O2, with line tables for the reports: at -O1 mycloth's Eigen loops ran 25 to
#   85 times slower than in the release build, and at -O2 the suite took a third less
#   time (docs/hardening.md). TSan at -O1: its few tests are short, its build is the cost.
# - Linked by lld when it is installed (.ci/run installs it).
# Nothing is suppressed but what Mesa allocates inside OSMesaCreateContextAttribs and
# OSMesaMakeCurrent and keeps (compare/draw/render.cpp): Debian's libOSMesa cannot be unwound,
# so a suppressions file could not name those calls.
set -euo pipefail
cd "$(dirname "$0")/../.."
fuzz_seconds="${1:-60}"
lld=""
if command -v ld.lld >/dev/null; then lld=" -fuse-ld=lld"; fi

# ASan + UBSan, the whole suite. With CLOTHCMP_FUZZ the libraries the fuzz
# targets reach get libFuzzer's coverage, so the targets link from the same objects.
# The numerical kernels (mycloth, bullet_ref, core's metrics) and the test programs' own
# files go without five UBSan checks: each kept their small Eigen and Bullet vector
# functions out of line, and together they made the CS184 reference test 6.5 times slower
# (3.8 s against 25 s). ASan still checks every access there. The code that reads scenes,
# runs, baselines, textures and flags, which the fuzz targets reach, keeps every check.
kernel_checks="-fno-sanitize=alignment,null,object-size,pointer-overflow,vptr"
if [[ ! -f build-asan/build.ninja ]]; then
  CC=clang CXX=clang++ cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_CXX_FLAGS_RELEASE="-O2 -gline-tables-only" \
    -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer" \
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined$lld" \
    -DCLOTHCMP_KERNEL_CXX_FLAGS="$kernel_checks" -DCLOTHCMP_TEST_CXX_FLAGS="$kernel_checks" \
    -DCLOTHCMP_FUZZ=ON -DCLOTHCMP_BUILD_TESTS=ON -DCLOTHCMP_BUILD_BENCH=OFF \
    -DCLOTHCMP_FLOAT_TWIN=OFF >/dev/null
fi
cmake --build build-asan
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# The stability suite's tests start first (their COST, tests/CMakeLists.txt): its two
# six-solver drapes took 170 s (plane) and 93 s (sphere) here in CI, most of it Bullet's
# deformable solver allocating large blocks at every step (docs/hardening.md).
ctest --test-dir build-asan --output-on-failure -j2
echo "ASan+UBSan: every test passed with no sanitizer report"

CLOTHCMP_FUZZ_BUILD=build-asan ./tests/fuzz/run.sh "$fuzz_seconds"
unset ASAN_OPTIONS UBSAN_OPTIONS

# TSan: the tests whose code runs on several threads (runs, frames, cases and sweep points
# over parallel_tasks; frames read by concurrent threads; threads that cannot start), and
# the clothcmp binary the CLI ones start. PROGRAM:GTEST_FILTER.
tsan_tests=(
  "compare_test:Compare.*"
  "core_frame_store_test:*"
  "max_step_test:MaxStepStudy.TablesDoNotDependOnThreads"
  "compare_sweep_test:SmallSweep.ErrorsShrinkWithTheStepAndDoNotDependOnThreads"
  "cli_stability_test:CliStability.TheVerdictsDoNotDependOnTheThreads"
  "cli_hardening_runs_test:ParallelTasks.*:CliHardeningRuns.TwoThousandThreadsRun"
)
if [[ ! -f build-tsan/build.ninja ]]; then
  CC=clang CXX=clang++ cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_CXX_FLAGS_RELEASE="-O1 -gline-tables-only" \
    -DCMAKE_CXX_FLAGS="-fsanitize=thread" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=thread$lld" \
    -DCLOTHCMP_BUILD_TESTS=ON -DCLOTHCMP_BUILD_BENCH=OFF -DCLOTHCMP_FLOAT_TWIN=OFF >/dev/null
fi
cmake --build build-tsan --target clothcmp "${tsan_tests[@]%%:*}"
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1"
for entry in "${tsan_tests[@]}"; do
  (cd build-tsan/tests && "./${entry%%:*}" --gtest_brief=1 --gtest_filter="${entry#*:}")
done
echo "TSan: ${#tsan_tests[@]} test programs passed with no data race reported"
