//! Joining the files of a grid of searches run as shards (`optimize --shard K/N`): the
//! evaluations, validation and front files, each into the file the unsharded search writes.
//!
//! A search's rows do not depend on the other searches of its grid (each has its own seed
//! stream; the `row` column only numbers the file), so the unsharded file is the shards'
//! rows interleaved in the order it keeps, and its rows numbered again:
//! - evaluations: generation by generation (each generation of every search one batch), the
//!   searches in order within one;
//! - validation: every search's bests, then every search's reference;
//! - fronts: search by search.
//!
//! Each shard keeps that order itself, so the merge streams: one row of each input at a time.

use super::{cells, check_same_sweep, mixed_makers, Format, Part, LINES_PER_WRITE};
use crate::output::csv::SearchBlock;
use crate::output::damage::{damaged, Damage};
use crate::output::error::{Contents, IoContext, OutputError, Refusal, Result};
use crate::output::provenance::is_finished_record;
use crate::output::results::ParquetRows;
use crate::output::schema::{header_schema, KNEE_COLUMN, VALIDATION_COLUMNS};
use crate::output::sink::{Durability, Layout, Policy, Sink, Target};
use std::fs::File;
use std::io::{BufRead, BufReader, Read, Seek, SeekFrom};
use std::path::Path;

/// Which file of a search the inputs are, by their columns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Kind {
    Evaluations,
    Validation,
    Front,
}

impl Kind {
    /// The kind of a search's file with these columns; `None` for a sweep's rows.
    pub(super) fn of(header: &[String]) -> Option<Kind> {
        let has = |name: &str| header.iter().any(|h| h == name);
        if !has("opt.search") {
            return None;
        }
        Some(if has(KNEE_COLUMN.0) {
            Kind::Front
        } else if has(VALIDATION_COLUMNS[0].0) {
            Kind::Validation
        } else {
            Kind::Evaluations
        })
    }

    fn contents(self) -> Contents {
        match self {
            Kind::Evaluations => Contents::Evaluations,
            Kind::Validation => Contents::Validation,
            Kind::Front => Contents::Front,
        }
    }

    /// Whether its first column is `row`, numbered again by the merge.
    fn numbered(self) -> bool {
        self != Kind::Front
    }
}

/// Where a row goes in the merged file: the order its kind keeps (see the module's doc),
/// then its search.
type Key = (u64, u64);

/// The columns a row's [`Key`] is read from.
struct KeyColumns {
    kind: Kind,
    search: usize,
    /// `opt.generation` (evaluations) or `opt.role` (validation).
    first: Option<usize>,
}

impl KeyColumns {
    fn new(kind: Kind, header: &[String]) -> KeyColumns {
        let at = |name: &str| header.iter().position(|h| h == name);
        KeyColumns {
            kind,
            search: at("opt.search").expect("a search file's column"),
            first: match kind {
                Kind::Evaluations => at("opt.generation"),
                Kind::Validation => at(VALIDATION_COLUMNS[0].0),
                Kind::Front => None,
            },
        }
    }

    /// The key of a row whose cells `cell(i)` gives; `None` where a cell is not what its
    /// column holds.
    fn key<'a>(&self, cell: impl Fn(usize) -> Option<&'a str>) -> Option<Key> {
        let search = cell(self.search)?.parse().ok()?;
        let first = match (self.kind, self.first) {
            (Kind::Evaluations, Some(i)) => cell(i)?.parse().ok()?,
            (Kind::Validation, Some(i)) => match cell(i)? {
                "best" => 0,
                "reference" => 1,
                _ => return None,
            },
            _ => 0,
        };
        Some((first, search))
    }
}

/// Cell `i` of a CSV line (a quoted cell with its quotes: only numbers and names are asked
/// for here, which are never quoted).
fn cell_at(line: &str, i: usize) -> Option<&str> {
    let line = line.trim_end_matches(['\n', '\r']);
    let (mut k, mut start, mut quoted) = (0, 0, false);
    for (at, b) in line.bytes().enumerate() {
        match b {
            b'"' => quoted = !quoted,
            b',' if !quoted => {
                if k == i {
                    return Some(&line[start..at]);
                }
                k += 1;
                start = at + 1;
            }
            _ => {}
        }
    }
    (k == i).then(|| &line[start..])
}

