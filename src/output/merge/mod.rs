//! Joining shard outputs back into one file in row order (a sweep's rows here; a grid of
//! searches' files in [`searches`]).

mod searches;

use super::batch::ColumnData;
use super::csv::{is_parquet, FileTag};
use super::damage::{check_results_file, damaged, Damage};
use super::error::{Contents, IoContext, OutputError, Refusal, Result};
use super::provenance::describe_differences;
use super::results::{ParquetBatches, ParquetRows};
use super::schema::header_schema;
use super::sink::{refuse_overwrite, Durability, Layout, Policy, Sink, Target};
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

/// How `merge` may bend its rules.
#[derive(Clone, Copy, Debug, Default)]
pub struct MergeOptions {
    /// Merge although rows are missing; the output's first line lists the rows it holds.
    pub allow_gaps: bool,
    /// Merge files of different versions, engines or precisions; the output records it.
    pub allow_mixed: bool,
    /// Overwrite an existing non-empty output.
    pub force: bool,
}

/// `a..b,c..d`: the row ranges in `rows` (sorted, distinct).
fn ranges(rows: &[(u64, u64)]) -> String {
    if rows.is_empty() {
        return "none".into();
    }
    rows.iter()
        .map(|(a, b)| format!("{a}..{b}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// Merges shard files into `out`. Refuses files of different sweeps, different columns or
/// different makers (unless `allow_mixed`), overlapping rows, missing rows unless
/// `allow_gaps`, and an existing output unless `force`. The shards of a grid of searches
/// (their evaluations, validation or front files) merge by the same rules, by searches
/// instead of rows ([`searches`]). Run records (`# run` lines) are kept
/// before the rows they made. Returns the number of rows written.
///
/// Inputs and output may be CSV or Parquet (by extension), in any mix: rows go from each
/// input to the output through [`super::sink`], as CSV lines where both are CSV and typed
/// otherwise, never through a temporary file of the other format. The output is written
/// under a temporary name and renamed onto its own once whole.
pub fn merge(inputs: &[PathBuf], out: &Path, opts: MergeOptions) -> Result<u64> {
    if inputs.is_empty() {
        return Err(OutputError::NoInputs);
    }
    // Before reading the inputs, so that a refusal costs nothing.
    refuse_overwrite(out, opts.force)?;
    let mut parts = inputs.iter().map(read_part).collect::<Result<Vec<_>>>()?;
    if let Some(kind) = searches::Kind::of(&parts[0].header) {
        return searches::merge(parts, kind, out, opts);
    }
    check_same_sweep(&parts)?;
    let mixed = mixed_makers(&parts, opts.allow_mixed)?;
    let base = &parts[0];
    let tag = FileTag {
        start: 0,
        end: base.tag.total,
        mixed: (!mixed.is_empty()).then(|| mixed.join(",")),
        ..base.tag.clone()
    };
    let layout = Layout::of_rows(
        Contents::Rows,
        tag.clone(),
        header_schema(&base.header),
        Durability::Whole,
    );
    parts.sort_by_key(|p| (p.first_row.unwrap_or(p.tag.start), p.tag.start));
    let policy = Policy {
        force: true,
        ..Policy::default()
    };
    let mut sink = Sink::open(Target::File(out.to_path_buf()), layout, policy)?;
    sink.begin(0, None)?;
    let mut rows = Rows::default();
    for p in &parts {
        match p.format {
            Format::Csv => copy_csv(p, &mut sink, &mut rows, opts.allow_gaps)?,
            Format::Parquet => copy_parquet(p, &mut sink, &mut rows, opts.allow_gaps)?,
        }
    }
    let total = tag.total;
    if rows.expect < total && !opts.allow_gaps {
        return Err(Refusal::RowsMissing {
            from: rows.expect,
            to: total,
            before: None,
        }
        .into());
    }
    // The first line says which rows the output holds, known now.
    sink.retag(&identity_line(&tag, &rows.held));
    sink.finish()?;
    Ok(rows.written)
}

/// How an input is written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Csv,
    Parquet,
}

/// One input, as its first lines describe it.
struct Part {
    path: PathBuf,
    format: Format,
    tag: FileTag,
    header: Vec<String>,
    first_row: Option<u64>,
}

/// The rows copied so far.
#[derive(Default)]
struct Rows {
    /// The row the next one must be (one past the last copied).
    expect: u64,
    /// How many rows were copied.
    written: u64,
    /// The row ranges copied, `a..b` each, in order.
    held: Vec<(u64, u64)>,
}

/// Reads an input's identity line, header and first row: what decides whether it may join
/// the others, and where.
fn read_part(p: &PathBuf) -> Result<Part> {
    let merge = |e: OutputError| e.context("merge");
    check_results_file(p).map_err(merge)?;
    let no_identity = |found: String| merge(damaged(p, Damage::NoIdentity { found }));
    if is_parquet(p) {
        let mut rows = ParquetRows::open(p).map_err(merge)?;
        let first = rows.comments.first().cloned().unwrap_or_default();
        let tag = FileTag::parse(&first).ok_or_else(|| no_identity(first.clone()))?;
        let header = rows.header.clone();
        let first_row = match rows.next() {
            Some(row) => row.map_err(merge)?.first().and_then(|c| c.parse().ok()),
            None => None,
        };
        return Ok(Part {
            path: p.clone(),
            format: Format::Parquet,
            tag,
            header,
            first_row,
        });
    }
    let label = p.display();
    let f = File::open(p).map_err(|e| merge(damaged(p, Damage::Unopenable(e))))?;
    let mut r = BufReader::new(f);
    let mut tag_line = String::new();
    let mut header = String::new();
    r.read_line(&mut tag_line)
        .io(|| format!("merge: {label}"))?;
    r.read_line(&mut header).io(|| format!("merge: {label}"))?;
    let tag = FileTag::parse(&tag_line).ok_or_else(|| no_identity(tag_line.clone()))?;
    if header.trim().is_empty() || header.starts_with('#') {
        return Err(merge(damaged(p, Damage::NoHeader)));
    }
    let header = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(header.as_bytes())
        .records()
        .next()
        .and_then(|r| r.ok())
        .map(|r| r.iter().map(String::from).collect())
        .unwrap_or_default();
    let mut first = String::new();
    loop {
        first.clear();
        let n = r.read_line(&mut first).io(|| format!("merge: {label}"))?;
        if n == 0 || !first.starts_with('#') {
            break;
        }
    }
    let first_row = first.split(',').next().and_then(|s| s.trim().parse().ok());
    Ok(Part {
        path: p.clone(),
        format: Format::Csv,
        tag,
        header,
        first_row,
    })
}

/// Refuses inputs of different sweeps or different columns: their rows are not one table.
fn check_same_sweep(parts: &[Part]) -> Result<()> {
    let base = &parts[0];
    for p in &parts[1..] {
        if p.tag.hash != base.tag.hash || p.tag.total != base.tag.total {
            return Err(Refusal::OtherSweeps {
                a: base.path.clone(),
                b: p.path.clone(),
                hash_a: base.tag.hash.clone(),
                hash_b: p.tag.hash.clone(),
            }
            .into());
        }
        if p.header != base.header {
            return Err(Refusal::ColumnsDiffer {
                a: base.path.clone(),
                b: p.path.clone(),
            }
            .into());
        }
    }
    Ok(())
}

/// The output's `mixed=` items: the inputs' own and where their makers differ from the
/// first's. Refuses a difference unless `allow_mixed`.
fn mixed_makers(parts: &[Part], allow_mixed: bool) -> Result<Vec<String>> {
    let base = &parts[0];
    let mut mixed: Vec<String> = Vec::new();
    for p in parts {
        if let Some(m) = &p.tag.mixed {
            mixed.extend(m.split(',').map(String::from));
        }
        let d = base.tag.maker.differences(&p.tag.maker);
        if !d.is_empty() && !allow_mixed {
            return Err(Refusal::MakersDiffer {
                a: base.path.clone(),
                b: p.path.clone(),
                differences: describe_differences(&d),
            }
            .into());
        }
        for (n, a, b) in d {
            let f = format!("{n}:{a}+{b}");
            if !mixed.contains(&f) {
                mixed.push(f);
            }
        }
    }
    Ok(mixed)
}

/// The cells of one CSV line: its commas outside quotes, plus one.
fn cells(line: &str) -> usize {
    let mut quoted = false;
    let mut n = 1;
    for b in line.trim_end_matches(['\n', '\r']).bytes() {
        match b {
            b'"' => quoted = !quoted,
            b',' if !quoted => n += 1,
            _ => {}
        }
    }
    n
}

/// Rows of CSV lines gathered before they go to the sink together.
const LINES_PER_WRITE: u64 = 65_536;

/// Copies one CSV input past its first two lines into the sink, refusing torn lines, rows
/// seen before and (unless `allow_gaps`) rows skipped; its run records stay before the rows
/// they made.
fn copy_csv(p: &Part, sink: &mut Sink, rows: &mut Rows, allow_gaps: bool) -> Result<()> {
    let label = p.path.display();
    let merge = |e: OutputError| e.context("merge");
    let mut r = BufReader::new(File::open(&p.path).io(|| format!("merge: cannot open {label}"))?);
    let mut line = String::new();
    let mut n_line = 0;
    let want = p.header.len();
    let (mut pending, mut n_pending) = (String::new(), 0u64);
    loop {
        line.clear();
        if r.read_line(&mut line).io(|| format!("merge: {label}"))? == 0 {
            break;
        }
        n_line += 1;
        if n_line <= 2 {
            continue;
        }
        if line.starts_with('#') && line.ends_with('\n') {
            // A run record: it stays before the rows it made.
            sink.write_lines(&pending, n_pending)?;
            (pending, n_pending) = (String::new(), 0);
            sink.record(&line)?;
            continue;
        }
        if !line.ends_with('\n') {
            let torn = Damage::Torn {
                line: n_line,
                cells: cells(&line),
                want,
            };
            return Err(merge(damaged(&p.path, torn)));
        }
        let got = cells(&line);
        if got != want {
            let bad = Damage::Ragged {
                line: n_line,
                cells: got,
                want,
            };
            return Err(merge(damaged(&p.path, bad)));
        }
        let Some(row) = line.split(',').next().and_then(|s| s.parse().ok()) else {
            let bad = Damage::NoRowNumber { line: n_line };
            return Err(merge(damaged(&p.path, bad)));
        };
        rows.admit(row, &p.path, allow_gaps)?;
        pending.push_str(&line);
        n_pending += 1;
        if n_pending == LINES_PER_WRITE {
            sink.write_lines(&pending, n_pending)?;
            (pending, n_pending) = (String::new(), 0);
        }
    }
    sink.write_lines(&pending, n_pending)
}

/// Copies one Parquet input into the sink, typed: its run records, then its rows (refused as
/// [`copy_csv`] refuses them).
fn copy_parquet(p: &Part, sink: &mut Sink, rows: &mut Rows, allow_gaps: bool) -> Result<()> {
    let merge = |e: OutputError| e.context("merge");
    let batches = ParquetBatches::open(&p.path).map_err(merge)?;
    for record in batches.comments.iter().skip(1) {
        sink.record(record)?;
    }
    for batch in batches {
        let batch = batch.map_err(merge)?;
        if let Some(ColumnData::Int64 { values, valid }) = batch.columns.first() {
            for (i, (&row, &ok)) in values.iter().zip(valid).enumerate() {
                if !ok {
                    let bad = Damage::NoRowNumber { line: i as u64 + 1 };
                    return Err(merge(damaged(&p.path, bad)));
                }
                rows.admit(row as u64, &p.path, allow_gaps)?;
            }
        }
        sink.write_batch(&batch)?;
    }
    Ok(())
}

impl Rows {
    /// Records `row` as copied from `path`, where it may come next: not seen before, and
    /// (unless `allow_gaps`) with no row skipped.
    fn admit(&mut self, row: u64, path: &Path, allow_gaps: bool) -> Result<()> {
        let expect = self.expect;
        if row < expect {
            return Err(Refusal::RowTwice {
                row,
                path: path.to_path_buf(),
            }
            .into());
        }
        if row > expect && !allow_gaps {
            return Err(Refusal::RowsMissing {
                from: expect,
                to: row,
                before: Some(path.to_path_buf()),
            }
            .into());
        }
        match self.held.last_mut() {
            Some((_, b)) if *b == row => *b = row + 1,
            _ => self.held.push((row, row + 1)),
        }
        self.expect = row + 1;
        self.written += 1;
        Ok(())
    }
}

/// The output's identity line: the sweep's, with the rows it holds where some are missing.
fn identity_line(tag: &FileTag, held: &[(u64, u64)]) -> String {
    let total = tag.total;
    let complete = total == 0 || held == [(0, total)];
    let mut first = tag.line();
    if !complete {
        // A merge with gaps says which rows it holds.
        first.pop();
        first.push_str(&format!(" holds={}\n", ranges(held)));
    }
    first
}
