//! The results CSV: one identifying comment line, a header, then one row per network in row
//! order.
//!
//! The comment line (`# syncsweep ...`) records which sweep (by content hash) and which block of
//! rows a file holds, so that `merge` and `--resume` can refuse files of another sweep. It holds
//! nothing that varies between runs (no times, no paths), so a merged set of shards is byte for
//! byte the file an unsharded run writes.

use crate::metrics::{Metrics, Status};
use crate::sweep::{Sweep, Value};
use std::fmt::Write as _;

/// The metric columns, after the parameters.
pub const METRIC_COLUMNS: &[&str] = &[
    "sync_err_max",
    "sync_err_final",
    "sync_time",
    "track_err_final",
    "track_time",
    "sync_iae",
    "tau_peak",
    "tau_rms",
    "effort",
    "lambda2",
    "steps",
    "status",
];

/// What the comment line of a results file says.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FileTag {
    /// `sweep.name`.
    pub name: String,
    /// SHA-256 of the sweep file.
    pub hash: String,
    /// Rows of the whole sweep.
    pub total: u64,
    /// First row of this file's block.
    pub start: u64,
    /// One past the last row of this file's block.
    pub end: u64,
}

impl FileTag {
    /// The tag for rows `start..end` of `sweep`.
    pub fn new(sweep: &Sweep, start: u64, end: u64) -> Self {
        Self {
            name: sweep.name.clone(),
            hash: sweep.hash.clone(),
            total: sweep.rows(),
            start,
            end,
        }
    }

    /// The comment line, with its newline.
    pub fn line(&self) -> String {
        format!(
            "# syncsweep sweep={} sha256={} rows={} block={}..{}\n",
            self.name.replace(char::is_whitespace, "_"),
            self.hash,
            self.total,
            self.start,
            self.end
        )
    }

    /// Parses a comment line.
    pub fn parse(line: &str) -> Option<FileTag> {
        let rest = line.trim_end().strip_prefix("# syncsweep ")?;
        let mut name = None;
        let mut hash = None;
        let mut total = None;
        let mut block = None;
        for field in rest.split(' ') {
            let (k, v) = field.split_once('=')?;
            match k {
                "sweep" => name = Some(v.to_string()),
                "sha256" => hash = Some(v.to_string()),
                "rows" => total = v.parse().ok(),
                "block" => {
                    let (a, b) = v.split_once("..")?;
                    block = Some((a.parse().ok()?, b.parse().ok()?));
                }
                _ => {}
            }
        }
        let (start, end) = block?;
        Some(FileTag {
            name: name?,
            hash: hash?,
            total: total?,
            start,
            end,
        })
    }
}

/// The header line, with its newline.
pub fn header_line(sweep: &Sweep) -> String {
    let mut cols = vec!["row".to_string()];
    cols.extend(sweep.columns());
    cols.extend(METRIC_COLUMNS.iter().map(|s| s.to_string()));
    let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
    w.write_record(&cols).expect("in memory");
    String::from_utf8(w.into_inner().expect("in memory")).expect("utf8")
}

/// One CSV cell, quoted where it must be (a matrix holds commas).
fn cell(text: &str, out: &mut String) {
    if text.contains([',', '"', '\n', '\r']) {
        out.push('"');
        out.push_str(&text.replace('"', "\"\""));
        out.push('"');
    } else {
        out.push_str(text);
    }
}

/// Writes the results lines of one sweep. The parameters that no row changes are formatted
/// once, not once per row: a row costs the formatting of what varies.
#[derive(Clone, Debug)]
pub struct RowFormat {
    /// Per parameter column: its cell, where it is the same on every row.
    fixed: Vec<Option<String>>,
}

impl RowFormat {
    /// The format of `sweep`'s rows.
    pub fn new(sweep: &Sweep) -> Self {
        let mut fixed: Vec<Option<String>> = sweep
            .params
            .iter()
            .map(|p| match &p.values {
                crate::sweep::Values::Fixed(v) => {
                    let mut c = String::new();
                    cell(&v.to_string(), &mut c);
                    Some(c)
                }
                _ => None,
            })
            .collect();
        // Random initial conditions draw a seed per row.
        if let Some(i) = sweep.param_index("initial.seed") {
            fixed[i] = None;
        }
        // The replicate column, where there is one.
        fixed.resize(sweep.columns().len(), None);
        RowFormat { fixed }
    }

    /// Appends the results line (with its newline) of row `row`, whose parameter values are
    /// `params`.
    pub fn line(
        &self,
        row: u64,
        params: &[Value],
        m: &Metrics,
        lambda2: Option<f64>,
        out: &mut String,
    ) {
        use std::fmt::Write as _;
        let _ = write!(out, "{row}");
        for (p, fixed) in params.iter().zip(&self.fixed) {
            out.push(',');
            match fixed {
                Some(c) => out.push_str(c),
                None => cell(&p.to_string(), out),
            }
        }
        let mut num = |x: Option<f64>| {
            out.push(',');
            if let Some(v) = x {
                let _ = write!(out, "{v:?}");
            }
        };
        num(m.sync_err_max);
        num(m.sync_err_final);
        num(m.sync_time);
        num(m.track_err_final);
        num(m.track_time);
        num(Some(m.sync_iae));
        num(m.tau_peak);
        num(m.tau_rms);
        num(Some(m.effort));
        num(lambda2);
        let _ = writeln!(out, ",{},{}", m.steps, m.status.name());
    }
}

/// Counts of rows by status.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StatusCounts {
    /// `ok` rows.
    pub ok: u64,
    /// `diverged` rows.
    pub diverged: u64,
    /// `singular` rows.
    pub singular: u64,
}

impl StatusCounts {
    /// Counts one row.
    pub fn add(&mut self, s: Status) {
        match s {
            Status::Ok => self.ok += 1,
            Status::Diverged => self.diverged += 1,
            Status::Singular => self.singular += 1,
        }
    }
    /// All rows.
    pub fn total(&self) -> u64 {
        self.ok + self.diverged + self.singular
    }
    /// `ok=.. diverged=.. singular=..`.
    pub fn describe(&self) -> String {
        let mut s = String::new();
        let _ = write!(
            s,
            "ok={} diverged={} singular={}",
            self.ok, self.diverged, self.singular
        );
        s
    }
}
