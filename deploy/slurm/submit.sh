#!/usr/bin/env bash
# Submit a syncsweep sweep to Slurm: an array of NTASKS shards plus a merge job
# that runs when every shard succeeded.
#
#   deploy/slurm/submit.sh [--wait] SWEEP.toml NTASKS [RUN_NAME] [-- SBATCH_ARGS...]
#
#   SWEEP.toml   a sweep, or a search (an [optimize] table): then each task runs
#                a block of its grid of searches (optimize --shard K/N) and the
#                merge joins their evaluations (all.csv), fronts (front.csv) and
#                validation files (all.validate.csv); NTASKS at most its searches
#   RUN_NAME     defaults to the sweep file's name without .toml
#   --wait       block until the array (and then the merge) finished; exit with
#                the array's exit status if a shard failed, else the merge's
#   SBATCH_ARGS  extra options for the array job, e.g. `--gres=gpu:1`, `-p gpu`,
#                `--time=2:00:00`; `--array=3,7` re-submits only those indices
#                (the number of shards stays NTASKS; --resume completes them)
#
# Environment: RUNS_DIR (default ./runs), SYNCSWEEP (the binary; default
# `syncsweep` on PATH, else ./target/release/syncsweep), SYNCSWEEP_ENGINE
# (force auto|cpu|gpu), SYNCSWEEP_ARGS (more options for each task's command, e.g.
# "--validate 64"), and sbatch's own SBATCH_PARTITION, SBATCH_ACCOUNT, ...
#
# Layout: RUNS_DIR/RUN_NAME/{SWEEP.toml (a copy), shard-K.csv, all.csv,
#         logs/shard-K.out, logs/shard-K.exit, logs/merge-JOBID.out, jobs.log}
#         and for a search front-K.csv, front.csv (several objectives),
#         shard-K.validate.csv, all.validate.csv (SYNCSWEEP_ARGS="--validate N")
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
usage() {
  sed -n '5,22p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2
  exit 2
}

wait=0
if [ "${1:-}" = --wait ]; then wait=1; shift; fi
[ $# -ge 2 ] || usage
sweep=$1
ntasks=$2
shift 2
name=
if [ $# -gt 0 ] && [ "$1" != -- ]; then name=$1; shift; fi
if [ $# -gt 0 ]; then
  [ "$1" = -- ] || usage
  shift
fi
extra=("$@")

[ -f "$sweep" ] || { echo "submit.sh: no such sweep file: $sweep" >&2; exit 2; }
case "$ntasks" in ''|*[!0-9]*|0) echo "submit.sh: NTASKS must be a positive number, got '$ntasks'" >&2; exit 2;; esac
[ -n "$name" ] || name=$(basename "$sweep" .toml)
case "$name" in */*|.*|'') echo "submit.sh: bad RUN_NAME '$name'" >&2; exit 2;; esac
command -v sbatch >/dev/null || { echo "submit.sh: sbatch not found (is Slurm installed?)" >&2; exit 2; }

# The binary, as an absolute path the jobs can run on the compute nodes.
bin=${SYNCSWEEP:-}
if [ -z "$bin" ]; then
  if command -v syncsweep >/dev/null; then bin=$(command -v syncsweep)
  elif [ -x target/release/syncsweep ]; then bin=target/release/syncsweep
  else echo "submit.sh: syncsweep not found; set SYNCSWEEP=/path/to/syncsweep" >&2; exit 2
  fi
elif [[ "$bin" != */* ]]; then
  bin=$(command -v "$bin") || { echo "submit.sh: $SYNCSWEEP not found on PATH" >&2; exit 2; }
fi
[ -x "$bin" ] || { echo "submit.sh: $bin is not executable" >&2; exit 2; }
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")
export SYNCSWEEP=$bin

