//! `syncsweep._native`: the engine in-process for the Python package (`python/python/syncsweep`
//! wraps it). A thin binding: Python values become a sweep and options, the library runs them
//! and decides everything a command decides (refusals, resume, provenance), and its typed rows
//! come back as Arrow record batches ([`arrow`]). The GIL is released while an engine runs.

mod arrow;
mod values;

use arrow::{record_batch, ArrowBatch};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::{Path, PathBuf};
use syncsweep::engine::EngineChoice;
use syncsweep::output::error::OutputError;
use syncsweep::output::schema::{column_type, ColumnType};
use syncsweep::output::sink::{Policy, Target};
use syncsweep::runner::{run_sweep_with, RunHooks, RunOptions, Shard};
use syncsweep::sweep::Sweep;
use syncsweep::Error;
use values::{py_value, toml_value};

create_exception!(
    syncsweep,
    SweepError,
    PyValueError,
    "A sweep (file, TOML text or dict) or an argument holds what it may not; the message names the file, the key and what was expected."
);
create_exception!(
    syncsweep,
    ResultsError,
    PyException,
    "A results file syncsweep will not write or cannot read: an overwrite or a mix it refuses, a damaged file."
);
create_exception!(
    syncsweep,
    ColumnError,
    PyValueError,
    "A column asked for by name (a metric, a parameter) that the results file does not have; the message names it and the column it most likely meant."
);
create_exception!(
    syncsweep,
    SweepWarning,
    pyo3::exceptions::PyUserWarning,
    "A sweep file that is valid but most likely does not mean what it says (replicates that cannot differ, a push after the run, a key set twice for one robot); strict=True refuses it."
);
create_exception!(
    syncsweep,
    EngineError,
    PyRuntimeError,
    "The engine asked for cannot run here (no GPU adapter, a tolerance below the GPU's f32 floor, threads)."
);

/// The library's error as the Python exception of its kind, with the CLI's message (its
/// options spelt as this package's arguments).
pub(crate) fn py_err(e: impl Into<Error>) -> PyErr {
    let e = e.into();
    let msg = e
        .to_string()
        .replace("--resume", "resume=True")
        .replace("--force", "force=True")
        .replace("--allow-mixed", "allow_mixed=True")
        .replace("--shard", "shard")
        .replace("--indices", "indices=")
        .replace("--row", "row=")
        .replace("--every", "every")
        .replace("(-o)", "(out=)")
        .replace("--engine gpu", "engine=\"gpu\"");
    match e {
        Error::Spec(_) | Error::Coupling(_) | Error::Invalid(_) => SweepError::new_err(msg),
        // Arguments that do not go together.
        Error::Output(
            OutputError::ResumeWithoutFile | OutputError::ResumeAndForce | OutputError::NoInputs,
        ) => SweepError::new_err(msg),
        Error::Output(OutputError::Io { .. }) => PyOSError::new_err(msg),
        Error::Output(OutputError::NoColumn { .. }) => ColumnError::new_err(msg),
        Error::Output(_) => ResultsError::new_err(msg),
        Error::Engine(_) => EngineError::new_err(msg),
        _ => PyRuntimeError::new_err(msg),
    }
}

/// A sweep as Python gives it: `(kind, payload, strict)`, `kind` being `path` (a file), `toml`
/// (the text of one) or `dict`; `strict` refuses a sweep its lints warn of.
type Source<'py> = (String, Bound<'py, PyAny>, bool);

/// Reads a sweep, and its TOML text; its lints are `SweepWarning`s (or, `strict`, the first
/// a `SweepError`).
fn load(source: &Source<'_>) -> PyResult<(Sweep, String)> {
    let (sweep, text) = parse(source)?;
    let py = source.1.py();
    if let (true, Some(first)) = (source.2, sweep.lints.first()) {
        return Err(SweepError::new_err(format!(
            "{first} (refused: strict=True)"
        )));
    }
    for l in &sweep.lints {
        let category = py.get_type::<SweepWarning>();
        let msg = std::ffi::CString::new(l.to_string()).unwrap_or_default();
        PyErr::warn(py, &category, &msg, 2)?;
    }
    Ok((sweep, text))
}

