"""The Python package against the command line: the same rows, types, metadata, errors and
interruption rules. The CLI is the release binary (SYNCSWEEP_BIN, default
target/release/syncsweep of this checkout); the engine is the CPU engine throughout, so that
every comparison is exact."""

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pyarrow as pa
import pytest

import syncsweep

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("SYNCSWEEP_BIN", ROOT / "target" / "release" / "syncsweep"))

RANDOM_START = """\
[sweep]
name = "random_start"
replicates = 3
[network]
robots = 4
coupling = [0.5, 2.0]
topology = ["ring", "complete"]
[integrator]
duration = 0.5
[initial]
kind = "random"
[[disturbance]]
robot = 2
fx = 5.0
t0 = 0.1
duration = 0.05
"""

PLANT = """\
[sweep]
name = "plant_small"
[network]
robots = 4
coupling = [0.0, 1.0]
[control]
sample_steps = 2
[integrator]
dt = 0.005
duration = 0.5
[plant]
payload = [0.0, 0.3]
payload_spread = 1.0
mass_spread = 0.1
seed = [1, 2]
"""


def cli(*args, check=True):
    if not BIN.exists():
        pytest.fail(f"{BIN} does not exist: build it with cargo build --release (or set SYNCSWEEP_BIN)")
    return subprocess.run([str(BIN), *map(str, args)], capture_output=True, text=True, check=check)


def write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def cli_table(tmp_path, sweep_path, *extra, name="cli.csv", engine="cpu"):
    out = tmp_path / name
    cli("run", sweep_path, "--engine", engine, "-q", "-o", out, *extra)
    return syncsweep.read(out), out


def assert_same_rows(a: pa.Table, b: pa.Table):
    assert a.schema.remove_metadata() == b.schema.remove_metadata()
    assert a.num_rows == b.num_rows
    for name in a.column_names:
        assert a.column(name).to_pylist() == b.column(name).to_pylist(), name


def assert_same_maker(a: pa.Table, b: pa.Table):
    pa_, pb = syncsweep.provenance(a), syncsweep.provenance(b)
    runs_a, runs_b = pa_.pop("runs"), pb.pop("runs")
    assert pa_ == pb
    assert len(runs_a) == len(runs_b) == 1
    for k in ("syncsweep", "commit", "engine", "precision", "vectors", "sweep_file", "rows"):
        assert runs_a[0][k] == runs_b[0][k], k


@pytest.mark.parametrize("which", ["paper", "random_start", "plant"])
def test_table_equals_the_cli_results_file(tmp_path, which):
    path = {
        "paper": ROOT / "sweeps" / "paper.toml",
        "random_start": write(tmp_path, "random_start.toml", RANDOM_START),
        "plant": write(tmp_path, "plant_small.toml", PLANT),
    }[which]
    expected, _ = cli_table(tmp_path, path)
    got = syncsweep.run(path, engine="cpu", progress=False)
    assert_same_rows(got, expected)
    assert_same_maker(got, expected)
    assert got.num_rows > 0


def test_gpu_rows_equal_the_cli_gpu_file(tmp_path):
    if not syncsweep.devices()["gpus"]:
        pytest.skip("no GPU adapter (install a Vulkan driver, e.g. mesa-vulkan-drivers)")
    path = write(tmp_path, "random_start.toml", RANDOM_START)
    expected, _ = cli_table(tmp_path, path, name="gpu.csv", engine="gpu")
    got = syncsweep.run(path, engine="gpu", progress=False)
    assert syncsweep.provenance(got)["precision"] == "f32"
    assert_same_rows(got, expected)


def test_a_shard_equals_the_cli_shard(tmp_path):
    path = write(tmp_path, "random_start.toml", RANDOM_START)
    expected, _ = cli_table(tmp_path, path, "--shard", "1/3")
    got = syncsweep.run(path, engine="cpu", shard="1/3", progress=False)
    assert_same_rows(got, expected)
    assert syncsweep.provenance(got)["block"] == syncsweep.provenance(expected)["block"] == (4, 8)


