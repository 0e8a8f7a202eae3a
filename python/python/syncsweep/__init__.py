"""syncsweep from Python: sweeps of networks of synchronising five-bar robots, run in-process.

    import syncsweep
    table = syncsweep.run({"network": {"robots": 4, "coupling": [0.5, 1, 2]}})
    df = table.to_pandas()

Every function returns a ``pyarrow.Table`` whose columns are typed by the key catalogue
(``syncsweep.keys()``), the same in every file and every call: real keys and metrics are
float64, whole-number keys, ``row`` and ``steps`` int64, flags bool, names (laws, topologies,
``status``) dictionary strings; an unset parameter or a settle time that never came is null.
What made the rows (version, engine, precision, sweep hash, run records) is in the schema
metadata; ``syncsweep.provenance(table)`` parses it.
"""

from __future__ import annotations

import os
import sys
from typing import Any, Callable, Dict, List, Mapping, Optional, Union

import pyarrow as pa

from . import _native
from ._native import ColumnError, EngineError, ResultsError, SweepError, SweepWarning

__version__ = _native.__version__
__all__ = [
    "run",
    "optimize",
    "sensitivity",
    "trace",
    "read",
    "keys",
    "devices",
    "check",
    "provenance",
    "compare",
    "SweepError",
    "SweepWarning",
    "ResultsError",
    "ColumnError",
    "EngineError",
]

Sweep = Union[str, "os.PathLike[str]", Mapping[str, Any]]


def _sweep_source(sweep: Sweep):
    """(kind, payload) for the native module: a dict, a TOML text, or a path."""
    if isinstance(sweep, Mapping):
        return "dict", dict(sweep)
    if isinstance(sweep, os.PathLike):
        return "path", os.fspath(sweep)
    if isinstance(sweep, str):
        # A file that exists is a path; otherwise a TOML text has a table header or a
        # key = value line, and a path has neither.
        if "\n" not in sweep and os.path.isfile(sweep):
            return "path", sweep
        if "\n" in sweep or "=" in sweep or sweep.lstrip().startswith("["):
            return "toml", sweep
        return "path", sweep
    raise TypeError(
        f"sweep: expected a path, a TOML string or a dict, got {type(sweep).__name__}"
    )


def _count(name: str, value) -> int:
    """A whole number >= 0 (None: 0, which means the default), or a SweepError naming it."""
    if value is None:
        return 0
    try:
        n = int(value)
    except (TypeError, ValueError):
        raise SweepError(f"{name}={value!r}: expected a whole number >= 0") from None
    if n < 0 or n != value:
        raise SweepError(f"{name}={value!r}: expected a whole number >= 0")
    return n


def _table(batches, schema=None) -> pa.Table:
    batches = [pa.record_batch(b) for b in batches]
    if not batches:
        return pa.table({}, schema=schema)
    return pa.Table.from_batches(batches)


def _progress(progress, total_hint=None):
    """The native progress callback, and what to close after the run."""
    if progress is False:
        return None, None
    if callable(progress):
        return progress, None
    if progress is None or progress is True:
        if progress is None and not sys.stderr.isatty():
            return None, None
        try:
            from tqdm.auto import tqdm
        except ImportError:
            if progress is None:
                return None, None

            # Asked for without tqdm: a plain line on stderr.
            def line(done, total):
                sys.stderr.write(f"\rsyncsweep: {done}/{total} rows")
                if done == total:
                    sys.stderr.write("\n")
                sys.stderr.flush()

            return line, None
        bar = {"bar": None}

        def tell(done, total):
            if bar["bar"] is None:
                bar["bar"] = tqdm(total=total, unit="row", desc="syncsweep")
            bar["bar"].n = done
            bar["bar"].refresh()

        def close():
            if bar["bar"] is not None:
                bar["bar"].close()

        return tell, close
    raise TypeError("progress: expected None, True, False or a callable(done, total)")


