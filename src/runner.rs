//! Running a sweep: in chunks (memory stays flat however many rows), streaming rows to the
//! output in row order as chunks finish, with progress, interruption, shards and resume.

use crate::engine::Engine;
use crate::error::{Error, Result};
use crate::model::Method;
use crate::output::batch::RowBatch;
use crate::output::csv::{header_line, FileTag, RowFormat, StatusCounts};
use crate::output::damage::{damaged, Damage};
use crate::output::error::IoContext;
use crate::output::schema::sweep_schema;
use crate::sweep::{Sweep, Value};
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, IsTerminal, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

mod chunk;
mod to_parquet;
use chunk::run_chunk;

pub use crate::interrupt::install_handler as install_interrupt_handler;

/// The engine `choice` asks for (`adapter`: a GPU adapter name filter; `threads`: CPU
/// threads, 0 for all cores), fitted to `sweep` (auto weighs its work and whether the GPU can
/// run it), and the line that says which and why.
pub fn engine_for(
    sweep: &Sweep,
    choice: crate::engine::EngineChoice,
    adapter: Option<&str>,
    threads: usize,
) -> Result<(Engine, String)> {
    Ok(Engine::select(
        choice,
        adapter,
        threads,
        gpu_unfit(sweep).as_deref(),
        work(sweep),
    )?)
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

/// The sweep's work in robot-steps, from its first row (rows of a sweep mostly share robots
/// and steps).
fn work(sweep: &Sweep) -> Option<u64> {
    sweep.network(0).ok().map(|n| {
        let steps = if n.stepping.method.is_adaptive() {
            (n.stepping.duration / n.stepping.dt).ceil() as u64
        } else {
            n.stepping.fixed_steps() as u64
        };
        sweep.rows().saturating_mul(n.robots() as u64 * steps)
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
    /// Output file; `None` writes to stdout.
    pub out: Option<PathBuf>,
    /// Run only this shard.
    pub shard: Option<Shard>,
    /// Continue into an existing output.
    pub resume: bool,
    /// No progress bar.
    pub quiet: bool,
    /// Overwrite an existing non-empty output.
    pub force: bool,
    /// Let `--resume` continue a file made by another version, engine or precision (the
    /// file's identity line records it).
    pub allow_mixed: bool,
    /// When the run began, for its `wall_s` and `setup_s`: the CLI sets it before it reads
    /// the sweep file and starts the engine (default: when [`run_sweep`] is called).
    pub started: Option<Instant>,
}

/// Given each chunk's rows as typed columns (the threads' pieces, in row order).
pub(crate) type RowsHook<'a> = dyn FnMut(RowBatch) -> Result<()> + 'a;

/// What a caller other than the CLI (the Python package) hooks into a run.
#[derive(Default)]
pub struct RunHooks<'a> {
    /// Receives each chunk's rows as typed columns, in row order, once they are written.
    pub rows: Option<&'a mut RowsHook<'a>>,
    /// Told after each chunk the rows this run has done and has to do in all; returning
    /// `false` stops the run there, as an interrupt does (every finished row written).
    pub progress: Option<&'a mut (dyn FnMut(u64, u64) -> bool + 'a)>,
    /// Without an output file, write the rows nowhere but to `rows` (not to stdout).
    pub no_stdout: bool,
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

/// Checks an existing output for `--resume`: same sweep and block, the same maker (unless
/// `allow_mixed`), every line complete. Truncates a torn last line and returns the next row to
/// compute and the file's identity line.
fn resume_point(
    path: &Path,
    tag: &FileTag,
    header: &str,
    allow_mixed: bool,
) -> Result<(u64, Option<FileTag>)> {
    let label = path.display();
    crate::output::damage::check_results_file(path).map_err(|e| e.context("--resume"))?;
    let mut f = OpenOptions::new()
        .read(true)
        .write(true)
        .open(path)
        .io(|| format!("--resume: cannot open {label}"))?;
    let mut reader = BufReader::new(&mut f);
    let mut line = String::new();
    let mut good_len: u64 = 0;
    let mut expect_row = tag.start;
    let mut n_line = 0;
    let mut found_tag = None;
    loop {
        line.clear();
        let n = reader
            .read_line(&mut line)
            .io(|| format!("--resume: reading {label}"))?;
        if n == 0 || !line.ends_with('\n') {
            break; // end, or a torn last line that the next write replaces
        }
        n_line += 1;
        match n_line {
            1 => {
                let what = "an output of this sweep and shard";
                found_tag = Some(tag.resumable(&line, &label.to_string(), what, allow_mixed)?);
            }
            2 => {
                if line != header {
                    return Err(Error::Refused(format!(
                        "--resume: {label} has other columns than this sweep writes"
                    )));
                }
            }
            _ if line.starts_with('#') => {}
            _ => {
                let row: u64 = line
                    .split(',')
                    .next()
                    .and_then(|s| s.parse().ok())
                    .ok_or_else(|| {
                        let bad = Damage::NoRowNumber { line: n_line };
                        Error::from(damaged(path, bad).context("--resume"))
                    })?;
                if row != expect_row {
                    return Err(Error::Refused(format!("--resume: {label}: line {n_line} holds row {row}, expected row {expect_row}")));
                }
                expect_row += 1;
            }
        }
        good_len += n as u64;
    }
    if n_line < 2 {
        // Not even a header: start over.
        f.set_len(0).io(|| format!("--resume: {label}"))?;
        return Ok((tag.start, None));
    }
    f.set_len(good_len)
        .io(|| format!("--resume: truncating {label}"))?;
    Ok((expect_row, found_tag))
}

/// Replaces the first line of `path` (through a temporary file and a rename, so that a crash
/// leaves the old file or the new one).
fn rewrite_first_line(path: &Path, first: &str) -> Result<()> {
    let label = path.display();
    let tmp = path.with_extension("rewrite.partial");
    let mut r = BufReader::new(File::open(path).io(|| label.to_string())?);
    let mut old = String::new();
    r.read_line(&mut old).io(|| label.to_string())?;
    let mut w = std::io::BufWriter::new(
        File::create(&tmp).io(|| format!("cannot create {}", tmp.display()))?,
    );
    w.write_all(first.as_bytes())
        .and_then(|_| std::io::copy(&mut r, &mut w).map(|_| ()))
        .and_then(|_| w.flush())
        .io(|| tmp.display().to_string())?;
    drop(w);
    Ok(std::fs::rename(&tmp, path).io(|| label.to_string())?)
}

/// Runs `sweep` (or one shard of it) on `engine`, streaming rows as chunks finish. An output
/// ending in `.parquet` gets row groups as they fill, and a journal of the finished rows for
/// `--resume` until it is complete ([`crate::output::journal`]).
pub fn run_sweep(sweep: &Sweep, engine: &Engine, opts: &RunOptions) -> Result<RunReport> {
    run_sweep_with(sweep, engine, opts, RunHooks::default())
}

/// [`run_sweep`], with `hooks` told of each chunk's rows and of the progress.
pub fn run_sweep_with(
    sweep: &Sweep,
    engine: &Engine,
    opts: &RunOptions,
    hooks: RunHooks,
) -> Result<RunReport> {
    use crate::output::results::is_parquet;
    if sweep.search.is_some() {
        return Err(crate::sweep::SpecError {
            file: sweep.file.clone(),
            key: "optimize".into(),
            msg: "this file is a search (it has [optimize]): run it with `syncsweep optimize`, \
                  or remove [optimize] and give its ranges `steps` or a sweep.design"
                .into(),
        }
        .into());
    }
    let started = opts.started.unwrap_or_else(Instant::now);
    let opts = &RunOptions {
        started: Some(started),
        ..opts.clone()
    };
    if let Some(out) = opts
        .out
        .as_ref()
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
    {
        return Err(Error::Invalid(format!(
            "-o {}: that is a sweep file's name; a results file is CSV (.csv) or Parquet \
             (.parquet, .pq)",
            out.display()
        )));
    }
    let Some(out) = opts.out.as_ref().filter(|p| is_parquet(p)) else {
        return run_csv(
            sweep,
            engine,
            opts,
            hooks.rows,
            hooks.progress,
            hooks.no_stdout.then_some(0),
        )
        .map(|(report, _)| report);
    };
    to_parquet::run_parquet(sweep, engine, opts, hooks, out)
}

/// [`run_sweep`] into a CSV file or stdout (or, with `rows_only = Some(from)` and no file,
/// only into `rows_hook`, from row `from` or the block's start if later); also returns the
/// comment lines a fresh output starts with (identity, run record).
fn run_csv(
    sweep: &Sweep,
    engine: &Engine,
    opts: &RunOptions,
    mut rows_hook: Option<&mut RowsHook<'_>>,
    mut progress: Option<&mut dyn FnMut(u64, u64) -> bool>,
    rows_only: Option<u64>,
) -> Result<(RunReport, Vec<String>)> {
    let (start, end) = opts
        .shard
        .map_or((0, sweep.rows()), |s| s.range(sweep.rows()));
    let tag = FileTag::new(sweep, start, end, engine.maker());
    let header = header_line(sweep);
    let format = RowFormat::new(sweep, engine.precision());
    let record = |from: u64| engine.run_record(&sweep.file, (from, end)).line();
    let prelude = vec![tag.line(), record(start)];
    let no_text = opts.out.is_none() && rows_only.is_some();
    let (mut sink, mut next) = if let Some(from) = rows_only.filter(|_| no_text) {
        if opts.resume {
            return Err(Error::Invalid("resume needs an output file".into()));
        }
        (
            Box::new(std::io::sink()) as Box<dyn Write>,
            from.clamp(start, end),
        )
    } else {
        open_sink(opts, &prelude, &header, (start, end), &tag, &record)?
    };
    let text = !no_text;
    let schema = rows_hook.is_some().then(|| sweep_schema(sweep));
    let skipped = next - start;
    let todo = end - next;
    let bar = progress_bar(opts.quiet, todo);
    let started = opts.started.unwrap_or_else(Instant::now);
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
        let (lines, batch) = run_chunk(
            sweep,
            engine,
            (text.then_some(&format), schema.as_deref()),
            (next, hi),
            &mut counts,
            &mut robot_steps,
        )?;
        // The threads' pieces in order (whole lines each; not copied into one buffer), then
        // flush: a finished chunk is on disk before the next starts. A kill between two
        // pieces leaves whole rows in order, and at worst a torn last line, which --resume
        // drops.
        lines
            .iter()
            .try_for_each(|s| sink.write_all(s.as_bytes()))
            .and_then(|_| sink.flush())
            .io(|| "writing the output".to_string())?;
        if let (Some(f), Some(pieces)) = (rows_hook.as_mut(), batch) {
            for piece in pieces {
                f(piece)?;
            }
        }
        let done = hi - next;
        next = hi;
        bar.inc(done);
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
        let per_row = tc.elapsed().as_secs_f64() / done as f64;
        chunk = ((target_s / per_row.max(1e-9)) as u64).clamp(min_chunk, max_chunk);
    }
    bar.finish_and_clear();
    // Compiles of pipeline variants met on the way count as set-up, not stepping.
    let compiles = engine.compile_s() - compiled_before;
    let report = RunReport {
        rows: counts.total(),
        skipped,
        counts,
        wall_s: started.elapsed().as_secs_f64(),
        setup_s: t0.duration_since(started).as_secs_f64() + compiles,
        step_s: (t0.elapsed().as_secs_f64() - compiles).max(0.0),
        robot_steps,
        interrupted,
    };
    Ok((report, prelude))
}

/// Opens where the rows go, its first lines written (identity, header, run record), so that
/// the chunks only append; returns it and the first row to compute (past the rows `--resume`
/// found done).
fn open_sink(
    opts: &RunOptions,
    prelude: &[String],
    header: &str,
    (start, end): (u64, u64),
    tag: &FileTag,
    record: &dyn Fn(u64) -> String,
) -> Result<(Box<dyn Write>, u64)> {
    let write_fresh = |w: &mut dyn Write| {
        w.write_all(prelude[0].as_bytes())
            .and_then(|_| w.write_all(header.as_bytes()))
            .and_then(|_| w.write_all(prelude[1].as_bytes()))
    };
    match &opts.out {
        None => {
            if opts.resume {
                return Err(Error::Invalid("--resume needs an output file (-o)".into()));
            }
            let mut out = std::io::stdout().lock();
            write_fresh(&mut out).io(|| "writing the output".to_string())?;
            Ok((Box::new(out), start))
        }
        Some(path) => {
            let label = path.display();
            let holds_something = path.metadata().map(|m| m.len() > 0).unwrap_or(false);
            if holds_something && !opts.resume && !opts.force {
                return Err(Error::Refused(format!(
                    "{label} already exists and is not empty; it is left untouched. Pass --resume to continue it, or --force to overwrite it"
                )));
            }
            if opts.resume && holds_something {
                let (f, next) = resume_file(path, tag, header, opts.allow_mixed, end, record)?;
                Ok((Box::new(f), next))
            } else {
                let mut f = File::create(path).io(|| format!("cannot create {label}"))?;
                write_fresh(&mut f).io(|| label.to_string())?;
                Ok((Box::new(f), start))
            }
        }
    }
}

/// Continues an existing output for `--resume`: checks it, records a maker mix in its
/// identity line, and returns it open for appending with the next row to compute.
fn resume_file(
    path: &Path,
    tag: &FileTag,
    header: &str,
    allow_mixed: bool,
    end: u64,
    record: &dyn Fn(u64) -> String,
) -> Result<(File, u64)> {
    let label = path.display();
    let (next, found) = resume_point(path, tag, header, allow_mixed)?;
    if let Some(found) = &found {
        if let Some(marked) = found.mixed_with(&tag.maker) {
            rewrite_first_line(path, &marked.line())?;
        }
    }
    let mut f = OpenOptions::new()
        .append(true)
        .open(path)
        .io(|| label.to_string())?;
    if f.seek(SeekFrom::End(0)).io(|| label.to_string())? == 0 {
        f.write_all(tag.line().as_bytes())
            .and_then(|_| f.write_all(header.as_bytes()))
            .io(|| label.to_string())?;
    }
    if next < end {
        f.write_all(record(next).as_bytes())
            .io(|| label.to_string())?;
    }
    Ok((f, next))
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