def test_out_writes_what_the_cli_writes(tmp_path):
    path = write(tmp_path, "random_start.toml", RANDOM_START)
    for suffix in ("csv", "parquet"):
        _, cli_file = cli_table(tmp_path, path, name=f"cli.{suffix}")
        out = tmp_path / f"py.{suffix}"
        table = syncsweep.run(path, engine="cpu", out=out, progress=False)
        assert_same_rows(table, syncsweep.read(cli_file))
        if suffix == "csv":
            rows = lambda p: [l for l in p.read_text().splitlines() if not l.startswith("# run")]
            assert rows(out) == rows(cli_file)


def test_threads_do_not_change_rows():
    one = syncsweep.run(RANDOM_START, engine="cpu", threads=1, progress=False)
    two = syncsweep.run(RANDOM_START, engine="cpu", threads=2, progress=False)
    assert_same_rows(one, two)


def test_a_dict_sweep_equals_the_same_toml():
    as_dict = {
        "sweep": {"name": "random_start", "replicates": 3},
        "network": {"robots": 4, "coupling": [0.5, 2.0], "topology": ["ring", "complete"]},
        "integrator": {"duration": 0.5},
        "initial": {"kind": "random"},
        "disturbance": [{"robot": 2, "fx": 5.0, "t0": 0.1, "duration": 0.05}],
    }
    assert_same_rows(
        syncsweep.run(as_dict, engine="cpu", progress=False),
        syncsweep.run(RANDOM_START, engine="cpu", progress=False),
    )
    ranged = {"control": {"kp": {"from": 50.0, "to": 150.0, "steps": 3}}, "integrator": {"duration": 0.1}}
    t = syncsweep.run(ranged, engine="cpu", progress=False)
    assert t.column("control.kp").to_pylist() == [50.0, 100.0, 150.0]


def test_numpy_values_in_a_dict_sweep():
    np = pytest.importorskip("numpy")
    sweep = {"network": {"robots": np.int64(4), "coupling": np.array([0.5, 2.0])},
             "integrator": {"duration": np.float64(0.1)}}
    t = syncsweep.run(sweep, engine="cpu", progress=False)
    assert t.column("network.coupling").to_pylist() == [0.5, 2.0]
    assert t.column("network.robots").to_pylist() == [4, 4]


def test_a_complete_parquet_file_of_another_engine_is_not_resumed(tmp_path):
    if not syncsweep.devices()["gpus"]:
        pytest.skip("no GPU adapter (install a Vulkan driver, e.g. mesa-vulkan-drivers)")
    sweep = "[network]\nrobots = 4\n[integrator]\nduration = 0.1\n"
    for suffix in ("csv", "parquet"):
        out = tmp_path / f"r.{suffix}"
        syncsweep.run(sweep, engine="cpu", out=out, progress=False)
        with pytest.raises(syncsweep.ResultsError, match="another engine"):
            syncsweep.run(sweep, engine="gpu", out=out, resume=True, progress=False)


BAD = [
    ({"network": {"robot": 4}}, ["network.robot", "unknown key", "robots"]),
    ({"netwrok": {"robots": 4}}, ["netwrok", "unknown section"]),
    ({"network": {"topology": "torus"}}, ["network.topology", "torus", "ring"]),
    ({"control": {"law": "lqr"}}, ["control.law", "lqr", "pd_plus"]),
    ({"control": {"kp": -1.0}}, ["control.kp", ">= 0"]),
    ({"control": {"kd": [20.0, -3.0]}}, ["control.kd", "item 2"]),
    ({"integrator": {"dt": -0.01}}, ["integrator.dt", "> 0"]),
    ({"integrator": {"dt": 0.1, "duration": 0.05}}, ["integrator.duration", "dt"]),
    ({"network": {"robots": 3}, "initial": {"kind": "paper"}}, ["initial.kind", "4 robots"]),
    ({"network": {"robots": 4, "topology": "ring", "coupling": -0.25}}, ["network.coupling", "singular"]),
    ({"control": {"kp": {"from": 200.0, "to": 100.0, "steps": 3}}}, ["control.kp", "reversed"]),
    ({"sweep": {"design": "halton"}}, ["sweep.design", "halton", "sobol"]),
    ({"disturbance": [{"robot": 7, "fx": 1.0}]}, ["disturbance1.robot", "robot 7"]),
    ({"metrics": {"t_from": 3.0, "t_to": 1.0}}, ["metrics.t_from", "reversed"]),
    ({"trajectory": {"center_x": 2.0}}, ["trajectory", "reach"]),
    ({"control": {"kp": "fast"}}, ["control.kp", "a number >= 0", "fast"]),
]