def run(
    sweep: Sweep,
    *,
    engine: str = "auto",
    adapter: Optional[str] = None,
    threads: Optional[int] = None,
    shard: Optional[str] = None,
    out: Optional[Union[str, "os.PathLike[str]"]] = None,
    resume: bool = False,
    force: bool = False,
    allow_mixed: bool = False,
    progress: Union[None, bool, Callable[[int, int], Any]] = None,
    strict: bool = False,
) -> pa.Table:
    """Run a sweep: one row per network, as a pyarrow.Table (``syncsweep run``).

    sweep: the sweep file (a path), its TOML text, or a dict with the same sections and keys
        (``{"network": {"robots": 4, "coupling": {"from": 0, "to": 4, "steps": 9}}}``).
    engine: "auto" (the CPU engine, unless the sweep is large enough for a GPU adapter that
        is not a CPU adapter to win; see ``devices()``), "gpu" or "cpu".
    adapter: pick a GPU adapter whose name contains this text (see ``devices()``).
    threads: CPU threads (default: all cores).
    shard: run one shard: "K/N" (0-based K), "N" (K from SLURM_ARRAY_TASK_ID or
        JOB_COMPLETION_INDEX) or "auto".
    out: also write the rows to this results file, exactly as ``syncsweep run -o`` writes
        them (CSV, or Parquet for .parquet/.pq); the table returned is then the file's.
    resume: continue into an existing ``out``, skipping the rows already there.
    force: overwrite an existing non-empty ``out`` (without it, the run refuses with
        ResultsError and leaves the file untouched).
    allow_mixed: with resume, continue a file made by another syncsweep version, engine or
        precision (the file's first line then records the mix).
    progress: None (a tqdm bar on a terminal, when tqdm is installed), True (a tqdm bar),
        False (nothing), or a callable(done, total) told after every chunk.
    strict: refuse (SweepError) a sweep whose lints would otherwise warn (SweepWarning:
        replicates that cannot differ, a push after the run, a key set twice for one robot).

    The GIL is released while the engine runs. Ctrl-C raises KeyboardInterrupt within one
    chunk; with ``out`` every finished row is then on disk, whole, and ``resume=True``
    continues it. Bad input raises SweepError (a ValueError naming the key and what was
    expected); a refused overwrite or mix, or a damaged results file, ResultsError.
    """
    kind, payload = _sweep_source(sweep)
    threads = _count("threads", threads)
    tell, close = _progress(progress)
    out_path = None if out is None else os.fspath(out)
    try:
        batches, _why, _summary = _native.run(
            (kind, payload, bool(strict)),
            (engine, adapter, threads),
            shard,
            out_path,
            (bool(resume), bool(force), bool(allow_mixed)),
            tell,
        )
    finally:
        if close is not None:
            close()
    if out_path is not None:
        return read(out_path)
    return _table(batches)


def trace(
    sweep: Sweep,
    row: int,
    *,
    every: int = 1,
    engine: str = "auto",
    adapter: Optional[str] = None,
    threads: Optional[int] = None,
    strict: bool = False,
) -> pa.Table:
    """The time series of one network of a sweep (``syncsweep trace``), as a pyarrow.Table.

    row: which row of the sweep (0-based, as in the ``row`` column).
    every: keep every K-th sample.
    Columns (float64): t (s), xd, yd (m), per robot i q1_i, q2_i (rad), dq1_i, dq2_i (rad/s),
    x_i, y_i (m), tau1_i, tau2_i (N m), then sync_err, track_err (m), and under the
    adaptive law each robot's payload estimate m_hat_i (kg).
    """
    kind, payload = _sweep_source(sweep)
    batch, _why = _native.trace(
        (kind, payload, bool(strict)),
        _count("row", row),
        _count("every", every),
        (engine, adapter, _count("threads", threads)),
    )
    return _table([batch])


def read(path: Union[str, "os.PathLike[str]"]) -> pa.Table:
    """A results file (CSV or Parquet, from ``run`` or ``merge``) as a pyarrow.Table.

    Columns are typed by their names (the key catalogue), not by their cells, so that every
    file of a sweep reads with the same schema; the identity line and the run records are in
    the schema metadata (``provenance``). The journal ``OUT.partial.rows`` of an interrupted
    run into the Parquet file ``OUT`` reads as the rows it has finished so far.
    """
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise FileNotFoundError(f"{path}: no such results file")
    if path.endswith((".parquet", ".pq")):
        import pyarrow.parquet as pq

        try:
            t = pq.read_table(path)
        except (OSError, pa.ArrowInvalid) as e:
            raise ResultsError(f"{path}: not a Parquet file that syncsweep can read: {e}") from e
        types = _native.column_types(t.column_names)
        fields = []
        for f, ty in zip(t.schema, types):
            if ty == "dictionary":
                f = f.with_type(pa.dictionary(pa.int32(), pa.string()))
            fields.append(f)
        schema = pa.schema(fields, metadata=t.schema.metadata)
        return t.cast(schema)
    return _table([_native.read_rows(path)])


def provenance(table: pa.Table) -> Dict[str, Any]:
    """What made a table's rows, from its schema metadata: the identity line's fields
    (sweep, sha256, rows, block, version, commit, engine, precision, mixed where rows of
    several makers were let in, and searches where a search's file holds a shard's searches,
    ``"a..b/G"``) and the run records (``runs``, one dict per session)."""
    meta = table.schema.metadata or {}
    tag = meta.get(b"syncsweep.tag", b"").decode()
    runs = meta.get(b"syncsweep.runs", b"").decode()
    out: Dict[str, Any] = dict(_native.comment_fields(tag) or {})
    out["runs"] = [_native.comment_fields(r) or {} for r in runs.splitlines() if r.strip()]
    return out


