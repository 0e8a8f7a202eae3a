//! One results file from open to finish, whatever writes it (`run`, `optimize`, `merge`, the
//! Python package) and whatever it is (CSV to a file or stdout, Parquet with its journal, rows
//! kept in memory):
//!
//! - [`Sink::open`] refuses what would overwrite or mix results ([`Policy`]), or finds where a
//!   `--resume` continues (the file's identity, its columns, its rows in order, a torn last
//!   line or journal frame cut off);
//! - [`Sink::begin`] starts this session's rows after the ones kept, with its run record;
//! - [`Sink::write`] takes each chunk of finished rows ([`Rows`], or typed [`RowBatch`]es and
//!   CSV lines read from another file), on disk when it returns;
//! - [`Sink::finish`] makes the file whole (a Parquet file's footer, a merged file renamed
//!   onto its name) and says what it holds ([`Finished`]); [`Sink::stop`] leaves an
//!   interrupted file for `--resume`.
//!
//! ```no_run
//! use syncsweep::output::sink::{Layout, Policy, Sink, Target};
//! # fn rows() -> Vec<syncsweep::output::sink::Rows<'static>> { vec![] }
//! # fn main() -> syncsweep::output::error::Result<()> {
//! # let layout: Layout = unimplemented!();
//! let mut sink = Sink::open(Target::File("out.parquet".into()), layout, Policy::default())?;
//! sink.begin(sink.done(), Some("# run ..."))?;
//! for chunk in rows() {
//!     sink.write(&chunk)?;
//! }
//! let finished = sink.finish()?;
//! # Ok(()) }
//! ```

mod csv_file;
mod encode;
mod parquet_file;

use super::batch::RowBatch;
use super::csv::{FileTag, RowFormat};
use super::error::{Contents, OutputError, Refusal, Result};
use super::schema::Column;
use crate::model::Network;
use crate::physics::metrics::Metrics;
use crate::sweep::Value;
use std::path::{Path, PathBuf};

/// Where a sink's rows go.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum Target {
    /// CSV on standard output.
    #[default]
    Stdout,
    /// A file: CSV, or Parquet where its name ends in `.parquet` or `.pq`.
    File(PathBuf),
    /// Nowhere but memory: the rows come back typed from [`Sink::finish`] (the Python
    /// package's tables).
    Memory,
}

impl Target {
    /// A file where one is named, else standard output.
    pub fn file_or_stdout(out: Option<PathBuf>) -> Target {
        out.map_or(Target::Stdout, Target::File)
    }

    /// The file, if the target is one.
    pub fn path(&self) -> Option<&Path> {
        match self {
            Target::File(p) => Some(p),
            _ => None,
        }
    }
}

/// What the user allows with a file that is already there.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Policy {
    /// Continue it (`--resume`).
    pub resume: bool,
    /// Overwrite it (`--force`).
    pub force: bool,
    /// Let `--resume` continue a file made by another version, engine or precision (the file
    /// then records the mix).
    pub allow_mixed: bool,
}

impl Policy {
    /// The policy of `--resume`, `--force` and `--allow-mixed`; refuses the first two
    /// together.
    pub fn new(resume: bool, force: bool, allow_mixed: bool) -> Result<Policy> {
        if resume && force {
            return Err(OutputError::ResumeAndForce);
        }
        Ok(Policy {
            resume,
            force,
            allow_mixed,
        })
    }
}

/// Refuses to write `path` where it holds something and `force` is not given: the one rule of
/// every output that cannot be resumed (figures, a pinned sweep file, a trace).
pub fn refuse_overwrite(path: &Path, force: bool) -> Result<()> {
    if !force && holds_something(path) {
        return Err(Refusal::Exists {
            path: path.to_path_buf(),
            resumable: false,
        }
        .into());
    }
    Ok(())
}

fn holds_something(p: &Path) -> bool {
    p.metadata().map(|m| m.len() > 0).unwrap_or(false)
}

/// Whether a file that a kill leaves behind keeps its finished rows ([`Durability::Resumable`])
/// or is written whole or not at all ([`Durability::Whole`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Durability {
    /// Rows are on disk as they come (a CSV streamed, a Parquet file's journal), and
    /// `--resume` continues a file a kill left.
    Resumable,
    /// The file is written under a temporary name and renamed onto its own when finished
    /// (`merge`): a results file under its own name is always whole.
    Whole,
}

/// What a results file is: what it holds, its identity line, its columns and how rows from
/// the engine become its cells.
#[derive(Clone, Debug)]
pub struct Layout {
    /// What it holds, for the words of a refusal.
    pub contents: Contents,
    /// Its identity line: which rows of which sweep, made by whom.
    pub tag: FileTag,
    /// Its columns, in order.
    pub schema: Vec<Column>,
    /// How rows from the engine become CSV lines (none where rows come only typed or as lines).
    pub(crate) format: Option<RowFormat>,
    /// The engine computed the metrics in `f32`.
    pub(crate) single: bool,
    /// Whether a kill keeps the finished rows.
    pub durability: Durability,
    /// Keep the rows a resumed file holds, for the caller to read back ([`Sink::restored`])
    /// and to keep only some of ([`Sink::begin`]): a search replays them.
    pub restore: bool,
}