@pytest.mark.parametrize("sweep,parts", BAD, ids=[str(p[0]) for _, p in enumerate(BAD)])
def test_bad_input_raises_sweep_error_naming_the_key(sweep, parts):
    with pytest.raises(syncsweep.SweepError) as e:
        syncsweep.run(sweep, engine="cpu", progress=False)
    assert isinstance(e.value, ValueError)
    for p in parts:
        assert p in str(e.value), (p, str(e.value))


def test_bad_arguments_are_sweep_errors(tmp_path):
    with pytest.raises(syncsweep.SweepError, match="engine"):
        syncsweep.run(RANDOM_START, engine="tpu")
    with pytest.raises(syncsweep.SweepError, match="shard"):
        syncsweep.run(RANDOM_START, shard="3/2")
    with pytest.raises(syncsweep.SweepError, match="out="):
        syncsweep.run(RANDOM_START, resume=True)
    with pytest.raises(syncsweep.SweepError, match="threads=-1"):
        syncsweep.run(RANDOM_START, threads=-1)
    with pytest.raises(syncsweep.SweepError, match="row=-1"):
        syncsweep.trace(RANDOM_START, -1)
    with pytest.raises(FileNotFoundError):
        syncsweep.read(tmp_path / "none.parquet")
    with pytest.raises(syncsweep.SweepError, match="does-not-exist.toml: cannot read"):
        syncsweep.run(tmp_path / "does-not-exist.toml")


def test_a_refused_overwrite_raises_results_error_and_leaves_the_file(tmp_path):
    out = tmp_path / "r.csv"
    syncsweep.run(RANDOM_START, engine="cpu", out=out, progress=False)
    before = out.read_bytes()
    with pytest.raises(syncsweep.ResultsError, match="force=True"):
        syncsweep.run(RANDOM_START, engine="cpu", out=out, progress=False)
    assert out.read_bytes() == before
    other = RANDOM_START.replace("duration = 0.5", "duration = 0.4")
    with pytest.raises(syncsweep.ResultsError, match="not an output of this sweep"):
        syncsweep.run(other, engine="cpu", out=out, resume=True, progress=False)
    assert out.read_bytes() == before
    syncsweep.run(other, engine="cpu", out=out, force=True, progress=False)
    assert out.read_bytes() != before