/// Parses a sweep, and its TOML text.
fn parse((kind, sweep, _): &Source<'_>) -> PyResult<(Sweep, String)> {
    let (text, label) = match kind.as_str() {
        "path" => {
            let p: PathBuf = sweep.extract()?;
            // The file's own error (a SweepError naming it) where it cannot be read.
            let s = Sweep::from_file(&p).map_err(py_err)?;
            let text = std::fs::read_to_string(&p).map_err(|e| {
                py_err(Error::io(
                    format!("{}: cannot read the sweep file", p.display()),
                    e,
                ))
            })?;
            return Ok((s, text));
        }
        "toml" => (sweep.extract()?, "<toml string>".to_string()),
        "dict" => {
            let toml::Value::Table(table) = toml_value(sweep, "")? else {
                return Err(SweepError::new_err("a sweep dict must be a dict"));
            };
            let text = toml::to_string(&table)
                .map_err(|e| SweepError::new_err(format!("the sweep dict as TOML: {e}")))?;
            (text, "<dict>".to_string())
        }
        other => {
            return Err(PyValueError::new_err(format!(
                "unknown sweep kind {other:?}"
            )))
        }
    };
    let s = Sweep::from_toml_str(&text, &label).map_err(py_err)?;
    Ok((s, text))
}

/// The engine a name asks for.
fn choice(engine: &str) -> PyResult<EngineChoice> {
    match engine {
        "auto" => Ok(EngineChoice::Auto),
        "cpu" => Ok(EngineChoice::Cpu),
        "gpu" => Ok(EngineChoice::Gpu),
        other => Err(SweepError::new_err(format!(
            "engine={other:?}: expected \"auto\", \"cpu\" or \"gpu\""
        ))),
    }
}

/// Which engine, where and on how many threads: `(engine, adapter, threads)`.
type EngineArgs = (String, Option<String>, usize);

/// The engine of `args` fitted to `sweep` (a search's work counted as a search's; a
/// `shard`'s choice by the whole sweep's work, as on the CLI), and the line that says which
/// and why.
fn engine_of(
    sweep: &Sweep,
    args: &EngineArgs,
    shard: Option<Shard>,
) -> syncsweep::Result<(syncsweep::Engine, String)> {
    let c = choice(&args.0).map_err(|e| Error::Invalid(e.to_string()))?;
    let how = (args.1.as_deref(), args.2);
    match sweep.search {
        Some(_) => syncsweep::optimize::engine_for(sweep, c, how, shard),
        None => {
            let work = syncsweep::runner::Work::of_sweep(sweep).for_shard(shard);
            syncsweep::runner::engine_for_work(sweep, c, how, work)
        }
    }
}

/// The Ctrl-C a callback from the engine's thread saw, raised as the package says it.
fn interrupted(py: Python<'_>, stop: PyErr, what: &str) -> PyErr {
    if stop.is_instance_of::<PyKeyboardInterrupt>(py) {
        PyKeyboardInterrupt::new_err(format!("interrupted: {what}"))
    } else {
        stop
    }
}

/// How a call runs its rows into `target`: its shard (`"K/N"`, ...), its policy (`resume`,
/// `force`, `allow_mixed`), no bar (the caller's `progress` is told instead), started now.
fn run_options(
    target: Target,
    shard: Option<String>,
    policy: (bool, bool, bool),
) -> PyResult<RunOptions> {
    Ok(RunOptions {
        target,
        shard: shard
            .map(|s| Shard::parse(&s, &|v| std::env::var(v).ok()))
            .transpose()
            .map_err(py_err)?,
        policy: Policy::new(policy.0, policy.1, policy.2).map_err(py_err)?,
        quiet: true,
        started: Some(std::time::Instant::now()),
    })
}

