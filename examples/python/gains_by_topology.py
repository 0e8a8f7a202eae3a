"""Gain against synchronisation, per topology: a sweep written as a Python dict.

Four robots start from random angles (three replicates of each point, other seeds) and track
the circle under computed torque; once it is done, at t = 4.5 s, robot 2 is pushed for 50 ms.
Robot 2 is a leaf of the star (robot 1 is its hub), so the three graphs share the push
differently. Kp is swept over a log range (Kd = 20 1/s, the paper's), the topology over ring,
complete and star, and the metrics are scored over the window after the push: 5 x 3 x 3 = 45
rows, a fraction of a second on the CPU engine.

    python examples/python/gains_by_topology.py                 # writes gains_by_topology.png
    python examples/python/gains_by_topology.py fig.png --force # overwrites fig.png

It prints the table grouped by topology and Kp (means over the replicates) and draws
sync_iae and sync_time against Kp, one line per topology. An existing PNG is left untouched
unless --force is given.
"""

from __future__ import annotations

import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import pandas as pd  # noqa: E402

import syncsweep  # noqa: E402

PUSH_T0 = 4.5  # s

SWEEP = {
    "sweep": {"name": "gains-by-topology", "seed": 3, "replicates": 3},
    "network": {
        "robots": 4,
        "scheme": "laplacian",
        "topology": ["ring", "complete", "star"],
        "coupling": 1.0,
    },
    "control": {
        "law": "computed_torque",
        "kp": {"from": 25.0, "to": 400.0, "steps": 5, "log": True},  # 25, 50, 100, 200, 400
        "kd": 20.0,
    },
    "integrator": {"method": "rk4", "dt": 0.01, "duration": 6.0},
    "initial": {"kind": "random"},
    "metrics": {"t_from": PUSH_T0, "eps_sync": 1e-4},
    # [[disturbance]] in a sweep file: a list of tables here.
    "disturbance": [{"robot": 2, "fx": 1.0, "fy": -0.5, "t0": PUSH_T0, "duration": 0.05}],
}

TOPOLOGIES = SWEEP["network"]["topology"]


def grouped(df: pd.DataFrame) -> pd.DataFrame:
    """Means over the replicates, per topology and Kp. `synced` counts the rows whose
    sync_time came (it is null where the error never stayed under eps_sync); the mean
    sync_time is given only where every replicate synchronised (NaN otherwise)."""
    g = df.groupby(["network.topology", "control.kp"], observed=True)
    out = g.agg(
        rows=("row", "size"),
        ok=("status", lambda s: int((s == "ok").sum())),
        lambda2=("lambda2", "first"),
        sync_iae=("sync_iae", "mean"),
        sync_time=("sync_time", "mean"),
        synced=("sync_time", "count"),
        sync_err_max=("sync_err_max", "mean"),
    )
    out.loc[out["synced"] < out["rows"], "sync_time"] = float("nan")
    return out


def draw(table: pd.DataFrame, path: str, force: bool) -> None:
    fig, (left, right) = plt.subplots(
        1, 2, figsize=(10, 4.2), sharex=True, constrained_layout=True
    )
    styles = {"ring": ("o", "-"), "complete": ("s", "--"), "star": ("^", ":")}
    for topo in TOPOLOGIES:
        t = table.xs(topo, level="network.topology")
        marker, line = styles.get(topo, ("x", "-"))
        lam = t["lambda2"].iloc[0]
        label = f"{topo} (lambda2 = {lam:g})"
        left.plot(t.index, t["sync_iae"], marker=marker, linestyle=line, label=label)
        right.plot(t.index, t["sync_time"], marker=marker, linestyle=line, label=label)
    kps = sorted(table.index.get_level_values("control.kp").unique())
    for ax in (left, right):
        ax.set_xscale("log")
        ax.set_xticks(kps, [f"{k:g}" for k in kps])
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel("control.kp (1/s^2)")
        ax.grid(True, which="both", alpha=0.3)
    left.set_yscale("log")
    left.set_ylabel("sync_iae (m s)")
    left.set_title("synchronisation error integrated after the push")
    right.axhline(PUSH_T0, color="grey", linewidth=0.8, label=f"push, t0 = {PUSH_T0:g} s")
    right.set_ylabel("sync_time (s)")
    right.set_title("time from which the error stays under 1e-4 m\n(gaps: not every start got there, null)")
    left.legend(title="network.topology")
    right.legend(loc="upper right")
    fig.suptitle(
        "4 robots, robot 2 pushed at t = 4.5 s: gain against synchronisation per topology "
        "(c = 1, Kd = 20 1/s, mean of 3 random starts)",
        fontsize=10,
    )
    # "xb" refuses an existing file even if one appeared since the check in main().
    with open(path, "wb" if force else "xb") as f:
        fig.savefig(f, format="png", dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("png", nargs="?", default="gains_by_topology.png", help="the figure to write")
    ap.add_argument("--force", action="store_true", help="overwrite an existing figure")
    args = ap.parse_args(argv)
    if os.path.exists(args.png) and not args.force:
        print(f"{args.png} exists; it is left untouched (pass --force to overwrite it)",
              file=sys.stderr)
        return 1

    table = syncsweep.run(SWEEP, engine="cpu")
    df = table.to_pandas()
    by = grouped(df)
    with pd.option_context("display.width", 120, "display.max_columns", 20):
        print(by.to_string(float_format=lambda x: f"{x:.4g}"))
    print(f"{table.num_rows} rows; statuses: {df['status'].value_counts().to_dict()}")

    draw(by, args.png, args.force)
    print(f"wrote {args.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
