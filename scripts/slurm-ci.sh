#!/usr/bin/env bash
# Live test of deploy/slurm against a real single-node Slurm on this machine.
#
#   SYNCSWEEP=target/release/syncsweep bash scripts/slurm-ci.sh
#
# Installs Debian's slurm-wlm and munge when they are missing (skips, exit 0,
# when that is impossible: not root, no apt-get, no network), starts munged,
# slurmctld and slurmd from a temporary folder (no systemd, nothing in /etc is
# changed), then checks with deploy/slurm/submit.sh:
#   1. the sbatch scripts' own logic, outside Slurm, with a stub binary
#      (shard K/N, --resume, engine choice, exit status, NSHARDS guard);
#   2. a 4-task array (sbatch --wait) + merge job: merged CSV == unsharded run
#      (cmp), and the merge job's summary == `syncsweep summary` of that run;
#   2b. a grid of 4 searches (deploy/slurm/example_search.toml) as 2 array
#      tasks (optimize --shard K/2 --validate 4) + merge job: the merged
#      evaluations, front and validation files == the unsharded search's (cmp);
#   3. the failure path: one task cannot write its shard (a folder stands
#      where the file goes; root ignores read-only modes), its exit status
#      reaches `sbatch --wait`, submit.sh names it, the merge is refused
#      (merge.sbatch and `syncsweep merge` itself), and without --wait Slurm
#      cancels the afterok merge job; then, with a half-written shard left
#      behind, re-submitting only that index (and a finished one) without
#      --wait resumes it, the merge job runs after it, and the merged CSV is
#      again byte for byte the unsharded run.
# Every daemon it started is stopped by PID on exit (also on failure or
# SIGTERM), and it checks that none of its processes are left. Exit status
# non-zero if a check fails. About 15-25 s, plus about 20 s to install Slurm.
#
#   bash scripts/slurm-ci.sh --run CMD [ARGS...]
# instead starts the same cluster, runs CMD in the current folder with
# SLURM_CONF set (sbatch, squeue, sinfo, scontrol then talk to it), and stops
# the cluster again; the exit status is CMD's. E.g. to try deploy/slurm by hand:
#   bash scripts/slurm-ci.sh --run bash -c 'deploy/slurm/submit.sh --wait sweeps/paper.toml 3'
#
# Environment: SYNCSWEEP (default target/release/syncsweep),
# SLURM_CI_SWEEP (default deploy/slurm/example.toml), SLURM_CI_ENGINE (engine
# for the whole test, default cpu, so that shards and the reference agree),
# SLURM_CI_KEEP=1 keeps the temporary folder.
set -euo pipefail

t0=$(date +%s)
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
deploy=$repo/deploy/slurm
ntasks=4

say() { echo "slurm-ci: [$(( $(date +%s) - t0 ))s] $*"; }
fail() { echo "slurm-ci: FAIL: $*" >&2; exit 1; }
skip() { echo "slurm: cannot install ($1); skipping the live Slurm test"; exit 0; }

