#!/usr/bin/env bash
# Merge the shards of a syncsweep run and print its summary.
#
#   sbatch --dependency=afterok:$ARRAY_JOB_ID deploy/slurm/merge.sbatch RUN_DIR NSHARDS
#
# Expects RUN_DIR/shard-0.csv .. shard-(NSHARDS-1).csv (written by sweep.sbatch),
# writes RUN_DIR/all.csv with `syncsweep merge` (which refuses overlaps, gaps and
# shards of different sweeps) and prints `syncsweep summary RUN_DIR/all.csv`.
# For a grid of searches, the shards are evaluations files, and their fronts
# (front-K.csv) and validation files (shard-K.validate.csv), where written, merge
# into RUN_DIR/front.csv and RUN_DIR/all.validate.csv.
# It can also be run directly, without Slurm: bash merge.sbatch RUN_DIR NSHARDS.
# The binary is $SYNCSWEEP (default: `syncsweep` on PATH).
#SBATCH --job-name=syncsweep-merge
#SBATCH --output=slurm-%j.out
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
set -euo pipefail

[ $# -eq 2 ] || { echo "usage: sbatch [--dependency=afterok:JOBID] merge.sbatch RUN_DIR NSHARDS" >&2; exit 2; }
run_dir=$1
nshards=$2
bin=${SYNCSWEEP:-syncsweep}
case "$nshards" in ''|*[!0-9]*|0) echo "merge.sbatch: NSHARDS must be a positive number, got '$nshards'" >&2; exit 2;; esac

shards=()
missing=()
for ((k = 0; k < nshards; k++)); do
  f="$run_dir/shard-$k.csv"
  st="$run_dir/logs/shard-$k.exit"
  if [ ! -f "$f" ] || { [ -f "$st" ] && [ "$(cat "$st")" != 0 ]; }; then
    missing+=("$k")
  fi
  shards+=("$f")
done
if [ ${#missing[@]} -gt 0 ]; then
  list=$(IFS=,; echo "${missing[*]}")
  echo "merge.sbatch: shard(s) $list of $nshards missing, unfinished or failed in $run_dir;" \
       "re-submit them with: sbatch --array=$list ... (deploy/slurm/submit.sh SWEEP $nshards NAME -- --array=$list)" >&2
  exit 3
fi

out="$run_dir/all.csv"
# --force: all.csv is derived from the shards alone; a re-run after repairing a shard
# rebuilds it (the shards themselves are never overwritten).
"$bin" merge "${shards[@]}" -o "$out" --force
# A grid of searches: its shards' fronts and validation files too, where they wrote them.
for kind in front validate; do
  files=()
  for ((k = 0; k < nshards; k++)); do
    if [ $kind = front ]; then f="$run_dir/front-$k.csv"; else f="$run_dir/shard-$k.validate.csv"; fi
    [ -f "$f" ] && files+=("$f")
  done
  [ ${#files[@]} -eq 0 ] && continue
  if [ ${#files[@]} -ne "$nshards" ]; then
    echo "merge.sbatch: only ${#files[@]} of $nshards shards wrote a $kind file; not merged" >&2
    exit 3
  fi
  if [ $kind = front ]; then to="$run_dir/front.csv"; else to="$run_dir/all.validate.csv"; fi
  "$bin" merge "${files[@]}" -o "$to" --force
done
"$bin" summary "$out"
