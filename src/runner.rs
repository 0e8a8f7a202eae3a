//! Running a sweep: in chunks (memory stays flat however many rows), streaming rows to the
//! output in row order as chunks finish, with progress, interruption, shards and resume.

use crate::engine::Engine;
use crate::error::{Error, Result};
use crate::model::Method;
use crate::output::batch::RowBatch;
use crate::output::csv::{FileTag, RowFormat, StatusCounts};
use crate::output::error::Contents;
use crate::output::schema::sweep_schema;
use crate::output::sink::{Layout, Policy, Sink, Target};
use crate::sweep::{Sweep, Value};
use std::io::IsTerminal;
use std::time::Instant;

mod chunk;
use chunk::run_chunk;

pub use crate::interrupt::install_handler as install_interrupt_handler;

/// The engine `choice` asks for (`adapter`: a GPU adapter name filter; `threads`: CPU
/// threads, 0 for all cores), fitted to `sweep` (auto weighs its work, [`Work::of_sweep`], and
/// whether the GPU can run it), and the line that says which and why.
pub fn engine_for(
    sweep: &Sweep,
    choice: crate::engine::EngineChoice,
    adapter: Option<&str>,
    threads: usize,
) -> Result<(Engine, String)> {
    engine_for_work(sweep, choice, (adapter, threads), Work::of_sweep(sweep))
}

/// [`engine_for`], given the work (a search's, which counts its candidates and draws).
pub fn engine_for_work(
    sweep: &Sweep,
    choice: crate::engine::EngineChoice,
    (adapter, threads): (Option<&str>, usize),
    work: Work,
) -> Result<(Engine, String)> {
    let how = format!("{} robot-steps ({})", work.robot_steps, work.how);
    Ok(Engine::select(
        choice,
        adapter,
        threads,
        gpu_unfit(sweep).as_deref(),
        Some((work.robot_steps, how.as_str())),
    )?)
}

/// How much a run steps, for `--engine auto`: integrator steps times robots, and how they were
/// counted.
#[derive(Clone, Debug, PartialEq)]
pub struct Work {
    /// Robot-steps.
    pub robot_steps: u64,
    /// How they were counted (`over all 6 rows`, `estimated from 100,000 of 10,000,000 rows`).
    pub how: String,
}

/// Rows whose work [`Work::of_sweep`] adds up one by one; a larger sweep is counted from this
/// many rows spread over it.
const COUNTED_ROWS: u64 = 100_000;

impl Work {
    /// This work as a shard's engine choice reads it: the whole sweep's, so that every shard
    /// of a run (or of a grid of searches) takes the same engine and their files merge, and
    /// its line says so.
    pub fn for_shard(mut self, shard: Option<Shard>) -> Work {
        if let Some(s) = shard {
            self.how.push_str(&format!(
                "; the whole sweep's, for shard {}/{}, so that every shard takes the same engine",
                s.index, s.count
            ));
        }
        self
    }

    /// The work of every row of `sweep` (rows of other robot counts, steps or durations
    /// included): summed over its rows, or estimated from [`COUNTED_ROWS`] of them spread
    /// evenly over a larger sweep.
    pub fn of_sweep(sweep: &Sweep) -> Work {
        let rows = sweep.rows();
        let every = rows.div_ceil(COUNTED_ROWS).max(1);
        let (mut sum, mut counted) = (0u128, 0u64);
        let mut r = 0;
        while r < rows {
            sum += row_work(sweep, &sweep.assignment(r)) as u128;
            counted += 1;
            r += every;
        }
        let total = (sum * rows as u128 / counted.max(1) as u128).min(u64::MAX as u128) as u64;
        let how = if counted == rows {
            format!("over all {rows} rows")
        } else {
            format!("estimated from {counted} of {rows} rows")
        };
        Work {
            robot_steps: total,
            how,
        }
    }
}

