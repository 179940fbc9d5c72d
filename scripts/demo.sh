#!/usr/bin/env bash
# The main job on the sample data shipped in data/: builds the `deepsig` command and runs it.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DDEEPSIG_BUILD_TESTS=OFF -DDEEPSIG_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build build --target example_deepsig -j2
mkdir -p out
set -x
build/bin/deepsig info data/cmu/amc/*.amc data/cmu/bvh/*.bvh data/hdm05/amc/*.amc
build/bin/deepsig info --json data/cmu/amc/02_01.amc data/cmu/bvh/131_01.bvh
build/bin/deepsig convert data/cmu/amc/02_01.amc out/02_01.bvh
build/bin/deepsig convert out/02_01.bvh out/02_01_back.amc
build/bin/deepsig convert data/cmu/bvh/131_01.bvh out/131_01.amc
build/bin/deepsig info out/02_01.bvh out/02_01_back.amc out/131_01.amc
