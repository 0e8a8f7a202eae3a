//! What is wrong with a file given where a results file is read, worded once for every
//! command that reads one (`summary`, `compare`, `plot`, `merge`, `run --resume`): the file,
//! the line, what was expected there, and what most likely fixes it.

use super::error::OutputError;
use std::fs::File;
use std::io::{BufRead, BufReader, Read, Seek, SeekFrom};
use std::path::Path;

/// What is wrong with a file given as a results file.
#[derive(Debug)]
#[non_exhaustive]
pub enum Damage {
    /// It cannot be opened (missing, a folder, not readable): the system's error.
    Unopenable(std::io::Error),
    /// A sweep file (TOML), not the results of one.
    SweepFile,
    /// The time series of `syncsweep trace`, not a sweep's results.
    Trace,
    /// Nothing in it.
    Empty,
    /// Comment lines only: no header, no rows.
    NoHeader,
    /// Its first line is not the `# syncsweep` identity line (which `merge` needs); `found` is
    /// that line.
    NoIdentity {
        /// The first line as found.
        found: String,
    },
    /// The last line is cut off: no line end, or fewer cells than the header.
    Torn {
        /// Its line number (1-based).
        line: u64,
        /// Its cells.
        cells: usize,
        /// The header's cells.
        want: usize,
    },
    /// A line, not the last, with another number of cells than the header.
    Ragged {
        /// Its line number (1-based).
        line: u64,
        /// Its cells.
        cells: usize,
        /// The header's cells.
        want: usize,
    },
    /// A row that does not start with its row number.
    NoRowNumber {
        /// Its line number (1-based).
        line: u64,
    },
    /// Not text: a Parquet file not named `.parquet`, an image, ...
    NotText {
        /// The line where the reader gave up (1-based).
        line: u64,
        /// The file starts as a Parquet file does.
        parquet: bool,
    },
    /// Not a Parquet file syncsweep can read: the reader's words.
    NotParquet(String),
    /// Anything else the CSV reader refused: where, and its words.
    Unreadable {
        /// The line (1-based), where known.
        line: Option<u64>,
        /// The reader's words.
        why: String,
    },
}