/// The progress hook of a call: tells `progress` (done, total) after each chunk and checks
/// for Ctrl-C; an exception from either stops the run there, kept in `stop` to be raised.
fn telling<'a>(
    progress: &'a Option<Py<PyAny>>,
    stop: &'a mut Option<PyErr>,
) -> impl FnMut(u64, u64) -> bool + 'a {
    move |done, total| {
        Python::attach(|py| {
            let told = match progress {
                Some(f) => f.call1(py, (done, total)).map(|_| ()),
                None => Ok(()),
            };
            match py.check_signals().and(told) {
                Ok(()) => true,
                Err(e) => {
                    *stop = Some(e);
                    false
                }
            }
        })
    }
}

/// Runs a sweep; returns its rows (empty with `out`, whose file the caller reads), the line
/// that says which engine and why, and the run's summary line.
#[pyfunction]
#[pyo3(signature = (sweep, engine, shard, out, policy, progress))]
fn run(
    py: Python<'_>,
    sweep: Source<'_>,
    engine: EngineArgs,
    shard: Option<String>,
    out: Option<PathBuf>,
    policy: (bool, bool, bool),
    progress: Option<Py<PyAny>>,
) -> PyResult<(Vec<ArrowBatch>, String, String)> {
    let (sweep, _) = load(&sweep)?;
    let opts = run_options(out.map_or(Target::Memory, Target::File), shard, policy)?;
    let mut stop: Option<PyErr> = None;
    let outcome = py.detach(|| -> syncsweep::Result<_> {
        let (engine, why) = engine_of(&sweep, &engine, opts.shard)?;
        let mut tell = telling(&progress, &mut stop);
        let hooks = RunHooks {
            on_start: None,
            progress: Some(&mut tell),
        };
        let report = run_sweep_with(&sweep, &engine, &opts, hooks)?;
        Ok((report.summary_line(&engine), why, report))
    });
    let (summary, why, report) = outcome.map_err(py_err)?;
    let kept = match opts.target {
        Target::Memory => "the rows of this call are lost (pass out= to keep finished rows)",
        _ => "every finished row is written; run again with resume=True to continue",
    };
    if let Some(e) = stop {
        return Err(interrupted(py, e, kept));
    }
    if report.interrupted {
        return Err(PyKeyboardInterrupt::new_err(format!("interrupted: {kept}")));
    }
    let batches = match report.table {
        Some(rows) => vec![record_batch(rows, &report.comments)?],
        None => Vec::new(),
    };
    Ok((batches, why, summary))
}

