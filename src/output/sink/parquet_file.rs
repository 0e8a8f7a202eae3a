//! A Parquet results file: row groups encoded as rows come, the file written under a
//! temporary name and renamed onto its own when finished (its footer comes last, so it cannot
//! be continued). A [`Durability::Resumable`] one keeps each finished chunk's rows in its
//! journal ([`crate::output::journal`]), which `--resume` continues after a kill.

use super::{holds_something, resumable, trimmed, Durability, Layout, Out, Policy, Sink};
use crate::output::batch::{ColumnData, RowBatch};
use crate::output::csv::FileTag;
use crate::output::error::{IoContext, Refusal, Result};
use crate::output::journal::{journal_path, read_journal, JournalHead, JournalWriter};
use crate::output::parquet::ParquetWriter;
use std::path::{Path, PathBuf};

/// A Parquet file being written (or, resumed finished, left as it is).
pub(super) struct ParquetOut {
    /// The file's writer; none for a finished file that `--resume` found.
    writer: Option<ParquetWriter>,
    /// The journal of a resumable file.
    journal: Option<JournalWriter>,
    journal_path: PathBuf,
    /// A resumed journal's rows not yet given to the writer, with where its frames lie:
    /// kept until [`ParquetOut::begin`] says how many stay (a search may drop some).
    pending: Option<(RowBatch, JournalHead)>,
}

/// Opens the Parquet file `path` under `policy` (see [`Sink::open`]).
pub(super) fn open(path: &Path, layout: Layout, policy: Policy) -> Result<Sink> {
    let journal = journal_path(path);
    let mut sink = Sink {
        comments: vec![trimmed(&layout.tag.line())],
        layout,
        out: Out::Memory(RowBatch::new(&[])),
        done: 0,
        written: 0,
        found: None,
        restored: None,
        begun: false,
    };
    let whole = sink.layout.durability == Durability::Whole;
    let mut out = ParquetOut {
        writer: None,
        journal: None,
        journal_path: journal.clone(),
        pending: None,
    };
    if policy.force && !whole {
        for p in [path, &journal] {
            if p.exists() {
                std::fs::remove_file(p).io(|| format!("--force: {}", p.display()))?;
            }
        }
    } else if holds_something(path) && !policy.force {
        if policy.resume && !whole {
            resume_finished(path, &mut sink, policy.allow_mixed)?;
            sink.out = Out::Parquet(Box::new(out));
            return Ok(sink);
        }
        return Err(Refusal::Exists {
            path: path.to_path_buf(),
            resumable: !whole,
        }
        .into());
    } else if !policy.resume && !whole && holds_something(&journal) {
        return Err(Refusal::Interrupted {
            journal,
            out: path.to_path_buf(),
        }
        .into());
    }
    out.writer = Some(ParquetWriter::create(path, &sink.layout.schema)?);
    if !whole {
        if policy.resume && holds_something(&journal) {
            continue_journal(&mut out, &mut sink, policy.allow_mixed)?;
        } else {
            let tag = sink.layout.tag.line();
            out.journal = Some(JournalWriter::create(&journal, &sink.layout.schema, &tag)?);
        }
    }
    sink.out = Out::Parquet(Box::new(out));
    Ok(sink)
}

/// `--resume` of a Parquet file that is finished: checks it is this run's, and then there is
/// nothing to add (a search that would replace rows of it is refused).
fn resume_finished(path: &Path, sink: &mut Sink, allow_mixed: bool) -> Result<()> {
    let layout = &sink.layout;
    let t = crate::output::results::ParquetRows::open(path)?;
    let first = t.comments.first().map_or("", String::as_str);
    resumable(&layout.tag, first, path, layout.contents, allow_mixed)?;
    if layout.restore {
        return Err(Refusal::Finished {
            path: path.to_path_buf(),
        }
        .into());
    }
    // A journal beside a finished file is one a kill left between the file's rename and the
    // journal's removal: its rows are all in the file.
    let journal = journal_path(path);
    if journal.exists() {
        std::fs::remove_file(&journal).io(|| journal.display().to_string())?;
    }
    sink.done = layout.tag.end - layout.tag.start;
    sink.comments = t.comments.clone();
    Ok(())
}

