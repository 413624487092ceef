cmake_minimum_required(VERSION 3.25)
project(clothcmp LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CLOTHCMP_WERROR "Treat warnings as errors (CI turns this on)" OFF)
option(CLOTHCMP_BULLET_DOUBLE "Use Debian's double-precision Bullet build (bullet-float64)" ON)
option(CLOTHCMP_NATIVE "Compile mycloth's kernels for this machine's CPU (-march=native)" ON)
option(CLOTHCMP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CLOTHCMP_BUILD_BENCH "Build the Google Benchmark programs" ON)
# build/clothcmp-float: the same tool against Debian's single-precision Bullet, so that a
# regression baseline's "measured" bands can be measured across builds (docs/regress.md).
option(CLOTHCMP_FUZZ "Build the libFuzzer targets of tests/fuzz (needs Clang)" OFF)
option(CLOTHCMP_FLOAT_TWIN "Also build clothcmp-float, against single-precision Bullet" ON)
# Extra flags for the numerical kernels alone: mycloth, bullet_ref and core's metrics, the
# code whose small Eigen and Bullet vector functions run millions of times per test. The
# sanitizer build (tests/sanitizers/run.sh) turns off there the five UBSan checks that keep
# those functions from being inlined; everything that reads input keeps them all.
set(CLOTHCMP_KERNEL_CXX_FLAGS "" CACHE STRING "Extra compile flags for the numerical kernels")
separate_arguments(kernel_cxx_flags UNIX_COMMAND "${CLOTHCMP_KERNEL_CXX_FLAGS}")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Determinism: no fused multiply-add contraction, so the same source gives the same
# rounding whatever the optimiser decides; no -ffast-math anywhere.
add_compile_options(-Wall -Wextra -ffp-contract=off)
# One Eigen heap alignment in every file: mycloth is built for this CPU (AVX-512: Eigen
# aligns to 64 bytes with its own malloc wrapper) and the rest is not (16 bytes, plain
# malloc), and Eigen's out-of-line aligned_malloc and aligned_free are one symbol each in
# the program, so memory one allocated could be freed by the other's rule
# (AddressSanitizer caught it). Eigen's documented remedy: the same bound everywhere.
add_compile_definitions(EIGEN_MAX_ALIGN_BYTES=64)
# GCC 12 reports false -Wrestrict positives inside std::string at -O3 (GCC bug 105329).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict)
endif()
if(CLOTHCMP_WERROR)
  add_compile_options(-Werror)
endif()

# Precompiled third-party and standard headers for the targets with the most files. With
# Clang (the sanitizer builds) the four files measured compiled 6 to 28 % faster; with
# GCC 12 not faster (docs/hardening.md), so it is off there.
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  set(pch_default ON)
else()
  set(pch_default OFF)
endif()
option(CLOTHCMP_PCH "Precompile the third-party headers (compile time only)" ${pch_default})
set(clothcmp_pch_headers <nlohmann/json.hpp> <Eigen/Core> <algorithm> <cmath> <filesystem>
  <functional> <map> <memory> <string> <vector>)
# clothcmp_precompile(TARGET [HEADER...]): TARGET's files start from those headers and
# the common ones.
function(clothcmp_precompile target)
  if(CLOTHCMP_PCH)
    target_precompile_headers(${target} PRIVATE ${clothcmp_pch_headers} ${ARGN})
  endif()
endfunction()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
if(CLOTHCMP_BULLET_DOUBLE)
  pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)
  if(CLOTHCMP_FLOAT_TWIN)
    pkg_check_modules(BULLET_FLOAT REQUIRED IMPORTED_TARGET bullet)
  endif()
else()
  pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet)
endif()

add_subdirectory(core)
add_subdirectory(mycloth)
add_subdirectory(bullet_ref)
add_subdirectory(compare)

if(CLOTHCMP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CLOTHCMP_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(CLOTHCMP_FUZZ)
  # libFuzzer's coverage on the code the targets reach (scene loading, run files, the
  # run-directory loader), not on the solvers, whose tests it would only slow down.
  target_compile_options(clothcmp_core PRIVATE -fsanitize=fuzzer-no-link)
  foreach(folder ${CLOTHCMP_COMPARE_FOLDERS})
    target_compile_options(clothcmp_${folder} PRIVATE -fsanitize=fuzzer-no-link)
  endforeach()
  add_subdirectory(tests/fuzz)
endif()
