#!/usr/bin/env bash
# On a machine with a real GPU: build, check every kernel against the CPU reference, and
# measure both engines side by side. Writes everything under OUT_DIR (default gpu-bench-out/,
# or $OUT where the caller sets it) for BENCHMARKS.md.
#   bash scripts/gpu-bench.sh [OUT_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-${OUT:-gpu-bench-out}}"
mkdir -p "$out"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/syncsweep-xdg}"
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
{
  echo "date: $(date -u +%FT%TZ)"
  echo "host: $(uname -a)"
  if command -v nvidia-smi >/dev/null; then nvidia-smi -L || true; fi
} > "$out/machine.txt"
cargo build --release 2>&1 | tail -2
bin=target/release/syncsweep
$bin devices | tee "$out/devices.txt"
$bin check --seed 1 | tee "$out/check.txt"
# The points: 1e3..1e6 paper networks (rk4, 4 s), 1e4 networks of 16 and 64 robots, every
# method at 1e4 networks (dopri5 at rtol 1e-5, atol 1e-7), and rk4 and dopri5 grids: 1e3..1e7
# networks of 4 robots and 1e4 of 16 and 64 over 0.4 s (networks built outside the clock in
# run-sized chunks). The CPU engine is measured in the same run on this machine's cores, with
# its vector width in the device column.
$bin bench --batches 1000,10000,100000,1000000 --robots 4,16,64 --size-batch 10000 \
  --methods euler,ode3,rk4,dopri5 --repeats 2 \
  --grid-batches 1000,10000,100000,1000000,10000000 --grid-robots 4 --grid-duration 0.4 \
  --grid-methods rk4,dopri5 \
  -o "$out/bench.csv" | tee "$out/bench.txt"
# 1e4 networks of 16 and 64 robots under dopri5 over the full 4 s (the grid series).
$bin bench --batches 10000 --robots 4 --size-batch 10000 --methods dopri5 --repeats 1 \
  --grid-batches 10000 --grid-robots 16,64 --grid-methods rk4,dopri5 --grid-duration 4 \
  -o "$out/bench_sizes.csv" | tee "$out/bench_sizes.txt"
# The layout knobs on this card (workgroup size, steps per dispatch, dispatches per
# submission, private capacity, specialisation), each beside the defaults in one run: 1e6 paper
# networks (rk4, 0.4 s), 1e4 networks of 16 and 64 robots; ratios to the first engine printed.
$bin bench --batches 1000000 --robots 16,64 --size-batch 10000 --methods rk4 --duration 0.4 \
  --repeats 1 \
  --engines gpu,gpu:wg=32,gpu:wg=128,gpu:wg=256,gpu:spd=25,gpu:spd=400,gpu:dps=32,gpu:cap=64,gpu:spec=0 \
  -o "$out/tune.csv" | tee "$out/tune.txt"
echo "gpu-bench: wrote $out/{machine,devices,check,bench,bench_sizes,tune}.txt and $out/*.csv"