# A search: refuse more tasks than it has searches before anything is submitted.
if grep -q '^[[:space:]]*\[optimize\][[:space:]]*\(#.*\)\{0,1\}$' "$sweep"; then
  "$bin" optimize "$sweep" --dry-run --shard "0/$ntasks" >/dev/null ||
    { echo "submit.sh: $sweep cannot be run as $ntasks shards (above)" >&2; exit 2; }
  plan=$("$bin" optimize "$sweep" --dry-run)
  echo "search:    ${plan#plan: }"
fi

runs=${RUNS_DIR:-runs}
mkdir -p "$runs/$name/logs"
run_dir=$(cd "$runs/$name" && pwd)

# Freeze the sweep with the run (under its own file name, which is the sweep's
# name unless it sets [sweep] name): every (re-)submission must use the same file.
snap=$run_dir/$(basename "$sweep")
for f in "$run_dir"/*.toml; do
  [ -f "$f" ] || continue
  if [ "$f" != "$snap" ] || ! cmp -s "$sweep" "$f"; then
    echo "submit.sh: $run_dir already belongs to another sweep ($(basename "$f")); choose another RUN_NAME" >&2
    exit 2
  fi
done
[ -f "$snap" ] || cp "$sweep" "$snap"

array_args=(--parsable --array="0-$((ntasks - 1))" --job-name="syncsweep-$name"
            --output="$run_dir/logs/shard-%a.out" --open-mode=append)
[ $wait = 1 ] && array_args+=(--wait)
array_args+=("${extra[@]}")   # later options win, so --array=3,7 here overrides

rc=0
array_id=$(sbatch "${array_args[@]}" "$here/sweep.sbatch" "$snap" "$run_dir" "$ntasks") || rc=$?
array_id=${array_id%%;*}
array_id=${array_id##*$'\n'}
if [ -z "$array_id" ]; then
  echo "submit.sh: sbatch failed to submit the array (exit $rc)" >&2
  exit $((rc ? rc : 1))
fi
echo "run:       $run_dir ($ntasks shards of $sweep, binary $bin)"
echo "array job: $array_id (logs: $run_dir/logs/shard-K.out)"
echo "$(date -u +%FT%TZ) array=$array_id ntasks=$ntasks args=${extra[*]:-}$([ $wait = 1 ] && echo " (waited: exit $rc)")" >> "$run_dir/jobs.log"

if [ $wait = 1 ] && [ $rc -ne 0 ]; then
  failed=()
  for ((k = 0; k < ntasks; k++)); do
    st="$run_dir/logs/shard-$k.exit"
    if [ ! -f "$st" ] || [ "$(cat "$st")" != 0 ]; then failed+=("$k"); fi
  done
  list=$(IFS=,; echo "${failed[*]}")
  echo "array job $array_id failed (exit $rc); shards not complete: ${list:-?}" >&2
  echo "re-submit them with: $0 $sweep $ntasks $name -- --array=${list:-K}" >&2
  exit "$rc"
fi

merge_args=(--parsable --dependency="afterok:$array_id" --kill-on-invalid-dep=yes
            --job-name="syncsweep-$name-merge" --output="$run_dir/logs/merge-%j.out")
[ $wait = 1 ] && merge_args+=(--wait)
merge_id=$(sbatch "${merge_args[@]}" "$here/merge.sbatch" "$run_dir" "$ntasks") || rc=$?
merge_id=${merge_id%%;*}
merge_id=${merge_id##*$'\n'}
if [ -z "$merge_id" ]; then
  echo "submit.sh: sbatch failed to submit the merge job (exit $rc)" >&2
  exit $((rc ? rc : 1))
fi
echo "merge job: $merge_id (after $array_id succeeds; writes $run_dir/all.csv, log $run_dir/logs/merge-$merge_id.out)"
echo "$(date -u +%FT%TZ) merge=$merge_id after=$array_id" >> "$run_dir/jobs.log"
if [ $wait = 1 ]; then
  cat "$run_dir/logs/merge-$merge_id.out" 2>/dev/null || true
  exit "$rc"
fi
