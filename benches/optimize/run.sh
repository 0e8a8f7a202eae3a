#!/usr/bin/env bash
# Search against a dense grid on one 3-parameter problem (Kp, Kd, c of sweeps/tune_robust.toml,
# ring only, 4 draws, mean sync_iae, no constraint): the grid's best, CMA-ES's and random
# search's at 5 % of the grid's evaluations, and the time of each, in one run.
#   benches/optimize/run.sh [GRID_STEPS]   (default 30: 27,000 points x 4 draws)
set -euo pipefail
cd "$(dirname "$0")/../.."
B=target/release/syncsweep
STEPS=${1:-30}
OUT=target/optimize-bench
mkdir -p "$OUT"
RANGES_LOG="kp = { from = 10.0, to = 10000.0, log = true }"
KD="kd = { from = 2.0, to = 200.0 }"
C="coupling = { from = 0.05, to = 5.0, log = true }"
common=$(cat benches/optimize/common.toml)
# The draws' seeds of [optimize] seed = 1, as the search derives them (draw_seeds): the grid
# evaluates every point on the same four draws.
search() { # method budget
  cat <<TOML
[sweep]
name = "bench3d_$1"
[optimize]
minimize = "sync_iae"
method = "$1"
budget = $2
draws = 4
seed = 1
${common}
TOML
}
budget=$(( STEPS * STEPS * STEPS * 4 / 20 ))
for m in cmaes random; do
  search "$m" "$budget" | sed -e "s|^topology = \"ring\"|topology = \"ring\"\n${C}|" \
    -e "s|^sample_steps = 2|sample_steps = 2\n${RANGES_LOG}\n${KD}|" > "$OUT/$m.toml"
  /usr/bin/time -f "$m wall %e s" $B optimize "$OUT/$m.toml" -o "$OUT/$m.csv" --force -q --engine cpu --best "$OUT/$m-best.toml" 2>&1 | grep -E "wall|summary|best of"
done
# The grid: the same keys stepped, the draws zipped as one axis of four.
seeds=$(python3 - "$OUT/cmaes-best.toml" <<'PY'
import sys, tomllib
t = tomllib.load(open(sys.argv[1], "rb"))
print(t["plant"]["seed"], "|", t["initial"]["seed"])
PY
)
plant=${seeds%%|*}; initial=${seeds##*|}
{
  echo "[sweep]"; echo "name = \"bench3d_grid\""; echo "zip = [[\"initial.seed\", \"plant.seed\"]]"
  echo "$common" | sed -e "s|^topology = \"ring\"|topology = \"ring\"\ncoupling = { from = 0.05, to = 5.0, log = true, steps = $STEPS }|" \
    -e "s|^sample_steps = 2|sample_steps = 2\nkp = { from = 10.0, to = 10000.0, log = true, steps = $STEPS }\nkd = { from = 2.0, to = 200.0, steps = $STEPS }|" \
    -e "s|^q_max = 6.283185307179586|q_max = 6.283185307179586\nseed = ${initial}|" \
    -e "s|^viscous = 0.005|viscous = 0.005\nseed = ${plant}|"
} > "$OUT/grid.toml"
/usr/bin/time -f "grid wall %e s" $B run "$OUT/grid.toml" -o "$OUT/grid.csv" --force -q --engine cpu 2>&1 | grep -E "wall|summary"
python3 - "$OUT" "$budget" <<'PY'
import csv, sys, collections
out, budget = sys.argv[1], int(sys.argv[2])
def rows(p):
    with open(p) as f:
        return list(csv.DictReader(l for l in f if not l.startswith("#")))
g = collections.defaultdict(list)
for r in rows(f"{out}/grid.csv"):
    key = (r["control.kp"], r["control.kd"], r["network.coupling"])
    g[key].append(float(r["sync_iae"]) if r["status"] == "ok" and r["sync_iae"] else float("inf"))
grid = min(sum(v) / len(v) for v in g.values() if len(v) == 4)
n_grid = 4 * len(g)
print(f"grid: {len(g)} points x 4 draws = {n_grid} evaluations, best mean sync_iae {grid:.6e}")
for m in ["cmaes", "random"]:
    ev = rows(f"{out}/{m}.csv")
    best = min(float(r["opt.objective"]) for r in ev if r["opt.feasible"] == "true")
    print(f"{m}: {len(ev)} evaluations ({100 * len(ev) / n_grid:.1f} % of the grid's), best {best:.6e}, {100 * (best / grid - 1):+.2f} % from the grid's best")
PY
