"""A search batch-native against the same search driven from Python one candidate per call.

The problem: Kp, Kd and the coupling of `benches/optimize/common.toml` (ring, 4 draws, mean
sync_iae), a budget of BUDGET candidates. `syncsweep.optimize` runs it with its CMA-ES, each
generation one batch; pycma (`cma`, Hansen's reference implementation) runs its CMA-ES on the
same box (unit coordinates, the same log scales, bounds by pycma's own handling) and scores each
candidate with one `syncsweep.run` call of its 4 draws, in-process (no file, no process start):
what a researcher writes around an engine that has no search of its own. Same machine, same
run, the wall time of each and the best objective each finds.

    python benches/python/optimize_vs_pycma.py [--budget 1344] [--popsize 7]
"""

import argparse
import math
import os
import sys
import tempfile
import time
import tomllib

import cma
import syncsweep

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
RANGES = {
    ("control", "kp"): (10.0, 10000.0, True),
    ("control", "kd"): (2.0, 200.0, False),
    ("network", "coupling"): (0.05, 5.0, True),
}


def base():
    with open(os.path.join(ROOT, "benches", "optimize", "common.toml"), "rb") as f:
        return tomllib.load(f)


def value(u, lo, hi, log):
    return math.exp(math.log(lo) + u * (math.log(hi) - math.log(lo))) if log else lo + u * (hi - lo)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--budget", type=int, default=1344, help="candidates")
    ap.add_argument("--popsize", type=int, default=7)
    a = ap.parse_args()
    draws = 4
    # The batch-native search.
    search = base()
    search["sweep"] = {"name": "pycma_peer"}
    search["optimize"] = {"minimize": "sync_iae", "budget": a.budget * draws, "draws": draws,
                          "population": a.popsize, "seed": 1}
    for (sec, key), (lo, hi, log) in RANGES.items():
        search[sec][key] = {"from": lo, "to": hi, "log": log}
    out = os.path.join(tempfile.mkdtemp(), "evals.csv")
    t0 = time.perf_counter()
    r = syncsweep.optimize(search, out=out, engine="cpu")
    t_native = time.perf_counter() - t0
    n_native = r["evaluations"].num_rows // draws
    best_native = r["best"][0]["objective"]
    # The draws the native search used, for the peer's candidates (the same robots and starts).
    seeds = r["evaluations"].to_pandas().groupby("opt.draw")[["plant.seed", "initial.seed"]].first()
    plant_seeds = [int(x) for x in seeds["plant.seed"]]
    start_seeds = [int(x) for x in seeds["initial.seed"]]

    def score(u):
        s = base()
        for ((sec, key), (lo, hi, log)), x in zip(RANGES.items(), u):
            s[sec][key] = value(min(max(x, 0.0), 1.0), lo, hi, log)
        s["plant"]["seed"] = plant_seeds
        s["initial"]["seed"] = start_seeds
        s["sweep"] = {"zip": [["initial.seed", "plant.seed"]]}
        t = syncsweep.run(s, engine="cpu", progress=False)
        v = t.column("sync_iae").to_pylist()
        ok = all(x == "ok" for x in t.column("status").to_pylist())
        return sum(v) / len(v) if ok and None not in v else 1e6

    es = cma.CMAEvolutionStrategy([0.5] * 3, 0.3, {"bounds": [0, 1], "popsize": a.popsize,
                                                      "seed": 1, "verbose": -9})
    t0 = time.perf_counter()
    n_peer, best_peer = 0, math.inf
    while n_peer + a.popsize <= a.budget:
        xs = es.ask()
        fs = [score(x) for x in xs]
        es.tell(xs, fs)
        n_peer += len(xs)
        best_peer = min(best_peer, min(fs))
    t_peer = time.perf_counter() - t0
    print(f"machine: {os.cpu_count()} cores; {draws} draws per candidate")
    print(f"syncsweep.optimize: {n_native} candidates in {t_native:.2f} s, best {best_native:.6e}")
    print(f"pycma {cma.__version__} + syncsweep.run per candidate: {n_peer} candidates in {t_peer:.2f} s, best {best_peer:.6e}")
    print(f"wall-clock ratio (peer / native): {t_peer / t_native:.1f}x; per candidate "
          f"{1e3 * t_native / n_native:.2f} ms vs {1e3 * t_peer / n_peer:.2f} ms")


if __name__ == "__main__":
    sys.exit(main())
