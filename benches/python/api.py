"""The Python package's costs against the command line's, measured in one run on one machine
(BENCHMARKS.md, "Python package"):

1. syncsweep.run() of benches/sweeps/random_10k.toml against `syncsweep run -o x.parquet`
   (wall time, best of --repeats, alternated);
2. 1,000,000 one-step rows (benches/sweeps/rows_1m.toml) into a pyarrow.Table against the
   CLI's CSV path (`run -o x.csv`), and into Parquet (`run -o x.parquet`, written straight
   from the engine's values); the table's own size and the process's peak memory growth;
3. a loop of 100 calls of a one-row sweep, against 100 starts of the CLI on the same sweep.

    python benches/python/api.py [--bin target/release/syncsweep] [--repeats 3] [--quick]

Run it with the package installed (`pip install ./python`) and the release binary built.
"""

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import syncsweep

ROOT = Path(__file__).resolve().parents[2]


def wall(f):
    t = time.perf_counter()
    r = f()
    return time.perf_counter() - t, r


def cli_run(bin_, sweep, out, threads):
    if out.exists():
        out.unlink()
    subprocess.run(
        [bin_, "run", str(sweep), "--engine", "cpu", "-q", "-o", str(out), "--threads", str(threads)],
        check=True,
        stderr=subprocess.DEVNULL,
    )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=str(ROOT / "target" / "release" / "syncsweep"))
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--quick", action="store_true", help="100k rows instead of 1M")
    a = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="syncsweep-bench-"))
    print(f"# syncsweep {syncsweep.__version__}, {os.cpu_count()} cores, python {sys.version.split()[0]}")
    print(f"# {syncsweep.devices()['cpu']}")

    # 1. random_10k
    sweep = ROOT / "benches" / "sweeps" / "random_10k.toml"
    py, cl = [], []
    for _ in range(a.repeats):
        py.append(wall(lambda: syncsweep.run(sweep, engine="cpu", threads=a.threads, progress=False))[0])
        cl.append(wall(lambda: cli_run(a.bin, sweep, tmp / "x.parquet", a.threads))[0])
    print(f"random_10k: syncsweep.run {min(py):.3f} s, CLI -o x.parquet {min(cl):.3f} s, ratio {min(py) / min(cl):.3f}")

    # 2. one-step rows
    name = "rows_100k.toml" if a.quick else "rows_1m.toml"
    sweep = ROOT / "benches" / "sweeps" / name
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t_py, table = wall(lambda: syncsweep.run(sweep, engine="cpu", threads=a.threads, progress=False))
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    size = table.nbytes
    rows = table.num_rows
    del table
    t_csv = min(wall(lambda: cli_run(a.bin, sweep, tmp / "x.csv", a.threads))[0] for _ in range(a.repeats))
    t_pq = min(wall(lambda: cli_run(a.bin, sweep, tmp / "x.parquet", a.threads))[0] for _ in range(a.repeats))
    print(
        f"{rows} one-step rows: into a pyarrow.Table {t_py:.2f} s; CLI -o x.csv {t_csv:.2f} s; "
        f"CLI -o x.parquet {t_pq:.2f} s; table {size / 2**20:.0f} MiB, "
        f"peak memory growth {(rss1 - rss0) / 2**10:.0f} MiB ({(rss1 - rss0) * 1024 / size:.2f}x the table)"
    )

    # 3. one-row calls
    one = {"network": {"robots": 4}, "integrator": {"duration": 0.01}}
    syncsweep.run(one, engine="cpu", progress=False)
    n = 100
    t_loop = wall(lambda: [syncsweep.run(one, engine="cpu", progress=False) for _ in range(n)])[0]
    one_file = tmp / "one.toml"
    one_file.write_text("[network]\nrobots = 4\n[integrator]\nduration = 0.01\n")
    t_cli = wall(
        lambda: [
            subprocess.run([a.bin, "run", str(one_file), "--engine", "cpu", "-q"], check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            for _ in range(n)
        ]
    )[0]
    print(f"one-row sweep: syncsweep.run {t_loop / n * 1e3:.2f} ms per call; CLI {t_cli / n * 1e3:.2f} ms per process")


if __name__ == "__main__":
    main()
