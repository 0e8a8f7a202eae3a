#!/usr/bin/env bash
# Redraws every figure in docs/figures/ from the sweeps in sweeps/, with the CPU engine (its
# rows are the same on every machine with the same instruction-set family). Usage:
#   scripts/figures.sh [path/to/syncsweep]    (default: target/release/syncsweep)
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-target/release/syncsweep}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
out=docs/figures

"$bin" trace sweeps/paper.toml --row 2 --engine cpu -o "$work/cascade.csv" --force \
  --plot "$out/paper" --gif "$out/paper/robots.gif" --frames 40

"$bin" run sweeps/gains.toml --engine cpu -q -o "$work/gains.csv"
"$bin" plot "$work/gains.csv" --x control.kp --y control.kd --color sync_time --force \
  -o "$out/gains_sync_time.png"

"$bin" run sweeps/disturbance.toml --engine cpu -q -o "$work/dist.csv"
"$bin" plot "$work/dist.csv" --x network.coupling --y network.topology --color sync_err_max \
  --color-scale log --force -o "$out/disturbance_sync_err_max.png"

"$bin" run sweeps/robustness.toml --engine cpu -q -o "$work/robustness.csv"
for metric in sync_iae tau_sat_frac; do
  "$bin" plot "$work/robustness.csv" --x plant.payload --y network.coupling --color "$metric" \
    --spread std --force -o "$out/robustness_$metric.png"
done
for row in 2 3; do
  "$bin" trace sweeps/waypoints.toml --row "$row" --engine cpu -o "$work/wp$row.csv" --force \
    --plot "$work/wp$row"
done
cp "$work/wp2/paths.png" "$out/waypoints_ct_paths.png"
"$bin" trace sweeps/payload.toml --row 5 --engine cpu -o "$work/adaptive.csv" --force \
  --plot "$work/adaptive"
cp "$work/adaptive/estimate.png" "$out/payload_adaptive_estimate.png"
cp "$work/wp3/paths.png" "$out/waypoints_pid_paths.png"

"$bin" optimize sweeps/tune_front.toml --engine cpu -q -o "$work/front.csv" \
  --front "$work/front_points.csv"
"$bin" plot "$work/front_points.csv" --x sync_iae --y tau_rms --force -o "$out/tune_front.png"
"$bin" plot "$work/front.csv" --convergence --force -o "$out/tune_front_convergence.png"
"$bin" sensitivity sweeps/sensitivity.toml --engine cpu -q -o "$work/sa.csv" \
  --indices "$work/sa_indices.csv"
"$bin" plot "$work/sa_indices.csv" --indices --force -o "$out/sensitivity.png"
echo "figures: redrawn in $out"