/// The robot-steps of one row whose parameter values are `vals`: robots times its fixed steps
/// (for an adaptive method, its duration over `dt`, the step it starts with).
pub fn row_work(sweep: &Sweep, vals: &[Value]) -> u64 {
    use crate::sweep::Key;
    let value = |k: Key| sweep.key_index(k).map(|i| &vals[i]);
    let num = |k: Key| match value(k) {
        Some(Value::Num(x)) => *x,
        Some(Value::Int(i)) => *i as f64,
        _ => f64::NAN,
    };
    let robots = num(Key::NETWORK_ROBOTS).max(1.0);
    let stepping = crate::model::Stepping {
        method: match value(Key::INTEGRATOR_METHOD) {
            Some(Value::Str(m)) => Method::parse(m).unwrap_or(Method::Rk4),
            _ => Method::Rk4,
        },
        dt: num(Key::INTEGRATOR_DT),
        duration: num(Key::INTEGRATOR_DURATION),
        rtol: 0.0,
        atol: 0.0,
    };
    let steps = if stepping.method.is_adaptive() {
        (stepping.duration / stepping.dt).ceil().max(1.0)
    } else {
        stepping.fixed_steps() as f64
    };
    (robots * steps) as u64
}

/// Why the GPU engine cannot run some row of the sweep (an adaptive method's tolerance below
/// its f32 floor), if it cannot.
fn gpu_unfit(sweep: &Sweep) -> Option<String> {
    use crate::sweep::Key;
    let tolerance = |key: Key| sweep.lowest(&key.name()).unwrap_or(f64::INFINITY);
    Method::ALL
        .into_iter()
        .filter(|m| m.is_adaptive())
        .filter(|m| sweep.may_use(&Key::INTEGRATOR_METHOD.name(), &Value::Str(m.name())))
        .find_map(|m| {
            crate::engine::gpu::adaptive_unfit(
                m,
                tolerance(Key::INTEGRATOR_RTOL),
                tolerance(Key::INTEGRATOR_ATOL),
            )
        })
}

/// Shard `index` of `count`: a contiguous block of rows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// 0-based shard number.
    pub index: u64,
    /// Number of shards.
    pub count: u64,
}

impl Shard {
    /// Parses `K/N`, `N` (K from `SLURM_ARRAY_TASK_ID` or `JOB_COMPLETION_INDEX`) or `auto`
    /// (K as before, N from `SLURM_ARRAY_TASK_COUNT` or `SYNCSWEEP_SHARDS`).
    pub fn parse(spec: &str, env: &dyn Fn(&str) -> Option<String>) -> Result<Shard> {
        let bad = Error::Invalid;
        let env_index = || -> Result<u64> {
            for var in ["SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX"] {
                if let Some(v) = env(var) {
                    return v.trim().parse().map_err(|_| {
                        bad(format!("--shard: {var} = \"{v}\" is not a shard number"))
                    });
                }
            }
            Err(bad(format!("--shard {spec}: no shard number given and neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX is set")))
        };
        let num = |s: &str, what: &str| -> Result<u64> {
            s.trim().parse().map_err(|_| {
                bad(format!(
                    "--shard {spec}: {what} \"{s}\" is not a whole number"
                ))
            })
        };
        let (index, count) = if spec == "auto" {
            let mut count = None;
            for var in ["SLURM_ARRAY_TASK_COUNT", "SYNCSWEEP_SHARDS"] {
                if let Some(v) = env(var) {
                    count = Some(num(&v, var)?);
                    break;
                }
            }
            let count = count.ok_or_else(|| {
                bad(
                    "--shard auto: neither SLURM_ARRAY_TASK_COUNT nor SYNCSWEEP_SHARDS is set"
                        .into(),
                )
            })?;
            (env_index()?, count)
        } else if let Some((k, n)) = spec.split_once('/') {
            (num(k, "shard")?, num(n, "count")?)
        } else {
            let count: u64 = spec.trim().parse().map_err(|_| {
                bad(format!(
                    "--shard {spec}: expected K/N (shard K of N, K from 0 to N-1, e.g. 3/16), N \
                     (K from SLURM_ARRAY_TASK_ID or JOB_COMPLETION_INDEX) or auto"
                ))
            })?;
            (env_index()?, count)
        };
        if count == 0 || index >= count {
            return Err(bad(format!(
                "--shard: shard {index} of {count} does not exist (shards are 0..{count})"
            )));
        }
        Ok(Shard { index, count })
    }

