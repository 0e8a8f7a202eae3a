"""NSGA-II batch-native against a dense grid and against pymoo's NSGA-II driving the engine.

The problem: `sweeps/tune_front.toml` (Kp, Kd and the coupling of four mismatched robots on a
ring, payloads, a torque limit, sampled control; minimise the mean sync_iae and the mean
tau_rms over 4 draws, tau_sat_frac <= 0.05 on every draw), 40 candidates x 30 generations.

For each seed: `syncsweep.optimize` (its NSGA-II, each generation one batch); pymoo's NSGA2
(pop_size 40, 30 generations, the same seed; its defaults: random sampling, binary
tournaments, SBX, PM, duplicates eliminated) on the same unit box and the same draws, each
generation scored by one `syncsweep.run` of its candidates x draws zipped into one sweep (the
strongest way to drive the engine from Python); and the dense grid (STEPS^3 points, the same
draws, one `syncsweep.run`). The front of each is its feasible candidates that no other
dominates; the hypervolume of each is pymoo's `HV` after normalising both objectives by the
grid front's ideal and nadir points, from the reference point (1.1, 1.1).

    python benches/python/front_vs_pymoo.py [--steps 30] [--seeds 1 2 3]

The grid's front is kept in target/front-bench/ (the grid's time is printed where it ran).
"""

import argparse
import math
import os
import sys
import tempfile
import time
import tomllib

import numpy as np
import syncsweep
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.problem import Problem
from pymoo.indicators.hv import HV
from pymoo.optimize import minimize as pymoo_minimize

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
RANGES = {
    ("control", "kp"): (10.0, 10000.0, True),
    ("control", "kd"): (2.0, 200.0, False),
    ("network", "coupling"): (0.05, 5.0, True),
}
DRAWS = 4
LIMIT = 0.05


def search_file():
    with open(os.path.join(ROOT, "sweeps", "tune_front.toml"), "rb") as f:
        return tomllib.load(f)


def value(u, lo, hi, log):
    return math.exp(math.log(lo) + u * (math.log(hi) - math.log(lo))) if log else lo + u * (hi - lo)


def sweep_of(points, plants, starts):
    """One sweep of every point (search-key values) x draw, zipped."""
    s = search_file()
    s.pop("optimize")
    s["sweep"] = {"name": "front_peer"}
    cols = {k: [] for k in RANGES}
    ps, ss = [], []
    for p in points:
        for pl, st in zip(plants, starts):
            for k, x in zip(RANGES, p):
                cols[k].append(x)
            ps.append(pl)
            ss.append(st)
    for (sec, key), v in cols.items():
        s[sec][key] = v
    s["plant"]["seed"] = ps
    s["initial"]["seed"] = ss
    s["sweep"]["zip"] = [[f"{sec}.{key}" for sec, key in RANGES] + ["initial.seed", "plant.seed"]]
    return s


def scores(points, plants, starts):
    """Per point: (mean sync_iae, mean tau_rms) over the draws, and the violation (the sum of
    each draw's shortfall; 1e6 for a draw not ok), as the search scores them."""
    t = syncsweep.run(sweep_of(points, plants, starts), engine="cpu", progress=False)
    iae = t.column("sync_iae").to_pylist()
    rms = t.column("tau_rms").to_pylist()
    sat = t.column("tau_sat_frac").to_pylist()
    ok = t.column("status").to_pylist()
    F, G = [], []
    for c in range(len(points)):
        r = range(c * DRAWS, (c + 1) * DRAWS)
        good = all(ok[i] == "ok" and iae[i] is not None and rms[i] is not None for i in r)
        if good:
            F.append([sum(iae[i] for i in r) / DRAWS, sum(rms[i] for i in r) / DRAWS])
            G.append(sum(max(sat[i] - LIMIT, 0.0) for i in r))
        else:
            F.append([1e6, 1e6])
            G.append(1e6)
    return np.array(F), np.array(G)


def front(F, G):
    """The feasible points that no feasible point dominates."""
    F = F[G <= 0.0]
    keep = [i for i in range(len(F))
            if not any(np.all(F[j] <= F[i]) and np.any(F[j] < F[i]) for j in range(len(F)))]
    return F[keep]


