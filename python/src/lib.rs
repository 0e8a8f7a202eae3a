//! `syncsweep._native`: the engine in-process for the Python package (`python/python/syncsweep`
//! wraps it). Rows come back as Arrow record batches through the Arrow C data interface
//! (`__arrow_c_array__`), built from the engine's typed values ([`syncsweep::output::batch`]),
//! never through text. The GIL is released while an engine runs.

use arrow_array::{
    Array, ArrayRef, BooleanArray, DictionaryArray, Float64Array, Int32Array, Int64Array,
    RecordBatch, StringArray, StructArray,
};
use arrow_buffer::NullBuffer;
use arrow_schema::{DataType, Field, Schema};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyCapsule, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use syncsweep::engine::EngineChoice;
use syncsweep::output::batch::{ColumnData, RowBatch};
use syncsweep::output::csv::FileTag;
use syncsweep::output::schema::{column_type, ColumnType};
use syncsweep::runner::{run_sweep_with, RunHooks, RunOptions, Shard};
use syncsweep::sweep::{Sweep, Value};
use syncsweep::Error;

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
    EngineError,
    PyRuntimeError,
    "The engine asked for cannot run here (no GPU adapter, a tolerance below the GPU's f32 floor, threads)."
);

/// The library's error as the Python exception of its kind, with the CLI's message.
fn py_err(e: Error) -> PyErr {
    // The CLI's message, with the options spelt as this package's arguments.
    let msg = e
        .to_string()
        .replace("--resume", "resume=True")
        .replace("--force", "force=True")
        .replace("--allow-mixed", "allow_mixed=True")
        .replace("--shard", "shard")
        .replace("--engine gpu", "engine=\"gpu\"");
    match e {
        Error::Spec(_) | Error::Coupling(_) | Error::Invalid(_) => SweepError::new_err(msg),
        Error::Results(_) | Error::Refused(_) => ResultsError::new_err(msg),
        Error::Io { .. } => PyOSError::new_err(msg),
        Error::Gpu(_) | Error::Unavailable(_) => EngineError::new_err(msg),
        _ => PyRuntimeError::new_err(msg),
    }
}

/// A record batch handed to Python by the Arrow PyCapsule interface: `pyarrow.record_batch(b)`
/// takes it without copying.
#[pyclass(module = "syncsweep._native", frozen)]
struct ArrowBatch {
    batch: RecordBatch,
}

#[pymethods]
impl ArrowBatch {
    /// The Arrow C data interface: `(schema capsule, array capsule)`.
    #[pyo3(signature = (requested_schema=None))]
    fn __arrow_c_array__<'py>(
        &self,
        py: Python<'py>,
        requested_schema: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let _ = requested_schema; // the batch is given in its own schema
        let data = StructArray::from(self.batch.clone()).to_data();
        let array = arrow_array::ffi::FFI_ArrowArray::new(&data);
        // A struct schema whose fields are the columns, with the table's metadata.
        let schema = arrow_schema::ffi::FFI_ArrowSchema::try_from(self.batch.schema().as_ref())
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        let s = PyCapsule::new_with_value(py, schema, c"arrow_schema")?;
        let a = PyCapsule::new_with_value(py, array, c"arrow_array")?;
        PyTuple::new(py, [s.into_any(), a.into_any()])
    }

    /// Rows.
    #[getter]
    fn num_rows(&self) -> usize {
        self.batch.num_rows()
    }
}

/// The Arrow type of a results column.
fn arrow_type(ty: ColumnType) -> DataType {
    match ty {
        ColumnType::Int64 => DataType::Int64,
        ColumnType::Float64 => DataType::Float64,
        ColumnType::Bool => DataType::Boolean,
        ColumnType::Name => {
            DataType::Dictionary(Box::new(DataType::Int32), Box::new(DataType::Utf8))
        }
        ColumnType::Text => DataType::Utf8,
    }
}

fn nulls(valid: &[bool]) -> Option<NullBuffer> {
    valid
        .iter()
        .any(|v| !v)
        .then(|| NullBuffer::from(valid.to_vec()))
}

