//! A run into a Parquet file: row groups encoded straight from the engine's typed values, and
//! each finished chunk's rows in the journal beside it ([`crate::output::journal`]), which
//! `--resume` continues after a kill. A CSV sidecar left by an earlier version is continued
//! as a CSV and converted at the end.

use super::{run_csv, RunHooks, RunOptions, RunReport};
use crate::engine::Engine;
use crate::error::{Error, Result};
use crate::output::batch::{ColumnData, RowBatch};
use crate::output::csv::{FileTag, StatusCounts};
use crate::output::error::IoContext;
use crate::output::journal::{journal_path, read_journal, JournalWriter};
use crate::output::parquet::ParquetWriter;
use crate::output::results::{csv_to_parquet, sidecar};
use crate::output::schema::sweep_schema;
use crate::sweep::Sweep;
use std::path::Path;
use std::time::Instant;

/// [`super::run_sweep_with`] for the Parquet output `out`.
pub(super) fn run_parquet(
    sweep: &Sweep,
    engine: &Engine,
    opts: &RunOptions,
    hooks: RunHooks,
    out: &Path,
) -> Result<RunReport> {
    let started = opts.started.unwrap_or_else(Instant::now);
    let side = sidecar(out);
    let journal = journal_path(out);
    let label = out.display();
    let nonempty = |p: &Path| p.metadata().map(|m| m.len() > 0).unwrap_or(false);
    let (start, end) = opts
        .shard
        .map_or((0, sweep.rows()), |s| s.range(sweep.rows()));
    let tag = FileTag::new(sweep, start, end, engine.maker());
    if opts.force {
        for p in [out, &side, &journal] {
            if p.exists() {
                std::fs::remove_file(p).io(|| format!("--force: {}", p.display()))?;
            }
        }
    } else if nonempty(out) {
        if opts.resume && !side.exists() {
            let report = finished(out, &tag, opts, started)?;
            // A journal beside a finished file is one a kill left between the file's rename
            // and the journal's removal: its rows are all in the file.
            if journal.exists() {
                std::fs::remove_file(&journal).io(|| journal.display().to_string())?;
            }
            return Ok(report);
        }
        return Err(Error::Refused(format!(
            "{label} already exists and is not empty; it is left untouched. Pass --resume to continue it, or --force to overwrite it"
        )));
    } else if !opts.resume {
        if let Some(p) = [&journal, &side].into_iter().find(|p| nonempty(p)) {
            return Err(Error::Refused(format!(
                "{} holds the rows of an interrupted run into {label}; pass --resume to continue it, or --force to start over",
                p.display()
            )));
        }
    }
    if nonempty(&side) {
        // An earlier version's CSV sidecar: its rows and the new ones, converted at the end.
        let csv_opts = RunOptions {
            out: Some(side.clone()),
            ..opts.clone()
        };
        let (mut report, _) = run_csv(sweep, engine, &csv_opts, hooks.rows, hooks.progress, None)?;
        if !report.interrupted {
            csv_to_parquet(&side, out)?;
            std::fs::remove_file(&side).io(|| side.display().to_string())?;
        }
        report.wall_s = started.elapsed().as_secs_f64();
        return Ok(report);
    }
    let schema = sweep_schema(sweep);
    let mut writer = ParquetWriter::create(out, &schema, Vec::new())?;
    let opened = if opts.resume && nonempty(&journal) {
        continue_journal(
            &journal,
            &tag,
            opts.allow_mixed,
            &mut writer,
            engine,
            sweep,
            end,
        )
    } else {
        let record = engine.run_record(&sweep.file, (start, end)).line();
        JournalWriter::create(&journal, &schema, &tag.line(), &record)
            .map(|j| (j, start, vec![tag.line(), record]))
            .map_err(Error::from)
    };
    let (mut j, next, comments) = match opened {
        Ok(o) => o,
        Err(e) => {
            writer.abandon();
            return Err(e);
        }
    };
    let RunHooks {
        rows: mut user_rows,
        progress,
        ..
    } = hooks;
    // Row groups are encoded between chunks, on the engine's threads (so that `--threads`
    // bounds the cores a run takes); encoding beside the engine measured slower on 2 cores.
    let mut each = |batch: RowBatch| -> Result<()> {
        j.rows(&batch)?;
        engine.install(|| writer.write(&batch))?;
        match user_rows.as_mut() {
            Some(f) => f(batch),
            None => Ok(()),
        }
    };
    let rows_opts = RunOptions {
        out: None,
        resume: false,
        ..opts.clone()
    };
    let run = run_csv(
        sweep,
        engine,
        &rows_opts,
        Some(&mut each),
        progress,
        Some(next),
    );
    let report = match run {
        Ok((r, _)) if !r.interrupted => r,
        other => {
            // The journal keeps every finished row for --resume.
            writer.abandon();
            return other.map(|(r, _)| r);
        }
    };
    for line in comments {
        writer.add_comment(&line);
    }
    engine.install(|| writer.finish())?;
    std::fs::remove_file(&journal).io(|| journal.display().to_string())?;
    Ok(RunReport {
        wall_s: started.elapsed().as_secs_f64(),
        ..report
    })
}

