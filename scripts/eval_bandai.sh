#!/usr/bin/env bash
# The Bandai-Namco evaluation of docs/evaluation.md ("Another studio's rig"): a starter layout
# written by `deepsig layout` (unedited; its `size Head Foot_L` line measures this rig, whose
# rest pose does not stand upright, by a bone chain), retrieval over the contents with at least 5 clips (each
# clip one segment) for a model trained on the Bandai clips and for the CMU positions model read
# through the Bandai layout, and the two cross-rig queries against the CMU corpus; then the same
# with the root's path as a sixth channel (`deepsig layout --path-channel`, and for CMU
# examples/layouts/cmu62_path.layout), also on HDM05 and the CMU exercises, and with channel
# weights learned from the labels (nested leave-one-out, `eval retrieval --learn-weights`);
# last, each model with seeds 1-6 and a few other training and matching choices
# (docs/evaluation.md, "Seeds, what did not close the gap, and cross-rig clip matching").
# The Bandai clips are non-commercial (CC BY-NC 4.0): they are read from $DEEPSIG_DATA, never copied.
# usage: scripts/eval_bandai.sh [OUT_DIR]   (needs DEEPSIG_DATA and a built deepsig)
set -euo pipefail
cd "$(dirname "$0")/.."
: "${DEEPSIG_DATA:?set DEEPSIG_DATA to the shared data folder (it holds bandai/ and cmu/)}"
deepsig=${DEEPSIG:-build/bin/deepsig}
out=${1:-out/bandai}
mkdir -p "$out"
bandai="$DEEPSIG_DATA/bandai"
"$deepsig" layout "$bandai/bvh/dataset-1_bow_active_001.bvh" --name bandai22 -o "$out/bandai.layout"
# labels.tsv without the contents of fewer than 5 clips, file paths made absolute.
awk -F'\t' -v dir="$bandai/" 'NR == 1 { print; next } { n[$2]++; row[NR] = $0; cls[NR] = $2; file[NR] = $1 }
  END { for (i = 2; i <= NR; i++) if (n[cls[i]] >= 5) { sub(/^[^\t]*/, dir file[i], row[i]); print row[i] } }' \
  "$bandai/labels.tsv" > "$out/labels5.tsv"
echo "evaluated: $(( $(wc -l < "$out/labels5.tsv") - 1 )) clips"
# Training windows of 1 s every 0.27 s: 30:8 frames at these clips' 30 fps are the duration of
# the default 120:30 at CMU's 120 fps (the default would be 4 s windows here).
"$deepsig" train "$bandai/bvh" --layout "$out/bandai.layout" --segments windows:30:8 -o "$out/bandai.dsm"
# Status 2 from train and index: some CMU files were skipped (13_29-13_31 have no ASF in the corpus).
skipped_ok() { "$@" || [ $? -eq 2 ]; }
skipped_ok "$deepsig" train "$DEEPSIG_DATA/cmu/amc" -o "$out/cmu_pos.dsm"
# Clip matching (the deep-match row) over 1 s windows every 0.25 s, the duration of the CMU
# model's training windows, instead of the automatic segments (0.2-1.3 s on these clips).
match=(--match-segments windows:1s:0.25s)
# bandai_eval MODEL LAYOUT LABELS [ARGS...]: eval retrieval of MODEL read through LAYOUT over
# $out/LABELS.tsv, as JSON (an ARGS --match-segments overrides $match: the last one counts);
# p_at_7_pair turns that into "deep P@7 deep-match P@7" (and the -learned rows after each, with
# --learn-weights).
bandai_eval() {
  "$deepsig" eval retrieval --model "$1" --layout "$2" --labels "$out/$3.tsv" "${match[@]}" "${@:4}" --json 2>/dev/null
}
p_at_7_pair() {
  grep -o '"name": "deep[a-z-]*", "p_at_1": [0-9.]*, "p_at_7": [0-9.]*' | sed 's/"name": "//; s/", "p_at_1": [0-9.]*, "p_at_7"://' | tr '\n' ' '
}
echo "== protocol 1: trained on the Bandai clips"
"$deepsig" eval retrieval --model "$out/bandai.dsm" --labels "$out/labels5.tsv" "${match[@]}"
echo "== protocol 2: the CMU positions model through the Bandai layout"
"$deepsig" eval retrieval --model "$out/cmu_pos.dsm" --layout "$out/bandai.layout" --labels "$out/labels5.tsv" "${match[@]}"
skipped_ok "$deepsig" index --model "$out/cmu_pos.dsm" "$DEEPSIG_DATA/cmu/amc" -o "$out/cmu_pos.dsdb"
# The contents walk, walk-left and walk-right differ mostly in the direction the actor faces in
# the room, which the features remove (what is left: walk-left travels 4-26 degrees left of its
# facing, walk-right 14-36 right): also with the three merged into one "walk".
awk -F'\t' 'BEGIN { OFS = "\t" } NR > 1 && ($2 == "walk-left" || $2 == "walk-right") { $2 = "walk" } { print }' \
  "$out/labels5.tsv" > "$out/labels5_merged.tsv"