/// One CSV line of `cells` (quoted where a cell must be).
fn csv_line(cells: &[String]) -> String {
    let mut out = String::new();
    for (k, c) in cells.iter().enumerate() {
        if k > 0 {
            out.push(',');
        }
        crate::output::csv::cell(c, &mut out);
    }
    out.push('\n');
    out
}

/// What an input gives next: a run record, or a row with its key and its line.
enum Item {
    Record(String),
    Row(Key, String),
}

/// The items of one input, in its order, its rows checked.
struct Stream<'a> {
    part: &'a Part,
    /// The searches its shard holds (`None`: a file of every search).
    block: Option<&'a SearchBlock>,
    keys: KeyColumns,
    want: usize,
    source: Source,
    /// Lines (CSV) or rows (Parquet) read.
    line: u64,
    last: Option<Key>,
}

enum Source {
    Csv(BufReader<File>),
    /// The run records not yet given, then the rows.
    Parquet(Vec<String>, Box<ParquetRows>),
}

impl<'a> Stream<'a> {
    fn open(part: &'a Part, kind: Kind) -> Result<Stream<'a>> {
        let merge = |e: OutputError| e.context("merge");
        let label = part.path.display();
        let source = match part.format {
            Format::Csv => {
                let mut r = BufReader::new(
                    File::open(&part.path).io(|| format!("merge: cannot open {label}"))?,
                );
                // The identity line and the header, read by `read_part` already.
                let mut skip = String::new();
                for _ in 0..2 {
                    skip.clear();
                    r.read_line(&mut skip).io(|| format!("merge: {label}"))?;
                }
                Source::Csv(r)
            }
            Format::Parquet => {
                let rows = ParquetRows::open(&part.path).map_err(merge)?;
                let mut records: Vec<String> = rows.comments.iter().skip(1).cloned().collect();
                records.reverse();
                Source::Parquet(records, Box::new(rows))
            }
        };
        Ok(Stream {
            part,
            block: part.tag.searches.as_ref(),
            keys: KeyColumns::new(kind, &part.header),
            want: part.header.len(),
            source,
            line: if part.format == Format::Csv { 2 } else { 0 },
            last: None,
        })
    }

    /// The next item; `None` at the end.
    fn next(&mut self) -> Result<Option<Item>> {
        let path = &self.part.path;
        let merge = |e: OutputError| e.context("merge");
        let (key, line) = match &mut self.source {
            Source::Csv(r) => {
                let mut line = String::new();
                if r.read_line(&mut line)
                    .io(|| format!("merge: {}", path.display()))?
                    == 0
                {
                    return Ok(None);
                }
                self.line += 1;
                if line.starts_with('#') && line.ends_with('\n') {
                    return Ok(Some(Item::Record(line)));
                }
                let got = cells(&line);
                if !line.ends_with('\n') {
                    let torn = Damage::Torn {
                        line: self.line,
                        cells: got,
                        want: self.want,
                    };
                    return Err(merge(damaged(path, torn)));
                }
                if got != self.want {
                    let bad = Damage::Ragged {
                        line: self.line,
                        cells: got,
                        want: self.want,
                    };
                    return Err(merge(damaged(path, bad)));
                }
                (self.keys.key(|i| cell_at(&line, i)), line)
            }
            Source::Parquet(records, rows) => {
                if let Some(r) = records.pop() {
                    return Ok(Some(Item::Record(r)));
                }
                let Some(row) = rows.next() else {
                    return Ok(None);
                };
                let row = row.map_err(merge)?;
                self.line += 1;
                (
                    self.keys.key(|i| row.get(i).map(String::as_str)),
                    csv_line(&row),
                )
            }
        };
        let out_of_place = |why: String| Refusal::SearchRowOutOfPlace {
            path: path.clone(),
            line: self.line,
            why,
        };
        let key = key.ok_or_else(|| out_of_place("its search columns are not numbers".into()))?;
        if let Some(block) = self.block {
            if !block.held.iter().any(|(a, b)| (*a..*b).contains(&key.1)) {
                let why = format!(
                    "a row of search {}, which the file's shard ({}) does not hold",
                    key.1,
                    block.field()
                );
                return Err(out_of_place(why).into());
            }
        }
        if self.last.is_some_and(|last| key < last) {
            return Err(out_of_place("a row out of the order the search writes".into()).into());
        }
        self.last = Some(key);
        Ok(Some(Item::Row(key, line)))
    }
}

/// The searches the inputs hold together, checked: each input a shard of one grid, no
/// search in two inputs, and (unless `allow_gaps`) every search of the grid in one.
fn blocks(parts: &[Part], allow_gaps: bool) -> Result<SearchBlock> {
    let mut held: Vec<(u64, u64, &Path)> = Vec::new();
    let mut of = None;
    for p in parts {
        let Some(b) = &p.tag.searches else {
            if parts.len() == 1 {
                // One whole file: a copy.
                continue;
            }
            return Err(Refusal::NotAShard {
                path: p.path.clone(),
                why: "holds every search of its grid, not a shard's (optimize --shard K/N); \
                      it has nothing to merge with"
                    .into(),
            }
            .into());
        };
        if of.is_some_and(|g| g != b.of) {
            return Err(Refusal::NotAShard {
                path: p.path.clone(),
                why: format!(
                    "is a shard of a grid of {} searches, the others of {}",
                    b.of,
                    of.unwrap_or(0)
                ),
            }
            .into());
        }
        of = Some(b.of);
        held.extend(b.held.iter().map(|&(a, z)| (a, z, p.path.as_path())));
    }
    let Some(of) = of else {
        return Ok(SearchBlock {
            held: Vec::new(),
            of: 0,
        });
    };
    held.sort_by_key(|h| (h.0, h.1));
    let mut out: Vec<(u64, u64)> = Vec::new();
    let mut expect = 0;
    let mut last: Option<&Path> = None;
    for &(a, z, path) in &held {
        if a < expect {
            return Err(Refusal::SearchesTwice {
                from: a,
                to: expect.min(z),
                a: last.unwrap_or(path).to_path_buf(),
                b: path.to_path_buf(),
            }
            .into());
        }
        if a > expect && !allow_gaps {
            return Err(Refusal::SearchesMissing {
                from: expect,
                to: a,
                of,
            }
            .into());
        }
        match out.last_mut() {
            Some((_, b)) if *b == a => *b = z,
            _ => out.push((a, z)),
        }
        expect = z;
        last = Some(path);
    }
    if expect < of && !allow_gaps {
        return Err(Refusal::SearchesMissing {
            from: expect,
            to: of,
            of,
        }
        .into());
    }
    Ok(SearchBlock { held: out, of })
}

/// The record saying that the search of evaluations file `part` finished, where the file ends
/// with one (an interrupted search's file does not).
fn finished_record_of(part: &Part) -> Result<Option<String>> {
    let last = match part.format {
        Format::Csv => {
            let label = part.path.display();
            let mut f = File::open(&part.path).io(|| format!("merge: cannot open {label}"))?;
            let len = f.metadata().io(|| format!("merge: {label}"))?.len();
            // The record is one short line: the file's last few kB hold it.
            f.seek(SeekFrom::Start(len.saturating_sub(4096)))
                .io(|| format!("merge: {label}"))?;
            let mut tail = Vec::new();
            f.read_to_end(&mut tail).io(|| format!("merge: {label}"))?;
            let tail = String::from_utf8_lossy(&tail);
            match tail.strip_suffix('\n') {
                Some(whole) => whole.rsplit('\n').next().map(|l| format!("{l}\n")),
                None => None,
            }
        }
        Format::Parquet => ParquetRows::open(&part.path)
            .map_err(|e| e.context("merge"))?
            .comments
            .last()
            .map(|l| format!("{}\n", l.trim_end())),
    };
    Ok(last.filter(|l| is_finished_record(l)))
}

/// The latest of the evaluations files' finished records where every one of `parts` has one;
/// `None` where one has none and `allow_gaps`, else the refusal that names it.
fn latest_finished_record(parts: &[Part], allow_gaps: bool) -> Result<Option<String>> {
    let mut latest = String::new();
    for p in parts {
        match finished_record_of(p)? {
            Some(r) => latest = latest.max(r),
            None if allow_gaps => return Ok(None),
            None => {
                return Err(Refusal::SearchUnfinished {
                    path: p.path.clone(),
                }
                .into())
            }
        }
    }
    Ok(Some(latest))
}

/// Merges the search files `parts` (all of `kind`) into `out`; returns the rows written.
/// Evaluations files must each end with the record of a finished search (unless
/// `allow_gaps`): an interrupted search's rows lack its last generations, which nothing else
/// in the merged file would show. The merged file ends with the latest of their records
/// where every input has one.
pub(super) fn merge(
    parts: Vec<Part>,
    kind: Kind,
    out: &Path,
    opts: super::MergeOptions,
) -> Result<u64> {
    check_same_sweep(&parts)?;
    let mixed = mixed_makers(&parts, opts.allow_mixed)?;
    let block = blocks(&parts, opts.allow_gaps)?;
    let finished = match kind {
        Kind::Evaluations => latest_finished_record(&parts, opts.allow_gaps)?,
        Kind::Validation | Kind::Front => None,
    };
    // One file of every search: a copy.
    let whole = parts.len() == 1 && parts[0].tag.searches.is_none();
    let complete = whole || block.held == [(0, block.of)];
    let base = &parts[0];
    let tag = crate::output::csv::FileTag {
        mixed: (!mixed.is_empty()).then(|| mixed.join(",")),
        searches: (!complete).then(|| block.clone()),
        ..base.tag.clone()
    };
    let layout = Layout::of_rows(
        kind.contents(),
        tag,
        header_schema(&base.header),
        Durability::Whole,
    );
    let policy = Policy {
        force: true,
        ..Policy::default()
    };
    let mut sink = Sink::open(Target::File(out.to_path_buf()), layout, policy)?;
    sink.begin(0, None)?;
    let mut streams = parts
        .iter()
        .map(|p| Stream::open(p, kind))
        .collect::<Result<Vec<_>>>()?;
    // Each input's next row, run records written as they come (before the rows they made).
    let mut heads: Vec<Option<(Key, String)>> = Vec::with_capacity(streams.len());
    let mut pending = String::new();
    let mut n_pending = 0u64;
    let mut written = 0u64;
    for s in &mut streams {
        heads.push(next_row(s, &mut sink, (&mut pending, &mut n_pending))?);
    }
    while let Some(k) = (0..heads.len())
        .filter(|&k| heads[k].is_some())
        .min_by_key(|&k| heads[k].as_ref().map(|h| h.0))
    {
        let (_, line) = heads[k].take().expect("a head");
        if kind.numbered() {
            let rest = &line[line.find(',').unwrap_or(line.len())..];
            pending.push_str(&written.to_string());
            pending.push_str(rest);
        } else {
            pending.push_str(&line);
        }
        n_pending += 1;
        written += 1;
        if n_pending == LINES_PER_WRITE {
            sink.write_lines(&pending, n_pending)?;
            (pending, n_pending) = (String::new(), 0);
        }
        heads[k] = next_row(&mut streams[k], &mut sink, (&mut pending, &mut n_pending))?;
    }
    sink.write_lines(&pending, n_pending)?;
    if let Some(record) = finished {
        sink.record(&record)?;
    }
    sink.finish()?;
    Ok(written)
}

/// The next row of `s`, writing the run records before it (after the rows pending).
fn next_row(
    s: &mut Stream,
    sink: &mut Sink,
    (pending, n_pending): (&mut String, &mut u64),
) -> Result<Option<(Key, String)>> {
    loop {
        match s.next()? {
            None => return Ok(None),
            Some(Item::Row(key, line)) => return Ok(Some((key, line))),
            // The inputs' records of a finished search: the merged file ends with one of its
            // own.
            Some(Item::Record(r)) if is_finished_record(&r) => {}
            Some(Item::Record(r)) => {
                sink.write_lines(pending, *n_pending)?;
                pending.clear();
                *n_pending = 0;
                sink.record(&r)?;
            }
        }
    }
}
