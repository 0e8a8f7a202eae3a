#!/usr/bin/env bash
# A sensitivity analysis's rows/s against a run of the same number of like rows, alternated in
# one session (BENCHMARKS.md, "Sensitivity"). Usage:
#   benches/sensitivity_vs_run.sh [pairs] [path/to/syncsweep]   (default 3, target/release/syncsweep)
set -euo pipefail
cd "$(dirname "$0")/.."
pairs="${1:-3}"
bin="${2:-target/release/syncsweep}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
field() { sed -n "s/.* $1=\([^ ]*\).*/\1/p"; }
now() { date +%s.%N; }
for k in $(seq 1 "$pairs"); do
  t0=$(now)
  s=$("$bin" sensitivity sweeps/sensitivity.toml --engine cpu -q -o "$work/s$k.csv" \
    --indices "$work/i$k.csv" 2>&1 | grep '^summary:')
  t1=$(now)
  r=$("$bin" run benches/sweeps/sensitivity_as_run.toml --engine cpu -q -o "$work/r$k.csv" 2>&1 |
    grep '^summary:')
  t2=$(now)
  echo "pair $k: sensitivity rows=$(echo "$s" | field rows) wall_s=$(echo "$s" | field wall_s)" \
    "robot_steps_per_s=$(echo "$s" | field robot_steps_per_s)" \
    "process_s=$(echo "$t1 - $t0" | bc);" \
    "run rows=$(echo "$r" | field rows) wall_s=$(echo "$r" | field wall_s)" \
    "robot_steps_per_s=$(echo "$r" | field robot_steps_per_s)" \
    "process_s=$(echo "$t2 - $t1" | bc)"
done
