#!/usr/bin/env bash
# On a machine with a real GPU: build, check every kernel against the CPU reference, and
# measure both engines side by side. Writes everything under OUT_DIR (default gpu-bench-out/,
# or $OUT on the lent device machine) for BENCHMARKS.md.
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
# The 10^4..10^6-network series is where a real GPU pulls ahead; the CPU columns are the same run.
$bin bench --batches 1000,10000,100000,1000000 --robots 2,4,8,16,32,64 --size-batch 10000 \
  --methods euler,ode3,rk4 --repeats 2 -o "$out/bench.csv" | tee "$out/bench.txt"
echo "gpu-bench: wrote $out/{machine,devices,check,bench}.txt and $out/bench.csv"