def volume(F, ideal, nadir):
    return HV(ref_point=np.array([1.1, 1.1])).do((F - ideal) / (nadir - ideal))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--no-peer", action="store_true", help="leave pymoo out")
    a = ap.parse_args()
    print(f"machine: {os.cpu_count()} cores; syncsweep {syncsweep.__version__}")
    for seed in a.seeds:
        spec = search_file()
        spec["optimize"]["seed"] = seed
        out = os.path.join(tempfile.mkdtemp(), "evals.parquet")
        t0 = time.perf_counter()
        r = syncsweep.optimize(spec, out=out, engine="cpu")
        t_native = time.perf_counter() - t0
        ev = r["evaluations"].to_pandas()
        n_native = len(ev) // DRAWS
        by_draw = ev.groupby("opt.draw")[["plant.seed", "initial.seed"]].first()
        plants = [int(x) for x in by_draw["plant.seed"]]
        starts = [int(x) for x in by_draw["initial.seed"]]
        ours = np.array([[b["objectives"]["sync_iae"], b["objectives"]["tau_rms"]]
                         for b in r["best"]])

        # The dense grid on the same draws.
        axes = [[value(k / (a.steps - 1), lo, hi, log) for k in range(a.steps)]
                for (lo, hi, log) in RANGES.values()]
        grid = [(x, y, z) for x in axes[0] for y in axes[1] for z in axes[2]]
        # The grid's front, kept between runs of this script (it is a function of the draws).
        cache = os.path.join(ROOT, "target", "front-bench", f"grid_{a.steps}_{plants[0]}.npy")
        if os.path.exists(cache):
            gfront, t_grid = np.load(cache), float("nan")
        else:
            t0 = time.perf_counter()
            GF, GG = scores(grid, plants, starts)
            t_grid = time.perf_counter() - t0
            gfront = front(GF, GG)
            os.makedirs(os.path.dirname(cache), exist_ok=True)
            np.save(cache, gfront)
        ideal, nadir = gfront.min(axis=0), gfront.max(axis=0)

        hv_grid, hv_ours = volume(gfront, ideal, nadir), volume(ours, ideal, nadir)
        print(f"seed {seed}: grid {len(grid)} points ({len(grid) * DRAWS} evaluations) in "
              f"{t_grid:.1f} s, front {len(gfront)} points, hypervolume {hv_grid:.6f}")
        print(f"  syncsweep.optimize nsga2: {n_native} candidates "
              f"({100 * n_native / len(grid):.1f} % of the grid's) in {t_native:.2f} s, front "
              f"{len(ours)} points, hypervolume {hv_ours:.6f} ({100 * hv_ours / hv_grid:.2f} % of the grid's)")
        if a.no_peer:
            continue

        # pymoo's NSGA-II, each generation one syncsweep.run.
        class Tuning(Problem):
            def __init__(self):
                super().__init__(n_var=3, n_obj=2, n_ieq_constr=1, xl=0.0, xu=1.0)
                self.F, self.G = [], []

            def _evaluate(self, X, out, *args, **kwargs):
                pts = [[value(min(max(u, 0.0), 1.0), lo, hi, log)
                        for u, (lo, hi, log) in zip(x, RANGES.values())] for x in X]
                F, G = scores(pts, plants, starts)
                self.F.append(F)
                self.G.append(G)
                out["F"], out["G"] = F, G[:, None]

        problem = Tuning()
        t0 = time.perf_counter()
        pymoo_minimize(problem, NSGA2(pop_size=40), ("n_gen", 30), seed=seed, verbose=False)
        t_peer = time.perf_counter() - t0
        PF, PG = np.vstack(problem.F), np.concatenate(problem.G)
        theirs = front(PF, PG)
        hv_theirs = volume(theirs, ideal, nadir)
        print(f"  pymoo NSGA2 + syncsweep.run per generation: {len(PF)} candidates in "
              f"{t_peer:.2f} s, front {len(theirs)} points, hypervolume {hv_theirs:.6f} "
              f"({100 * hv_theirs / hv_grid:.2f} % of the grid's); wall-clock ratio "
              f"{t_peer / t_native:.2f}x")


if __name__ == "__main__":
    sys.exit(main())
