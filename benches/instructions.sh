#!/usr/bin/env bash
# Instructions the CPU engine executes stepping the plant mode and the exact mode, counted by
# valgrind's cachegrind: a measure of a change to the engine that does not move with the
# machine's speed (a shared VM's runs move by up to 2x, its instruction counts by under 1 %).
# It counts instructions, not time: a change that shortens a dependency chain of divisions, or
# adds memory traffic, shows in time and not here. Speed is still measured by `syncsweep bench`
# and whole runs (BENCHMARKS.md); this says whether a change did less work.
#
#   benches/instructions.sh OLD_BIN NEW_BIN ...   # e.g. a worktree's build against this one
#
# valgrind emulates no AVX-512, so the AVX2 kernel runs (SYNCSWEEP_SIMD=avx2; ISA=sse2 or
# ISA=scalar for the others), on one thread. The workloads are benches/sweeps/exact_10k.toml and
# plant_10k.toml at 1,600 networks (40 x 40); each binary's set-up (parsing, building the
# networks, a 0.01 s run) is counted apart and subtracted, so the figure is the stepping's.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
command -v valgrind > /dev/null || { echo "needs valgrind (apt-get install valgrind)" >&2; exit 2; }
[ $# -ge 1 ] || { echo "usage: $0 BIN [BIN ...]" >&2; exit 2; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
for s in exact plant; do
    sed 's/steps = 100 }/steps = 40 }/g' "$here/sweeps/${s}_10k.toml" > "$work/$s.toml"
    sed 's/duration = 4.0/duration = 0.01/' "$work/$s.toml" > "$work/${s}_setup.toml"
done
count() {
    rm -f "$work/out.csv"
    SYNCSWEEP_SIMD="${ISA:-avx2}" valgrind --tool=cachegrind --cache-sim=no \
        --cachegrind-out-file=/dev/null "$1" run "$2" --engine cpu --threads 1 \
        -o "$work/out.csv" -q 2>&1 | awk '/I[[:space:]]+refs/ { gsub(",", "", $NF); print $NF }'
}
printf '%-8s %-40s %16s %16s\n' mode binary stepping set-up
for s in exact plant; do
    for b in "$@"; do
        all=$(count "$b" "$work/$s.toml")
        setup=$(count "$b" "$work/${s}_setup.toml")
        printf '%-8s %-40s %16d %16d\n' "$s" "$b" $((all - setup)) "$setup"
    done
done
