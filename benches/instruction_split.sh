#!/usr/bin/env bash
# Where a plan's instructions go, per simulated step, counted by valgrind's callgrind (figures a
# busy machine does not move): each task is planned on seed 1 (10 s of motion; luxo tasks until
# their course ends, the gymnast's back tuck with its own budget cut to 200,000 trials), and the
# plan's stages are then stepped 10 times by the simulator alone (`tumble_core::task::
# bare_rollout`: no observation, clause, score or tree). Each function's own instructions are
# put in one of these groups:
#   physics      the step: dynamics, servos, contacts, terrain
#   evaluation   the prune clauses, score, goal and bound, and the variables they read
#   stage runner the stage loop and the native engine's glue (engine/, the task's problem)
#   sampling     the samplers and their random streams
#   tree, heap   the rest of search/: Figure 5's loop, the tree, the frontier
#   memory       allocation, copies and clones
#   other        anything else
# Our own code counts by the file it comes from, inlined or not; the standard library's and
# other crates' code by the function of ours it was inlined into.
#
#   benches/instruction_split.sh [TASK ...]      (default: flip luxo-gaps hop)
#
# Needs valgrind (Debian: apt-get install valgrind) and a Rust toolchain.
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { echo "benches/instruction_split.sh needs valgrind (apt-get install valgrind)" >&2; exit 2; }
tasks=("$@")
[ ${#tasks[@]} -gt 0 ] || tasks=(flip luxo-gaps hop)
out=target/callgrind
CARGO_PROFILE_RELEASE_DEBUG=true cargo build --quiet --release --example instruction_split --target-dir "$out"
bin="$out/release/examples/instruction_split"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for task in "${tasks[@]}"; do
  for part in planning rollout; do
    valgrind --tool=callgrind --collect-atstart=no --toggle-collect="*instruction_split::${part}*" \
      --callgrind-out-file="$tmp/$part" "$bin" "$task" 10 1 >"$tmp/$part.log" 2>&1
  done
  plan_steps=$(sed -n 's/.*trials, \([0-9]*\) simulated steps.*/\1/p' "$tmp/planning.log" | tail -1)
  roll_steps=$(sed -n 's/.*rollout \([0-9]*\) steps.*/\1/p' "$tmp/planning.log" | tail -1)
  for part in planning rollout; do
    callgrind_annotate --inclusive=no --auto=no --show-percs=no --threshold=100 "$tmp/$part" 2>/dev/null >"$tmp/$part.txt"
  done
  python3 - "$task" "$plan_steps" "$roll_steps" "$tmp/planning.txt" "$tmp/rollout.txt" <<'PY'
import re, sys
task, plan_steps, roll_steps, plan_file, roll_file = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4], sys.argv[5]
ORDER = ["physics", "evaluation", "stage runner", "sampling", "tree, heap", "memory", "other"]
# our own code by the file it comes from (inlined code keeps its file); the rest (the standard
# library, rand, libc) by the function it was inlined into
FILES = [
    ("physics", ("dynamics/", "contact/")),
    ("evaluation", ("task/expr/", "task/vars.rs")),
    ("stage runner", ("engine/",)),
    ("sampling", ("search/sampler", "search/uniform_box", "search/poses", "search/local", "search/adaptive", "search/primitives")),
    ("tree, heap", ("search/",)),
]
FUNCTIONS = [
    ("memory", r"malloc|free|realloc|_int_|__rust_(alloc|dealloc|realloc)|raw_vec|memcpy|memmove|memset|[Cc]lone"),
    ("evaluation", r"task::vars|task::expr|Evaluator|observe|fill_measured|Vars::|Needs::"),
    ("physics", r"dynamics::|contact::"),
    ("sampling", r"search::(sampler|uniform_box|poses|local|adaptive|primitives)|Sampler"),
    ("stage runner", r"engine::|TaskProblem|run_stage"),
    ("tree, heap", r"search::|BinaryHeap"),
]
def group(file, fn):
    if "tumble-core/src/" in file:
        rel = file.split("tumble-core/src/", 1)[1]
        for g, prefixes in FILES:
            if rel.startswith(prefixes):
                return g
    return next((g for g, pat in FUNCTIONS if re.search(pat, fn)), "other")
def split(path):
    total, by = 0, {}
    for line in open(path):
        m = re.match(r"\s*([\d,]+)\s+(\S.*)$", line)
        if not m or "PROGRAM TOTALS" in line or ":" not in m.group(2):
            continue
        ir = int(m.group(1).replace(",", ""))
        file, fn = m.group(2).split(":", 1)
        fn = re.sub(r"\s*\[[^\]]*\]$", "", fn)
        g = group(file, fn)
        by[g] = by.get(g, 0) + ir
        total += ir
    return total, by
pt, pb = split(plan_file)
rt, rb = split(roll_file)
print(f"{task}: planning {pt / plan_steps:,.0f} instructions per simulated step ({plan_steps:,} steps); "
      f"the same stages by the simulator alone {rt / roll_steps:,.0f} ({roll_steps:,} steps): "
      f"planning keeps {100 * (rt / roll_steps) / (pt / plan_steps):.0f}% of the rollout's rate")
for g in ORDER:
    if pb.get(g, 0) or rb.get(g, 0):
        print(f"  {g:<13} planning {pb.get(g, 0) / plan_steps:7,.0f} ({100 * pb.get(g, 0) / pt:4.1f}%)   rollout {rb.get(g, 0) / roll_steps:7,.0f}")
PY
done
