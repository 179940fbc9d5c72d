#!/usr/bin/env bash
# Builds everything (library checks, tests, benchmarks, examples) with warnings as errors and
# runs the whole test suite. Set DEEPSIG_DATA to the corpus folder to also run the corpus tests.
# Extra arguments go to the CMake configure step (e.g. -DDEEPSIG_SANITIZE=address,undefined).
# Its build folder (build/) is its own: scripts/demo.sh builds in build-demo/, so running the
# two in either order always builds and runs the tests here.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/deps.sh
build=${DEEPSIG_BUILD_DIR:-build}
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=${DEEPSIG_BUILD_TYPE:-Release} -DDEEPSIG_WERROR=ON \
  -DDEEPSIG_BUILD_TESTS=ON "$@"
cmake --build "$build" -j2
# --no-tests=error: a build that found no tests fails instead of passing silently.
ctest --test-dir "$build" --output-on-failure -j2 --timeout 900 --no-tests=error
