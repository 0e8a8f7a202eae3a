"""Synchronisation against effort: the Pareto front of a search of two objectives.

`sweeps/tune_front.toml` searched per topology (ring and complete, a grid axis: one search
each): Kp, Kd and the coupling of four robots that are not the controller's model (10 % mass
and inertia mismatch, payloads, 1 N m motors, noisy sensors, 100 Hz control), each candidate
scored on the same 4 draws by its mean sync_iae and its mean tau_rms, the motors out of
saturation in 95 % of the torque samples. NSGA-II, 40 candidates x 15 generations per search.

    python examples/python/pareto_front.py                  # writes pareto_front.png
    python examples/python/pareto_front.py fig.png --force  # overwrites fig.png

It prints each search's front size, final hypervolume and knee, and draws both fronts (the
knees ringed) beside the hypervolume against the generations. An existing PNG is left
untouched unless --force is given.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import syncsweep  # noqa: E402

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
TOPOLOGIES = ["ring", "complete"]


def search() -> str:
    """sweeps/tune_front.toml with the topology as a grid axis and 15 generations."""
    with open(os.path.join(ROOT, "sweeps", "tune_front.toml")) as f:
        text = f.read()
    text = text.replace('topology = "ring"', f"topology = {TOPOLOGIES!r}".replace("'", '"'))
    return text.replace("generations = 30", "generations = 15")


def draw(r: dict, path: str, force: bool) -> None:
    front = r["front"].to_pandas()
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
    for k, topo in enumerate(TOPOLOGIES):
        f = front[front["opt.search"] == k].sort_values("opt.minimize.sync_iae")
        line = left.plot(f["opt.minimize.sync_iae"], f["opt.minimize.tau_rms"], "o-",
                         markersize=4, linewidth=0.8, label=topo)[0]
        knee = f[f["opt.knee"]]
        left.plot(knee["opt.minimize.sync_iae"], knee["opt.minimize.tau_rms"], "o",
                  markersize=13, markerfacecolor="none", color=line.get_color())
        v = r["volumes"][k]["per_generation"]
        right.plot(range(1, len(v) + 1), v, "-", color=line.get_color(), label=topo)
    left.set_xlabel("sync_iae (m s), mean over 4 draws")
    left.set_ylabel("tau_rms (N m), mean over 4 draws")
    left.set_title("front (knee ringed)")
    left.legend(title="network.topology")
    right.set_xlabel("generation")
    right.set_ylabel("hypervolume (m s x N m)")
    right.set_title("hypervolume of the front so far\n(from 1.1x the first generation's nadir)")
    for ax in (left, right):
        ax.grid(True, alpha=0.3)
    fig.suptitle("4 mismatched robots: synchronisation against effort (NSGA-II, 40 x 15)",
                 fontsize=10)
    with open(path, "wb" if force else "xb") as f:
        fig.savefig(f, format="png", dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("png", nargs="?", default="pareto_front.png", help="the figure to write")
    ap.add_argument("--force", action="store_true", help="overwrite an existing figure")
    args = ap.parse_args(argv)
    if os.path.exists(args.png) and not args.force:
        print(f"{args.png} exists; it is left untouched (pass --force to overwrite it)",
              file=sys.stderr)
        return 1
    tmp = tempfile.mkdtemp()
    r = syncsweep.optimize(search(), out=os.path.join(tmp, "e.parquet"), engine="cpu",
                           front=os.path.join(tmp, "front.parquet"))
    front = r["front"].to_pandas()
    for k, topo in enumerate(TOPOLOGIES):
        f = front[front["opt.search"] == k]
        knee = f[f["opt.knee"]].iloc[0]
        print(f"{topo}: {len(f)} front points, hypervolume "
              f"{r['volumes'][k]['per_generation'][-1]:.4e}; knee Kp {knee['control.kp']:.4g}, "
              f"Kd {knee['control.kd']:.4g}, c {knee['network.coupling']:.3g} -> sync_iae "
              f"{knee['opt.minimize.sync_iae']:.3e} m s, tau_rms {knee['opt.minimize.tau_rms']:.3f} N m")
    draw(r, args.png, args.force)
    print(f"wrote {args.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