/// Runs a search (`syncsweep optimize`) into `out`; returns the engine line, each search's
/// best (or every point of each search's front) as a dict, the summary line, the validation
/// file (with `validate`) and, for a search of several objectives, each search's hypervolume
/// per generation; with `best`, writes the pinned sweep file there, with `front` the front.
#[pyfunction]
#[pyo3(signature = (sweep, out, engine, policy, validate, best, front, shard))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn optimize<'py>(
    py: Python<'py>,
    sweep: Source<'py>,
    out: PathBuf,
    engine: EngineArgs,
    policy: (bool, bool, bool),
    validate: Option<usize>,
    best: Option<(PathBuf, String)>,
    front: Option<PathBuf>,
    shard: Option<String>,
) -> PyResult<(
    String,
    Bound<'py, PyList>,
    String,
    Option<PathBuf>,
    Vec<(u64, Option<Vec<f64>>, Vec<f64>)>,
)> {
    use syncsweep::optimize::{check_outputs, write_best_file, BestDraws, OptimizeOptions};
    let which = match best.as_ref().map(|b| b.1.as_str()) {
        None | Some("search") => BestDraws::Search,
        Some("validate") => BestDraws::Validate,
        Some(other) => {
            return Err(SweepError::new_err(format!(
                "best_draws={other:?}: expected \"search\" or \"validate\""
            )))
        }
    };
    let best = best.map(|b| b.0);
    let (sweep, text) = load(&sweep)?;
    let opts = OptimizeOptions {
        out,
        policy: Policy::new(policy.0, policy.1, policy.2).map_err(py_err)?,
        quiet: true,
        validate,
        front,
        shard: shard
            .map(|s| Shard::parse(&s, &|v| std::env::var(v).ok()))
            .transpose()
            .map_err(py_err)?,
    };
    check_outputs(&opts, best.as_deref()).map_err(py_err)?;
    let mut stop: Option<PyErr> = None;
    let (why, report, summary) = py
        .detach(|| -> syncsweep::Result<_> {
            let (engine, why) = engine_of(&sweep, &engine, opts.shard)?;
            // Ctrl-C stops the search after the generation in flight, as on the CLI.
            let mut go_on = |_: u64, _: u64| {
                Python::attach(|py| py.check_signals())
                    .map_err(|e| stop = Some(e))
                    .is_ok()
            };
            let report = syncsweep::optimize::optimize_with(&sweep, &engine, &opts, &mut go_on)?;
            if let Some(path) = &best {
                write_best_file(&sweep, &text, &report, (path, which))?;
            }
            Ok((why, report.clone(), report.summary_line(&engine)))
        })
        .map_err(py_err)?;
    if let Some(e) = stop {
        let kept = "every finished generation is written; run again with resume=True to continue";
        return Err(interrupted(py, e, kept));
    }
    let validation = report.validation.as_ref().map(|v| v.1.clone());
    let volumes = report
        .volumes
        .iter()
        .map(|v| (v.search, v.reference.clone(), v.per_generation.clone()))
        .collect();
    Ok((
        why,
        best_dicts(py, &sweep, &report)?,
        summary,
        validation,
        volumes,
    ))
}

/// Runs a sensitivity analysis (`syncsweep sensitivity`): its samples into `out` and, with
/// `indices`, the indices there; returns the engine line, the summary line, the notes (base
/// samples left out, metrics not analysed) and the ranking lines.
#[pyfunction]
#[pyo3(signature = (sweep, out, indices, engine, shard, policy, progress))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn sensitivity(
    py: Python<'_>,
    sweep: Source<'_>,
    out: PathBuf,
    indices: Option<PathBuf>,
    engine: EngineArgs,
    shard: Option<String>,
    policy: (bool, bool, bool),
    progress: Option<Py<PyAny>>,
) -> PyResult<(String, String, Vec<String>, Vec<String>)> {
    use syncsweep::sensitivity::{check_outputs, sensitivity_with, SensitivityOptions};
    let (sweep, _) = load(&sweep)?;
    let opts = SensitivityOptions {
        run: run_options(Target::File(out), shard, policy)?,
        indices,
    };
    check_outputs(&sweep, &opts).map_err(py_err)?;
    let mut stop: Option<PyErr> = None;
    let outcome = py.detach(|| -> syncsweep::Result<_> {
        let (engine, why) = engine_of(&sweep, &engine, opts.run.shard)?;
        let mut tell = telling(&progress, &mut stop);
        let hooks = RunHooks {
            on_start: None,
            progress: Some(&mut tell),
        };
        let report = sensitivity_with(&sweep, &engine, &opts, hooks)?;
        Ok((report.run.summary_line(&engine), why, report))
    });
    let (summary, why, report) = outcome.map_err(py_err)?;
    let kept = "every finished row is written; run again with resume=True to continue";
    if let Some(e) = stop {
        return Err(interrupted(py, e, kept));
    }
    if report.run.interrupted {
        return Err(PyKeyboardInterrupt::new_err(format!("interrupted: {kept}")));
    }
    let (notes, ranking) = report
        .analysis
        .map_or((Vec::new(), Vec::new()), |a| (a.notes, a.ranking));
    Ok((why, summary, notes, ranking))
}