echo "== protocol 1, walk-left and walk-right merged into walk"
"$deepsig" eval retrieval --model "$out/bandai.dsm" --labels "$out/labels5_merged.tsv" "${match[@]}"
echo "== protocol 2, walk-left and walk-right merged into walk"
"$deepsig" eval retrieval --model "$out/cmu_pos.dsm" --layout "$out/bandai.layout" --labels "$out/labels5_merged.tsv" "${match[@]}"
# What each retrieved CMU trial is, from the corpus's trial descriptions: one line per result
# (describe_each), or counted (describe).
describe_each() {
  grep -o '[^/ ]*\.amc' | sed 's/\.amc$//' | while read -r t; do
    grep -m1 -P "^$t\t" "$DEEPSIG_DATA/cmu/cmu-mocap-index-text.txt" | cut -f2
  done
}
describe() { describe_each | sort | uniq -c | sort -rn; }
for q in walk_normal_001 run_normal_001; do
  echo "== cross-rig query: $q against the CMU corpus, automatic segments, top 7 of each"
  "$deepsig" query --db "$out/cmu_pos.dsdb" --model "$out/cmu_pos.dsm" --layout "$out/bandai.layout" \
    "$bandai/bvh/dataset-1_$q.bvh" -k 7 --stick "$out/$q.svg" | tee "$out/$q.txt"
  echo "-- the CMU descriptions of the results:"
  grep '\.amc ' "$out/$q.txt" | describe