/// One typed column as an Arrow array; the values move into Arrow's buffers, not copied.
fn arrow_column(ty: ColumnType, c: ColumnData) -> ArrayRef {
    match c {
        ColumnData::Int64 { values, valid } => {
            Arc::new(Int64Array::new(values.into(), nulls(&valid)))
        }
        ColumnData::Float64 { values, valid } => {
            Arc::new(Float64Array::new(values.into(), nulls(&valid)))
        }
        ColumnData::Bool { values, valid } => {
            Arc::new(BooleanArray::new(values.as_slice().into(), nulls(&valid)))
        }
        ColumnData::Strings {
            dict, keys, valid, ..
        } => {
            if ty == ColumnType::Name {
                let k: Vec<i32> = keys.into_iter().map(|k| k as i32).collect();
                let keys = Int32Array::new(k.into(), nulls(&valid));
                let values = StringArray::from_iter_values(dict.iter());
                Arc::new(
                    DictionaryArray::try_new(keys, Arc::new(values))
                        .expect("keys index the dictionary"),
                )
            } else {
                Arc::new(StringArray::from_iter(
                    keys.iter()
                        .zip(&valid)
                        .map(|(&k, &ok)| ok.then(|| dict[k as usize].as_str())),
                ))
            }
        }
    }
}

/// The Arrow schema of `batch`'s columns, with `metadata`.
fn arrow_schema(batch: &RowBatch, metadata: &HashMap<String, String>) -> Arc<Schema> {
    let fields: Vec<Field> = batch
        .schema
        .iter()
        .map(|c| Field::new(&c.name, arrow_type(c.ty), true))
        .collect();
    Arc::new(Schema::new(fields).with_metadata(metadata.clone()))
}

/// `batch` as an Arrow record batch of `schema` (its values moved, not copied).
fn record_batch(batch: RowBatch, schema: &Arc<Schema>) -> PyResult<ArrowBatch> {
    let cols: Vec<ArrayRef> = batch
        .schema
        .iter()
        .zip(batch.columns)
        .map(|(c, d)| arrow_column(c.ty, d))
        .collect();
    let batch = RecordBatch::try_new(schema.clone(), cols)
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(ArrowBatch { batch })
}

/// The metadata of a results table: the identity line and the run records, under the keys
/// the Parquet files use.
fn metadata(comments: &[String]) -> HashMap<String, String> {
    let tag = comments
        .first()
        .map(|l| l.trim_end().to_string())
        .unwrap_or_default();
    let runs: Vec<&str> = comments.iter().skip(1).map(|l| l.trim_end()).collect();
    HashMap::from([
        ("syncsweep.tag".to_string(), tag),
        ("syncsweep.runs".to_string(), runs.join("\n")),
    ])
}

