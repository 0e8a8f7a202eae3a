//! Running a sweep: in chunks (memory stays flat however many rows), streaming rows to the
//! output in row order as chunks finish, with progress, interruption, shards and resume.

use crate::engine::Engine;
use crate::model::Network;
use crate::output::csv::{header_line, FileTag, RowFormat, StatusCounts};
use crate::sweep::{Sweep, Value};
use rayon::prelude::*;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, IsTerminal, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

pub use crate::interrupt::install_handler as install_interrupt_handler;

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
    pub fn parse(spec: &str, env: &dyn Fn(&str) -> Option<String>) -> Result<Shard, String> {
        let env_index = || -> Result<u64, String> {
            for var in ["SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX"] {
                if let Some(v) = env(var) {
                    return v
                        .trim()
                        .parse()
                        .map_err(|_| format!("--shard: {var} = \"{v}\" is not a shard number"));
                }
            }
            Err(format!("--shard {spec}: no shard number given and neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX is set"))
        };
        let num = |s: &str, what: &str| -> Result<u64, String> {
            s.trim()
                .parse()
                .map_err(|_| format!("--shard {spec}: {what} \"{s}\" is not a whole number"))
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
                "--shard auto: neither SLURM_ARRAY_TASK_COUNT nor SYNCSWEEP_SHARDS is set"
                    .to_string()
            })?;
            (env_index()?, count)
        } else if let Some((k, n)) = spec.split_once('/') {
            (num(k, "shard")?, num(n, "count")?)
        } else {
            (env_index()?, num(spec, "count")?)
        };
        if count == 0 || index >= count {
            return Err(format!(
                "--shard: shard {index} of {count} does not exist (shards are 0..{count})"
            ));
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
    /// Wall time (s).
    pub wall_s: f64,
    /// Integrator steps times robots, summed over rows.
    pub robot_steps: u64,
    /// Stopped by a signal before the end.
    pub interrupted: bool,
}

impl RunReport {
    /// The one-line summary printed on stderr.
    pub fn summary_line(&self, engine: &Engine) -> String {
        format!(
            "summary: rows={} {} skipped={} wall_s={:.3} robot_steps_per_s={:.4e} engine={} threads={}{}",
            self.rows,
            self.counts.describe(),
            self.skipped,
            self.wall_s,
            self.robot_steps as f64 / self.wall_s.max(1e-9),
            engine.name(),
            engine.threads(),
            if self.interrupted { " interrupted" } else { "" }
        )
    }
}

/// Checks an existing output for `--resume`: same sweep and block, every line complete.
/// Truncates a torn last line and returns the next row to compute.
fn resume_point(path: &Path, tag: &FileTag, header: &str) -> Result<u64, String> {
    let label = path.display();
    let mut f = OpenOptions::new()
        .read(true)
        .write(true)
        .open(path)
        .map_err(|e| format!("--resume: cannot open {label}: {e}"))?;
    let mut reader = BufReader::new(&mut f);
    let mut line = String::new();
    let mut good_len: u64 = 0;
    let mut expect_row = tag.start;
    let mut n_line = 0;
    loop {
        line.clear();
        let n = reader
            .read_line(&mut line)
            .map_err(|e| format!("--resume: reading {label}: {e}"))?;
        if n == 0 || !line.ends_with('\n') {
            break; // end, or a torn last line that the next write replaces
        }
        n_line += 1;
        match n_line {
            1 => {
                let found = FileTag::parse(&line);
                if found.as_ref() != Some(tag) {
                    return Err(format!(
                        "--resume: {label} is not an output of this sweep and shard (its first line is {:?}, expected {:?})",
                        line.trim_end(),
                        tag.line().trim_end()
                    ));
                }
            }
            2 => {
                if line != header {
                    return Err(format!(
                        "--resume: {label} has other columns than this sweep writes"
                    ));
                }
            }
            _ => {
                let row: u64 = line
                    .split(',')
                    .next()
                    .and_then(|s| s.parse().ok())
                    .ok_or_else(|| format!("--resume: {label}: line {n_line} has no row number"))?;
                if row != expect_row {
                    return Err(format!("--resume: {label}: line {n_line} holds row {row}, expected row {expect_row}"));
                }
                expect_row += 1;
            }
        }
        good_len += n as u64;
    }
    if n_line < 2 {
        // Not even a header: start over.
        f.set_len(0)
            .map_err(|e| format!("--resume: {label}: {e}"))?;
        return Ok(tag.start);
    }
    f.set_len(good_len)
        .map_err(|e| format!("--resume: truncating {label}: {e}"))?;
    Ok(expect_row)
}