def compare(
    path: Union[str, "os.PathLike[str]"],
    *,
    between: str,
    metric: str = "sync_iae",
    paired_on: Optional[str] = None,
    higher_is_better: bool = False,
    level: float = 0.95,
    test: str = "t",
) -> Dict[str, Any]:
    """How much `metric` differs between the levels of the parameter `between` in a results
    file, every other parameter held equal (``syncsweep compare``): for each pair of levels A,
    B the mean and median of A - B, an interval at `level` ("ci": Student's t on the pair
    differences with `paired_on`, e.g. "sweep.replicate" on a sweep with
    ``initial.seed_by = "replicate"``; Welch's t with each cell's mean taken out without it),
    the two-sided "p" of `test` ("t", or "wilcoxon": the signed-rank test on the pair
    differences, Mann-Whitney's U unpaired; exact, permutation or normal as SciPy chooses,
    said in "p_method") and "p_holm" (Holm's adjustment over the pairs), n, the cells that
    hold both, and the share of differences each level wins (lower is better unless
    `higher_is_better`). Returns the dict ``syncsweep compare --json`` prints."""
    import json

    return json.loads(
        _native.compare(os.fspath(path), metric, between, paired_on, bool(higher_is_better),
                        float(level), test)
    )


def optimize(
    sweep: Sweep,
    *,
    out: Union[str, "os.PathLike[str]"],
    engine: str = "auto",
    adapter: Optional[str] = None,
    threads: Optional[int] = None,
    resume: bool = False,
    force: bool = False,
    allow_mixed: bool = False,
    validate: Optional[int] = None,
    best: Optional[Union[str, "os.PathLike[str]"]] = None,
    best_draws: str = "search",
    front: Optional[Union[str, "os.PathLike[str]"]] = None,
    shard: Optional[str] = None,
    strict: bool = False,
) -> Dict[str, Any]:
    """Search a sweep's ranges without steps for the best candidate (``syncsweep optimize``),
    or, with several objectives, for each search's Pareto front.

    sweep: a search (a path, TOML text or dict with an ``[optimize]`` table: ``minimize`` or
        ``maximize`` a metric or a list of them (or ``objectives``), ``subject_to``,
        ``chance``, ``method`` cmaes/nsga2/random/sobol, ``population``, ``generations`` or
        ``budget``, ``draws``, ``aggregate``, ``seed``, ``reference``, ``reference_point``).
        Its lists and stepped ranges are grid axes: one search per grid point.
    out: the evaluations file (one row per candidate and draw, CSV or Parquet), which is also
        the checkpoint: ``resume=True`` continues a search an earlier call left there.
    force: overwrite an existing ``out`` (and ``best``).
    validate: re-run each best candidate (and ``[optimize] reference``) on this many draws
        the search never saw.
    best: also write a sweep file pinned to the best candidates, which ``run`` reproduces.
    best_draws: "search" (the search's own draws) or "validate" (the held-out draws of
        ``validate``, each search's reference after its best: the validation file's rows).
    front: with several objectives, also write each search's front there (CSV or Parquet),
        and return it as ``"front"``.
    shard: run one shard of the grid of searches, a contiguous block of them numbered as in
        the whole grid: "K/N" (0-based K), "N" (K from SLURM_ARRAY_TASK_ID or
        JOB_COMPLETION_INDEX) or "auto"; ``syncsweep merge`` joins the shards' files (the
        evaluations, validation and front) into the unsharded run's.

    Returns ``{"evaluations": pyarrow.Table, "best": [dict per search], "engine": str,
    "summary": str}`` (and, with ``validate``, ``"validation"``: the held-out rows, the file
    ``OUT.validate.EXT`` as ``read`` gives it); each best has its ``search``, ``generation``, ``candidate``,
    ``values`` (search key -> value), ``grid_point``, ``objective``, ``feasible``,
    ``violation`` and, with ``validate``, ``validated`` / ``reference`` objectives and
    ``validated_constraints`` / ``reference_constraints``: per constraint, a dict of the
    held-out draws that kept it (``held`` of ``draws``), its ``share`` and the share's Wilson
    95 % interval (``wilson_lo``, ``wilson_hi``). With several objectives ``best`` holds
    every point of each search's front (``objectives``: metric -> aggregate), and
    ``"volumes"`` per search its hypervolume after each generation and the corner it is
    measured from (``{"search", "reference", "per_generation"}``).
    """
    kind, payload = _sweep_source(sweep)
    why, bests, summary, validation, volumes = _native.optimize(
        (kind, payload, bool(strict)),
        os.fspath(out),
        (engine, adapter, _count("threads", threads)),
        (bool(resume), bool(force), bool(allow_mixed)),
        None if validate is None else _count("validate", validate),
        None if best is None else (os.fspath(best), best_draws),
        None if front is None else os.fspath(front),
        shard,
    )
    result = {"evaluations": read(out), "best": bests, "engine": why, "summary": summary}
    if validation is not None:
        result["validation"] = read(validation)
    if volumes:
        result["volumes"] = [
            {"search": s, "reference": r, "per_generation": v} for s, r, v in volumes
        ]
    if front is not None:
        result["front"] = read(front)
    return result