/// `--resume` of a Parquet file that is finished: checks it is this sweep's (and, as for a file
/// still to be continued, that a run of another maker does not adopt it as its own unless
/// `--allow-mixed`), then there is nothing to do.
fn finished(out: &Path, tag: &FileTag, opts: &RunOptions, started: Instant) -> Result<RunReport> {
    let t = crate::output::results::ParquetRows::open(out)?;
    let first = t.comments.first().map_or("", String::as_str);
    let what = "an output of this sweep and shard";
    tag.resumable(first, &out.display().to_string(), what, opts.allow_mixed)?;
    let wall_s = started.elapsed().as_secs_f64();
    Ok(RunReport {
        rows: 0,
        skipped: tag.end - tag.start,
        counts: StatusCounts::default(),
        wall_s,
        setup_s: wall_s,
        step_s: 0.0,
        robot_steps: 0,
        interrupted: false,
    })
}

/// `--resume` from the journal `path`: its rows into `writer`, after the checks a CSV output
/// gets (this sweep's block, the same columns, the same maker unless `allow_mixed`, rows in
/// order); returns it open for appending (a mix of makers and this run's record added), the
/// next row to compute and the comment lines the Parquet file will record.
fn continue_journal(
    path: &Path,
    tag: &FileTag,
    allow_mixed: bool,
    writer: &mut ParquetWriter,
    engine: &Engine,
    sweep: &Sweep,
    end: u64,
) -> Result<(JournalWriter, u64, Vec<String>)> {
    let label = path.display().to_string();
    let context = |e: crate::output::OutputError| Error::from(e.context("--resume"));
    // The identity and the columns first, the rows not decoded: a refusal costs a read of
    // the journal, not the encoding of its rows.
    let head = read_journal(path, None).map_err(context)?;
    let last = head.tags.last().expect("read_journal demands one");
    let what = "the journal of this sweep and shard";
    let found = tag.resumable(last, &label, what, allow_mixed)?;
    if head.schema != sweep_schema(sweep) {
        return Err(Error::Refused(format!(
            "--resume: {label} has other columns than this sweep writes"
        )));
    }
    let mut next = tag.start;
    let mut out_of_order = None;
    let mut each = |batch: RowBatch| {
        if let Some(ColumnData::Int64 { values, .. }) = batch.columns.first() {
            for &r in values {
                if r as u64 != next && out_of_order.is_none() {
                    out_of_order = Some((r, next));
                }
                next += 1;
            }
        }
        engine.install(|| writer.write(&batch))
    };
    read_journal(path, Some(&mut each)).map_err(context)?;
    if let Some((r, expected)) = out_of_order {
        return Err(Error::Refused(format!(
            "--resume: {label} holds row {r} where row {expected} belongs: it is damaged; run again with --force"
        )));
    }
    let mut j = JournalWriter::continue_at(path, head.whole_len)?;
    let identity = match found.mixed_with(&tag.maker) {
        Some(marked) => {
            let line = marked.line().trim_end().to_string();
            j.tag(&line)?;
            line
        }
        None => last.clone(),
    };
    let mut comments = vec![identity];
    comments.extend(head.records);
    if next < end {
        let record = engine.run_record(&sweep.file, (next, end)).line();
        j.record(&record)?;
        comments.push(record);
    }
    Ok((j, next, comments))
}
