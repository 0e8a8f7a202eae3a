#!/usr/bin/env bash
# One shard of a syncsweep parameter sweep per Slurm array task.
#
#   sbatch --array=0-7 deploy/slurm/sweep.sbatch SWEEP.toml RUN_DIR [NSHARDS]
#
# Task K of the array runs `syncsweep run SWEEP.toml --shard K/NSHARDS --resume`
# into RUN_DIR/shard-K.csv. A search file (one with an [optimize] table) runs
# `syncsweep optimize ... --shard K/NSHARDS --resume` instead, a block of its grid of
# searches per task: its evaluations into RUN_DIR/shard-K.csv and, where it has
# several objectives (`optimize --dry-run` says), its front into RUN_DIR/front-K.csv.
# $SYNCSWEEP_ARGS (split on whitespace) is added to the command, e.g.
# SYNCSWEEP_ARGS="--validate 64" (a search's held-out rows then go to
# RUN_DIR/shard-K.validate.csv). NSHARDS defaults to $SYNCSWEEP_SHARDS, else to the
# array size -- but only when the array is exactly 0..N-1, because re-submitting
# some indices (`--array=3,7`) changes SLURM_ARRAY_TASK_COUNT, not the number of
# shards. deploy/slurm/submit.sh always passes NSHARDS.
#
# Because of --resume, re-running an index that failed or was killed keeps the
# rows already in its shard file and computes only the missing ones.
#
# Engine: $SYNCSWEEP_ENGINE (auto|cpu|gpu) when set; otherwise `gpu` when the
# job was given a GPU (SLURM_JOB_GPUS / SLURM_STEP_GPUS / CUDA_VISIBLE_DEVICES,
# e.g. with `--gres=gpu:1`) or `nvidia-smi -L` lists one, else `cpu`.
# CPU threads: --threads $SLURM_CPUS_PER_TASK (set by --cpus-per-task, 1 by
# default below; e.g. `sbatch --cpus-per-task=8 ...` for CPU sweeps).
# The binary is $SYNCSWEEP (default: `syncsweep` on PATH).
#
# The exit status of the task is syncsweep's, so a failed shard shows as FAILED
# in Slurm, `sbatch --wait` returns non-zero and `afterok` dependants do not run.
# RUN_DIR/logs/shard-K.exit records the last exit status of index K
# ("running" while it runs, and if it was killed).
#
# Options below are defaults; anything on the sbatch command line wins
# (submit.sh sets --job-name, --output and --open-mode=append).
#SBATCH --job-name=syncsweep
#SBATCH --output=slurm-%A_%a.out
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
## For the GPU engine, request a GPU at submission: sbatch --gres=gpu:1 ...
## (or uncomment the next line by removing one '#').
##SBATCH --gres=gpu:1
set -euo pipefail

usage() { echo "usage: sbatch --array=0-\$((N-1)) sweep.sbatch SWEEP.toml RUN_DIR [NSHARDS]" >&2; exit 2; }
if [ $# -lt 2 ] || [ $# -gt 3 ]; then usage; fi
sweep=$1
run_dir=$2
nshards=${3:-${SYNCSWEEP_SHARDS:-}}
bin=${SYNCSWEEP:-syncsweep}

k=${SLURM_ARRAY_TASK_ID:-}
if [ -z "$k" ]; then
  echo "sweep.sbatch: SLURM_ARRAY_TASK_ID is not set; submit with sbatch --array=..." >&2
  exit 2
fi
if [ -z "$nshards" ]; then
  # Only trust the array's size when the array is exactly 0..COUNT-1.
  count=${SLURM_ARRAY_TASK_COUNT:-}
  if [ -n "$count" ] && [ "${SLURM_ARRAY_TASK_MIN:-}" = 0 ] \
     && [ "${SLURM_ARRAY_TASK_MAX:-}" = "$((count - 1))" ] \
     && [ "${SLURM_ARRAY_TASK_STEP:-1}" = 1 ]; then
    nshards=$count
  else
    echo "sweep.sbatch: the number of shards is unknown (array ${SLURM_ARRAY_TASK_MIN:-?}-${SLURM_ARRAY_TASK_MAX:-?}," \
         "${count:-?} tasks); pass NSHARDS as the third argument or set SYNCSWEEP_SHARDS" >&2
    exit 2
  fi
fi
case "$nshards" in ''|*[!0-9]*) echo "sweep.sbatch: NSHARDS must be a number, got '$nshards'" >&2; exit 2;; esac
if [ "$k" -ge "$nshards" ]; then
  echo "sweep.sbatch: array index $k is outside 0..$((nshards - 1))" >&2
  exit 2
fi

mkdir -p "$run_dir/logs"
out="$run_dir/shard-$k.csv"
status_file="$run_dir/logs/shard-$k.exit"

engine=${SYNCSWEEP_ENGINE:-}
if [ -z "$engine" ]; then
  gpus=${SLURM_JOB_GPUS:-${SLURM_STEP_GPUS:-${CUDA_VISIBLE_DEVICES:-}}}
  case "$gpus" in
    ''|NoDevFiles|-1) gpus= ;;
  esac
  if [ -n "$gpus" ]; then
    engine=gpu
  elif command -v nvidia-smi >/dev/null 2>&1 && nvidia-smi -L 2>/dev/null | grep -q '^GPU '; then
    engine=gpu
  else
    engine=cpu
  fi
fi

echo "syncsweep shard $k/$nshards of $sweep -> $out (engine $engine)" \
     "job ${SLURM_ARRAY_JOB_ID:-?}_$k on $(hostname -s) at $(date -u +%FT%TZ)"

if grep -q '^[[:space:]]*\[optimize\][[:space:]]*\(#.*\)\{0,1\}$' "$sweep"; then
  args=(optimize "$sweep" -o "$out" --shard "$k/$nshards" --resume --engine "$engine" --quiet)
  plan=$("$bin" optimize "$sweep" --dry-run --shard "$k/$nshards") || {
    rc=$?; echo "sweep.sbatch: $bin optimize --dry-run refused the search (exit $rc)" >&2; exit "$rc"; }
  case " $plan " in
    *" objectives=1 "*) ;;
    *) args+=(--front "$run_dir/front-$k.csv") ;;
  esac
else
  args=(run "$sweep" -o "$out" --shard "$k/$nshards" --resume --engine "$engine" --quiet)
fi
# shellcheck disable=SC2206 # extra options, one per word: the split is wanted
[ -n "${SYNCSWEEP_ARGS:-}" ] && args+=($SYNCSWEEP_ARGS)
# Use the CPUs Slurm gave the task, not every core of the node.
[ -n "${SLURM_CPUS_PER_TASK:-}" ] && args+=(--threads "$SLURM_CPUS_PER_TASK")

# "running" until the end: a task killed by scancel, a time limit or a node
# failure leaves it behind, so merge.sbatch and submit.sh --wait see it.
echo running > "$status_file"
rc=0
"$bin" "${args[@]}" || rc=$?
echo "$rc" > "$status_file" || true
if [ "$rc" -ne 0 ]; then
  echo "syncsweep shard $k/$nshards FAILED with exit code $rc;" \
       "re-run this index with: sbatch --array=$k ... (deploy/slurm/submit.sh ... -- --array=$k)" >&2
else
  echo "syncsweep shard $k/$nshards done at $(date -u +%FT%TZ)"
fi
exit "$rc"
