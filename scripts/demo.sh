#!/usr/bin/env bash
# The main job on the sample data shipped in data/: builds the `deepsig` command, trains a
# deep-signature model on the sample clips (windows of 120 frames every 10, as the 19 sample
# clips cut into only about 80 automatic segments; 30 epochs instead of the paper's 50, so it
# takes well under a minute on two cores), indexes their automatic segments, and asks the
# question deepsig exists for: which segments are most like this one?
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/deps.sh
build=${DEEPSIG_DEMO_BUILD_DIR:-build-demo}
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DDEEPSIG_BUILD_TESTS=OFF -DDEEPSIG_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build" --target example_deepsig -j2
deepsig="$build/bin/deepsig"
mkdir -p out
set -x
"$deepsig" info data/cmu/amc/02_01.amc data/cmu/bvh/131_01.bvh
"$deepsig" train data/cmu/amc data/hdm05/amc --segments windows:120:10 --epochs 30 --seed 1 -o out/sample.dsm
"$deepsig" index --model out/sample.dsm data/cmu/amc data/hdm05/amc -o out/sample.dsdb
"$deepsig" info out/sample.dsm out/sample.dsdb
# A walk of subject 16: which segments of the database move like its segment at frames 121-240?
"$deepsig" query --db out/sample.dsdb --model out/sample.dsm data/cmu/amc/16_15.amc --frames 121:240 -k 7 \
  --svg out/query.svg --stick out/query_stick.svg --html out/query.html
# The whole walk as a sequence of segments: which other clips contain the best-matching run?
"$deepsig" match --db out/sample.dsdb --model out/sample.dsm data/cmu/amc/16_15.amc -k 3 --exclude-self
# Do Hamming distances of signatures follow the DTW distances of the motions? (and pictures)
"$deepsig" eval correlation --model out/sample.dsm data/cmu/amc --svg out/correlation.svg
# Repair a channel: the left arm of 16_05 rebuilt from the other clips' motion (the clip itself
# is passed over), drawn over the original.
"$deepsig" reconstruct --db out/sample.dsdb --model out/sample.dsm data/cmu/amc/16_05.amc --channel left_arm \
  -o out/16_05_left_arm.amc --stick out/reconstruct.svg
"$deepsig" convert data/cmu/amc/02_01.amc out/02_01.bvh
