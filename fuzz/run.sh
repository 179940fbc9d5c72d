#!/usr/bin/env bash
# Runs every fuzz target for SECONDS each. Usage: fuzz/run.sh BUILD_DIR [SECONDS]
# Seeds: the kept corpus fuzz/corpus/<target>/ plus the first 16 KiB of each sample file of
# the target's format. A crash, leak, timeout or out-of-memory fails the run; the reproducer is
# left in BUILD_DIR/fuzz-artifacts/ (minimize it and add it to fuzz/corpus/<target>/).
set -euo pipefail
cd "$(dirname "$0")/.."
build=$1
secs=${2:-60}
art="$build/fuzz-artifacts"
mkdir -p "$art"
status=0
for exe in "$build"/fuzz/fuzz_*; do
  [ -x "$exe" ] || continue
  name=$(basename "$exe")
  fmt=${name#fuzz_}
  work="$build/fuzz-corpus/$name"
  rm -rf "$work"; mkdir -p "$work"
  if [ -d "fuzz/corpus/$name" ]; then cp fuzz/corpus/"$name"/* "$work"/ 2>/dev/null || true; fi
  for f in $(find data -name "*.$fmt" 2>/dev/null | sort); do
    head -c 16384 "$f" > "$work/seed-$(basename "$f")"
  done
  echo "fuzz: $name for ${secs}s ($(ls "$work" | wc -l) seeds)"
  if ! "$exe" "$work" -max_total_time="$secs" -max_len=20000 -timeout=10 -rss_limit_mb=2048 \
       -print_final_stats=1 -artifact_prefix="$art/$name-" > "$build/$name.log" 2>&1; then
    echo "fuzz: $name FAILED; last lines of $build/$name.log:"
    tail -40 "$build/$name.log"
    status=1
  else
    grep -E 'stat::number_of_executed_units|Done' "$build/$name.log" | tail -2 || true
  fi
done
exit $status
