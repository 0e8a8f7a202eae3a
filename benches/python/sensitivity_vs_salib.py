"""`syncsweep sensitivity` against SALib on the same samples: the Sobol' indices of every grid
point and metric of `sweeps/sensitivity.toml` (three topologies, four factors, 512 base
samples, 3,072 rows each), and Morris's of the same factors (40 trajectories, 6 levels), by
syncsweep's indices and by SALib 1.6's `sobol.analyze` / `morris.analyze` on the samples file;
the largest difference of each index, the intervals' ratio (other random resamples), and the
time of each side's analysis (the samples made once, outside the timing).

syncsweep's side is `syncsweep.sensitivity(..., resume=True)` on the whole samples file (it
reads the file, analyses it and returns both tables; no row runs), and the same by the CLI
(`syncsweep sensitivity ... --resume --indices`, the whole process). SALib's is written as a researcher would: the
file read once with pandas, per grid point the metric's column in row order, `analyze` with
1,000 resamples (its default) per metric, the Morris rows mapped to the unit cube first.

    python benches/python/sensitivity_vs_salib.py [--repeats 3]
"""

import argparse
import os
import subprocess
import tempfile
import time

import numpy as np
import pandas as pd
import syncsweep
from SALib.analyze import morris, sobol

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
SWEEP = os.path.join(ROOT, "sweeps", "sensitivity.toml")
FACTORS = ["network.coupling", "control.kp", "control.kd", "plant.payload"]
BOUNDS = [(0.0, 2.0, False), (25.0, 400.0, True), (5.0, 40.0, True), (0.0, 0.3, False)]
METRICS = ["sync_iae", "track_err_final", "tau_rms"]


def unit(x):
    cols = []
    for k, (lo, hi, log) in enumerate(BOUNDS):
        v = x[:, k]
        cols.append((np.log(v / lo) / np.log(hi / lo)) if log else (v - lo) / (hi - lo))
    return np.column_stack(cols)


def salib_side(samples, method):
    df = pd.read_csv(samples, comment="#").sort_values("row")
    problem = {"num_vars": 4, "names": FACTORS, "bounds": [[0.0, 1.0]] * 4}
    out = {}
    for topo, g in df.groupby("network.topology", sort=False):
        for m in METRICS:
            y = g[m].to_numpy()
            if method == "sobol":
                r = sobol.analyze(problem, y, calc_second_order=False, print_to_console=False)
                out[(topo, m)] = (r["S1"], r["ST"], r["S1_conf"], r["ST_conf"])
            else:
                x = unit(g[FACTORS].to_numpy())
                r = morris.analyze(problem, x, y, num_levels=6, print_to_console=False)
                out[(topo, m)] = (r["mu"], r["mu_star"], r["sigma"], r["mu_star_conf"])
    return out


def ours_side(text, samples, indices):
    r = syncsweep.sensitivity(text, out=samples, indices=indices, engine="cpu", resume=True)
    i = r["indices"].to_pandas()
    return i


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    base = open(SWEEP).read()
    morris_text = base.replace('method = "sobol"\nsamples = 512\n', 'method = "morris"\ntrajectories = 40\nlevels = 6\n')
    tmp = tempfile.mkdtemp()
    binary = os.environ.get("SYNCSWEEP_BIN", os.path.join(ROOT, "target", "release", "syncsweep"))
    for method, text, cols in [
        ("sobol", base, ["S1", "ST", "S1_conf", "ST_conf"]),
        ("morris", morris_text, ["mu", "mu_star", "sigma", "mu_star_conf"]),
    ]:
        toml = os.path.join(tmp, f"{method}.toml")
        open(toml, "w").write(text)
        samples = os.path.join(tmp, f"{method}.csv")
        indices = os.path.join(tmp, f"{method}_indices.csv")
        syncsweep.sensitivity(text, out=samples, engine="cpu")
        t_ours, t_salib, t_cli = [], [], []
        for _ in range(a.repeats):
            t = time.perf_counter()
            subprocess.run([binary, "sensitivity", toml, "-o", samples, "--resume", "--indices",
                            indices + ".cli.csv", "--engine", "cpu", "-q"], check=True,
                           capture_output=True)
            t_cli.append(time.perf_counter() - t)
            t = time.perf_counter()
            ours = ours_side(text, samples, indices)
            t_ours.append(time.perf_counter() - t)
            t = time.perf_counter()
            theirs = salib_side(samples, method)
            t_salib.append(time.perf_counter() - t)
        # Point estimates equal; intervals (other resamples) of the same size.
        points = cols[:2] if method == "sobol" else cols[:3]
        intervals = cols[2:] if method == "sobol" else cols[3:]
        diff, ratio = {c: 0.0 for c in points}, {c: [] for c in intervals}
        for (topo, m), vals in theirs.items():
            mine = ours[(ours["network.topology"] == topo) & (ours["metric"] == m)]
            for k, c in enumerate(cols):
                got = mine[c].to_numpy()
                if c in diff:
                    diff[c] = max(diff[c], float(np.max(np.abs(got - vals[k]))))
                else:
                    r = got / vals[k]
                    ratio[c].extend(r[np.isfinite(r)])
        print(
            f"{method}: largest difference "
            + ", ".join(f"{c} {v:.1e}" for c, v in diff.items())
            + "; intervals ours / SALib's "
            + ", ".join(f"{c} {min(v):.2f} to {max(v):.2f}" for c, v in ratio.items())
            + f"; syncsweep.sensitivity {min(t_ours) * 1e3:.1f} ms, CLI {min(t_cli) * 1e3:.1f} ms,"
            f" pandas + SALib {min(t_salib) * 1e3:.1f} ms (best of {a.repeats});"
            f" ratios {min(t_salib) / min(t_ours):.1f}x, {min(t_salib) / min(t_cli):.1f}x"
        )


if __name__ == "__main__":
    main()