impl Layout {
    /// The layout of rows `tag.start..tag.end` of a sweep whose columns are `schema`, rows from
    /// the engine formatted by `format`.
    pub(crate) fn new(
        contents: Contents,
        tag: FileTag,
        schema: Vec<Column>,
        format: RowFormat,
    ) -> Layout {
        Layout {
            contents,
            tag,
            schema,
            single: format.single(),
            format: Some(format),
            durability: Durability::Resumable,
            restore: false,
        }
    }

    /// The layout of a file whose rows come typed or as CSV lines (a merge).
    pub(crate) fn of_rows(
        contents: Contents,
        tag: FileTag,
        schema: Vec<Column>,
        durability: Durability,
    ) -> Layout {
        Layout {
            contents,
            tag,
            schema,
            format: None,
            single: false,
            durability,
            restore: false,
        }
    }

    /// The CSV header line, with its newline.
    pub(crate) fn header_line(&self) -> String {
        let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
        w.write_record(self.schema.iter().map(|c| &c.name))
            .expect("in memory");
        String::from_utf8(w.into_inner().expect("in memory")).expect("utf8")
    }
}

/// A chunk of finished rows from the engine, in row order: row `first + k` has the parameter
/// values `params[k]` (its columns between `row` and the metrics), the network `nets[k]` and
/// the metrics `metrics[k]`.
#[derive(Clone, Copy, Debug)]
pub struct Rows<'a> {
    /// The first row's number.
    pub first: u64,
    /// Each row's parameter cells.
    pub params: &'a [Vec<Value>],
    /// Each row's network.
    pub nets: &'a [Network],
    /// Each row's metrics.
    pub metrics: &'a [Metrics],
}

/// What a finished (or stopped) sink wrote.
#[derive(Clone, Debug)]
pub struct Finished {
    /// Rows written by this session.
    pub rows: u64,
    /// The comment lines the file records: its identity line, then the run records, without
    /// their newlines.
    pub comments: Vec<String>,
    /// The rows, typed, of a [`Target::Memory`] sink.
    pub batch: Option<RowBatch>,
}

/// Where the rows go.
enum Out {
    Csv(csv_file::CsvOut),
    Parquet(Box<parquet_file::ParquetOut>),
    Memory(RowBatch),
}

/// One results file from open to finish (see the module's documentation).
pub struct Sink {
    layout: Layout,
    out: Out,
    /// Rows of its block the file held when opened (kept ones, after [`Sink::begin`]).
    done: u64,
    /// Rows written by this session.
    written: u64,
    /// What the file records: identity line, run records.
    comments: Vec<String>,
    /// The identity line the file had when resumed, where it is not this run's (a mix).
    found: Option<FileTag>,
    /// The rows a resumed file held, where the layout asks for them.
    restored: Option<RowBatch>,
    begun: bool,
}

impl Sink {
    /// Opens `target` for the rows `layout` describes, under `policy`: a fresh file (refused
    /// where one is there, unless `--force`), or with `--resume` the one an earlier session
    /// left, checked to be this run's (its rows then [`Sink::done`]).
    pub fn open(target: Target, layout: Layout, policy: Policy) -> Result<Sink> {
        if policy.resume && policy.force {
            return Err(OutputError::ResumeAndForce);
        }
        let fresh = |out: Out, layout: Layout| Sink {
            comments: vec![trimmed(&layout.tag.line())],
            layout,
            out,
            done: 0,
            written: 0,
            found: None,
            restored: None,
            begun: false,
        };
        match target {
            Target::Stdout | Target::Memory if policy.resume => Err(OutputError::ResumeWithoutFile),
            Target::Stdout => {
                let out = csv_file::CsvOut::stdout(&layout)?;
                Ok(fresh(Out::Csv(out), layout))
            }
            Target::Memory => {
                let rows = (layout.tag.end - layout.tag.start) as usize;
                let batch = RowBatch::with_capacity(&layout.schema, rows);
                Ok(fresh(Out::Memory(batch), layout))
            }
            Target::File(path) if super::csv::is_parquet(&path) => {
                parquet_file::open(&path, layout, policy)
            }
            Target::File(path) => csv_file::open(&path, layout, policy),
        }
    }

    /// Rows of its block the file holds: those a resumed file had (all of them for a finished
    /// Parquet file), 0 for a fresh one.
    pub fn done(&self) -> u64 {
        self.done
    }

    /// The rows a resumed file holds, typed, where the layout asked for them
    /// ([`Layout::restore`]).
    pub fn restored(&self) -> Option<&RowBatch> {
        self.restored.as_ref()
    }