/// Runs `sweep` (or one shard of it) on `engine`, streaming rows as chunks finish.
pub fn run_sweep(sweep: &Sweep, engine: &Engine, opts: &RunOptions) -> Result<RunReport, String> {
    let (start, end) = opts
        .shard
        .map_or((0, sweep.rows()), |s| s.range(sweep.rows()));
    let tag = FileTag::new(sweep, start, end);
    let header = header_line(sweep);
    let format = RowFormat::new(sweep);
    let mut next = start;
    let mut sink: Box<dyn Write> = match &opts.out {
        None => {
            if opts.resume {
                return Err("--resume needs an output file (-o)".into());
            }
            let mut out = std::io::stdout().lock();
            out.write_all(tag.line().as_bytes())
                .and_then(|_| out.write_all(header.as_bytes()))
                .map_err(|e| e.to_string())?;
            Box::new(out)
        }
        Some(path) => {
            let label = path.display();
            if opts.resume && path.exists() {
                next = resume_point(path, &tag, &header)?;
                let mut f = OpenOptions::new()
                    .append(true)
                    .open(path)
                    .map_err(|e| format!("{label}: {e}"))?;
                if f.seek(SeekFrom::End(0)).map_err(|e| e.to_string())? == 0 {
                    f.write_all(tag.line().as_bytes())
                        .and_then(|_| f.write_all(header.as_bytes()))
                        .map_err(|e| format!("{label}: {e}"))?;
                }
                Box::new(f)
            } else {
                let mut f =
                    File::create(path).map_err(|e| format!("cannot create {label}: {e}"))?;
                f.write_all(tag.line().as_bytes())
                    .and_then(|_| f.write_all(header.as_bytes()))
                    .map_err(|e| format!("{label}: {e}"))?;
                Box::new(f)
            }
        }
    };
    let skipped = next - start;
    let todo = end - next;
    let bar = if opts.quiet || !std::io::stderr().is_terminal() {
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
    };
    let t0 = Instant::now();
    let mut counts = StatusCounts::default();
    let mut robot_steps: u64 = 0;
    // Chunks sized to take about half a second (bounded memory, prompt progress and
    // interruption); the GPU wants bigger batches to fill the device.
    let (min_chunk, max_chunk, target_s) = match engine.name() {
        "gpu" => (4096u64, 1 << 16, 2.0),
        _ => (16u64, 1 << 12, 0.5),
    };
    let mut chunk = min_chunk.max(4 * engine.threads() as u64);
    let mut interrupted = false;
    let mut buf = String::new();
    while next < end {
        if crate::interrupt::requested() {
            interrupted = true;
            break;
        }
        let hi = (next + chunk).min(end);
        let tc = Instant::now();
        let (vals, nets): (Vec<Vec<Value>>, Vec<Network>) = engine
            .install(|| {
                (next..hi)
                    .into_par_iter()
                    .map(|r| {
                        let vals = sweep.assignment(r);
                        sweep.network_of(r, &vals).map(|n| (vals, n))
                    })
                    .collect::<Result<Vec<_>, _>>()
            })
            .map_err(|e| e.to_string())?
            .into_iter()
            .unzip();
        let metrics = engine.run_batch(&nets)?;
        let lines: Vec<String> = engine.install(|| {
            metrics
                .par_iter()
                .zip(nets.par_iter().zip(vals.par_iter()))
                .enumerate()
                .fold(String::new, |mut out, (k, (m, (n, v)))| {
                    format.line(next + k as u64, v, m, n.lambda2, &mut out);
                    out
                })
                .collect()
        });
        buf.clear();
        for s in &lines {
            buf.push_str(s);
        }
        for (m, n) in metrics.iter().zip(&nets) {
            counts.add(m.status);
            robot_steps += m.steps * n.robots() as u64;
        }
        // One write per chunk, then flush: a finished chunk is on disk before the next starts.
        sink.write_all(buf.as_bytes())
            .and_then(|_| sink.flush())
            .map_err(|e| format!("writing the output: {e}"))?;
        let done = hi - next;
        next = hi;
        bar.inc(done);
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
    Ok(RunReport {
        rows: counts.total(),
        skipped,
        counts,
        wall_s: t0.elapsed().as_secs_f64(),
        robot_steps,
        interrupted,
    })
}