/// `--resume` from the journal: after the checks a CSV gets (this sweep's block, the same
/// columns, the same maker unless `allow_mixed`, rows in order), its rows go to the writer
/// (or wait for [`ParquetOut::begin`], where the layout restores them), and the journal is
/// open for appending after its whole frames.
fn continue_journal(out: &mut ParquetOut, sink: &mut Sink, allow_mixed: bool) -> Result<()> {
    let path = out.journal_path.clone();
    let layout = &sink.layout;
    let context = |e: crate::output::OutputError| e.context("--resume");
    // The identity and the columns first, the rows not decoded: a refusal costs a read of
    // the journal, not the encoding of its rows.
    let head = read_journal(&path, None).map_err(context)?;
    let last = head.tags.last().expect("read_journal demands one");
    let found = resumable(&layout.tag, last, &path, layout.contents, allow_mixed)?;
    if head.schema != layout.schema {
        return Err(Refusal::OtherColumns {
            path: path.clone(),
            contents: layout.contents,
        }
        .into());
    }
    let mut next = layout.tag.start;
    let mut out_of_order = None;
    let writer = out.writer.as_mut().expect("made before");
    let mut kept = layout.restore.then(|| RowBatch::new(&layout.schema));
    let mut each = |batch: RowBatch| {
        if let Some(ColumnData::Int64 { values, .. }) = batch.columns.first() {
            for &r in values {
                if r as u64 != next && out_of_order.is_none() {
                    out_of_order = Some((r as u64, next));
                }
                next += 1;
            }
        }
        match kept.as_mut() {
            Some(k) => {
                k.append_rows(&batch, 0..batch.len());
                Ok(())
            }
            None => writer.write(&batch),
        }
    };
    let head = read_journal(&path, Some(&mut each)).map_err(context)?;
    if let Some((found, expected)) = out_of_order {
        return Err(Refusal::OutOfPlace {
            path,
            line: None,
            found,
            expected,
        }
        .into());
    }
    out.journal = Some(JournalWriter::continue_at(&path, head.whole_len)?);
    sink.comments = vec![head.tags.last().cloned().unwrap_or_default()];
    sink.comments.extend(head.records.iter().cloned());
    sink.done = next - layout.tag.start;
    sink.found = Some(found);
    if let Some(k) = kept {
        sink.restored = Some(k.clone());
        out.pending = Some((k, head));
    }
    Ok(())
}

impl ParquetOut {
    /// Starts this session after the first `keep` rows (a resumed journal cut back to them),
    /// the identity line marked with a mix of makers where `marked`, then the run record;
    /// `comments` (the identity line and the records) follows the journal.
    pub(super) fn begin(
        &mut self,
        keep: u64,
        marked: Option<&FileTag>,
        record: Option<&str>,
        comments: &mut Vec<String>,
    ) -> Result<()> {
        if let Some((rows, head)) = self.pending.take() {
            let cut = head.cut(keep);
            let j = JournalWriter::continue_at(&self.journal_path, cut.offset)?;
            self.journal = Some(j);
            let writer = self.writer.as_mut().expect("a resumed journal's writer");
            let mut kept = RowBatch::new(&rows.schema);
            kept.append_rows(&rows, 0..keep as usize);
            writer.write(&kept)?;
            if cut.rows_before < keep {
                let mut again = RowBatch::new(&rows.schema);
                again.append_rows(&rows, cut.rows_before as usize..keep as usize);
                self.journal.as_mut().expect("set above").rows(&again)?;
            }
            *comments = vec![head.tags[..cut.tags].last().cloned().unwrap_or_default()];
            comments.extend(head.records[..cut.records].iter().cloned());
        }
        let Some(j) = self.journal.as_mut() else {
            return Ok(());
        };
        if let Some(m) = marked {
            j.tag(&m.line())?;
        }
        if let Some(r) = record {
            j.record(r)?;
        }
        Ok(())
    }

    /// Appends rows: to the journal (on disk when this returns), then to the row groups.
    pub(super) fn write(&mut self, batch: &RowBatch) -> Result<()> {
        if let Some(j) = self.journal.as_mut() {
            j.rows(batch)?;
        }
        match self.writer.as_mut() {
            Some(w) => w.write(batch),
            None => Err(Refusal::Finished {
                path: self.journal_path.clone(),
            }
            .into()),
        }
    }

    /// Writes the last row group and the footer (`comments`: the identity line and the run
    /// records), renames the file onto its name and removes the journal. A finished file
    /// resumed stays as it was.
    pub(super) fn finish(mut self, comments: &[String]) -> Result<()> {
        let Some(mut w) = self.writer.take() else {
            return Ok(());
        };
        for line in comments {
            w.add_comment(line);
        }
        w.finish()?;
        if self.journal.take().is_some() {
            std::fs::remove_file(&self.journal_path)
                .io(|| self.journal_path.display().to_string())?;
        }
        Ok(())
    }

    /// Stops without a file: the journal keeps every finished row for `--resume`.
    pub(super) fn stop(self) {
        if let Some(w) = self.writer {
            w.abandon();
        }
    }
}