def sensitivity(
    sweep: Sweep,
    *,
    out: Union[str, "os.PathLike[str]"],
    indices: Optional[Union[str, "os.PathLike[str]"]] = None,
    engine: str = "auto",
    adapter: Optional[str] = None,
    threads: Optional[int] = None,
    shard: Optional[str] = None,
    resume: bool = False,
    force: bool = False,
    allow_mixed: bool = False,
    progress: Union[None, bool, Callable[[int, int], Any]] = None,
    strict: bool = False,
) -> Dict[str, Any]:
    """Which factors move each metric (``syncsweep sensitivity``): Sobol' indices or Morris's
    screening over a sweep's ranges without steps, one analysis per grid point.

    sweep: a sensitivity analysis (a path, TOML text or dict with a ``[sensitivity]`` table:
        ``method`` sobol/morris, ``samples`` (sobol), ``second_order``, ``trajectories`` and
        ``levels`` (morris), ``metrics``, ``seed``, ``bootstrap``, ``level``, ``drop``).
    out: the samples file (CSV or Parquet), one row per network in SALib's sample order, as
        ``run`` writes rows: ``resume=True`` continues it, ``shard`` runs a block of it.
    indices: also compute the indices once every row is in ``out`` and write them there
        (CSV or Parquet); refused with ``shard`` (merge the shards, then call again with
        ``resume=True``).
    force: overwrite an existing ``out`` and ``indices``.

    Returns ``{"samples": pyarrow.Table, "indices": pyarrow.Table (with indices), "notes":
    [str], "ranking": [str], "engine": str, "summary": str}``: ``notes`` says which base
    samples were left out (``drop = "base_sample"``) and which metrics could not be analysed,
    ``ranking`` per grid point and metric the factors by total order (Morris: ``mu_star``).
    Rows that are not ``ok`` refuse the analysis (SweepError naming each grid point's count;
    the samples stay in ``out``) unless ``drop = "base_sample"``.
    """
    kind, payload = _sweep_source(sweep)
    tell, close = _progress(progress)
    try:
        why, summary, notes, ranking = _native.sensitivity(
            (kind, payload, bool(strict)),
            os.fspath(out),
            None if indices is None else os.fspath(indices),
            (engine, adapter, _count("threads", threads)),
            shard,
            (bool(resume), bool(force), bool(allow_mixed)),
            tell,
        )
    finally:
        if close is not None:
            close()
    result = {
        "samples": read(out),
        "notes": notes,
        "ranking": ranking,
        "engine": why,
        "summary": summary,
    }
    if indices is not None:
        result["indices"] = read(indices)
    return result


def keys() -> List[Dict[str, Any]]:
    """The key catalogue (``syncsweep keys``): one dict per key with its name, column type,
    what it accepts, default (None: unset), unit (``"1/s^2"``, ``"N m"``; ``"1"`` for a ratio,
    ``""`` for names, choices and seeds) and meaning. Keys of the ``[[robot_gains]]``,
    ``[[robot_plant]]`` and ``[[disturbance]]`` tables are listed as their first table's
    (``robot_gains1.kp``)."""
    return _native.keys()


def devices() -> Dict[str, Any]:
    """The CPU's vector instructions and the GPU adapters wgpu finds (``syncsweep devices``),
    and which engine ``engine="auto"`` would take."""
    return _native.devices()


def check(seed: Optional[int] = None, adapter: Optional[str] = None) -> Dict[str, Any]:
    """Run every GPU kernel against the CPU reference on fresh random inputs
    (``syncsweep check``): ``{"passed": bool, "seed": int, "report": str}``. Raises
    EngineError where no GPU adapter exists."""
    if seed is None:
        import time

        seed = time.time_ns() & ((1 << 63) - 1)
    passed, report = _native.check(int(seed), adapter)
    return {"passed": passed, "seed": int(seed), "report": report}