mode="test"
if [ "${1:-}" = --run ]; then
  mode="run"; shift
  [ $# -gt 0 ] || fail "usage: $0 --run CMD [ARGS...]"
  run_cmd=("$@")
elif [ $# -gt 0 ]; then
  fail "usage: $0 [--run CMD [ARGS...]]"
fi

if [ $mode = test ]; then
  bin=${SYNCSWEEP:-target/release/syncsweep}
  [[ "$bin" == */* ]] || bin=$(command -v "$bin" || echo "$bin")
  [ -x "$bin" ] || fail "syncsweep binary not found or not executable: $bin (set SYNCSWEEP)"
  bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")
  sweep=${SLURM_CI_SWEEP:-$deploy/example.toml}
  [ -f "$sweep" ] || fail "no sweep file $sweep"
  sweep=$(cd "$(dirname "$sweep")" && pwd)/$(basename "$sweep")
  export SYNCSWEEP_ENGINE=${SLURM_CI_ENGINE:-cpu}
fi

# ---------------------------------------------------------------- install ---
have_slurm() {
  command -v sbatch >/dev/null 2>&1 && command -v sinfo >/dev/null 2>&1 &&
    [ -x /usr/sbin/slurmctld ] && [ -x /usr/sbin/slurmd ] && [ -x /usr/sbin/munged ] &&
    command -v munge >/dev/null 2>&1
}
[ "$(id -u)" = 0 ] || skip "not root: munged and slurmd need root"
if ! have_slurm; then
  command -v apt-get >/dev/null 2>&1 || skip "no apt-get"
  say "installing slurm-wlm and munge from Debian's packages"
  apt_log=$(mktemp /tmp/slurm-ci-apt.XXXXXX)
  export DEBIAN_FRONTEND=noninteractive
  # Keep the packages' init scripts from starting system-wide daemons.
  policy=/usr/sbin/policy-rc.d made_policy=0
  if [ ! -e $policy ]; then printf '#!/bin/sh\nexit 101\n' > $policy && chmod 755 $policy && made_policy=1; fi
  apt_install() { timeout 300 apt-get install -y -q --no-install-recommends slurm-wlm munge >>"$apt_log" 2>&1 </dev/null; }
  ok=1
  if ! apt_install; then
    if ! timeout 180 apt-get update -q >>"$apt_log" 2>&1 </dev/null; then ok=0; reason="apt-get update failed: $(tail -n 1 "$apt_log")"
    elif ! apt_install; then ok=0; reason="apt-get install failed: $(tail -n 1 "$apt_log")"
    fi
  fi
  [ $made_policy = 1 ] && rm -f $policy
  if [ $ok = 0 ] || ! have_slurm; then rm -f "$apt_log"; skip "${reason:-the packages did not provide sbatch/slurmctld/slurmd/munged}"; fi
  rm -f "$apt_log"
  say "installed in $(( $(date +%s) - t0 )) s"
fi
say "$(/usr/sbin/slurmctld -V), $(/usr/sbin/munged --version 2>&1 | awk '{print $1; exit}')"

# ------------------------------------------------------------------ setup ---
T=$(mktemp -d /tmp/slurm-ci.XXXXXX)
chmod 755 "$T"
host=$(hostname -s)
conf=$T/etc/slurm.conf
tag="SLURM_CI_TAG=$T"     # marks every process started for this test
pids=()                   # daemons, in start order
failed=0

tagged_pids() {           # PIDs of the processes that carry our tag
  grep -lsxzF "$tag" /proc/[0-9]*/environ 2>/dev/null | cut -d/ -f3 || true
}
alive() { kill -0 "$1" 2>/dev/null; }
stop_pid() {              # stop_pid PID NAME: TERM, wait up to 10 s, then KILL
  local pid=$1 i
  alive "$pid" || return 0
  kill -TERM "$pid" 2>/dev/null || true
  for ((i = 0; i < 100; i++)); do alive "$pid" || break; sleep 0.1; done
  if alive "$pid"; then say "$2 ($pid) ignored SIGTERM; killing"; kill -KILL "$pid" 2>/dev/null || true; fi
  wait "$pid" 2>/dev/null || true
}
show_logs() {
  local f
  for f in "$T"/log/* "$T"/runs/*/logs/*.out; do
    [ -f "$f" ] || continue
    echo "----- $f (last 25 lines)"; tail -n 25 "$f"
  done >&2
}
exec 3>&1 4>&2            # the real stdout/stderr, for cleanup()
cleanup() {
  local rc=$? i p
  set +e
  trap - EXIT INT TERM
  exec 1>&3 2>&4          # a signal may arrive inside a redirected command
  if [ $mode = test ] && { [ $rc -ne 0 ] || [ $failed -ne 0 ]; }; then show_logs; fi
  if [ -n "${ctld_pid:-}" ] && alive "$ctld_pid"; then
    ids=$(SLURM_CONF=$conf timeout 5 squeue -h -o %A 2>/dev/null)
    # shellcheck disable=SC2086 # one job id per word: the split is wanted
    [ -n "$ids" ] && SLURM_CONF=$conf timeout 5 scancel $ids 2>/dev/null
  fi
  # Let finished jobs' slurmstepd exit on their own (about a second) ...
  # (our processes other than the daemons and their helpers, e.g. slurmscriptd)
  for ((i = 0; i < 50; i++)); do
    left=
    for p in $(tagged_pids); do
      pp=$(awk '/^PPid:/ {print $2}' "/proc/$p/status" 2>/dev/null)
      printf '%s\n' "${pids[@]}" | grep -qxF -e "$p" -e "${pp:-x}" || left="$left $p"
    done
    [ -z "$left" ] && break
    sleep 0.1
  done
  # ... then stop the daemons, newest first, and anything of ours still left.
  [ -n "${slurmd_pid:-}" ] && stop_pid "$slurmd_pid" slurmd
  [ -n "${ctld_pid:-}" ] && stop_pid "$ctld_pid" slurmctld
  for p in $(tagged_pids); do
    [ "$p" = "${munged_pid:-}" ] && continue
    say "killing leftover process $p ($(tr '\0' ' ' < "/proc/$p/cmdline" 2>/dev/null))"
    kill -KILL "$p" 2>/dev/null
  done
  [ -n "${munged_pid:-}" ] && stop_pid "$munged_pid" munged
  # A finished slurmstepd is re-parented to PID 1 and stays a zombie until PID 1
  # reaps it (about a second in some containers): wait for that too.
  for ((i = 0; i < 50; i++)); do
    ps -eo stat=,comm= | awk '$1 ~ /^Z/ && $2 == "slurmstepd" {z = 1} END {exit !z}' || break
    sleep 0.1
  done
  sleep 0.2
  left=$(tagged_pids)
  zombies=$(ps -eo pid=,stat=,comm= | awk '$2 ~ /^Z/ && $3 == "slurmstepd" {print $1}')
  [ -n "$zombies" ] && say "note: slurmstepd zombies not yet reaped by PID 1: $zombies"
  if [ -n "$left" ]; then
    echo "slurm-ci: FAIL: processes left running: $left" >&2; rc=1
  fi
  if [ "${SLURM_CI_KEEP:-0}" = 1 ]; then say "kept $T"; else rm -rf "$T"; fi
  if [ $mode = run ]; then
    say "cluster stopped after $(( $(date +%s) - t0 )) s; the command exited with $rc"
  elif [ $rc -eq 0 ] && [ $failed -eq 0 ]; then
    say "PASS in $(( $(date +%s) - t0 )) s (no processes left)"
  else
    echo "slurm-ci: FAILED after $(( $(date +%s) - t0 )) s" >&2
    [ $rc -eq 0 ] && rc=1
  fi
  exit $rc
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# Run a long command in the background and wait for it, so that a signal to
# this script is handled (cleanup) at once instead of after the command.
bgwait() { "$@" & wait $!; }

same_rows() {             # same_rows A B: equal but for the run records (`# run ...` lines)
  cmp -s <(grep -v '^# run ' "$1") <(grep -v '^# run ' "$2")
}

check() {                 # check DESCRIPTION COMMAND...: record, do not abort
  if "${@:2}"; then say "ok: $1"; else echo "slurm-ci: FAIL: $1" >&2; failed=$((failed + 1)); fi
}

# -------------------------------------- 1. the scripts' logic, no Slurm -----
if [ $mode = test ]; then
mkdir -p "$T/stub"
cat > "$T/stub/syncsweep" <<'EOF'
#!/usr/bin/env bash
echo "$*" > "$STUB_ARGS"
exit "${STUB_RC:-0}"
EOF
chmod +x "$T/stub/syncsweep"
stub() {                  # stub ENV... : run sweep.sbatch outside Slurm; echo args|rc
  local rc=0
  env -u SYNCSWEEP_ENGINE -u SLURM_JOB_GPUS -u SLURM_STEP_GPUS -u CUDA_VISIBLE_DEVICES -u SLURM_CPUS_PER_TASK \
    PATH=/usr/bin:/bin SYNCSWEEP="$T/stub/syncsweep" STUB_ARGS="$T/stub/args" "$@" \
    bash "$deploy/sweep.sbatch" "$T/stub/s.toml" "$T/stub/run" ${NSH:+"$NSH"} >/dev/null 2>&1 || rc=$?
  if [ $rc = 0 ]; then cat "$T/stub/args"; else echo "rc=$rc"; fi
  rm -f "$T/stub/args"
}
touch "$T/stub/s.toml"
nogpu_engine=cpu
command -v nvidia-smi >/dev/null 2>&1 && nvidia-smi -L 2>/dev/null | grep -q '^GPU ' && nogpu_engine=gpu
want() { echo "run $T/stub/s.toml -o $T/stub/run/shard-2.csv --shard 2/4 --resume --engine $1 --quiet"; }
check "sweep.sbatch runs shard K/N with --resume, engine $nogpu_engine without an allocated GPU" \
  test "$(NSH=4 stub SLURM_ARRAY_TASK_ID=2)" = "$(want $nogpu_engine)"
check "sweep.sbatch picks --engine gpu when Slurm allocated a GPU (SLURM_JOB_GPUS)" \
  test "$(NSH=4 stub SLURM_ARRAY_TASK_ID=2 SLURM_JOB_GPUS=0)" = "$(want gpu)"
check "sweep.sbatch picks --engine gpu with CUDA_VISIBLE_DEVICES" \
  test "$(NSH=4 stub SLURM_ARRAY_TASK_ID=2 CUDA_VISIBLE_DEVICES=1)" = "$(want gpu)"
check "SYNCSWEEP_ENGINE overrides the engine choice" \
  test "$(NSH=4 stub SLURM_ARRAY_TASK_ID=2 SLURM_JOB_GPUS=0 SYNCSWEEP_ENGINE=cpu)" = "$(want cpu)"
check "sweep.sbatch takes N from a full array 0..N-1 when NSHARDS is not given" \
  test "$(stub SLURM_ARRAY_TASK_ID=2 SLURM_ARRAY_TASK_COUNT=4 SLURM_ARRAY_TASK_MIN=0 SLURM_ARRAY_TASK_MAX=3)" = "$(want $nogpu_engine)"
check "sweep.sbatch refuses a partial array (--array=3) without NSHARDS" \
  test "$(stub SLURM_ARRAY_TASK_ID=3 SLURM_ARRAY_TASK_COUNT=1 SLURM_ARRAY_TASK_MIN=3 SLURM_ARRAY_TASK_MAX=3)" = "rc=2"
check "sweep.sbatch passes --threads from SLURM_CPUS_PER_TASK" \
  test "$(NSH=4 stub SLURM_ARRAY_TASK_ID=2 SLURM_CPUS_PER_TASK=3)" = "$(want $nogpu_engine) --threads 3"
check "sweep.sbatch passes syncsweep's exit status through (7)" \
  test "$(NSH=4 stub SLURM_ARRAY_TASK_ID=1 STUB_RC=7)" = "rc=7"
check "sweep.sbatch refuses an index >= NSHARDS" \
  test "$(NSH=4 stub SLURM_ARRAY_TASK_ID=4)" = "rc=2"
printf '[optimize]\nminimize = ["sync_iae", "tau_rms"]\n' > "$T/stub/s.toml"
check "sweep.sbatch runs a search file's shard with optimize --shard K/N --resume and its front" \
  test "$(NSH=4 stub SLURM_ARRAY_TASK_ID=2)" = "optimize $T/stub/s.toml -o $T/stub/run/shard-2.csv --shard 2/4 --resume --engine $nogpu_engine --quiet --front $T/stub/run/front-2.csv"
check "sweep.sbatch adds SYNCSWEEP_ARGS to the command" \
  test "$(NSH=4 stub SLURM_ARRAY_TASK_ID=2 SYNCSWEEP_ARGS='--validate 8')" = "optimize $T/stub/s.toml -o $T/stub/run/shard-2.csv --shard 2/4 --resume --engine $nogpu_engine --quiet --front $T/stub/run/front-2.csv --validate 8"
: > "$T/stub/s.toml"

fi

# ------------------------------------------------------ start the cluster ---
mkdir -p "$T/etc" "$T/log" "$T/state" "$T/spool" "$T/runs" "$T/munge"
chown munge:munge "$T/munge"
chmod 755 "$T/munge"
head -c 1024 /dev/urandom > "$T/munge/munge.key"
chown munge:munge "$T/munge/munge.key"
chmod 400 "$T/munge/munge.key"
socket=$T/munge/munge.socket.2

env "$tag" setpriv --reuid=munge --regid=munge --clear-groups \
  /usr/sbin/munged --foreground --socket="$socket" --key-file="$T/munge/munge.key" \
  --pid-file="$T/munge/munged.pid" --log-file="$T/munge/munged.log" \
  --seed-file="$T/munge/munged.seed" > "$T/log/munged.out" 2>&1 &
munged_pid=$!; pids+=("$munged_pid")
for ((i = 0; i < 50; i++)); do [ -S "$socket" ] && break; alive $munged_pid || break; sleep 0.1; done
[ -S "$socket" ] || { cat "$T/munge/munged.log" >&2 2>/dev/null; fail "munged did not start"; }
munge -n -S "$socket" | unmunge -S "$socket" >/dev/null || fail "munge credential round trip failed"

free_port() {             # first port from $1 on that nobody listens on
  local p=$1
  while (: < "/dev/tcp/127.0.0.1/$p") 2>/dev/null; do p=$((p + 1)); done
  echo "$p"
}
ctld_port=$(free_port 16817)
slurmd_port=$(free_port $((ctld_port + 1)))
cpus=$(nproc)
mem=$(awk '/^MemTotal:/ {print int($2 / 1024 * 0.9)}' /proc/meminfo)
cat > "$conf" <<EOF
# Single-node Slurm for scripts/slurm-ci.sh (generated)
ClusterName=slurmci
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/state/slurmctld.pid
SlurmdPidFile=$T/spool/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerParameters=batch_sched_delay=0
MpiDefault=none
ReturnToService=2
KillWait=2
InactiveLimit=0
MinJobAge=300
MailProg=/bin/true
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=ci Nodes=$host Default=YES MaxTime=INFINITE State=UP OverSubscribe=FORCE:4
EOF
export SLURM_CONF=$conf

env "$tag" /usr/sbin/slurmctld -D -i -f "$conf" > "$T/log/slurmctld.out" 2>&1 &
ctld_pid=$!; pids+=("$ctld_pid")
env "$tag" /usr/sbin/slurmd -D -f "$conf" -N "$host" > "$T/log/slurmd.out" 2>&1 &
slurmd_pid=$!; pids+=("$slurmd_pid")
state=
for ((i = 0; i < 60; i++)); do
  alive $ctld_pid || fail "slurmctld exited"
  alive $slurmd_pid || fail "slurmd exited"
  state=$(timeout 3 sinfo -h -N -n "$host" -o %T 2>/dev/null || true)
  [ "$state" = idle ] && break
  sleep 0.5
done
[ "$state" = idle ] || fail "node $host not idle after 30 s (state '${state:-no answer}')"
say "cluster up in $(( $(date +%s) - t0 )) s: node $host, $cpus CPUs, controller port $ctld_port"

if [ $mode = run ]; then
  say "running: ${run_cmd[*]}"
  rc=0; bgwait env "$tag" PATH="$PATH:/usr/sbin" "${run_cmd[@]}" || rc=$?
  exit $rc
fi

# ------------------------------------------------ 2. the happy path ---------
ref=$T/ref.csv
s=$(date +%s%N)
bgwait env "$tag" "$bin" run "$sweep" -o "$ref" --engine "$SYNCSWEEP_ENGINE" --quiet || fail "unsharded reference run failed"
rows=$(( $(grep -vc '^#' "$ref") - 1 ))   # not comments, less the header
say "reference: $rows rows, unsharded, engine $SYNCSWEEP_ENGINE, $(( ($(date +%s%N) - s) / 1000000 )) ms"
"$bin" summary "$ref" > "$T/ref.summary" || fail "syncsweep summary failed on the reference"

submit() { bgwait env "$tag" RUNS_DIR="$T/runs" SYNCSWEEP="$bin" bash "$deploy/submit.sh" --wait "$@"; }

s=$(date +%s%N)
rc=0; submit "$sweep" $ntasks ok > "$T/ok.out" 2>&1 || rc=$?
say "array of $ntasks + merge under Slurm: $(( ($(date +%s%N) - s) / 1000000 )) ms"
sed 's/^/  | /' "$T/ok.out"
run=$T/runs/ok
check "4-task array + merge job exit 0 (sbatch --wait)" test $rc = 0
check "all 4 tasks recorded exit status 0" \
  test "$(cat "$run"/logs/shard-{0,1,2,3}.exit 2>/dev/null | tr -d '\n')" = 0000
total=0
for k in 0 1 2 3; do
  # rows: the lines that are not comments (identity line, run records), less the header
  n=$(( $(grep -vc '^#' "$run/shard-$k.csv") - 1 )) || n=0; total=$((total + n))
done
check "the shards hold $rows rows together, each with a '# syncsweep' first line" \
  test "$total" = "$rows" -a "$(head -qn1 "$run"/shard-{0,1,2,3}.csv | grep -c '^# syncsweep')" = 4
check "each task wrote its own shard (4 different files)" \
  test "$(md5sum "$run"/shard-{0,1,2,3}.csv | awk '{print $1}' | sort -u | wc -l)" = 4
check "merged CSV equals the unsharded run byte for byte, run records aside (cmp)" same_rows "$run/all.csv" "$ref"
check "merge job printed syncsweep summary of the merged CSV" \
  grep -qxFf <(grep -v '^[[:space:]]*$' "$T/ref.summary") "$run"/logs/merge-*.out

# ------------------------------------------- 2b. a grid of searches --------
# deploy/slurm/example_search.toml: 4 searches of two objectives as 2 array tasks
# (optimize --shard K/2, with --validate through SYNCSWEEP_ARGS), merged: the
# evaluations, front and validation files equal the unsharded search's.
search=$deploy/example_search.toml
sref=$T/search-ref
mkdir -p "$sref"
bgwait env "$tag" "$bin" optimize "$search" -o "$sref/all.csv" --front "$sref/front.csv" --validate 4 \
  --engine "$SYNCSWEEP_ENGINE" --quiet || fail "unsharded reference search failed"
s=$(date +%s%N)
rc=0; bgwait env "$tag" RUNS_DIR="$T/runs" SYNCSWEEP="$bin" SYNCSWEEP_ARGS="--validate 4" \
  bash "$deploy/submit.sh" --wait "$search" 2 search > "$T/search.out" 2>&1 || rc=$?
say "search: array of 2 + merge under Slurm: $(( ($(date +%s%N) - s) / 1000000 )) ms"
sed 's/^/  | /' "$T/search.out"
run=$T/runs/search
check "search: 2-task array + merge job exit 0 (sbatch --wait)" test $rc = 0
check "search: each task ran its block of the 4 searches (searches=0..2/4, 2..4/4)" \
  test "$(head -qn1 "$run"/shard-{0,1}.csv 2>/dev/null | grep -o 'searches=[^ ]*' | tr '\n' ' ')" = "searches=0..2/4 searches=2..4/4 "
check "search: merged evaluations equal the unsharded search's, run records aside (cmp)" \
  same_rows "$run/all.csv" "$sref/all.csv"
check "search: merged fronts equal the unsharded search's (cmp)" \
  same_rows "$run/front.csv" "$sref/front.csv"
check "search: merged validation rows equal the unsharded search's (cmp)" \
  same_rows "$run/all.validate.csv" "$sref/all.validate.csv"

# ------------------------------------------------ 3. the failure path -------
run=$T/runs/fail
K=2
mkdir -p "$run/shard-$K.csv"          # a folder where the shard file belongs:
                                      # even root cannot write it
rc=0; submit "$sweep" $ntasks fail > "$T/fail.out" 2>&1 || rc=$?
sed 's/^/  | /' "$T/fail.out"
task_rc=$(cat "$run/logs/shard-$K.exit" 2>/dev/null || echo missing)
check "a failing task makes sbatch --wait fail (exit $rc)" test $rc -ne 0
check "the failed task's own exit status ($task_rc) is what sbatch --wait returned" test "$task_rc" = "$rc"
check "the other tasks succeeded" \
  test "$(cat "$run"/logs/shard-{0,1,3}.exit 2>/dev/null | tr -d '\n')" = 000
check "submit.sh names the failed index and does not submit the merge" \
  bash -c "grep -q 'shards not complete: $K\$' '$T/fail.out' && ! grep -q '^merge job' '$T/fail.out'"
check "merge.sbatch refuses the incomplete run" \
  bash -c "! SYNCSWEEP='$bin' bash '$deploy/merge.sbatch' '$run' $ntasks >/dev/null 2>&1"
check "syncsweep merge itself refuses the gap (shards 0,1,3)" \
  bash -c "! '$bin' merge '$run/shard-0.csv' '$run/shard-1.csv' '$run/shard-3.csv' -o '$T/gap.csv' >/dev/null 2>&1"

# Without --wait, as on a real cluster: the merge job waits on the array with
# afterok; when a task fails Slurm cancels it (--kill-on-invalid-dep=yes).
job_state() { timeout 5 scontrol show job -o "$1" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | cut -d= -f2; }
final_state() {           # final_state JOBID: poll (up to 2 min) until it ended
  local i st=
  for ((i = 0; i < 240; i++)); do
    st=$(job_state "$1")
    case "$st" in PENDING|RUNNING|CONFIGURING|COMPLETING|'') sleep 0.5;; *) break;; esac
  done
  echo "$st"
}
rc=0; bgwait env "$tag" RUNS_DIR="$T/runs" SYNCSWEEP="$bin" bash "$deploy/submit.sh" \
  "$sweep" $ntasks fail -- --array=$K > "$T/fail2.out" 2>&1 || rc=$?
sed 's/^/  | /' "$T/fail2.out"
merge_id=$(awk '/^merge job:/ {print $3}' "$T/fail2.out")
state=$(final_state "${merge_id:-0}")
reason=$(timeout 5 scontrol show job -o "${merge_id:-0}" 2>/dev/null | grep -o 'Reason=[^ ]*' || true)
check "with the index still failing, Slurm cancels the afterok merge job ($state, $reason)" \
  test "$state" = CANCELLED -a ! -e "$run/all.csv"

# Fix the cause, and leave a half-written shard behind as a killed task would:
# the identity line, the header, the run record and the first row of shard K.
rmdir "$run/shard-$K.csv"
bgwait env "$tag" "$bin" run "$sweep" -o "$T/part.csv" --shard $K/$ntasks --engine "$SYNCSWEEP_ENGINE" --quiet ||
  fail "local run of shard $K/$ntasks failed"
head -n 4 "$T/part.csv" > "$run/shard-$K.csv"
# Again without --wait: this time the merge job runs after the array. Index 0,
# already complete, is re-submitted too: that must change nothing.
sum0=$(md5sum < "$run/shard-0.csv")
rc=0; bgwait env "$tag" RUNS_DIR="$T/runs" SYNCSWEEP="$bin" bash "$deploy/submit.sh" \
  "$sweep" $ntasks fail -- --array=0,$K > "$T/resubmit.out" 2>&1 || rc=$?
sed 's/^/  | /' "$T/resubmit.out"
array_id=$(awk '/^array job:/ {print $3}' "$T/resubmit.out")
merge_id=$(awk '/^merge job:/ {print $3}' "$T/resubmit.out")
check "submit.sh (no --wait) submitted the array and the merge job and printed their ids" \
  test $rc = 0 -a -n "$array_id" -a -n "$merge_id"
dep=$(timeout 5 scontrol show job -o "${merge_id:-0}" 2>/dev/null | grep -o 'Dependency=[^ ]*' || true)
say "merge job $merge_id: ${dep:-Dependency=(already satisfied)}"
state=$(final_state "${merge_id:-0}")
check "re-submitted index $K ran, then the merge job ran after it and COMPLETED (state ${state:-unknown})" \
  test "$state" = COMPLETED -a "$(cat "$run/logs/shard-$K.exit" 2>/dev/null)" = 0
{ sed 's/^/  | /' "$run/logs/merge-$merge_id.out" | head -n 3; } 2>/dev/null || true
check "re-running the finished index 0 left its shard unchanged" \
  test "$(md5sum < "$run/shard-0.csv")" = "$sum0" -a "$(cat "$run/logs/shard-0.exit")" = 0
check "the resumed shard equals a fresh run of shard $K/$ntasks" same_rows "$run/shard-$K.csv" "$T/part.csv"
check "merged CSV of the repaired run equals the unsharded run byte for byte, run records aside (cmp)" same_rows "$run/all.csv" "$ref"
if grep -q 'skipped=' "$run/logs/shard-$K.out"; then
  check "the re-run task resumed: it skipped the row already in its shard (skipped=1)" \
    grep -q 'skipped=1\b' "$run/logs/shard-$K.out"
fi
check "the index's log keeps all 3 attempts (--open-mode=append)" \
  test "$(grep -c "^syncsweep shard $K/$ntasks of" "$run/logs/shard-$K.out")" = 3

[ $failed -eq 0 ] || fail "$failed check(s) failed"