/// The error for `path`, damaged as `d` says: one wording in every command. A file that
/// cannot be opened stays an I/O error (with the system's error as its source); the rest are
/// results errors.
pub fn damaged(path: &Path, d: Damage) -> OutputError {
    let f = path.display();
    let expected = "a results file that `syncsweep run -o FILE` or `syncsweep merge -o FILE` \
                    wrote (CSV, or Parquet named .parquet or .pq)";
    let msg = match d {
        Damage::Unopenable(source) => {
            let verb = if path.is_dir() { "read" } else { "open" };
            let mut what = format!("cannot {verb} {f}: expected {expected}");
            let journal = super::journal::journal_path(path);
            if source.kind() == std::io::ErrorKind::NotFound && journal.exists() {
                // A Parquet run writes its file when it ends; until then its rows are in
                // the journal.
                what.push_str(&format!(
                    "; the run that writes it was interrupted ({} holds its rows so far): \
                     finish it by giving the command that wrote it again with --resume \
                     (`syncsweep run SWEEP.toml -o {f} --resume`, or `syncsweep optimize`)",
                    journal.display()
                ));
            } else if source.kind() == std::io::ErrorKind::NotFound {
                what.push_str("; check the path");
            }
            return OutputError::Io { what, source };
        }
        Damage::SweepFile => format!(
            "{f} is a sweep file, not a results file: run it with `syncsweep run {f} -o {}` \
             first, and give that results file here",
            csv_name(path)
        ),
        Damage::Trace => format!(
            "{f} is a trace (the time series of one network, from `syncsweep trace`), not a \
             sweep's results; expected {expected}"
        ),
        Damage::Empty => format!(
            "{f} is empty; expected {expected}. A run that stopped before its first line? \
             Run it again with {}",
            rerun(path, "--force")
        ),
        Damage::NoHeader => format!(
            "{f} has no header line (only comment lines): expected the column names (`row,...,status`) \
             after its `# syncsweep` line. A run that stopped before writing it? Run it again \
             with {}",
            rerun(path, "--force")
        ),
        Damage::NoIdentity { found } => format!(
            "{f}: line 1 is {:?}, expected the `# syncsweep sweep=... rows=... block=...` line \
             that every output of `syncsweep run` starts with: not a syncsweep output (or an \
             edited one); write it with `syncsweep run SWEEP.toml -o {f} --shard K/N`",
            clip(found.trim_end())
        ),
        Damage::Torn { line, cells, want } => {
            let got = if cells == want {
                "has no line end".to_string()
            } else {
                format!("has {cells} of the header's {want} cells and no line end")
            };
            format!(
                "{f}: line {line}, the last, is cut off (it {got}); expected whole rows. The run \
                 that wrote it was interrupted: finish it with {}",
                rerun(path, "--resume")
            )
        }
        Damage::Ragged { line, cells, want } => format!(
            "{f}: line {line} has {cells} cells, expected {want} as in the header: the file is \
             damaged (edited, or two files run together?); write it again with `syncsweep run` \
             (or `syncsweep merge` for shards)"
        ),
        Damage::NoRowNumber { line } => format!(
            "{f}: line {line} does not start with a row number; expected a row (`ROW,...`) or a \
             `#` comment line: the file is damaged (edited?); write it again with `syncsweep run`"
        ),
        Damage::NotText { line, parquet: true } => format!(
            "{f} is a Parquet file (not CSV text, line {line}): name it .parquet or .pq and give \
             that name"
        ),
        Damage::NotText { line, .. } => format!(
            "{f}: line {line} is not text (not UTF-8); expected {expected}"
        ),
        Damage::NotParquet(why) => format!(
            "{f} is not a Parquet file that syncsweep can read ({why}); expected {expected}. A \
             Parquet run that was interrupted leaves its rows in {}: finish it with {}",
            super::journal::journal_path(path).display(),
            rerun(path, "--resume")
        ),
        Damage::Unreadable { line, why } => match line {
            Some(l) => format!("{f}: line {l}: {why}; expected {expected}"),
            None => format!("{f}: {why}; expected {expected}"),
        },
    };
    OutputError::Results(msg)
}

/// A long line shortened for a message.
fn clip(s: &str) -> String {
    if s.chars().count() <= 60 {
        s.to_string()
    } else {
        format!("{}...", s.chars().take(60).collect::<String>())
    }
}

/// The results file a sweep file `path` would be run into: its name with `.csv` (another
/// where that is its own name).
fn csv_name(path: &Path) -> String {
    let stem = path
        .file_stem()
        .map_or("out".into(), |s| s.to_string_lossy().to_string());
    if path
        .file_name()
        .is_some_and(|n| *n == *format!("{stem}.csv"))
    {
        format!("{stem}-results.csv")
    } else {
        format!("{stem}.csv")
    }
}

/// `` `syncsweep run SWEEP -o FILE FLAG` ``, SWEEP the sweep file its first run record names
/// (`sweep_file=`), or a placeholder.
fn rerun(path: &Path, flag: &str) -> String {
    let sweep = sweep_file_of(path).unwrap_or_else(|| "SWEEP.toml".into());
    format!("`syncsweep run {sweep} -o {} {flag}`", path.display())
}

/// The sweep file named by the first run record of the results CSV `path` (within its first
/// lines), when it is a plain word.
fn sweep_file_of(path: &Path) -> Option<String> {
    let r = BufReader::new(File::open(path).ok()?);
    for line in r.lines().take(4) {
        let line = line.ok()?;
        if let Some(rec) = line.strip_prefix("# run ") {
            let v = rec.split(' ').find_map(|f| f.strip_prefix("sweep_file="))?;
            return (!v.is_empty() && !v.starts_with('"')).then(|| v.to_string());
        }
    }
    None
}

