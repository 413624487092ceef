#!/usr/bin/env bash
# Rewrites tests/baselines (docs/regress.md): every canonical scene and its reduced form,
# from build/clothcmp, with the measured bands set by the spread against the
# single-precision Bullet build (build/clothcmp-float) and a Clang -O2 build (build-clang/,
# configured here when missing; CLANG=0 skips it). Commit your change first: a baseline
# records the commit that made it, and `regress --update` refuses without one.
set -euo pipefail
cd "$(dirname "$0")/.."
scenes=(scenes/drape_sphere.json scenes/drape_plane.json
        tests/regression/drape_sphere_small.json tests/regression/drape_plane_small.json
        tests/regression/fold_plane_small.json tests/regression/pinned_plane_small.json)

cmake --build build --target clothcmp clothcmp-float
rm -rf out/baselines-float
./build/clothcmp-float regress "${scenes[@]}" --baselines out/baselines-float --update -q
spread=(--spread-from out/baselines-float)

if [[ "${CLANG:-1}" == 1 ]]; then
  if [[ ! -f build-clang/build.ninja ]]; then
    CC=clang CXX=clang++ cmake -S . -B build-clang -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_CXX_FLAGS_RELEASE="-O2 -DNDEBUG" -DCLOTHCMP_BUILD_TESTS=OFF \
      -DCLOTHCMP_BUILD_BENCH=OFF -DCLOTHCMP_FLOAT_TWIN=OFF
  fi
  cmake --build build-clang --target clothcmp
  rm -rf out/baselines-clang
  ./build-clang/clothcmp regress "${scenes[@]}" --baselines out/baselines-clang --update -q
  spread+=(--spread-from out/baselines-clang)
fi

# --remeasure: the bands are what these builds measure now, not the wider of now and before.
./build/clothcmp regress "${scenes[@]}" --baselines tests/baselines --update --remeasure "${spread[@]}"
