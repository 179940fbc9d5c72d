#!/usr/bin/env bash
# The channel-reconstruction evaluation of docs/reconstruction.md on the shared CMU corpus:
# every 5th AMC file with an ASF (sorted by name) is held out; a model (encoder and top RBM) is trained on,
# and a database indexed from, the other files; then every channel of every held-out clip is
# removed in turn and repaired, against the baselines, with 3 donors and with 1.
# usage: scripts/eval_reconstruction.sh [OUT_DIR]   (needs DEEPSIG_DATA and a built deepsig)
set -euo pipefail
cd "$(dirname "$0")/.."
: "${DEEPSIG_DATA:?set DEEPSIG_DATA to the shared data folder (it holds cmu/amc and cmu/asf)}"
deepsig=${DEEPSIG:-build/bin/deepsig}
out=${1:-out/reconstruction}
mkdir -p "$out"
# The clips whose subject's ASF is there (13_29, 13_30 and 13_31 have none in the corpus).
for f in $(ls "$DEEPSIG_DATA"/cmu/amc/*.amc | sort); do
  subject=$(basename "$f" | cut -d_ -f1)
  if [ -f "$DEEPSIG_DATA/cmu/asf/$subject.asf" ]; then echo "$f"; fi
done > "$out/clips.txt"
awk 'NR % 5 == 0' "$out/clips.txt" > "$out/held_out.txt"
awk 'NR % 5 != 0' "$out/clips.txt" > "$out/train.txt"
echo "held out: $(wc -l < "$out/held_out.txt") clips, training and database: $(wc -l < "$out/train.txt")"
set -x
"$deepsig" train $(cat "$out/train.txt") --seed 1 -o "$out/model.dsm"
"$deepsig" index --model "$out/model.dsm" $(cat "$out/train.txt") -o "$out/db.dsdb"
"$deepsig" eval reconstruction --model "$out/model.dsm" --db "$out/db.dsdb" --channel all $(cat "$out/held_out.txt")
"$deepsig" eval reconstruction --model "$out/model.dsm" --db "$out/db.dsdb" --channel all --donors 1 $(cat "$out/held_out.txt")
# The signatures' shortlist as long as the database: every segment reranked by DTW on the
# healthy channels (the exhaustive DTW baseline of docs/reconstruction.md; slow).
"$deepsig" eval reconstruction --model "$out/model.dsm" --db "$out/db.dsdb" --channel all --shortlist 100000 $(cat "$out/held_out.txt")