    /// The rows of this shard of a sweep of `rows` rows.
    pub fn range(&self, rows: u64) -> (u64, u64) {
        let at = |k: u64| ((k as u128 * rows as u128) / self.count as u128) as u64;
        (at(self.index), at(self.index + 1))
    }
}

/// How to run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Where the rows go: a file, stdout, or memory (returned in [`RunReport::table`]).
    pub target: Target,
    /// Run only this shard.
    pub shard: Option<Shard>,
    /// What may happen to a file already there (`--resume`, `--force`, `--allow-mixed`).
    pub policy: Policy,
    /// No progress bar.
    pub quiet: bool,
    /// When the run began, for its `wall_s` and `setup_s`: the CLI sets it before it reads
    /// the sweep file and starts the engine (default: when [`run_sweep`] is called).
    pub started: Option<Instant>,
}

/// Told after each chunk the rows a run has done and has to do in all; returning `false`
/// stops the run there, as an interrupt does (every finished row written).
pub type Progress<'a> = dyn FnMut(u64, u64) -> bool + 'a;

/// What a caller hooks into a run.
#[derive(Default)]
pub struct RunHooks<'a> {
    /// Called once the output is open and checked, before the first chunk: the work starts
    /// (the CLI says which engine here, after any refusal).
    pub on_start: Option<&'a mut dyn FnMut()>,
    /// Told after each chunk ([`Progress`]).
    pub progress: Option<&'a mut Progress<'a>>,
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct RunReport {
    /// Rows written by this invocation.
    pub rows: u64,
    /// Rows skipped because `--resume` found them done.
    pub skipped: u64,
    /// Rows by status.
    pub counts: StatusCounts,
    /// Wall time of the whole run (s): from [`RunOptions::started`] to the last row written
    /// (and, for Parquet, the file finished).
    pub wall_s: f64,
    /// Set-up time within it (s): from the start to the first chunk (the sweep read, the
    /// engine started, the output opened or checked for `--resume`), plus the GPU pipeline
    /// compiles done while stepping.
    pub setup_s: f64,
    /// Stepping time within it (s): computing and writing the rows, pipeline compiles left
    /// out. `robot_steps_per_s` is over it.
    pub step_s: f64,
    /// Integrator steps times robots, summed over rows.
    pub robot_steps: u64,
    /// Stopped by a signal before the end.
    pub interrupted: bool,
    /// What the output records: its identity line and run records (without newlines).
    pub comments: Vec<String>,
    /// The rows of a run into [`Target::Memory`], typed.
    pub table: Option<RowBatch>,
}

impl RunReport {
    /// The one-line summary printed on stderr: rows by status, then the times (`wall_s` the
    /// whole run, `setup_s` and `step_s` within it) and `robot_steps_per_s` over `step_s`.
    pub fn summary_line(&self, engine: &Engine) -> String {
        format!(
            "summary: rows={} {} skipped={} wall_s={:.3} setup_s={:.3} step_s={:.3} robot_steps_per_s={:.4e} engine={} threads={}{}",
            self.rows,
            self.counts.describe(),
            self.skipped,
            self.wall_s,
            self.setup_s,
            self.step_s,
            self.robot_steps as f64 / self.step_s.max(1e-9),
            engine.name(),
            engine.threads(),
            if self.interrupted { " interrupted" } else { "" }
        )
    }
}