/// A Python value of a sweep dict as TOML.
fn toml_value(v: &Bound<'_, PyAny>, at: &str) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract().map_err(|_| {
            SweepError::new_err(format!("{at}: an integer too large for a sweep file"))
        })?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    // NumPy's and other integer types: whatever `operator.index` takes.
    if v.hasattr("__index__")? {
        if let Ok(i) = v.extract::<i64>() {
            return Ok(toml::Value::Integer(i));
        }
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(toml::Value::String(s.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            let k: String = k.extract().map_err(|_| {
                SweepError::new_err(format!("{at}: keys of a sweep dict are strings"))
            })?;
            let here = if at.is_empty() {
                k.clone()
            } else {
                format!("{at}.{k}")
            };
            t.insert(k, toml_value(&x, &here)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if let Ok(items) = v.try_iter() {
        if !v.is_instance_of::<PyString>() {
            let mut a = Vec::new();
            for (i, x) in items.enumerate() {
                a.push(toml_value(&x?, &format!("{at}[{i}]"))?);
            }
            return Ok(toml::Value::Array(a));
        }
    }
    Err(SweepError::new_err(format!(
        "{at}: {} is not a sweep value; expected a number, a string, a bool, a list or a dict",
        v.get_type().name()?
    )))
}

/// Reads a sweep: `kind` is `path` (a file), `toml` (the text of one) or `dict`.
fn load(kind: &str, sweep: &Bound<'_, PyAny>) -> PyResult<Sweep> {
    load_text(kind, sweep).map(|(s, _)| s)
}

/// [`load`], with the sweep's TOML text.
fn load_text(kind: &str, sweep: &Bound<'_, PyAny>) -> PyResult<(Sweep, String)> {
    let (text, label) = match kind {
        "path" => {
            let p: PathBuf = sweep.extract()?;
            // The file's own error (a SweepError naming it) where it cannot be read.
            let s = Sweep::from_file(&p).map_err(|e| py_err(e.into()))?;
            let text = std::fs::read_to_string(&p).map_err(|e| {
                py_err(Error::Io {
                    what: format!("{}: cannot read the sweep file", p.display()),
                    source: e,
                })
            })?;
            return Ok((s, text));
        }
        "toml" => (sweep.extract()?, "<toml string>".to_string()),
        "dict" => {
            let table = match toml_value(sweep, "")? {
                toml::Value::Table(t) => t,
                _ => return Err(SweepError::new_err("a sweep dict must be a dict")),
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
    let s = Sweep::from_toml_str(&text, &label).map_err(|e| py_err(e.into()))?;
    Ok((s, text))
}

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

/// Runs a sweep; returns the record batches (empty with `out`, whose file the caller reads),
/// the line that says which engine and why, and the run's summary line.
#[pyfunction]
#[pyo3(signature = (kind, sweep, engine, adapter, threads, shard, out, resume, force, allow_mixed, progress))]
#[allow(clippy::too_many_arguments)]
fn run(
    py: Python<'_>,
    kind: &str,
    sweep: &Bound<'_, PyAny>,
    engine: &str,
    adapter: Option<String>,
    threads: usize,
    shard: Option<String>,
    out: Option<PathBuf>,
    resume: bool,
    force: bool,
    allow_mixed: bool,
    progress: Option<Py<PyAny>>,
) -> PyResult<(Vec<ArrowBatch>, String, String, bool)> {
    let sweep = load(kind, sweep)?;
    let shard = shard
        .map(|s| Shard::parse(&s, &|v| std::env::var(v).ok()))
        .transpose()
        .map_err(py_err)?;
    let choice = choice(engine)?;
    if resume && force {
        return Err(SweepError::new_err(
            "resume=True and force=True contradict each other",
        ));
    }
    if resume && out.is_none() {
        return Err(SweepError::new_err(
            "resume=True needs out= (the file to continue)",
        ));
    }
    let collect = out.is_none();
    let opts = RunOptions {
        out,
        shard,
        resume,
        quiet: true,
        force,
        allow_mixed,
        started: Some(std::time::Instant::now()),
    };
    let outcome = py.detach(|| -> Result<_, Error> {
        let (engine, why) =
            syncsweep::runner::engine_for(&sweep, choice, adapter.as_deref(), threads)?;
        // One batch for the whole run: its string columns share one dictionary.
        // One batch for the whole run, reserved at its size: its string columns share one
        // dictionary, and a million rows cost one copy, not a copy per doubling.
        let mut rows: Option<RowBatch> = None;
        let todo = opts.shard.map_or(sweep.rows(), |s| {
            let (a, b) = s.range(sweep.rows());
            b - a
        }) as usize;
        let mut keep = |b: RowBatch| -> syncsweep::Result<()> {
            match &mut rows {
                None if b.len() == todo => rows = Some(b),
                None => {
                    let mut all = RowBatch::with_capacity(&b.schema, todo);
                    all.append_rows(&b, 0..b.len());
                    rows = Some(all);
                }
                Some(all) => all.append_rows(&b, 0..b.len()),
            }
            Ok(())
        };
        let mut stop: Option<PyErr> = None;
        let mut tell = |done: u64, total: u64| -> bool {
            Python::attach(|py| {
                if let Err(e) = py.check_signals() {
                    stop = Some(e);
                    return false;
                }
                if let Some(f) = &progress {
                    if let Err(e) = f.call1(py, (done, total)) {
                        stop = Some(e);
                        return false;
                    }
                }
                true
            })
        };
        let report = run_sweep_with(
            &sweep,
            &engine,
            &opts,
            RunHooks {
                rows: if collect { Some(&mut keep) } else { None },
                progress: Some(&mut tell),
                no_stdout: true,
            },
        )?;
        let (start, end) = opts
            .shard
            .map_or((0, sweep.rows()), |s| s.range(sweep.rows()));
        let comments = vec![
            FileTag::new(&sweep, start, end, engine.maker()).line(),
            engine.run_record(&sweep.file, (start, end)).line(),
        ];
        Ok((
            rows,
            why,
            report.summary_line(&engine),
            report.interrupted,
            stop,
            comments,
        ))
    });
    let (rows, why, summary, interrupted, stop, comments) = outcome.map_err(py_err)?;
    if let Some(e) = stop {
        if e.is_instance_of::<PyKeyboardInterrupt>(py) {
            return Err(PyKeyboardInterrupt::new_err(if collect {
                "interrupted: the rows of this call are lost (pass out= to keep finished rows)"
            } else {
                "interrupted: every finished row is written; run again with resume=True to continue"
            }));
        }
        return Err(e);
    }
    if interrupted {
        return Err(PyKeyboardInterrupt::new_err(
            "interrupted: every finished row is written; run again with resume=True to continue",
        ));
    }
    let rows =
        rows.unwrap_or_else(|| RowBatch::new(&syncsweep::output::schema::sweep_schema(&sweep)));
    let schema = arrow_schema(&rows, &metadata(&comments));
    let batches = if collect {
        vec![record_batch(rows, &schema)?]
    } else {
        Vec::new()
    };
    Ok((batches, why, summary, false))
}

/// Runs a search (`syncsweep optimize`) into `out`; returns the engine line, each search's
/// best as a dict, the summary line and, with `pin`, the pinned sweep file's text.
#[pyfunction]
#[pyo3(signature = (kind, sweep, out, engine, adapter, threads, resume, force, allow_mixed, validate, pin))]
#[allow(clippy::too_many_arguments)]
fn optimize<'py>(
    py: Python<'py>,
    kind: &str,
    sweep: &Bound<'py, PyAny>,
    out: PathBuf,
    engine: &str,
    adapter: Option<String>,
    threads: usize,
    resume: bool,
    force: bool,
    allow_mixed: bool,
    validate: Option<usize>,
    pin: bool,
) -> PyResult<(String, Bound<'py, PyList>, String, Option<String>)> {
    use syncsweep::optimize::{best_sweep_file, dimensions, OptimizeOptions};
    let (sweep, text) = load_text(kind, sweep)?;
    let choice = choice(engine)?;
    if resume && force {
        return Err(SweepError::new_err(
            "resume=True and force=True contradict each other",
        ));
    }
    if validate == Some(0) {
        return Err(SweepError::new_err(
            "validate=0: give at least one held-out draw",
        ));
    }
    let opts = OptimizeOptions {
        out,
        resume,
        force,
        allow_mixed,
        quiet: true,
        validate,
    };
    let mut stop: Option<PyErr> = None;
    let (why, report, summary, pinned) = py
        .detach(|| -> Result<_, Error> {
            let (engine, why) =
                syncsweep::runner::engine_for(&sweep, choice, adapter.as_deref(), threads)?;
            // Ctrl-C stops the search after the generation in flight, as on the CLI.
            let mut go_on = |_: u64, _: u64| {
                Python::attach(|py| match py.check_signals() {
                    Ok(()) => true,
                    Err(e) => {
                        stop = Some(e);
                        false
                    }
                })
            };
            let report = syncsweep::optimize::optimize_with(&sweep, &engine, &opts, &mut go_on)?;
            let pinned = if pin {
                Some(best_sweep_file(&sweep, &text, &report)?)
            } else {
                None
            };
            let summary = report.summary_line(&engine);
            Ok((why, report, summary, pinned))
        })
        .map_err(py_err)?;
    if let Some(e) = stop {
        if e.is_instance_of::<PyKeyboardInterrupt>(py) {
            return Err(PyKeyboardInterrupt::new_err(
                "interrupted: every finished generation is written; run again with resume=True \
                 to continue",
            ));
        }
        return Err(e);
    }
    let dims = dimensions(&sweep);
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
        d.set_item("objective", b.objective)?;
        d.set_item("feasible", b.rank.feasible)?;
        d.set_item("violation", b.rank.violation)?;
        d.set_item("validated", b.validated.map(|v| v.0))?;
        d.set_item("validated_feasible", b.validated.map(|v| v.1))?;
        d.set_item("reference", b.reference.map(|v| v.0))?;
        d.set_item("reference_feasible", b.reference.map(|v| v.1))?;
        best.append(d)?;
    }
    Ok((why, best, summary, pinned))
}

/// A results CSV as one record batch, its columns typed by their names.
#[pyfunction]
fn read_csv(py: Python<'_>, path: PathBuf) -> PyResult<ArrowBatch> {
    read_with(py, &path, syncsweep::output::results::read_csv_batch)
}

/// The rows so far of an interrupted Parquet run (its journal, `OUT.partial.rows`) as one
/// record batch.
#[pyfunction]
fn read_journal(py: Python<'_>, path: PathBuf) -> PyResult<ArrowBatch> {
    read_with(py, &path, syncsweep::output::results::read_journal_batch)
}

/// A reader of a file's rows as one batch, with its comment lines (identity, run records).
type BatchReader = fn(&Path) -> syncsweep::output::error::Result<(RowBatch, Vec<String>)>;

/// The file `path` read by `read` (the GIL released) as one record batch, its comment lines
/// in the schema's metadata.
fn read_with(py: Python<'_>, path: &Path, read: BatchReader) -> PyResult<ArrowBatch> {
    let (batch, comments) = py.detach(|| read(path)).map_err(|e| py_err(e.into()))?;
    let schema = arrow_schema(&batch, &metadata(&comments));
    record_batch(batch, &schema)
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

fn py_value<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Num(x) => x.into_pyobject(py)?.into_any(),
        Value::Int(i) => i.into_pyobject(py)?.into_any(),
        Value::Str(s) => s.into_pyobject(py)?.into_any(),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Matrix(m) => m.clone().into_pyobject(py)?.into_any(),
        Value::Unset => py.None().into_bound(py),
    })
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
    use syncsweep::engine::cpu::Isa;
    let (isa, available, adapters, why) = py.detach(|| {
        let isa = Isa::best();
        let available: Vec<String> = Isa::available().iter().map(|i| i.to_string()).collect();
        let adapters = syncsweep::engine::gpu::list_adapters();
        let probe = syncsweep::engine::gpu::best_adapter(None).map_err(|e| e.to_string());
        let (_, why) =
            syncsweep::engine::auto_choice(probe.as_ref().map_err(|e| e.as_str()), false);
        (isa, available, adapters, why)
    });
    let isa = isa.map_err(|e| py_err(e.into()))?;
    let d = PyDict::new(py);
    let cpu = PyDict::new(py);
    cpu.set_item(
        "threads",
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
    )?;
    cpu.set_item("vectors", isa.to_string())?;
    cpu.set_item("lanes", isa.lanes())?;
    cpu.set_item("available", available)?;
    d.set_item("cpu", cpu)?;
    let gpus = PyList::empty(py);
    for a in adapters {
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
    d.set_item("auto", why)?;
    Ok(d)
}

/// Runs every GPU kernel against the CPU reference on fresh random inputs: `(passed,
/// report)`.
#[pyfunction]
#[pyo3(signature = (seed, adapter=None))]
fn check(py: Python<'_>, seed: u64, adapter: Option<String>) -> PyResult<(bool, String)> {
    let out = py.detach(|| -> Result<(bool, String), Error> {
        let engine = syncsweep::engine::gpu::GpuEngine::new(adapter.as_deref())
            .map_err(|e| Error::from(e).context("check"))?;
        let report = syncsweep::check::check(&engine, seed);
        Ok((
            report.passed(),
            format!(
                "check: adapter {}, seed {seed}\n{report}",
                engine.adapter_summary()
            ),
        ))
    });
    out.map_err(py_err)
}

/// The time series of row `row` of a sweep as one record batch (columns as `syncsweep
/// trace` writes them), and the engine line.
#[pyfunction]
#[pyo3(signature = (kind, sweep, row, every, engine, adapter, threads))]
#[allow(clippy::too_many_arguments)]
fn trace(
    py: Python<'_>,
    kind: &str,
    sweep: &Bound<'_, PyAny>,
    row: u64,
    every: usize,
    engine: &str,
    adapter: Option<String>,
    threads: usize,
) -> PyResult<(ArrowBatch, String)> {
    let sweep = load(kind, sweep)?;
    if row >= sweep.rows() {
        return Err(SweepError::new_err(format!(
            "row={row}: {} has rows 0..{}",
            sweep.file,
            sweep.rows()
        )));
    }
    if every == 0 {
        return Err(SweepError::new_err("every must be at least 1"));
    }
    let choice = choice(engine)?;
    let out = py.detach(|| -> Result<_, Error> {
        let net = sweep.network(row)?;
        let (engine, why) =
            syncsweep::runner::engine_for(&sweep, choice, adapter.as_deref(), threads)?;
        let (trace, _) = engine.trace(&net, every)?;
        let single = engine.precision() == "f32";
        let batch = syncsweep::output::batch::trace_batch(&trace, single);
        let tag = FileTag::new(&sweep, row, row + 1, engine.maker())
            .line()
            .replacen("# syncsweep ", "# syncsweep trace ", 1);
        let comments = vec![tag, engine.run_record(&sweep.file, (row, row + 1)).line()];
        Ok((batch, comments, why))
    });
    let (batch, comments, why) = out.map_err(py_err)?;
    let schema = arrow_schema(&batch, &metadata(&comments));
    Ok((record_batch(batch, &schema)?, why))
}

/// `syncsweep compare`: the levels of `between` against each other in the results file
/// `path`; the comparison as the JSON the CLI's `--json` prints.
#[pyfunction]
#[pyo3(signature = (path, metric, between, paired_on=None, higher_is_better=false))]
fn compare(
    py: Python<'_>,
    path: PathBuf,
    metric: String,
    between: String,
    paired_on: Option<String>,
    higher_is_better: bool,
) -> PyResult<String> {
    use syncsweep::output::compare::{compare, CompareOptions};
    let opts = CompareOptions {
        metric,
        between,
        paired_on,
        higher_is_better,
    };
    py.detach(|| compare(&path, &opts))
        .map(|c| c.json())
        .map_err(|e| py_err(e.into()))
}

/// The native half of the `syncsweep` package.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SweepError", m.py().get_type::<SweepError>())?;
    m.add("ResultsError", m.py().get_type::<ResultsError>())?;
    m.add("EngineError", m.py().get_type::<EngineError>())?;
    m.add("__version__", syncsweep::output::VERSION)?;
    m.add("COMMIT", syncsweep::output::COMMIT)?;
    m.add_class::<ArrowBatch>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(read_csv, m)?)?;
    m.add_function(wrap_pyfunction!(read_journal, m)?)?;
    m.add_function(wrap_pyfunction!(column_types, m)?)?;
    m.add_function(wrap_pyfunction!(keys, m)?)?;
    m.add_function(wrap_pyfunction!(devices, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(trace, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(optimize, m)?)?;
    Ok(())
}
