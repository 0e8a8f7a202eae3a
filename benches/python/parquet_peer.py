"""The CLI's Parquet output against the strongest peer a Python user has: the rows into a
pyarrow.Table in process (syncsweep.run) and pyarrow's C++ writer (pq.write_table, Snappy),
alternated, two rounds (BENCHMARKS.md, "Results files").

    python benches/python/parquet_peer.py   # with the package installed and the release binary built
"""
import os
import subprocess
import tempfile
import time
from pathlib import Path

import pyarrow.parquet as pq
import syncsweep

ROOT = Path(__file__).resolve().parents[2]
BIN = os.environ.get("SYNCSWEEP_BIN", str(ROOT / "target" / "release" / "syncsweep"))
sw = str(ROOT / "benches" / "sweeps" / "rows_1m.toml")
tmp = Path(tempfile.mkdtemp())
for i in range(2):
    t = time.perf_counter()
    subprocess.run([BIN, "run", sw, "-o", str(tmp / "c.parquet"), "--engine", "cpu", "-q", "--force"], check=True, capture_output=True)
    cl = time.perf_counter() - t
    t = time.perf_counter()
    tab = syncsweep.run(sw, engine="cpu", progress=False)
    t1 = time.perf_counter() - t
    t = time.perf_counter()
    pq.write_table(tab, str(tmp / "p.parquet"), compression="snappy")
    t2 = time.perf_counter() - t
    del tab
    print(
        f"round {i}: CLI -o x.parquet {cl:.2f} s; syncsweep.run {t1:.2f} s + pyarrow write_table "
        f"{t2:.2f} s = {t1 + t2:.2f} s; bytes {os.path.getsize(tmp / 'c.parquet')} "
        f"{os.path.getsize(tmp / 'p.parquet')}"
    )