    /// Starts this session's rows after the first `keep` rows the file holds (the rest are
    /// dropped: a search's generation that a kill cut short), with the run record `record`
    /// (its comment line; none for a merge, which copies the records of its inputs).
    pub fn begin(&mut self, keep: u64, record: Option<&str>) -> Result<()> {
        assert!(!self.begun, "a sink begins once");
        assert!(keep <= self.done, "keeps at most the rows it holds");
        let marked = self
            .found
            .as_ref()
            .and_then(|f| f.mixed_with(&self.layout.tag.maker));
        match &mut self.out {
            Out::Csv(c) => c.begin(keep, marked.as_ref(), record)?,
            Out::Parquet(p) => {
                p.begin(keep, marked.as_ref(), record, &mut self.comments)?;
            }
            Out::Memory(_) => {}
        }
        if let Some(m) = marked {
            self.comments[0] = trimmed(&m.line());
        }
        self.comments.extend(record.map(trimmed));
        self.done = keep;
        self.restored = None;
        self.begun = true;
        Ok(())
    }

    /// Appends a chunk of rows from the engine, formatted or typed on the current thread pool;
    /// they are on disk (the operating system's) when this returns.
    pub fn write(&mut self, rows: &Rows) -> Result<()> {
        debug_assert!(self.begun, "begin before write");
        let n = rows.metrics.len() as u64;
        match &mut self.out {
            Out::Csv(c) => {
                let format = self
                    .layout
                    .format
                    .as_ref()
                    .expect("a layout of engine rows has a format");
                c.write_pieces(&encode::lines(rows, format))?;
            }
            Out::Parquet(p) => {
                for piece in encode::batches(rows, &self.layout.schema, self.layout.single) {
                    p.write(&piece)?;
                }
            }
            Out::Memory(all) => {
                for piece in encode::batches(rows, &self.layout.schema, self.layout.single) {
                    all.append_rows(&piece, 0..piece.len());
                }
            }
        }
        self.written += n;
        Ok(())
    }

    /// Appends typed rows (read from another results file).
    pub fn write_batch(&mut self, batch: &RowBatch) -> Result<()> {
        debug_assert!(self.begun, "begin before write");
        match &mut self.out {
            Out::Csv(c) => c.write_batch(batch)?,
            Out::Parquet(p) => p.write(batch)?,
            Out::Memory(all) => all.append_rows(batch, 0..batch.len()),
        }
        self.written += batch.len() as u64;
        Ok(())
    }

    /// Appends `rows` rows given as whole CSV lines of this layout's columns (read from a
    /// results CSV; parsed by the column types where the file is not a CSV).
    pub fn write_lines(&mut self, text: &str, rows: u64) -> Result<()> {
        debug_assert!(self.begun, "begin before write");
        match &mut self.out {
            Out::Csv(c) => c.write_pieces(&[text])?,
            Out::Parquet(_) | Out::Memory(_) => {
                let batch = super::results::parse_lines(text, &self.layout.schema)?;
                return self.write_batch(&batch);
            }
        }
        self.written += rows;
        Ok(())
    }

    /// Records a run record of rows copied from another file (a merge keeps each shard's),
    /// before the rows that follow.
    pub fn record(&mut self, line: &str) -> Result<()> {
        if let Out::Csv(c) = &mut self.out {
            c.write_pieces(&[&format!("{}\n", trimmed(line))])?;
        }
        self.comments.push(trimmed(line));
        Ok(())
    }

    /// The identity line and the run records so far (those of a restored file included).
    pub fn comments(&self) -> &[String] {
        &self.comments
    }

    /// Replaces the identity line, before [`Sink::finish`] writes it (a merge knows which rows
    /// it holds at the end); a [`Durability::Whole`] file only.
    pub fn retag(&mut self, line: &str) {
        debug_assert_eq!(self.layout.durability, Durability::Whole);
        self.comments[0] = trimmed(line);
    }

    /// Makes the file whole and says what it holds.
    pub fn finish(self) -> Result<Finished> {
        let Sink {
            out,
            written,
            comments,
            ..
        } = self;
        let batch = match out {
            Out::Csv(c) => {
                c.finish(&comments[0])?;
                None
            }
            Out::Parquet(p) => {
                p.finish(&comments)?;
                None
            }
            Out::Memory(b) => Some(b),
        };
        Ok(Finished {
            rows: written,
            comments,
            batch,
        })
    }

    /// Stops before the end (an interrupt): every row written stays for `--resume` (a CSV as
    /// it is, a Parquet run's journal; no Parquet file).
    pub fn stop(self) -> Result<Finished> {
        let Sink {
            out,
            written,
            comments,
            ..
        } = self;
        let batch = match out {
            Out::Csv(mut c) => {
                c.stop()?;
                None
            }
            Out::Parquet(p) => {
                p.stop();
                None
            }
            Out::Memory(b) => Some(b),
        };
        Ok(Finished {
            rows: written,
            comments,
            batch,
        })
    }
}

/// A comment line without its line end.
fn trimmed(line: &str) -> String {
    line.trim_end_matches(['\n', '\r']).to_string()
}

/// Whether a resumed file's identity line `line` is this run's (`tag`: the same rows of the
/// same sweep, and the same maker unless `allow_mixed`); its tag.
fn resumable(
    tag: &FileTag,
    line: &str,
    path: &Path,
    contents: Contents,
    allow_mixed: bool,
) -> Result<FileTag> {
    Ok(tag.resumable(line, path, contents, allow_mixed)?)
}

#[cfg(test)]
mod tests;
