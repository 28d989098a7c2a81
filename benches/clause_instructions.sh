#!/usr/bin/env bash
# Instructions per simulated step with and without a task's prune clauses, counted by valgrind's
# callgrind: figures that a busy machine does not move (the timed `tumble bench --only clauses`
# is the same measurement in seconds). Each task is planned on seed 1 (10 s of motion; luxo
# tasks until their course ends), then its plan's stages run 3 times with the clauses and 3
# times without, through the search's own stage runner (`tumble_core::task::clause_cost`);
# only those passes are counted.
#
#   benches/clause_instructions.sh [TASK ...]      (default: flip luxo-gaps hop)
#
# Needs valgrind (Debian: apt-get install valgrind) and a Rust toolchain.
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { echo "benches/clause_instructions.sh needs valgrind (apt-get install valgrind)" >&2; exit 2; }
tasks=("$@")
[ ${#tasks[@]} -gt 0 ] || tasks=(flip luxo-gaps hop)
repeat=3
out=target/callgrind
CARGO_PROFILE_RELEASE_DEBUG=true cargo build --quiet --release --example clause_cost --target-dir "$out"
bin="$out/release/examples/clause_cost"
printf '%-12s %8s %14s %14s %8s\n' task steps "with, Ir/step" "without" share
for task in "${tasks[@]}"; do
  declare -A ir=()
  steps=0
  for side in with without; do
    log=$(valgrind --tool=callgrind --collect-atstart=no --toggle-collect="*clause_cost::pass_${side}_clauses*" \
      --callgrind-out-file=/dev/null "$bin" "$task" 10 1 "$repeat" 2>&1)
    ir[$side]=$(sed -n 's/.*Collected : \([0-9]*\).*/\1/p' <<<"$log" | tail -1)
    steps=$(sed -n 's/.*stages, \([0-9]*\) steps:.*/\1/p' <<<"$log" | tail -1)
  done
  awk -v t="$task" -v n="$steps" -v r="$repeat" -v w="${ir[with]}" -v o="${ir[without]}" \
    'BEGIN { printf "%-12s %8d %14.0f %14.0f %7.0f%%\n", t, n, w / (n * r), o / (n * r), 100 * o / w }'
done