/// Runs `sweep` (or one shard of it) on `engine`, streaming rows into `opts.target` as
/// chunks finish ([`crate::output::sink`]: a CSV, a Parquet file and its journal, or memory).
pub fn run_sweep(sweep: &Sweep, engine: &Engine, opts: &RunOptions) -> Result<RunReport> {
    run_sweep_with(sweep, engine, opts, RunHooks::default())
}

/// [`run_sweep`], with `hooks` told when the work starts and after each chunk.
pub fn run_sweep_with(
    sweep: &Sweep,
    engine: &Engine,
    opts: &RunOptions,
    hooks: RunHooks,
) -> Result<RunReport> {
    if sweep.search.is_some() {
        return Err(crate::sweep::SpecError {
            file: sweep.file.clone(),
            key: "optimize".into(),
            row: None,
            msg: "this file is a search (it has [optimize]): run it with `syncsweep optimize`, \
                  or remove [optimize] and give its ranges `steps` or a sweep.design"
                .into(),
        }
        .into());
    }
    if sweep.sensitivity.is_some() {
        return Err(crate::sweep::SpecError {
            file: sweep.file.clone(),
            key: "sensitivity".into(),
            row: None,
            msg: "this file is a sensitivity analysis (it has [sensitivity]): run it with \
                  `syncsweep sensitivity`, which writes its samples and their indices"
                .into(),
        }
        .into());
    }
    run_rows(sweep, engine, opts, hooks, Contents::Rows)
}

/// [`run_sweep_with`] for any file of rows (`contents`: a sweep's rows, a sensitivity
/// analysis's samples), without its refusals.
pub(crate) fn run_rows(
    sweep: &Sweep,
    engine: &Engine,
    opts: &RunOptions,
    hooks: RunHooks,
    contents: Contents,
) -> Result<RunReport> {
    let RunHooks {
        on_start,
        mut progress,
    } = hooks;
    let started = opts.started.unwrap_or_else(Instant::now);
    if let Some(out) = opts
        .target
        .path()
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
    {
        return Err(Error::Invalid(format!(
            "-o {}: that is a sweep file's name; a results file is CSV (.csv) or Parquet \
             (.parquet, .pq)",
            out.display()
        )));
    }
    let (start, end) = opts
        .shard
        .map_or((0, sweep.rows()), |s| s.range(sweep.rows()));
    let layout = Layout::new(
        contents,
        FileTag::new(sweep, start, end, engine.maker()),
        sweep_schema(sweep),
        RowFormat::new(sweep, engine.precision()),
    );
    // On the engine's threads: a resumed journal's rows are encoded again.
    let mut sink = engine.install(|| Sink::open(opts.target.clone(), layout, opts.policy))?;
    let mut next = start + sink.done();
    let skipped = next - start;
    if next < end {
        let record = engine.run_record(&sweep.file, (next, end)).line();
        engine.install(|| sink.begin(sink.done(), Some(&record)))?;
    }
    let todo = end - next;
    if let Some(f) = on_start {
        f();
    }
    let bar = progress_bar(opts.quiet, todo);
    let t0 = Instant::now();
    let compiled_before = engine.compile_s();
    let mut counts = StatusCounts::default();
    let mut robot_steps: u64 = 0;
    let sizing = engine.chunking();
    let (min_chunk, max_chunk, target_s) = (sizing.min_rows, sizing.max_rows, sizing.target_s);
    let mut chunk = min_chunk.max(4 * engine.threads() as u64);
    let mut interrupted = false;
    while next < end {
        if crate::interrupt::requested() {
            interrupted = true;
            break;
        }
        let hi = (next + chunk).min(end);
        let tc = Instant::now();
        let done = run_chunk(sweep, engine, &mut sink, (next, hi))?;
        counts.add_counts(&done.counts);
        robot_steps += done.robot_steps;
        let rows = hi - next;
        next = hi;
        bar.inc(rows);
        if let Some(f) = progress.as_mut() {
            if !f(next - start - skipped, todo) {
                interrupted = next < end;
                break;
            }
        }
        let elapsed = t0.elapsed().as_secs_f64();
        bar.set_message(format!(
            "{:.3e} robot-steps/s  {}",
            robot_steps as f64 / elapsed.max(1e-9),
            engine.describe()
        ));
        let per_row = tc.elapsed().as_secs_f64() / rows as f64;
        chunk = ((target_s / per_row.max(1e-9)) as u64).clamp(min_chunk, max_chunk);
    }
    bar.finish_and_clear();
    // Compiles of pipeline variants met on the way count as set-up, not stepping.
    let compiles = engine.compile_s() - compiled_before;
    let step_s = (t0.elapsed().as_secs_f64() - compiles).max(0.0);
    let finished = if interrupted {
        sink.stop()?
    } else {
        // Its last row group and footer encoded on the engine's threads.
        engine.install(|| sink.finish())?
    };
    Ok(RunReport {
        rows: counts.total(),
        skipped,
        counts,
        wall_s: started.elapsed().as_secs_f64(),
        setup_s: t0.duration_since(started).as_secs_f64() + compiles,
        step_s,
        robot_steps,
        interrupted,
        comments: finished.comments,
        table: finished.batch,
    })
}

