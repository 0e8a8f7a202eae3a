#!/usr/bin/env python3
"""Runs the peers of syncsweep on W(B), times them, and checks that they agree.

    python compare.py                 # B = 10000, every peer, f64 and f32
    python compare.py --quick         # B = 256 (a CI-sized check)
    python compare.py --numpy-batch 2000 --peers numpy,numba

Timing: each peer is compiled / warmed up first (Numba on a 2-network batch, JAX ahead-of-time
for the timed batch shape; compile times are reported separately), then run --repeats times
(default 3); the best wall time counts. robot-steps/s = B * 4 * 400 / seconds.
Every timed run's time and the spread are printed; so is the desired table's share (each peer
builds it inside every timed run; it is timed once more alone).

Checks (exit status 1 if any fails):
  * agreement: every f64 peer against every other f64 peer and against syncsweep's CPU engine,
    every f32 peer (and syncsweep's GPU engine) against the f64 results, on the metrics of
    MODEL.md 7 and, between peers, the final joint angles; tolerances in TOLERANCES below;
  * physics: on a small traced batch, every robot's joint error e = M q - q_des follows the
    closed form of MODEL.md 4, e(t) = e0 (1 + 10 t) e^-10t (+ ed0 t e^-10t, ed0 = 0 here), within
    RK4's accuracy, and the joint trajectories do not depend on the coupling c.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import numpy as np  # noqa: E402

import common as cm  # noqa: E402

PEERS = ("numpy", "numba", "jax")
PRECISIONS = {"f64": np.float64, "f32": np.float32}

# |x - ref| <= rtol |ref| + atol, per quantity.
#
# f64: 1e-9 relative. track_err_final needs an absolute floor: its true value is ~6e-10 m
# (RK4's truncation error; the circle is tracked to within e^-40 by t = 4 s), and what is left
# of it after P is computed from q ~ 1 rad is rounding at the 1e-16 m level (different
# summation orders give 1e-7 relative differences there). q_final is compared between peers only
# (syncsweep's CSV has no final state).
#
# f32: 1e-4 relative. f32 carries ~6e-8 relative per operation; 1601 right-hand-side
# evaluations with trigonometry, a 2x2 inversion of Phi_p and the coupled solve leave the
# metrics of the CPU f32 peers within ~1e-6 of f64 (measured), and a GPU's sin/cos/atan2 may be
# less accurate than libm's (WGSL allows 2^-11 absolute error for sin/cos), hence 100x margin;
# a physics or formula error shows up at 1e-2 or worse. track_err_final is under f32's
# resolution of P (~1e-8 m) plus its error through q (~1e-6 rad x 0.3 m): 1e-5 m absolute;
# q_final ~1e-6 rad measured: 2e-5 rad absolute.
TOLERANCES = {
    "f64": {
        "sync_err_max": (1e-9, 0.0),
        "track_err_final": (1e-9, 1e-13),
        "tau_peak": (1e-9, 0.0),
        "tau_rms": (1e-9, 0.0),
        "effort": (1e-9, 0.0),
        "q_final": (1e-9, 1e-12),
    },
    "f32": {
        "sync_err_max": (1e-4, 0.0),
        "track_err_final": (1e-4, 1e-5),
        "tau_peak": (1e-4, 0.0),
        "tau_rms": (1e-4, 0.0),
        "effort": (1e-4, 0.0),
        "q_final": (1e-4, 2e-5),
    },
}

# Physics check (radians). RK4 at h = 0.01 s on e'' = -100 e - 20 e' (h |lambda| = 0.1) is off
# the closed form by ~1e-6 relative to |e0| (measured 1.65e-5 rad with |e0| up to 15.5 rad);
# against RK4's own discrete solution of that linear ODE the remainder is RK4's error on the
# time-varying q_des (1.5e-7 rad measured in f64). f32: q is stored to ~2e-7 rad and e = M q with
# |M| up to 9: 2e-5 rad.
PHYSICS_TOL = {
    "f64": {"closed_form_rel": 5e-6, "rk4_linear": 1e-6, "coupling_independence": 1e-12},
    "f32": {"closed_form_rel": 1e-5, "rk4_linear": 5e-5, "coupling_independence": 5e-5},
}


def load_peer(name):
    if name == "numpy":
        import model_numpy as mod
    elif name == "numba":
        import model_numba as mod
    elif name == "jax":
        import model_jax as mod
    else:
        raise SystemExit(f"unknown peer {name!r}; choose from {', '.join(PEERS)}")
    return mod


def peer_threads(name):
    if name == "numba":
        import numba

        return numba.get_num_threads()
    if name == "jax":
        return os.cpu_count()  # XLA:CPU's intra-op pool; it decides per op
    return 1


def peer_version(name):
    if name == "numpy":
        return np.__version__
    if name == "numba":
        import numba

        return numba.__version__
    import jax

    return jax.__version__


# ---------------------------------------------------------------------------------------------
# Timing.


def prepare_peer(name, prec, batch):
    """Compiles / warms up a peer for W(batch); returns its run record with a `run` callable."""
    mod = load_peer(name)
    wl = cm.workload(batch, PRECISIONS[prec])
    t0 = time.perf_counter()
    run = mod.prepare(wl)
    return {
        "tool": name,
        "version": peer_version(name),
        "precision": prec,
        "batch": batch,
        "threads": peer_threads(name),
        "prepare_s": time.perf_counter() - t0,
        "times_s": [],
        "run": run,
    }


def timed(rec):
    t0 = time.perf_counter()
    rec["result"] = rec["run"]()
    rec["times_s"].append(time.perf_counter() - t0)


def finish(rec):
    rec["best_s"] = min(rec["times_s"])
    rec["robot_steps_per_s"] = cm.robot_steps(rec["batch"]) / rec["best_s"]
    rec.pop("run", None)


# ---------------------------------------------------------------------------------------------
# syncsweep.


def sweep_toml(batch):
    """The sweep file for W(B) (MODEL.md section 5's robots and start, this workload's c range)."""
    to = 2.0 if batch > 1 else 0.0
    return f"""# W({batch}): the peer benchmark workload (benches/peers/README.md)