done
# Every run and walk clip as ONE query (--segments clip) against the CMU corpus cut into windows
# of 0.8 s every 0.2 s (96:24 frames at 120 fps, about the length of a Bandai run stride pair):
# how many of each clip's top 7 are runs or jogs, and how many walks, by the CMU descriptions.
skipped_ok "$deepsig" index --model "$out/cmu_pos.dsm" "$DEEPSIG_DATA/cmu/amc" --segments windows:96:24 -o "$out/cmu_w96.dsdb"
# cross_rig DB MODEL LAYOUT [COMMAND ARGS...]: each run and walk clip queried (by default
# `query --segments clip`: the clip as one query), top 7, counted by description.
cross_rig() {
  local db=$1 model=$2 layout=$3
  shift 3
  local command=("$@")
  [ ${#command[@]} -gt 0 ] || command=(query --segments clip)
  for content in run walk; do
    runs=0 walks=0 results=0
    for f in "$bandai"/bvh/dataset-1_"$content"_*.bvh; do
      got=$("$deepsig" "${command[@]}" --db "$db" --model "$model" --layout "$layout" "$f" -k 7 | describe_each)
      r=$(grep -ci -E 'run|jog' <<< "$got" || true); w=$(grep -ci walk <<< "$got" || true)
      echo "$(basename "$f" .bvh): $r runs, $w walks of 7"
      runs=$((runs + r)) walks=$((walks + w)) results=$((results + 7))
    done
    echo "-- $content clips: $runs runs and $walks walks of $results results"
  done
}
echo "== cross-rig: every Bandai run and walk clip as one query, top 7 (runs/jogs and walks by CMU description)"
cross_rig "$out/cmu_w96.dsdb" "$out/cmu_pos.dsm" "$out/bandai.layout"
# The picture of docs/evaluation.md: run_angry_001, whose 2 runs of 7 are the median of the 7 run clips.
"$deepsig" query --db "$out/cmu_w96.dsdb" --model "$out/cmu_pos.dsm" --layout "$out/bandai.layout" \
  "$bandai/bvh/dataset-1_run_angry_001.bvh" -k 7 --segments clip --stick "$out/run_angry_001.svg"

# ---- The root's path as a sixth channel (docs/evaluation.md, "The root's path as a channel") ----
"$deepsig" layout "$bandai/bvh/dataset-1_bow_active_001.bvh" --name bandai22_path --path-channel -o "$out/bandai_path.layout"
"$deepsig" train "$bandai/bvh" --layout "$out/bandai_path.layout" --segments windows:30:8 -o "$out/bandai_path.dsm"
skipped_ok "$deepsig" train "$DEEPSIG_DATA/cmu/amc" --layout examples/layouts/cmu62_path.layout -o "$out/cmu_path.dsm"
for labels in labels5 labels5_merged; do
  echo "== path channel, protocol 1 ($labels)"
  "$deepsig" eval retrieval --model "$out/bandai_path.dsm" --labels "$out/$labels.tsv" "${match[@]}" --per-label
  echo "== path channel, protocol 2 ($labels)"
  "$deepsig" eval retrieval --model "$out/cmu_path.dsm" --layout "$out/bandai_path.layout" --labels "$out/$labels.tsv" \
    "${match[@]}" --per-label
done
# The path channel weighted up (eq. 5 weights 1 for the five body channels, W for the path).
# These weights were chosen by looking at these labels: an upper bound, not a held-out score.
for w in 2 3 5 8; do
  for labels in labels5 labels5_merged; do
    for model in bandai_path cmu_path; do
      echo "== path weight $w, $model, $labels: $(bandai_eval "$out/$model.dsm" "$out/bandai_path.layout" "$labels" \
        --weights "1,1,1,1,1,$w" | p_at_7_pair)"
    done
  done
done
# The same six-channel CMU model on the other labelled sets, against the five-channel one.
# hdm05 / exercises MODEL [ARGS...]: eval retrieval of MODEL on HDM05 / the CMU exercises.
hdm05() {
  "$deepsig" eval retrieval --model "$1" --labels "$DEEPSIG_DATA/hdm05/labels.tsv" --fit "$DEEPSIG_DATA/cmu/amc" \
    --segments windows:120:30 "${@:2}"
}
exercises() {
  "$deepsig" eval retrieval --model "$1" --labels "$DEEPSIG_DATA/cmu/labels/mocap6/segments.tsv" \
    --asf "$DEEPSIG_DATA/cmu/asf/14.asf" --fit "$DEEPSIG_DATA/cmu/amc" --segments windows:120:30 "${@:2}"
}
deep_p_at_7() { grep -o '"name": "deep", "p_at_1": [0-9.]*, "p_at_7": [0-9.]*' | sed 's/.*"p_at_7": //'; }
echo "== HDM05 (protocol 1): five channels, then the path channel"
for model in cmu_pos cmu_path; do hdm05 "$out/$model.dsm" --per-label; done
# Clip matching on HDM05 over 1 s windows instead of the automatic segments (docs/evaluation.md,
# "The codes or the alignment"; deep-match against its baseline euclidean-match).
echo "== HDM05 (protocol 1), clip matching over 1 s windows: five channels, then the path channel"
for model in cmu_pos cmu_path; do hdm05 "$out/$model.dsm" --match-segments windows:1s:0.25s; done
echo "== CMU exercises (protocol 1): five channels, then the path channel"
for model in cmu_pos cmu_path; do exercises "$out/$model.dsm"; done
# The path weight chosen without the Bandai labels: the six-channel CMU model's deep P@7 on
# HDM05 and the CMU exercises for each weight (docs/evaluation.md: both pick 1, or near it).
for w in 0.5 1 2 3 5 8; do
  echo "== held-out path weight $w: HDM05 $(hdm05 "$out/cmu_path.dsm" --weights "1,1,1,1,1,$w" --json 2>/dev/null | deep_p_at_7)" \
    "CMU exercises $(exercises "$out/cmu_path.dsm" --weights "1,1,1,1,1,$w" --json 2>/dev/null | deep_p_at_7)"
done
# ---- Channel weights learned from the labels (docs/evaluation.md, "Channel weights learned from
# the labels") ----
# --learn-weights adds the *-learned rows: each clip ranked with eq. 5 weights that a coordinate
# search chose on the OTHER clips' labels (nested leave-one-out), so unlike the path weights
# above they are held-out scores; the weights chosen on all clips are printed under the table.
echo "== learned weights, protocol 1 (labels5): five channels, then the path channel"
for model in bandai bandai_path; do
  "$deepsig" eval retrieval --model "$out/$model.dsm" --labels "$out/labels5.tsv" "${match[@]}" --learn-weights
done
echo "== learned weights, protocol 2 (labels5): five channels, then the path channel"
"$deepsig" eval retrieval --model "$out/cmu_pos.dsm" --layout "$out/bandai.layout" --labels "$out/labels5.tsv" \
  "${match[@]}" --learn-weights
"$deepsig" eval retrieval --model "$out/cmu_path.dsm" --layout "$out/bandai_path.layout" --labels "$out/labels5.tsv" \
  "${match[@]}" --learn-weights
echo "== learned weights, HDM05 (protocol 1), clip matching over 1 s windows: five channels, then the path channel"
for model in cmu_pos cmu_path; do hdm05 "$out/$model.dsm" --match-segments windows:1s:0.25s --learn-weights; done
# Cross-rig with the path channel: every Bandai run and walk clip against CMU windows of 0.8 s.
skipped_ok "$deepsig" index --model "$out/cmu_path.dsm" "$DEEPSIG_DATA/cmu/amc" --segments windows:96:24 -o "$out/cmu_path_w96.dsdb"
echo "== cross-rig with the path channel: every Bandai run and walk clip as one query, top 7"
cross_rig "$out/cmu_path_w96.dsdb" "$out/cmu_path.dsm" "$out/bandai_path.layout"
# The same clips cut into windows of 0.8 s every 0.2 s (24:6 frames at 30 fps, the duration of
# the database's windows), each clip's window sequence matched against every CMU clip
# (`deepsig match`: subsequence DTW over the window signatures), the 7 best CMU clips counted.
for layout in bandai bandai_path; do
  model=cmu_pos db=cmu_w96
  [ "$layout" = bandai ] || model=cmu_path db=cmu_path_w96
  echo "== cross-rig by clip matching ($layout layout): every Bandai run and walk clip in 0.8 s windows, top 7 CMU clips"
  cross_rig "$out/$db.dsdb" "$out/$model.dsm" "$out/$layout.layout" match --segments windows:24:6
done
# The page of docs/images/bandai_run_match_path.png (a headless Chromium screenshot of it).
"$deepsig" match --db "$out/cmu_path_w96.dsdb" --model "$out/cmu_path.dsm" --layout "$out/bandai_path.layout" \
  "$bandai/bvh/dataset-1_run_angry_001.bvh" --segments windows:24:6 -k 7 --html "$out/run_angry_001_match.html"

# ---- How far the numbers move with the seed, and what did not close the gap (session 12) ----
# seeds NAME LAYOUT TRAIN_ARGS...: the model trained with seeds 1-6, each evaluated as above
# (with the arguments in $seed_eval, if any).
seed_eval=()
seeds() {
  local name=$1 layout=$2
  shift 2
  for s in 1 2 3 4 5 6; do
    skipped_ok "$deepsig" train "$@" --seed "$s" -o "$out/seed_$name.dsm" > /dev/null 2>&1
    echo "== seed $s, $name: $(bandai_eval "$out/seed_$name.dsm" "$layout" labels5 "${seed_eval[@]}" | p_at_7_pair)"
  done
}
seeds bandai "$out/bandai.layout" "$bandai/bvh" --layout "$out/bandai.layout" --segments windows:30:8
seeds cmu_pos "$out/bandai.layout" "$DEEPSIG_DATA/cmu/amc"
seeds bandai_path "$out/bandai_path.layout" "$bandai/bvh" --layout "$out/bandai_path.layout" --segments windows:30:8
# The six-channel CMU model's seeds also with learned weights (deep, deep-learned, deep-match,
# deep-match-learned).
seed_eval=(--learn-weights)
seeds cmu_path "$out/bandai_path.layout" "$DEEPSIG_DATA/cmu/amc" --layout examples/layouts/cmu62_path.layout
seed_eval=()
# Other choices for the six-channel CMU model (seed 1): more training windows (a hop of 10
# frames instead of 30), HDM05's clips added to the training set, other clip-matching windows.
skipped_ok "$deepsig" train "$DEEPSIG_DATA/cmu/amc" --layout examples/layouts/cmu62_path.layout --segments windows:120:10 \
  -o "$out/cmu_path_hop10.dsm" > /dev/null 2>&1
echo "== cmu_path, training windows every 10 frames: $(bandai_eval "$out/cmu_path_hop10.dsm" "$out/bandai_path.layout" labels5 | p_at_7_pair)"
skipped_ok "$deepsig" train "$DEEPSIG_DATA/cmu/amc" "$DEEPSIG_DATA/hdm05/amc" --layout examples/layouts/cmu62_path.layout \
  -o "$out/cmu_hdm05_path.dsm" > /dev/null 2>&1
echo "== cmu_path, trained on CMU and HDM05: $(bandai_eval "$out/cmu_hdm05_path.dsm" "$out/bandai_path.layout" labels5 | p_at_7_pair)"
for w in 0.5s:0.125s 1s:0.125s 1.5s:0.25s 2s:0.25s; do
  echo "== cmu_path, match windows $w: $(bandai_eval "$out/cmu_path.dsm" "$out/bandai_path.layout" labels5 --match-segments "windows:$w" | p_at_7_pair)"
done
for cost in subsequence mean-min; do
  echo "== cmu_path, match cost $cost: $(bandai_eval "$out/cmu_path.dsm" "$out/bandai_path.layout" labels5 --match-cost "$cost" | p_at_7_pair)"
done
