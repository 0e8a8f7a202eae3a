"""`syncsweep.compare` against SciPy on the same rows: the paired intervals and p-values of
every pair of topologies in `sweeps/topology_crn.toml` (common random numbers, paired on the
replicate), by Student's t and by Wilcoxon's signed ranks, and Holm's adjustment over the
pairs; the largest relative difference of each figure, and the time of each side.

SciPy's side is written as a researcher would: the rows read once with pandas, the pair
differences by a merge on every parameter but the topology, then `ttest_rel` (its
`confidence_interval`) and `wilcoxon` per pair, Holm by its definition.

    python benches/python/compare_vs_scipy.py [--repeats 5]
"""

import argparse
import itertools
import os
import tempfile
import time

import numpy as np
import pandas as pd
import syncsweep
from scipy import stats


def holm(p):
    order = np.argsort(p, kind="stable")
    out, running = np.empty(len(p)), 0.0
    for k, i in enumerate(order):
        running = max(running, min(1.0, (len(p) - k) * p[i]))
        out[i] = running
    return out


def scipy_side(path, test):
    df = pd.read_parquet(path)
    df = df[df["status"] == "ok"]
    levels = list(dict.fromkeys(df["network.topology"]))
    # The parameters (every column up to the replicate, the metrics after it).
    last = list(df.columns).index("sweep.replicate")
    keys = [c for c in df.columns[:last + 1]
            if c not in ("row", "network.topology", "initial.seed", "plant.seed")]
    out = []
    for a, b in itertools.combinations(levels, 2):
        m = df[df["network.topology"] == a].merge(
            df[df["network.topology"] == b], on=keys, suffixes=("_a", "_b"))
        x, y = m["sync_iae_a"].to_numpy(), m["sync_iae_b"].to_numpy()
        assert len(x) > 1, f"{a} against {b}: no pairs"
        t = stats.ttest_rel(x, y)
        ci = t.confidence_interval(0.95)
        p = t.pvalue if test == "t" else stats.wilcoxon(x - y).pvalue
        out.append((a, b, ci.low, ci.high, p))
    ps = holm(np.array([o[4] for o in out]))
    return [(*o, h) for o, h in zip(out, ps)]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    path = os.path.join(tempfile.mkdtemp(), "crn.parquet")
    syncsweep.run("sweeps/topology_crn.toml", engine="cpu", out=path, progress=False)
    for test in ("t", "wilcoxon"):
        ours_t, theirs_t = [], []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            c = syncsweep.compare(path, between="network.topology",
                                  paired_on="sweep.replicate", test=test)
            ours_t.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            ref = scipy_side(path, test)
            theirs_t.append(time.perf_counter() - t0)
        worst = {"ci": 0.0, "p": 0.0, "p_holm": 0.0}
        for p, (a, b, lo, hi, pv, ph) in zip(c["pairs"], ref):
            assert (p["a"], p["b"]) == (a, b)
            rel = lambda x, y: abs(x - y) / abs(y)
            worst["ci"] = max(worst["ci"], rel(p["ci"][0], lo), rel(p["ci"][1], hi))
            worst["p"] = max(worst["p"], rel(p["p"], pv))
            worst["p_holm"] = max(worst["p_holm"], rel(p["p_holm"], ph))
        print(f"test={test}: {len(ref)} pairs; largest relative difference: interval "
              f"{worst['ci']:.1e}, p {worst['p']:.1e}, Holm {worst['p_holm']:.1e}; "
              f"best of {args.repeats}: syncsweep.compare {min(ours_t) * 1e3:.2f} ms, "
              f"pandas + SciPy {min(theirs_t) * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