[network]
robots = 4
scheme = "laplacian"
topology = "ring"
coupling = {{ from = 0.0, to = {to!r}, steps = {batch} }}

[control]
law = "computed_torque"
kp = 100.0
kd = 20.0

[integrator]
method = "rk4"
dt = 0.01
duration = 4.0

[initial]
kind = "paper"
"""


def find_syncsweep(explicit):
    cands = []
    if explicit:
        cands.append(Path(explicit))
    if os.environ.get("SYNCSWEEP_BIN"):
        cands.append(Path(os.environ["SYNCSWEEP_BIN"]))
    if os.environ.get("CARGO_TARGET_DIR"):
        cands.append(Path(os.environ["CARGO_TARGET_DIR"]) / "release" / "syncsweep")
    cands.append(HERE.parent.parent / "target" / "release" / "syncsweep")
    for c in cands:
        if c.is_file() and os.access(c, os.X_OK):
            return c
    return None


def parse_summary(stderr):
    lines = [l for l in stderr.strip().splitlines() if l.strip()]
    if not lines or not lines[-1].startswith("summary:"):
        return None
    out = {}
    for tok in lines[-1][len("summary:"):].split():
        if "=" in tok:
            k, v = tok.split("=", 1)
            try:
                out[k] = int(v) if v.isdigit() else float(v)
            except ValueError:
                out[k] = v
    return out


def parse_csv(path):
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(l for l in fh if not l.startswith("#")))
    if rows and "row" in rows[0]:
        rows.sort(key=lambda r: int(r["row"]))
    res = {}
    for name in cm.METRICS:
        res[name] = np.array([float(r[name]) if r.get(name, "") != "" else np.nan for r in rows])
    res["status"] = np.array([r.get("status", "") for r in rows])
    for col in ("network.coupling", "coupling"):
        if rows and col in rows[0]:
            res["coupling"] = np.array([float(r[col]) for r in rows])
            break
    return res


def prepare_syncsweep(binary, engine, batch, workdir):
    """A run record whose `run` executes syncsweep once; the time that counts is the stepping
    time of its `summary:` line, `step_s` (rows computed and written; the engine's set-up and
    pipeline compiles are its `setup_s`). Binaries whose line has no `step_s` give `wall_s`,
    which was that time then. The process wall time, with start-up, is kept too."""
    toml = Path(workdir) / f"w{batch}.toml"
    toml.write_text(sweep_toml(batch))
    out_csv = Path(workdir) / f"w{batch}_{engine}.csv"
    cmd = [str(binary), "run", str(toml), "-o", str(out_csv), "--engine", engine]
    rec = {
        "tool": f"syncsweep-{engine}",
        "version": "",
        "precision": "f64" if engine == "cpu" else "f32",
        "batch": batch,
        "threads": "",
        "prepare_s": 0.0,
        "times_s": [],
        "process_wall_s": [],
        "summaries": [],
        "command": " ".join(cmd),
    }

    def run():
        # syncsweep refuses to overwrite a finished results file; each timed run writes anew.
        out_csv.unlink(missing_ok=True)
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
            raise RuntimeError(f"`{' '.join(cmd)}` exited {proc.returncode}: " + " | ".join(tail))
        summary = parse_summary(proc.stderr)
        if summary is None or "wall_s" not in summary:
            raise RuntimeError("no `summary: ... wall_s=...` line on stderr: "
                               + " | ".join(proc.stderr.strip().splitlines()[-2:]))
        result = parse_csv(out_csv)
        if len(result["status"]) != batch:
            raise RuntimeError(f"CSV has {len(result['status'])} rows, expected {batch}")
        if "coupling" in result and not np.allclose(result["coupling"], cm.couplings(batch),
                                                    rtol=1e-12, atol=1e-15):
            raise RuntimeError("the CSV's coupling column is not c_i = 2 i / (B - 1): not W(B)")
        rec["threads"] = summary.get("threads", "")
        rec["summaries"].append(summary)
        rec["process_wall_s"].append(wall)
        rec["result"] = result
        return float(summary.get("step_s", summary["wall_s"]))

    rec["run_timed"] = run
    return rec


# ---------------------------------------------------------------------------------------------
# Checks.


def compare_results(res, ref, prec, with_q):
    """Worst (err / allowed) over quantities and rows; <= 1 passes. Returns (ratio, details)."""
    worst, details = 0.0, {}
    names = list(cm.METRICS) + (["q_final"] if with_q else [])
    for name in names:
        x = np.asarray(res[name], dtype=np.float64)
        y = np.asarray(ref[name], dtype=np.float64)
        rtol, atol = TOLERANCES[prec][name]
        err = np.abs(x - y)
        allowed = rtol * np.abs(y) + atol
        ratio = np.where(np.isfinite(err), err / np.maximum(allowed, 1e-300), np.inf)
        r = float(ratio.max())
        rel = float((err / np.maximum(np.abs(y), 1e-300)).max())
        details[name] = {"max_abs": float(err.max()), "max_rel": rel, "ratio": r}
        worst = max(worst, r)
    bad_status = int(np.sum(np.asarray(res["status"]) != "ok"))
    if bad_status:
        worst = np.inf
        details["status"] = f"{bad_status} rows not ok"
    return worst, details


def physics_check(name, prec, batch=8):
    """Closed form of MODEL.md 4 and coupling independence, on a traced batch."""
    mod = load_peer(name)
    wl = cm.workload(batch, PRECISIONS[prec])
    out = mod.prepare(wl, trace=True)()
    q = out["q_trace"].astype(np.float64)  # (S, B, N, 2)
    ts = cm.sample_times()
    _, (a, b), (ad, bd), _ = cm.desired(np, ts)
    q_des = np.stack([a, b], -1)[:, None, None, :]
    q_des_dot0 = np.array([ad[0], bd[0]])
    m = cm.workload(batch, np.float64)["m"]
    e = np.einsum("bij,sbjk->sbik", m, q) - q_des
    e0 = e[0]
    ed0 = np.einsum("bij,bjk->bik", m, wl["qd0"].astype(np.float64)) - q_des_dot0
    closed = cm.closed_form_error(e0, ed0, ts)
    rk4 = cm.rk4_linear_error(e0, ed0)
    scale = np.abs(e0).max()
    cf = float(np.abs(e - closed).max())
    rl = float(np.abs(e - rk4).max())
    ci = float(np.abs(q - q[:, :1]).max())
    tol = PHYSICS_TOL[prec]
    ok = cf <= tol["closed_form_rel"] * scale and rl <= tol["rk4_linear"] and ci <= tol["coupling_independence"]
    return {
        "tool": name,
        "precision": prec,
        "max_abs_e0": float(scale),
        "closed_form_max_err": cf,
        "rk4_linear_max_err": rl,
        "coupling_spread": ci,
        "pass": bool(ok),
    }


# ---------------------------------------------------------------------------------------------


def fmt_rate(x):
    return f"{x:.3e}" if x else "-"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--batch", "-B", type=int, default=10000, help="networks in W(B) (default 10000)")
    ap.add_argument("--quick", action="store_true", help="B = 256, one timed run (CI-sized)")
    ap.add_argument("--numpy-batch", type=int, default=None,
                    help="run the NumPy peer at this smaller B (robot-steps/s is per unit work); "
                         "its agreement is then checked against the other peers at that B")
    ap.add_argument("--peers", default=",".join(PEERS), help="comma list of numpy,numba,jax")
    ap.add_argument("--precisions", default="f64,f32", help="comma list of f64,f32")
    ap.add_argument("--repeats", type=int, default=None, help="timed runs per peer (default 3; 1 with --quick)")
    ap.add_argument("--syncsweep", default=None, help="syncsweep binary (default target/release/syncsweep)")
    ap.add_argument("--no-syncsweep", action="store_true")
    ap.add_argument("--no-gpu", action="store_true", help="skip syncsweep --engine gpu")
    ap.add_argument("--json", default=None, help="write every figure to this JSON file")
    args = ap.parse_args(argv)

    batch = 256 if args.quick else args.batch
    repeats = args.repeats or (1 if args.quick else 3)
    peers = [p for p in args.peers.split(",") if p]
    precs = [p for p in args.precisions.split(",") if p]
    np_batch = min(args.numpy_batch or batch, batch)

    print(f"W(B): B = {batch} networks x 4 robots x 400 RK4 steps (dt = 0.01 s); "
          f"best of {repeats}; {os.cpu_count()} CPUs; python {platform.python_version()}; "
          f"load average at start {os.getloadavg()[0]:.2f}", flush=True)

    # Prepare (compile, warm up) everything, then time round-robin: run 1 of every tool, run 2
    # of every tool, ... so that a change in the machine's load hits all tools alike.
    runs = []
    for name in peers:
        for prec in precs:
            b = np_batch if name == "numpy" else batch
            print(f"  preparing {name} {prec} at B = {b} ...", end="", flush=True)
            rec = prepare_peer(name, prec, b)
            print(f" {rec['prepare_s']:.1f} s", flush=True)
            runs.append(rec)

    skipped = []
    ss_runs = []
    tmp = tempfile.TemporaryDirectory(prefix="peers-")
    if not args.no_syncsweep:
        binary = find_syncsweep(args.syncsweep)
        if binary is None:
            skipped.append("syncsweep: no binary (build it with `cargo build --release`, or pass "
                           "--syncsweep PATH / set SYNCSWEEP_BIN); its rows are skipped")
        else:
            for engine in ("cpu",) + (() if args.no_gpu else ("gpu",)):
                rec = prepare_syncsweep(binary, engine, batch, tmp.name)
                try:  # one untimed run: checks it works, warms the page cache (and the GPU)
                    rec["run_timed"]()
                    rec["summaries"].clear()
                    rec["process_wall_s"].clear()
                    ss_runs.append(rec)
                except RuntimeError as err:
                    print(f"  syncsweep --engine {engine}: skipped ({err})")
                    skipped.append(f"syncsweep --engine {engine}: {err}")

    for rep in range(repeats):
        for rec in runs:
            timed(rec)
            print(f"  run {rep + 1}/{repeats} {rec['tool']} {rec['precision']} B = {rec['batch']}: "
                  f"{rec['times_s'][-1]:.3f} s", flush=True)
        for rec in ss_runs:
            rec["times_s"].append(rec["run_timed"]())
            print(f"  run {rep + 1}/{repeats} {rec['tool']} B = {rec['batch']}: {rec['times_s'][-1]:.3f} s "
                  f"(process {rec['process_wall_s'][-1]:.3f} s)", flush=True)
    for rec in runs + ss_runs:
        rec.pop("run_timed", None)
        finish(rec)
    tmp.cleanup()

    # The desired table is built once per batch inside every timed peer run; its share.
    for rec in runs:
        mod = load_peer(rec["tool"])
        if hasattr(mod, "table_seconds"):
            rec["table_s"] = mod.table_seconds(PRECISIONS[rec["precision"]])
            rec["table_share"] = rec["table_s"] / rec["best_s"]

    # Peers at a smaller B need f64 references at that B too.
    extra_refs = []
    for b in sorted({r["batch"] for r in runs} - {batch}):
        for name in peers:
            if name != "numpy" and "f64" in precs:
                extra_refs.append({"tool": name, "precision": "f64", "batch": b,
                                   "result": load_peer(name).simulate(cm.workload(b, np.float64))})

    # Agreement.
    f64_pool = [r for r in runs + extra_refs + ss_runs if r["precision"] == "f64"]
    failures = []
    for r in runs + ss_runs:
        is_peer = not r["tool"].startswith("syncsweep")
        refs = [x for x in f64_pool if x is not r and x["batch"] == r["batch"]]
        worst, against = 0.0, []
        for ref in refs:
            with_q = is_peer and not ref["tool"].startswith("syncsweep")
            w, det = compare_results(r["result"], ref["result"], r["precision"], with_q)
            against.append({"ref": f"{ref['tool']}-f64", "worst_ratio": w, "details": det})
            worst = max(worst, w)
        r["agreement"] = against
        r["agree"] = bool(refs) and worst <= 1.0
        r["agree_ratio"] = worst if refs else None
        if refs and worst > 1.0:
            failures.append(f"{r['tool']} {r['precision']}: worst error {worst:.3g} x tolerance")

    # Physics.
    phys = []
    for name in peers:
        for prec in precs:
            p = physics_check(name, prec)
            phys.append(p)
            if not p["pass"]:
                failures.append(f"physics {name} {prec}: {p}")

    # Report.
    ss_cpu = next((r for r in ss_runs if r["tool"] == "syncsweep-cpu"), None)
    ss_gpu = next((r for r in ss_runs if r["tool"] == "syncsweep-gpu"), None)
    print()
    hdr = (f"{'tool':<16}{'precision':<10}{'B':>7}{'threads':>8}{'best s':>10}{'robot-steps/s':>15}"
           f"{'ss-cpu/peer':>13}{'ss-gpu/peer':>13}  agreement")
    print(hdr)
    print("-" * len(hdr))
    for r in runs + ss_runs:
        rate = r["robot_steps_per_s"]
        rc = f"{ss_cpu['robot_steps_per_s'] / rate:.2f}x" if ss_cpu else "-"
        rg = f"{ss_gpu['robot_steps_per_s'] / rate:.2f}x" if ss_gpu else "-"
        if r["agree_ratio"] is None:
            ag = "n/a (no f64 reference at this B)"
        else:
            ag = ("pass" if r["agree"] else "FAIL") + f" (worst {r['agree_ratio']:.2g} of tol)"
        print(f"{r['tool']:<16}{r['precision']:<10}{r['batch']:>7}{str(r['threads']):>8}{r['best_s']:>10.3f}"
              f"{fmt_rate(rate):>15}{rc:>13}{rg:>13}  {ag}")
    print()
    print("timed runs (s), in order; spread = worst / best - 1:")
    for r in runs + ss_runs:
        ts = r["times_s"]
        print(f"  {r['tool']:<14} {r['precision']}: " + " / ".join(f"{t:.3f}" for t in ts)
              + f"  (spread {max(ts) / min(ts) - 1:.0%})")
    if any("table_s" in r for r in runs):
        print("desired table (built once per batch inside every timed run), alone:")
        for r in runs:
            if "table_s" in r:
                print(f"  {r['tool']:<6} {r['precision']}: {r['table_s'] * 1e3:.3f} ms "
                      f"= {r['table_share']:.2e} of the best run")
    print("worst relative difference on the metrics over its references (track_err_final apart: "
          "it has an absolute floor):")
    for r in runs + ss_runs:
        worst = None
        for a in r.get("agreement", []):
            for k, v in a["details"].items():
                if k in cm.METRICS and k != "track_err_final" and (worst is None or v["max_rel"] > worst[0]):
                    worst = (v["max_rel"], k, a["ref"])
        if worst:
            print(f"  {r['tool']:<14} {r['precision']}: {worst[0]:.1e} ({worst[1]}, against {worst[2]})")
    print()
    print("physics check (MODEL.md 4 closed form, traced B = 8):")
    for p in phys:
        print(f"  {p['tool']:<6} {p['precision']}: max|e - closed form| = {p['closed_form_max_err']:.2e} rad "
              f"(|e0| <= {p['max_abs_e0']:.1f}), max|e - RK4(linear)| = {p['rk4_linear_max_err']:.2e} rad, "
              f"spread over c = {p['coupling_spread']:.1e} rad: {'pass' if p['pass'] else 'FAIL'}")
    for s in skipped:
        print("skipped:", s)
    print(f"load average at end {os.getloadavg()[0]:.2f}")

    if args.json:
        def clean(r):
            return {k: v for k, v in r.items() if k != "result"}

        Path(args.json).write_text(json.dumps({
            "batch": batch, "repeats": repeats, "cpus": os.cpu_count(),
            "runs": [clean(r) for r in runs + ss_runs], "physics": phys, "skipped": skipped,
            "tolerances": TOLERANCES, "physics_tolerances": PHYSICS_TOL,
        }, indent=2, default=float))

    if failures:
        print("\nFAILED:\n  " + "\n  ".join(failures))
        return 1
    print("\nall checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