/// The progress bar on stderr, or a hidden one where nobody watches (`--quiet`, not a
/// terminal).
fn progress_bar(quiet: bool, todo: u64) -> indicatif::ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::new(todo);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:30} {pos}/{len} rows  {per_sec}  ETA {eta}  {msg}",
            )
            .expect("template"),
        );
        b
    }
}

/// The time series of one row of a sweep, with what made it.
#[derive(Clone, Debug)]
pub struct TraceRun {
    /// The samples.
    pub trace: crate::output::trace::Trace,
    /// The row's metrics.
    pub metrics: crate::physics::metrics::Metrics,
    /// What a trace file records of it: its identity line (`# syncsweep trace ...`) and run
    /// record, without newlines.
    pub comments: Vec<String>,
}

/// Refuses a trace `syncsweep trace` (or `syncsweep.trace`) cannot take: a row the sweep does
/// not have, `every = 0`, a search file (whose rows are not fixed until it runs).
pub fn check_trace(sweep: &Sweep, row: u64, every: usize) -> Result<()> {
    if sweep.search.is_some() {
        return Err(crate::sweep::SpecError {
            file: sweep.file.clone(),
            key: "optimize".into(),
            row: None,
            msg: "this file is a search (it has [optimize]), whose rows are the search's \
                  candidates: trace a file that pins them (`syncsweep optimize ... --best \
                  best.toml`, then `syncsweep trace best.toml --row N`)"
                .into(),
        }
        .into());
    }
    if row >= sweep.rows() {
        return Err(Error::Invalid(format!(
            "--row {row}: {} has rows 0..{}",
            sweep.file,
            sweep.rows()
        )));
    }
    if every == 0 {
        return Err(Error::Invalid("--every must be at least 1".into()));
    }
    Ok(())
}

/// Traces row `row` of `sweep` on `engine`, keeping every `every`-th sample (after
/// [`check_trace`]).
pub fn trace_row(sweep: &Sweep, engine: &Engine, row: u64, every: usize) -> Result<TraceRun> {
    check_trace(sweep, row, every)?;
    let net = sweep.network(row)?;
    let (trace, metrics) = engine.trace(&net, every)?;
    let tag = FileTag::new(sweep, row, row + 1, engine.maker());
    let record = engine.run_record(&sweep.file, (row, row + 1)).line();
    Ok(TraceRun {
        trace,
        metrics,
        comments: [tag.trace_line(), record]
            .iter()
            .map(|l| l.trim_end().to_string())
            .collect(),
    })
}