/// Each search's best candidate as a dict.
fn best_dicts<'py>(
    py: Python<'py>,
    sweep: &Sweep,
    report: &syncsweep::optimize::OptimizeReport,
) -> PyResult<Bound<'py, PyList>> {
    let dims = syncsweep::optimize::dimensions(sweep);
    let best = PyList::empty(py);
    for b in &report.best {
        let d = PyDict::new(py);
        d.set_item("search", b.search)?;
        d.set_item("generation", b.generation)?;
        d.set_item("candidate", b.candidate)?;
        let values = PyDict::new(py);
        for (dim, v) in dims.iter().zip(&b.values) {
            values.set_item(&dim.name, *v)?;
        }
        d.set_item("values", values)?;
        let point = PyDict::new(py);
        for (i, p) in sweep.params.iter().enumerate() {
            if p.values.is_axis() {
                point.set_item(&p.def.name, b.params[i].to_string())?;
            }
        }
        d.set_item("grid_point", point)?;
        d.set_item("objective", b.objective())?;
        let objectives = PyDict::new(py);
        for (o, v) in report.spec.objectives.iter().zip(&b.objectives) {
            objectives.set_item(o.metric, *v)?;
        }
        d.set_item("objectives", objectives)?;
        d.set_item("feasible", b.rank.feasible)?;
        d.set_item("violation", b.rank.violation)?;
        for (name, held) in [("validated", &b.validated), ("reference", &b.reference)] {
            d.set_item(name, held.as_ref().map(|h| h.objectives[0]))?;
            if let Some(h) = held {
                let objectives = PyDict::new(py);
                for (o, v) in report.spec.objectives.iter().zip(&h.objectives) {
                    objectives.set_item(o.metric, *v)?;
                }
                d.set_item(format!("{name}_objectives"), objectives)?;
            }
            d.set_item(
                format!("{name}_feasible"),
                held.as_ref().map(|h| h.feasible),
            )?;
            d.set_item(
                format!("{name}_constraints"),
                held.as_ref()
                    .map(|h| held_constraints(py, &report.spec, h))
                    .transpose()?,
            )?;
        }
        best.append(d)?;
    }
    Ok(best)
}

/// Per constraint of a candidate held out: `{constraint, held, draws, share, wilson_lo,
/// wilson_hi}` (the share of the draws that held it and its Wilson 95 % interval).
fn held_constraints<'py>(
    py: Python<'py>,
    spec: &syncsweep::optimize::OptimizeSpec,
    h: &syncsweep::optimize::Held,
) -> PyResult<Bound<'py, PyList>> {
    let out = PyList::empty(py);
    for ((c, k), (share, (lo, hi))) in spec.subject_to.iter().zip(&h.held).zip(h.shares()) {
        let d = PyDict::new(py);
        d.set_item("constraint", &c.text)?;
        d.set_item("held", *k)?;
        d.set_item("draws", h.draws)?;
        d.set_item("share", share)?;
        d.set_item("wilson_lo", lo)?;
        d.set_item("wilson_hi", hi)?;
        out.append(d)?;
    }
    Ok(out)
}

/// A results file's rows as one record batch, its columns typed by their names: a CSV, or the
/// journal (`OUT.partial.rows`) of an interrupted Parquet run (the rows finished so far).
#[pyfunction]
fn read_rows(py: Python<'_>, path: PathBuf) -> PyResult<ArrowBatch> {
    use syncsweep::output::results::{read_csv_batch, read_journal_batch};
    let journal = path.to_string_lossy().ends_with(".partial.rows");
    let read = |p: &Path| match journal {
        true => read_journal_batch(p),
        false => read_csv_batch(p),
    };
    let (batch, comments) = py.detach(|| read(&path)).map_err(py_err)?;
    record_batch(batch, &comments)
}

