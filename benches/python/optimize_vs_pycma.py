"""A search batch-native against the same search driven from Python one candidate per call.

The problem: Kp, Kd and the coupling of `benches/optimize/common.toml` (ring, 4 draws, mean
sync_iae), a budget of BUDGET candidates. `syncsweep.optimize` runs it with its CMA-ES, each
generation one batch; pycma (`cma`, Hansen's reference implementation) runs its CMA-ES on the
same box (unit coordinates, the same log scales, bounds by pycma's own handling) and scores each
candidate with one `syncsweep.run` call of its 4 draws, in-process (no file, no process start):
what a researcher writes around an engine that has no search of its own; and, the stronger
peer, the same pycma loop scoring each whole generation with one `syncsweep.run` (its
candidates x draws zipped into one sweep). Same machine, same run, the wall time of each and
the best objective each finds.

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

    def score_generation(us):
        """One sweep of every candidate x draw, zipped: one engine batch per generation."""
        s = base()
        cols = {k: [] for k in RANGES}
        plants, starts = [], []
        for u in us:
            for p, st in zip(plant_seeds, start_seeds):
                for ((sec, key), (lo, hi, log)), x in zip(RANGES.items(), u):
                    cols[(sec, key)].append(value(min(max(x, 0.0), 1.0), lo, hi, log))
                plants.append(p)
                starts.append(st)
        for (sec, key), v in cols.items():
            s[sec][key] = v
        s["plant"]["seed"] = plants
        s["initial"]["seed"] = starts
        s["sweep"] = {"zip": [[f"{sec}.{key}" for sec, key in RANGES] + ["initial.seed", "plant.seed"]]}
        t = syncsweep.run(s, engine="cpu", progress=False)
        v = t.column("sync_iae").to_pylist()
        ok = t.column("status").to_pylist()
        out = []
        for c in range(len(us)):
            vs, oks = v[c * draws:(c + 1) * draws], ok[c * draws:(c + 1) * draws]
            good = all(x == "ok" for x in oks) and None not in vs
            out.append(sum(vs) / len(vs) if good else 1e6)
        return out

    def pycma(batched):
        es = cma.CMAEvolutionStrategy([0.5] * 3, 0.3, {"bounds": [0, 1], "popsize": a.popsize,
                                                          "seed": 1, "verbose": -9})
        t0 = time.perf_counter()
        n, best = 0, math.inf
        while n + a.popsize <= a.budget:
            xs = es.ask()
            fs = score_generation(xs) if batched else [score(x) for x in xs]
            es.tell(xs, fs)
            n += len(xs)
            best = min(best, min(fs))
        return time.perf_counter() - t0, n, best

    t_peer, n_peer, best_peer = pycma(False)
    t_gen, n_gen, best_gen = pycma(True)
    print(f"machine: {os.cpu_count()} cores; {draws} draws per candidate")
    print(f"syncsweep.optimize: {n_native} candidates in {t_native:.2f} s, best {best_native:.6e}")
    print(f"pycma {cma.__version__} + syncsweep.run per candidate: {n_peer} candidates in {t_peer:.2f} s, best {best_peer:.6e}")
    print(f"pycma {cma.__version__} + one syncsweep.run per generation: {n_gen} candidates in {t_gen:.2f} s, best {best_gen:.6e}")
    print(f"wall-clock ratio (peer / native): per candidate {t_peer / t_native:.1f}x, per generation "
          f"{t_gen / t_native:.2f}x; ms per candidate {1e3 * t_native / n_native:.2f} (native), "
          f"{1e3 * t_peer / n_peer:.2f}, {1e3 * t_gen / n_gen:.2f}")


if __name__ == "__main__":
    sys.exit(main())