/// What a file given as a results file is, before it is parsed: refuses a file that cannot
/// be opened, a sweep file, a trace, an empty file, and (for a CSV) a Parquet file.
pub(crate) fn check_results_file(path: &Path) -> Result<(), OutputError> {
    let mut f = File::open(path).map_err(|e| damaged(path, Damage::Unopenable(e)))?;
    if path.is_dir() {
        let e = std::io::Error::other("it is a folder");
        return Err(damaged(path, Damage::Unopenable(e)));
    }
    if path.extension().and_then(|e| e.to_str()) == Some("toml") {
        return Err(damaged(path, Damage::SweepFile));
    }
    let mut head = Vec::with_capacity(4096);
    (&mut f)
        .take(4096)
        .read_to_end(&mut head)
        .map_err(|e| damaged(path, Damage::Unopenable(e)))?;
    if head.iter().all(u8::is_ascii_whitespace) {
        return Err(damaged(path, Damage::Empty));
    }
    if super::csv::is_parquet(path) {
        return Ok(());
    }
    if head.starts_with(b"PAR1") {
        return Err(damaged(
            path,
            Damage::NotText {
                line: 1,
                parquet: true,
            },
        ));
    }
    let text = String::from_utf8_lossy(&head);
    if text.starts_with(super::provenance::TRACE_IDENTITY) {
        return Err(damaged(path, Damage::Trace));
    }
    // A sweep file under another name: its first line that is neither blank nor a comment
    // opens a TOML table (a CSV header never starts with `[`).
    let first = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'));
    if first.is_some_and(|l| l.starts_with('[')) {
        return Err(damaged(path, Damage::SweepFile));
    }
    Ok(())
}

/// The error for a CSV reader's `e` on the results file `path` (whose header has `want`
/// cells): a cut-off last line, a ragged line, bytes that are not text, or the reader's words
/// with the line.
pub(crate) fn csv_damage(path: &Path, e: &csv::Error, want: usize) -> OutputError {
    let line = e.position().map(|p| p.line());
    let d = match e.kind() {
        csv::ErrorKind::Io(io) => {
            return damaged(
                path,
                Damage::Unopenable(std::io::Error::new(io.kind(), io.to_string())),
            )
        }
        csv::ErrorKind::Utf8 { pos, .. } => Damage::NotText {
            line: pos.as_ref().map_or(1, |p| p.line()),
            parquet: false,
        },
        csv::ErrorKind::UnequalLengths { pos, len, .. } => {
            // The reader's line is where it began to look for the record, which is the line
            // of a comment before it: the record's own line is counted here.
            let line = pos
                .as_ref()
                .and_then(|p| record_lines(path).get(p.record() as usize).copied())
                .unwrap_or_else(|| pos.as_ref().map_or(0, |p| p.line()));
            let cells = *len as usize;
            if torn_tail(path) == Some(line) {
                Damage::Torn { line, cells, want }
            } else {
                Damage::Ragged { line, cells, want }
            }
        }
        _ => Damage::Unreadable {
            line,
            why: e.to_string(),
        },
    };
    damaged(path, d)
}

/// The line (1-based) of each record of the CSV `path` (the header first): its lines that
/// are neither blank nor `#` comments.
pub(crate) fn record_lines(path: &Path) -> Vec<u64> {
    let Ok(f) = File::open(path) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let mut r = BufReader::new(f);
    let mut buf = Vec::new();
    let mut n = 0u64;
    while r.read_until(b'\n', &mut buf).unwrap_or(0) > 0 {
        n += 1;
        let blank = buf.iter().all(u8::is_ascii_whitespace);
        if !blank && !buf.starts_with(b"#") {
            out.push(n);
        }
        buf.clear();
    }
    out
}

/// Whether the file `path` ends without a line end (its last row cut off), and if so that
/// line's number (1-based).
pub(crate) fn torn_tail(path: &Path) -> Option<u64> {
    let mut f = File::open(path).ok()?;
    let len = f.seek(SeekFrom::End(0)).ok()?;
    if len == 0 {
        return None;
    }
    f.seek(SeekFrom::End(-1)).ok()?;
    let mut last = [0u8; 1];
    f.read_exact(&mut last).ok()?;
    if last[0] == b'\n' {
        return None;
    }
    f.seek(SeekFrom::Start(0)).ok()?;
    let mut n = 0u64;
    let mut r = BufReader::new(f);
    let mut buf = Vec::new();
    while r.read_until(b'\n', &mut buf).ok()? > 0 {
        n += 1;
        buf.clear();
    }
    Some(n)
}