/// The type of each named column (`int64`, `float64`, `bool`, `dictionary`, `string`;
/// `string` for a name the catalogue does not know).
#[pyfunction]
fn column_types(names: Vec<String>) -> Vec<&'static str> {
    names
        .iter()
        .map(|n| column_type(n).unwrap_or(ColumnType::Text).name())
        .collect()
}

/// The key catalogue: one dict per key (`name`, `type`, `accepts`, `default`, `unit`, `doc`);
/// keys of the `[[robot_gains]]`, `[[robot_plant]]` and `[[disturbance]]` tables as
/// `robot_gainsK.kp`, with K = 1.
#[pyfunction]
fn keys(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    use syncsweep::sweep::spec;
    let mut defs = spec::catalogue();
    defs.extend(spec::robot_gains_defs(1));
    defs.extend(spec::robot_plant_defs(1));
    defs.extend(spec::disturbance_defs(1));
    let list = PyList::empty(py);
    for d in defs {
        let e = PyDict::new(py);
        e.set_item("name", &d.name)?;
        e.set_item("type", ColumnType::of_kind(&d.kind).name())?;
        e.set_item("accepts", d.kind.expected())?;
        e.set_item("default", py_value(py, &d.default)?)?;
        e.set_item("doc", d.doc)?;
        e.set_item("unit", d.unit)?;
        list.append(e)?;
    }
    Ok(list)
}

/// The CPU's vector instructions and the GPU adapters wgpu finds, and what `auto` would pick.
#[pyfunction]
fn devices(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let found = py
        .detach(syncsweep::engine::Devices::probe)
        .map_err(py_err)?;
    let d = PyDict::new(py);
    let cpu = PyDict::new(py);
    cpu.set_item("threads", found.threads)?;
    cpu.set_item("vectors", found.isa.to_string())?;
    cpu.set_item("lanes", found.isa.lanes())?;
    let available: Vec<String> = found.available.iter().map(|i| i.to_string()).collect();
    cpu.set_item("available", available)?;
    d.set_item("cpu", cpu)?;
    let gpus = PyList::empty(py);
    for a in &found.adapters {
        let g = PyDict::new(py);
        g.set_item("name", &a.name)?;
        g.set_item("backend", &a.backend)?;
        g.set_item("device_type", &a.device_type)?;
        g.set_item("is_cpu", a.is_cpu)?;
        g.set_item("driver", &a.driver)?;
        g.set_item(
            "max_storage_buffer_binding_size",
            a.max_storage_buffer_binding_size,
        )?;
        g.set_item("max_buffer_size", a.max_buffer_size)?;
        gpus.append(g)?;
    }
    d.set_item("gpus", gpus)?;
    d.set_item("auto", &found.auto)?;
    Ok(d)
}

/// Runs every GPU kernel against the CPU reference on fresh random inputs: `(passed,
/// report)`.
#[pyfunction]
#[pyo3(signature = (seed, adapter=None))]
fn check(py: Python<'_>, seed: u64, adapter: Option<String>) -> PyResult<(bool, String)> {
    let out = py.detach(|| -> syncsweep::Result<(bool, String)> {
        let engine = syncsweep::engine::gpu::GpuEngine::new(adapter.as_deref())
            .map_err(|e| Error::from(e).context("check"))?;
        let report = syncsweep::check::check(&engine, seed);
        let text = format!(
            "check: adapter {}, seed {seed}\n{report}",
            engine.adapter_summary()
        );
        Ok((report.passed(), text))
    });
    out.map_err(py_err)
}

