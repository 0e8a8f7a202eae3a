"""Run a sweep file into a results file that a second run continues.

    python examples/python/resume_from_file.py                      # sweeps/coupling_map.toml -> ./results.parquet
    python examples/python/resume_from_file.py sweeps/gains.toml -o gains.csv

The sweep is a TOML file (default: sweeps/coupling_map.toml of this repository, 20,604 rows:
seconds to run, long enough to stop with Ctrl-C); the results go
to the path given by -o/--out, by default `results.parquet` in the current directory (CSV for
any other extension than .parquet/.pq). The run is `syncsweep.run(path, out=..., resume=True)`:
the first run computes every row; stopped with Ctrl-C, it leaves every finished row on disk
(for Parquet in the journal `results.parquet.partial.rows`) and the next run computes only the
rest; once the file is complete, a run computes nothing and adds no run record. A file made
from another sweep is refused (ResultsError), never overwritten.

It then prints what made the rows (syncsweep.provenance), the counts by status and the best
rows by sync_iae, with the parameters the sweep varies.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import syncsweep

DEFAULT_SWEEP = Path(__file__).resolve().parents[2] / "sweeps" / "coupling_map.toml"


def rows_on_disk(out: str) -> int:
    """Rows an earlier run left in `out` (or in the journal of an interrupted Parquet run)."""
    for path in (out, out + ".partial.rows"):
        if os.path.exists(path) and os.path.getsize(path) > 0:
            return syncsweep.read(path).num_rows
    return 0


def swept(df) -> list:
    """The parameter columns (between `row` and the first metric) that take more than one
    value, the seeds of random starts aside."""
    names = list(df.columns)
    params = names[1 : names.index("sync_err_max")]
    return [c for c in params if c != "initial.seed" and df[c].nunique(dropna=False) > 1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep", nargs="?", default=str(DEFAULT_SWEEP), help="a sweep file (TOML)")
    ap.add_argument("-o", "--out", default="results.parquet", help="the results file")
    ap.add_argument("--engine", default="auto", choices=["auto", "cpu", "gpu"])
    ap.add_argument("--best", type=int, default=5, help="how many best rows to print")
    args = ap.parse_args(argv)

    before = rows_on_disk(args.out)
    try:
        table = syncsweep.run(args.sweep, out=args.out, resume=True, engine=args.engine)
    except KeyboardInterrupt:
        print(f"\ninterrupted: the finished rows are on disk; run again to continue {args.out}",
              file=sys.stderr)
        return 130
    except (syncsweep.SweepError, syncsweep.ResultsError, syncsweep.EngineError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"{args.out}: {table.num_rows} rows, {table.num_rows - before} computed by this run")

    prov = syncsweep.provenance(table)
    print("\nprovenance:")
    for k, v in prov.items():
        if k != "runs":
            print(f"  {k} = {v}")
    for i, r in enumerate(prov["runs"]):
        print(f"  run {i}: started {r.get('started')} engine={r.get('engine')} "
              f"vectors={r.get('vectors')} threads={r.get('threads')} rows={r.get('rows')}")

    df = table.to_pandas()
    print("\ncounts by status:")
    print(df["status"].value_counts().to_string())

    cols = ["row"] + swept(df) + ["sync_iae", "sync_time", "sync_err_max", "status"]
    best = df[df["status"] == "ok"].nsmallest(args.best, "sync_iae")[cols]
    print(f"\nbest {len(best)} rows by sync_iae (m s):")
    print(best.to_string(index=False, float_format=lambda x: f"{x:.4g}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