def test_a_damaged_results_file_raises_results_error(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("row,control.kp\n0,fast\n")
    with pytest.raises(syncsweep.ResultsError, match="control.kp"):
        syncsweep.read(bad)
    with pytest.raises(syncsweep.ResultsError):
        syncsweep.read(write(tmp_path, "bad.parquet", "not parquet"))


LONG = """\
[sweep]
name = "long"
replicates = 20000
[network]
robots = 4
[integrator]
duration = 4.0
[initial]
kind = "random"
"""


def finished_rows(out):
    """The row numbers on disk: of a CSV output, or of a Parquet output's journal."""
    if out.suffix == ".csv":
        lines = out.read_text().split("\n") if out.exists() else [""]
        assert lines[-1] == "", "the file ends with a whole line"
        return [int(l.split(",")[0]) for l in lines if l[:1].isdigit()]
    journal = out.with_name(out.name + ".partial.rows")
    if not journal.exists():
        return []
    return syncsweep.read(journal).column("row").to_pylist()


@pytest.mark.parametrize("name", ["long.csv", "long.parquet"])
def test_keyboard_interrupt_keeps_whole_rows_and_resume_completes(tmp_path, name):
    sweep = write(tmp_path, "long.toml", LONG)
    out = tmp_path / name
    script = textwrap.dedent(
        f"""
        import syncsweep
        syncsweep.run({str(sweep)!r}, engine="cpu", threads=1, out={str(out)!r}, progress=False)
        """
    )
    proc = subprocess.Popen([sys.executable, "-c", script], stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while time.time() < deadline and not finished_rows(out):
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode != 0
    assert "KeyboardInterrupt" in err, err
    rows = finished_rows(out)
    assert 0 < len(rows) < 20000, len(rows)
    assert rows == list(range(len(rows)))
    done = syncsweep.run(sweep, engine="cpu", out=out, resume=True, progress=False)
    whole = syncsweep.run(sweep, engine="cpu", progress=False)
    assert_same_rows(done, whole)
    assert len(syncsweep.provenance(done)["runs"]) == 2


def test_the_gil_is_released_while_the_engine_runs():
    count = [0]
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            count[0] += 1

    t = threading.Thread(target=spin)
    t.start()
    try:
        start = count[0]
        syncsweep.run(LONG.replace("replicates = 20000", "replicates = 1500"), engine="cpu", threads=1, progress=False)
        during = count[0] - start
    finally:
        stop.set()
        t.join()
    assert during > 100_000, during


def test_progress_callable_sees_every_row():
    seen = []
    syncsweep.run(LONG.replace("replicates = 20000", "replicates = 300"), engine="cpu",
                  progress=lambda done, total: seen.append((done, total)))
    assert seen and seen[-1] == (300, 300)
    assert all(a <= b for (a, _), (b, _) in zip(seen, seen[1:]))


def test_pandas_and_polars_keep_types_and_nulls():
    t = syncsweep.run(RANDOM_START.replace("[integrator]", "[metrics]\neps_sync = 1e-12\n[integrator]"),
                      engine="cpu", progress=False)
    assert t.schema.field("sync_time").type == pa.float64()
    assert t.column("sync_time").null_count == t.num_rows
    assert t.schema.field("status").type == pa.dictionary(pa.int32(), pa.string())
    assert t.schema.field("steps").type == pa.int64()
    assert t.schema.field("initial.seed").type == pa.int64()
    assert t.schema.field("control.wrap_errors").type == pa.bool_()
    df = t.to_pandas()
    assert str(df["sync_time"].dtype) == "float64" and df["sync_time"].isna().all()
    assert str(df["status"].dtype) == "category"
    assert not [c for c in df.columns if df[c].dtype == object and c not in _text_columns(t)]
    import polars as pl

    p = pl.from_arrow(t)
    assert p["sync_time"].dtype == pl.Float64 and p["sync_time"].null_count() == t.num_rows
    assert p["steps"].dtype == pl.Int64


def _text_columns(t):
    return {f.name for f in t.schema if f.type == pa.string()}


def test_parquet_shards_scan_together(tmp_path):
    # Shard 0 holds rows that never synchronise (eps 1e-12 m), shard 1 rows that do at once.
    sweep = write(tmp_path, "eps.toml", "[network]\nrobots = 4\n[integrator]\nduration = 0.2\n[metrics]\neps_sync = [1e-12, 1.0]\n")
    for k in (0, 1):
        cli("run", sweep, "--engine", "cpu", "-q", "--shard", f"{k}/2", "-o", tmp_path / f"shard{k}.parquet")
    a, b = (syncsweep.read(tmp_path / f"shard{k}.parquet") for k in (0, 1))
    assert a.column("sync_time").null_count == 1 and b.column("sync_time").null_count == 0
    import pyarrow.parquet as pq

    assert pq.read_schema(tmp_path / "shard0.parquet").field("sync_time").type == pa.float64()
    import polars as pl

    both = pl.scan_parquet(str(tmp_path / "shard*.parquet")).collect()
    assert both.height == 2 and both["sync_time"].dtype == pl.Float64
    import pandas as pd

    df = pd.concat([syncsweep.read(tmp_path / f"shard{k}.parquet").to_pandas() for k in (0, 1)])
    assert str(df["sync_time"].dtype) == "float64"
    assert not [c for c in df.columns if df[c].dtype == object and c not in _text_columns(a)]


def test_trace_equals_the_cli_trace(tmp_path):
    out = tmp_path / "trace.csv"
    cli("trace", ROOT / "sweeps" / "paper.toml", "--row", 0, "--every", 10, "--engine", "cpu", "-o", out)
    import csv

    with open(out) as f:
        rows = [r for r in csv.reader(l for l in f if not l.startswith("#"))]
    t = syncsweep.trace(ROOT / "sweeps" / "paper.toml", 0, every=10, engine="cpu")
    assert t.column_names == rows[0]
    for name, col in zip(rows[0], zip(*rows[1:])):
        assert t.column(name).to_pylist() == [float(x) for x in col], name
    assert syncsweep.provenance(t)["trace"] is True
    assert syncsweep.provenance(t)["sweep"] == "paper"


def test_compare_equals_the_cli_json(tmp_path):
    import json

    out = tmp_path / "crn.parquet"
    cli("run", ROOT / "sweeps" / "topology_crn.toml", "--engine", "cpu", "-q", "-o", out)
    got = syncsweep.compare(out, between="network.topology", paired_on="sweep.replicate")
    want = json.loads(cli("compare", out, "--between", "network.topology", "--paired-on",
                          "sweep.replicate", "--json").stdout)
    assert got == want
    assert len(got["pairs"]) == 6 and got["unit"] == "m s"
    ranked = syncsweep.compare(out, between="network.topology", paired_on="sweep.replicate",
                               level=0.9, test="wilcoxon")
    assert ranked == json.loads(cli("compare", out, "--between", "network.topology", "--paired-on",
                                    "sweep.replicate", "--json", "--level", "0.9", "--test",
                                    "wilcoxon").stdout)
    assert ranked["test"] == "wilcoxon_signed_rank" and ranked["correction"] == "holm"
    for p, q in zip(ranked["pairs"], got["pairs"]):
        assert p["level"] == 0.9 and q["level"] == 0.95 and p["p_method"] in ("exact", "permutation")
        assert p["p"] <= p["p_holm"] <= 1 and q["ci"][0] <= p["ci"][0] <= p["ci"][1] <= q["ci"][1]
    with pytest.raises(syncsweep.ResultsError, match="wilcox"):
        syncsweep.compare(out, between="network.topology", test="wilcox")
    # A misspelt name is a ValueError that names it and what it most likely meant.
    with pytest.raises(syncsweep.ColumnError, match="did you mean 'sync_time'"):
        syncsweep.compare(out, between="network.topology", metric="sync_tme")
    with pytest.raises(ValueError, match="network.topology"):
        syncsweep.compare(out, between="network.topolgy")


def test_keys_devices_and_help():
    keys = {k["name"]: k for k in syncsweep.keys()}
    assert keys["control.kp"]["type"] == "float64" and keys["control.kp"]["default"] == 100.0
    assert keys["network.topology"]["type"] == "dictionary"
    assert keys["initial.seed"]["default"] is None
    assert keys["control.kp"]["unit"] == "1/s^2" and keys["network.topology"]["unit"] == ""
    assert keys["robot_plant1.payload"]["unit"] == "kg"
    d = syncsweep.devices()
    assert d["cpu"]["lanes"] >= 1 and isinstance(d["gpus"], list)
    doc = syncsweep.run.__doc__
    helptext = cli("run", "--help").stdout
    for option in ("engine", "adapter", "threads", "shard", "out", "resume", "force", "allow_mixed"):
        assert f"--{option.replace('_', '-')}" in helptext
        assert f"{option}:" in doc, option


SEARCH = {
    "sweep": {"name": "py_search"},
    "optimize": {
        "minimize": "sync_iae",
        "subject_to": ["tau_sat_frac <= 0.05"],
        "population": 6,
        "generations": 4,
        "draws": 2,
        "seed": 5,
        "reference": {"control.kp": 100.0, "control.kd": 20.0},
    },
    "network": {"topology": ["ring", "path"]},
    "control": {"kp": {"from": 20.0, "to": 400.0, "log": True}, "kd": {"from": 4.0, "to": 60.0}},
    "integrator": {"method": "rk4", "dt": 0.01, "duration": 1.0},
    "initial": {"kind": "random", "q_min": 0.0, "q_max": 6.283185307179586},
    "plant": {"payload": 0.1, "payload_spread": 1.0},
    "actuator": {"tau_max": 1.2},
}


def test_optimize_writes_what_the_cli_writes_and_reports_each_search(tmp_path):
    out = tmp_path / "py.csv"
    r = syncsweep.optimize(SEARCH, out=out, engine="cpu", validate=4, best=tmp_path / "best.toml")
    assert r["evaluations"].num_rows == 2 * 4 * 6 * 2
    assert r["evaluations"].schema.field("opt.generation").type == pa.int64()
    assert r["evaluations"].schema.field("opt.objective").type == pa.float64()
    assert [b["grid_point"]["network.topology"] for b in r["best"]] == ["ring", "path"]
    for b in r["best"]:
        assert set(b["values"]) == {"control.kp", "control.kd"}
        assert b["validated"] is not None and b["reference"] is not None
        for held in b["validated_constraints"] + b["reference_constraints"]:
            assert held["constraint"] == "tau_sat_frac <= 0.05" and held["draws"] == 4
            assert held["wilson_lo"] <= held["share"] == held["held"] / 4 <= held["wilson_hi"]
    # The same search from the CLI: the same rows.
    text = (tmp_path / "best.toml").read_text()
    assert "py_search_best" in text
    search_file = tmp_path / "search.toml"
    search_file.write_text(_toml(SEARCH))
    cli("optimize", search_file, "--engine", "cpu", "-q", "-o", tmp_path / "cli.csv")
    rows = lambda p: [l for l in p.read_text().splitlines() if not l.startswith("#")]
    assert rows(out) == rows(tmp_path / "cli.csv")
    with pytest.raises(syncsweep.ResultsError, match="resume=True"):
        syncsweep.optimize(SEARCH, out=out, engine="cpu")
    with pytest.raises(syncsweep.SweepError, match="optimize.minimize"):
        syncsweep.optimize({**SEARCH, "optimize": {"generations": 2}}, out=tmp_path / "x.csv")
    assert not (tmp_path / "x.csv").exists()


def test_optimize_of_two_objectives_returns_each_searchs_front(tmp_path):
    search = {**SEARCH, "optimize": {**SEARCH["optimize"], "minimize": ["sync_iae", "tau_rms"],
                                     "population": 8, "generations": 3}}
    search["optimize"].pop("reference")
    r = syncsweep.optimize(search, out=tmp_path / "e.parquet", engine="cpu",
                           front=tmp_path / "front.csv")
    cols = r["evaluations"].column_names
    assert "opt.minimize.sync_iae" in cols and "opt.rank" in cols and "opt.objective" not in cols
    front = r["front"]
    assert front.num_rows == len(r["best"]) > 0
    assert front.schema.field("opt.knee").type == pa.bool_()
    for b in r["best"]:
        assert b["feasible"] and set(b["objectives"]) == {"sync_iae", "tau_rms"}
    # No front point dominates another.
    pts = [(b["search"], b["objectives"]["sync_iae"], b["objectives"]["tau_rms"]) for b in r["best"]]
    for s, x, y in pts:
        assert not any(t == s and a <= x and c <= y and (a, c) != (x, y) for t, a, c in pts)
    assert [v["search"] for v in r["volumes"]] == [0, 1]
    for v in r["volumes"]:
        assert len(v["per_generation"]) == 3 and v["per_generation"] == sorted(v["per_generation"])


def test_optimize_shards_merge_to_the_unsharded_search(tmp_path):
    whole = tmp_path / "whole.csv"
    syncsweep.optimize(SEARCH, out=whole, engine="cpu")
    parts = []
    for k in range(2):
        part = tmp_path / f"shard-{k}.csv"
        r = syncsweep.optimize(SEARCH, out=part, engine="cpu", shard=f"{k}/2")
        assert [b["search"] for b in r["best"]] == [k]
        assert syncsweep.provenance(r["evaluations"])["searches"] == f"{k}..{k + 1}/2"
        parts.append(part)
    cli("merge", parts[1], parts[0], "-o", tmp_path / "merged.csv")
    rows = lambda p: [l for l in p.read_text().splitlines() if not l.startswith("# run")]
    assert rows(tmp_path / "merged.csv") == rows(whole)
    with pytest.raises(syncsweep.SweepError, match="at most 2 shards"):
        syncsweep.optimize(SEARCH, out=tmp_path / "x.csv", engine="cpu", shard="0/3")


def _toml(d):
    """A sweep dict (sections of keys) as a TOML file's text."""
    import json

    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return repr(v)
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{json.dumps(k)} = {value(x)}" for k, x in v.items()) + " }"
        raise TypeError(v)

    return "".join(
        f"[{sec}]\n" + "".join(f"{k} = {value(v)}\n" for k, v in body.items()) for sec, body in d.items()
    )


def test_lints_warn_and_strict_refuses():
    text = "[sweep]\nreplicates = 3\n[integrator]\nduration = 0.1\n"
    with pytest.warns(syncsweep.SweepWarning, match="sweep.replicates.*cannot differ"):
        t = syncsweep.run(text, engine="cpu", progress=False)
    assert t.num_rows == 3
    with pytest.raises(syncsweep.SweepError, match="strict=True"):
        syncsweep.run(text, engine="cpu", progress=False, strict=True)
    # A [[robot_plant]] table must say whose it is, and its columns are named by that robot.
    with pytest.raises(syncsweep.SweepError, match="robot_plant1.robot.*names no robot"):
        syncsweep.run("[[robot_plant]]\npayload = 0.2\n", engine="cpu", progress=False)
    t = syncsweep.run("[integrator]\nduration = 0.1\n[[robot_plant]]\nrobot = 3\npayload = 0.2\n",
                      engine="cpu", progress=False)
    assert t.column("robot_plant3.payload").to_pylist() == [0.2]
    assert t.column("plant.mode").to_pylist() == ["plant"]


def test_validate_writes_the_held_out_rows_and_best_pins_them(tmp_path):
    search = {
        "optimize": {"minimize": "sync_iae", "population": 4, "generations": 2, "draws": 2,
                     "reference": {"control.kp": 100.0}},
        "control": {"kp": {"from": 50.0, "to": 200.0}},
        "plant": {"mass_spread": 0.1},
        "integrator": {"duration": 0.3},
    }
    out = tmp_path / "tune.csv"
    best = tmp_path / "best.toml"
    r = syncsweep.optimize(search, out=out, engine="cpu", validate=3, best=best,
                           best_draws="validate")
    v = r["validation"]
    assert v.num_rows == 2 * 3
    assert v.column("opt.role").to_pylist() == ["best"] * 3 + ["reference"] * 3
    again = syncsweep.run(best, engine="cpu", progress=False)
    assert again.column("sync_iae").to_pylist() == v.column("sync_iae").to_pylist()



SENSITIVITY = """[sweep]
name = "py_sensitivity"
[sensitivity]
method = "sobol"
samples = 8
metrics = ["sync_iae", "tau_rms"]
bootstrap = 100
[network]
topology = ["ring", "star"]
coupling = { from = 0.0, to = 2.0 }
[control]
kp = { from = 25.0, to = 400.0, log = true }
kd = { from = 5.0, to = 30.0 }
[integrator]
method = "rk4"
dt = 0.01
duration = 1.0
[plant]
mode = "plant"
payload = 0.1
payload_spread = 0.8
"""


def test_sensitivity_writes_what_the_cli_writes_and_returns_both_tables(tmp_path):
    r = syncsweep.sensitivity(
        SENSITIVITY, out=tmp_path / "s.csv", indices=tmp_path / "i.parquet", engine="cpu"
    )
    # 2 grid points x 8 base samples x (3 + 2) rows; 2 x 2 metrics x 3 factors.
    assert r["samples"].num_rows == 80 and r["indices"].num_rows == 12
    i = r["indices"].to_pandas()
    assert list(i.columns[:3]) == ["network.topology", "metric", "parameter"]
    assert str(i["base_samples"].dtype) == "int64" and str(i["ST"].dtype) == "float64"
    assert len(r["ranking"]) == 4 and all("by ST:" in l for l in r["ranking"])
    (tmp_path / "sa.toml").write_text(SENSITIVITY)
    cli("sensitivity", tmp_path / "sa.toml", "-o", tmp_path / "c.csv", "--indices", tmp_path / "c.parquet", "--engine", "cpu")
    rows = lambda p: [l for l in p.read_text().splitlines() if not l.startswith("# run")]
    assert rows(tmp_path / "c.csv") == rows(tmp_path / "s.csv")
    c = syncsweep.read(tmp_path / "c.parquet").to_pandas()
    assert c.equals(i)
    with pytest.raises(syncsweep.SweepError, match="merge"):
        syncsweep.sensitivity(
            SENSITIVITY, out=tmp_path / "x.csv", indices=tmp_path / "y.csv", shard="0/2"
        )
    with pytest.raises(syncsweep.SweepError, match="syncsweep sensitivity"):
        syncsweep.run(SENSITIVITY)