/// The time series of row `row` of a sweep as one record batch (columns as `syncsweep
/// trace` writes them), and the engine line.
#[pyfunction]
#[pyo3(signature = (sweep, row, every, engine))]
fn trace(
    py: Python<'_>,
    sweep: Source<'_>,
    row: u64,
    every: usize,
    engine: EngineArgs,
) -> PyResult<(ArrowBatch, String)> {
    let (sweep, _) = load(&sweep)?;
    syncsweep::runner::check_trace(&sweep, row, every).map_err(py_err)?;
    let out = py.detach(|| -> syncsweep::Result<_> {
        let (engine, why) = engine_of(&sweep, &engine, None)?;
        let run = syncsweep::runner::trace_row(&sweep, &engine, row, every)?;
        let single = engine.precision() == "f32";
        let batch = syncsweep::output::batch::trace_batch(&run.trace, single);
        Ok((batch, run.comments, why))
    });
    let (batch, comments, why) = out.map_err(py_err)?;
    Ok((record_batch(batch, &comments)?, why))
}

/// `syncsweep compare`: the levels of `between` against each other in the results file
/// `path`; the comparison as the JSON the CLI's `--json` prints.
#[pyfunction]
#[pyo3(signature = (path, metric, between, paired_on=None, higher_is_better=false, level=0.95, test="t"))]
#[allow(clippy::too_many_arguments)]
fn compare(
    py: Python<'_>,
    path: PathBuf,
    metric: String,
    between: String,
    paired_on: Option<String>,
    higher_is_better: bool,
    level: f64,
    test: &str,
) -> PyResult<String> {
    use syncsweep::output::compare::{compare, CompareOptions, Test};
    let test = match test {
        "t" => Test::T,
        "wilcoxon" => Test::Wilcoxon,
        other => {
            return Err(ResultsError::new_err(format!(
                "test={other:?}: expected \"t\" or \"wilcoxon\""
            )))
        }
    };
    let opts = CompareOptions {
        metric,
        between,
        paired_on,
        higher_is_better,
        level,
        test,
    };
    py.detach(|| compare(&path, &opts))
        .map(|c| c.json())
        .map_err(py_err)
}

/// What a comment line says: its kind (`identity`, `trace` or `run`) and its fields, the
/// numbers of `rows` and `threads` as integers and the ranges `a..b` as pairs; `None` for a
/// line of no known kind.
#[pyfunction]
fn comment_fields<'py>(py: Python<'py>, line: &str) -> PyResult<Option<Bound<'py, PyDict>>> {
    use syncsweep::output::{comment, CommentKind};
    let Some((kind, fields)) = comment(line) else {
        return Ok(None);
    };
    let d = PyDict::new(py);
    if kind == CommentKind::Trace {
        d.set_item("trace", true)?;
    }
    for (k, v) in fields {
        let range = v.split_once("..").and_then(|(a, b)| {
            let n = |s: &str| s.parse::<u64>().ok();
            Some((n(a)?, n(b)?))
        });
        match (k.as_str(), range, v.parse::<u64>()) {
            ("rows" | "block", Some(r), _) => d.set_item(k, r)?,
            ("rows" | "threads", None, Ok(n)) => d.set_item(k, n)?,
            _ => d.set_item(k, v)?,
        }
    }
    Ok(Some(d))
}

/// The native half of the `syncsweep` package.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SweepError", m.py().get_type::<SweepError>())?;
    m.add("ResultsError", m.py().get_type::<ResultsError>())?;
    m.add("EngineError", m.py().get_type::<EngineError>())?;
    m.add("ColumnError", m.py().get_type::<ColumnError>())?;
    m.add("SweepWarning", m.py().get_type::<SweepWarning>())?;
    m.add("__version__", syncsweep::output::VERSION)?;
    m.add("COMMIT", syncsweep::output::COMMIT)?;
    m.add_class::<ArrowBatch>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(read_rows, m)?)?;
    m.add_function(wrap_pyfunction!(column_types, m)?)?;
    m.add_function(wrap_pyfunction!(keys, m)?)?;
    m.add_function(wrap_pyfunction!(devices, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(trace, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(optimize, m)?)?;
    m.add_function(wrap_pyfunction!(sensitivity, m)?)?;
    m.add_function(wrap_pyfunction!(comment_fields, m)?)?;
    Ok(())
}
