//! `syncsweep sensitivity`: which factors move a metric, alone or through interactions, per
//! grid point. A sensitivity file is a sweep with a `[sensitivity]` table: its ranges without
//! steps are the factors, its lists and stepped ranges grid axes. Its design
//! ([`crate::sweep::Design::Saltelli`], [`crate::sweep::Design::Morris`]) places each grid
//! point's rows in SALib's sample order, each row computed from its number alone, so the
//! samples file is written by the run machinery (one batch for the engine; provenance,
//! refusals, `--resume` and `--shard` as for `run`), and the indices are computed from it once
//! every row is there ([`indices`]).

pub mod indices;

pub use crate::sweep::sensitivity as spec;
pub use indices::Analysis;
pub use spec::SensitivitySpec;

use crate::engine::Engine;
use crate::error::{Error, Result};
use crate::output::csv::FileTag;
use crate::output::error::Contents;
use crate::output::results::Table;
use crate::output::sink::{Durability, Layout, Policy, Sink, Target};
use crate::runner::{RunHooks, RunOptions, RunReport};
use crate::sweep::Sweep;
use std::path::{Path, PathBuf};

/// What a sensitivity analysis writes.
#[derive(Clone, Debug, Default)]
pub struct SensitivityOptions {
    /// The samples file's run: its file (`-o`), shard, policy, progress.
    pub run: RunOptions,
    /// Where the indices go (CSV, or Parquet by the extension); `None`: the samples only.
    pub indices: Option<PathBuf>,
}

/// What a sensitivity analysis did.
#[derive(Clone, Debug)]
pub struct SensitivityReport {
    /// The samples' run.
    pub run: RunReport,
    /// The indices, where asked and the samples are whole.
    pub analysis: Option<Analysis>,
}

/// The `[sensitivity]` of `sweep`, or the refusal of a file without one.
fn spec_of(sweep: &Sweep) -> Result<&SensitivitySpec> {
    sweep.sensitivity.as_ref().ok_or_else(|| {
        crate::sweep::SpecError {
            file: sweep.file.clone(),
            key: "sensitivity".into(),
            row: None,
            msg: "this file has no [sensitivity] table: add one (e.g. [sensitivity] method = \
                  \"sobol\", samples = 256) whose factors are the ranges without steps, or run \
                  a sweep with `syncsweep run`"
                .into(),
        }
        .into()
    })
}

/// Refuses what cannot work before anything runs: no `[sensitivity]`, indices without a
/// samples file to read them from, of a shard (which holds some rows only), over an existing
/// file (without `--force` or `--resume`), or onto the samples file itself.
pub fn check_outputs(sweep: &Sweep, opts: &SensitivityOptions) -> Result<()> {
    spec_of(sweep)?;
    let Some(indices) = &opts.indices else {
        return Ok(());
    };
    let samples = opts.run.target.path().ok_or_else(|| {
        Error::Invalid("--indices reads the samples back from their file: give -o SAMPLES".into())
    })?;
    if samples == indices.as_path() {
        return Err(Error::Invalid(
            "--indices names the samples file; give it a file of its own".into(),
        ));
    }
    if indices.extension().is_some_and(|e| e == "toml") {
        return Err(Error::Invalid(format!(
            "--indices {}: that is a sweep file's name; an indices file is CSV (.csv) or \
             Parquet (.parquet, .pq)",
            indices.display()
        )));
    }
    if let Some(s) = opts.run.shard {
        return Err(Error::Invalid(format!(
            "--indices with --shard {}/{}: the indices need every row of a grid point; run the \
             shards without --indices, merge them (`syncsweep merge`), then `syncsweep \
             sensitivity {} -o MERGED --resume --indices {}`",
            s.index,
            s.count,
            sweep.file,
            indices.display()
        )));
    }
    // The indices are computed again from the same samples on --resume.
    let p = opts.run.policy;
    crate::output::sink::refuse_overwrite(indices, p.force || p.resume)?;
    Ok(())
}

/// Runs `sweep`'s samples on `engine` into `opts.run.target` (or the rows it lacks, with
/// `--resume`) and, with `opts.indices` and every row there, computes and writes the indices.
pub fn sensitivity_with(
    sweep: &Sweep,
    engine: &Engine,
    opts: &SensitivityOptions,
    hooks: RunHooks,
) -> Result<SensitivityReport> {
    check_outputs(sweep, opts)?;
    let run = crate::runner::run_rows(sweep, engine, &opts.run, hooks, Contents::Samples)?;
    let analysis = match (&opts.indices, run.interrupted) {
        (Some(path), false) => {
            let samples = opts.run.target.path().expect("checked: a samples file");
            let a = analyze_file(sweep, samples)?;
            write_indices(sweep, engine, &a, path)?;
            Some(a)
        }
        _ => None,
    };
    Ok(SensitivityReport { run, analysis })
}

/// The indices of the samples file `samples` of `sweep` ([`indices::analyze`]).
pub fn analyze_file(sweep: &Sweep, samples: &Path) -> Result<Analysis> {
    spec_of(sweep)?;
    let t = Table::read_columns(samples, Some(&indices::read_columns(sweep)))?;
    indices::analyze(sweep, &t, samples)
}

/// Writes `analysis` to `path` whole (a temporary file renamed onto it), with the identity
/// line of the samples it came from and this session's run record.
pub fn write_indices(sweep: &Sweep, engine: &Engine, a: &Analysis, path: &Path) -> Result<()> {
    let tag = FileTag::new(sweep, 0, sweep.rows(), engine.maker());
    let layout = Layout::of_rows(
        Contents::Indices,
        tag,
        a.batch.schema.clone(),
        Durability::Whole,
    );
    let policy = Policy {
        force: true,
        ..Policy::default()
    };
    let mut sink = Sink::open(Target::File(path.to_path_buf()), layout, policy)?;
    let record = engine.run_record(&sweep.file, (0, sweep.rows())).line();
    sink.begin(0, Some(&record))?;
    sink.write_batch(&a.batch)?;
    sink.finish()?;
    Ok(())
}
