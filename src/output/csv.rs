//! The results CSV: one identifying comment line, a header, then one row per network in row
//! order.
//!
//! The first comment line (`# syncsweep ...`, [`FileTag`]) records which sweep (by content hash)
//! and which block of rows a file holds and what made them (version, commit, engine,
//! precision), so that `merge` and `--resume` refuse files of another sweep or maker. It holds
//! nothing that varies between runs; what does (time, command, threads, adapter) is on the
//! `# run` lines of `output::provenance`, one before the rows of each session. Without those
//! lines a merged set of shards is byte for byte the file an unsharded run writes.

use super::provenance::{Maker, IDENTITY, TRACE_IDENTITY};
use crate::model::{Network, Stepping};
use crate::physics::metrics::{Cell, Metrics, Status, METRIC_COLUMNS};
use crate::sweep::{Sweep, Value};
use std::fmt::Write as _;
use std::path::Path;

/// Whether `path` names a Parquet file (`.parquet` or `.pq`).
pub fn is_parquet(path: &Path) -> bool {
    matches!(
        path.extension().and_then(|e| e.to_str()),
        Some("parquet") | Some("pq")
    )
}

/// What the first comment line of a results file says: which rows of which sweep it holds
/// and what made them (rows of other makers do not mix silently).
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
    /// syncsweep version and commit, engine and precision ("unknown" in files of versions
    /// that did not record them).
    pub maker: Maker,
    /// Where rows of other makers were let in (`--allow-mixed`): what differed.
    pub mixed: Option<String>,
    /// A file of a grid of searches that holds only some of them (`optimize --shard`, or a
    /// merge with gaps): which (`searches=a..b/G`); `None` where it holds every search or is
    /// not a search's file.
    pub searches: Option<SearchBlock>,
}

/// The searches (grid points of a search file) a file holds: ranges of search numbers out of
/// the grid's.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SearchBlock {
    /// The ranges `a..b` of search numbers held, sorted and apart.
    pub held: Vec<(u64, u64)>,
    /// The searches of the whole grid.
    pub of: u64,
}

impl SearchBlock {
    /// `a..b,c..d/G`, as the identity line writes it.
    pub fn field(&self) -> String {
        let held: Vec<String> = self.held.iter().map(|(a, b)| format!("{a}..{b}")).collect();
        format!("{}/{}", held.join(","), self.of)
    }

    /// Reads [`SearchBlock::field`]'s text back.
    pub fn parse(v: &str) -> Option<SearchBlock> {
        let (held, of) = v.split_once('/')?;
        let held = held
            .split(',')
            .map(|r| {
                let (a, b) = r.split_once("..")?;
                Some((a.parse().ok()?, b.parse().ok()?))
            })
            .collect::<Option<Vec<(u64, u64)>>>()?;
        Some(SearchBlock {
            held,
            of: of.parse().ok()?,
        })
    }
}

impl FileTag {
    /// The tag for rows `start..end` of `sweep`, made by `maker`.
    pub fn new(sweep: &Sweep, start: u64, end: u64, maker: Maker) -> Self {
        Self {
            name: sweep.name.clone(),
            hash: sweep.hash.clone(),
            total: sweep.rows(),
            start,
            end,
            maker,
            mixed: None,
            searches: None,
        }
    }

    /// The tag of a file of a search (evaluations, validation, front) of `sweep` made by
    /// `maker`: no rows fixed in advance (`rows=0 block=0..0`), and the searches `block` of
    /// a shard.
    pub fn of_search(sweep: &Sweep, maker: Maker, block: Option<SearchBlock>) -> Self {
        let mut tag = FileTag::new(sweep, 0, 0, maker);
        tag.total = 0;
        tag.searches = block;
        tag
    }

    /// Whether `other` holds the same rows of the same sweep (makers aside). Names compare
    /// as the line writes them (whitespace as `_`), so a tag read back from a file matches
    /// the tag of the sweep that wrote it.
    pub(crate) fn same_rows(&self, other: &FileTag) -> bool {
        let name = |t: &FileTag| t.name.replace(char::is_whitespace, "_");
        (
            name(self),
            &self.hash,
            self.total,
            self.start,
            self.end,
            &self.searches,
        ) == (
            name(other),
            &other.hash,
            other.total,
            other.start,
            other.end,
            &other.searches,
        )
    }

    /// The identity `line` of the file `path` that `--resume` would continue, checked against
    /// this run's tag: the same rows of the same sweep (the file holding `contents`), and the
    /// same maker unless `allow_mixed`. Returns the file's tag.
    pub(crate) fn resumable(
        &self,
        line: &str,
        path: &Path,
        contents: super::error::Contents,
        allow_mixed: bool,
    ) -> Result<FileTag, super::error::Refusal> {
        use super::error::Refusal;
        let Some(found) = FileTag::parse(line).filter(|f| f.same_rows(self)) else {
            return Err(Refusal::NotThis {
                path: path.to_path_buf(),
                contents,
                found: line.trim_end().to_string(),
                expected: self.line().trim_end().to_string(),
            });
        };
        let d = found.maker.differences(&self.maker);
        if !d.is_empty() && !allow_mixed {
            return Err(Refusal::OtherMaker {
                path: path.to_path_buf(),
                differences: super::provenance::describe_differences(&d),
            });
        }
        Ok(found)
    }

    /// This tag of a file that rows of `maker` are about to join (`--allow-mixed`), with what
    /// differs added to its `mixed=` field (`engine:cpu+gpu,...`); `None` when `maker` is the
    /// file's own.
    pub(crate) fn mixed_with(&self, maker: &super::Maker) -> Option<FileTag> {
        let d = self.maker.differences(maker);
        if d.is_empty() {
            return None;
        }
        let mut parts: Vec<String> = self
            .mixed
            .as_deref()
            .map(|e| e.split(',').map(String::from).collect())
            .unwrap_or_default();
        parts.extend(d.iter().map(|(n, a, b)| format!("{n}:{a}+{b}")));
        Some(FileTag {
            mixed: Some(parts.join(",")),
            ..self.clone()
        })
    }

    /// The comment line, with its newline.
    pub fn line(&self) -> String {
        let m = &self.maker;
        let mut s = format!(
            "# syncsweep sweep={} sha256={} rows={} block={}..{} version={} commit={} engine={} precision={}",
            self.name.replace(char::is_whitespace, "_"),
            self.hash,
            self.total,
            self.start,
            self.end,
            m.version,
            m.commit,
            m.engine,
            m.precision
        );
        if let Some(b) = &self.searches {
            let _ = write!(s, " searches={}", b.field());
        }
        if let Some(x) = &self.mixed {
            let _ = write!(s, " mixed={}", x.replace(char::is_whitespace, "_"));
        }
        s.push('\n');
        s
    }

    /// The comment line of a trace of this tag's row (`# syncsweep trace ...`), with its
    /// newline: a trace is not a sweep's results, and says so.
    pub fn trace_line(&self) -> String {
        self.line().replacen(IDENTITY, TRACE_IDENTITY, 1)
    }

    /// Parses a comment line (an identity line, or a trace's).
    pub fn parse(line: &str) -> Option<FileTag> {
        use super::provenance::{comment, CommentKind};
        let (kind, fields) = comment(line)?;
        if kind == CommentKind::Run {
            return None;
        }
        let unknown = || "unknown".to_string();
        let mut tag = FileTag {
            name: String::new(),
            hash: String::new(),
            total: 0,
            start: 0,
            end: 0,
            maker: Maker {
                version: unknown(),
                commit: unknown(),
                engine: unknown(),
                precision: unknown(),
            },
            mixed: None,
            searches: None,
        };
        let (mut name, mut hash, mut total, mut block) = (false, false, false, false);
        for (k, v) in fields {
            match k.as_str() {
                "sweep" => (tag.name, name) = (v, true),
                "sha256" => (tag.hash, hash) = (v, true),
                "rows" => (tag.total, total) = (v.parse().ok()?, true),
                "block" => {
                    let (a, b) = v.split_once("..")?;
                    (tag.start, tag.end) = (a.parse().ok()?, b.parse().ok()?);
                    block = true;
                }
                "version" => tag.maker.version = v,
                "commit" => tag.maker.commit = v,
                "engine" => tag.maker.engine = v,
                "precision" => tag.maker.precision = v,
                "mixed" => tag.mixed = Some(v),
                "searches" => tag.searches = Some(SearchBlock::parse(&v)?),
                _ => {}
            }
        }
        (name && hash && total && block).then_some(tag)
    }
}

/// One CSV cell, quoted where it must be (a matrix holds commas).
pub(crate) fn cell(text: &str, out: &mut String) {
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
///
/// Numbers are the shortest decimal that reads back to the value in the precision that
/// computed it (`f32` values of the GPU engine as `f32`); sample and settle times of
/// fixed-step runs are `k dt` from the step index `k` (`0.82`, not `0.8200000000000001`);
/// `lambda2`, an eigenvalue, comes to 12 significant digits from
/// [`crate::model::network::topology::algebraic_connectivity`].
#[derive(Clone, Debug)]
pub(crate) struct RowFormat {
    /// Per parameter column: its cell, where it is the same on every row.
    fixed: Vec<Option<String>>,
    /// The metrics were computed in `f32`.
    f32_metrics: bool,
}

impl RowFormat {
    /// The format of `sweep`'s rows, whose metrics an engine computed at `precision`
    /// (`f64` or `f32`).
    pub fn new(sweep: &Sweep, precision: &str) -> Self {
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
        // Random initial conditions draw a seed per row, the plant's may (plant.seed_by),
        // and `plant.mode = "auto"` is written as the mode each row ran in.
        use crate::sweep::Key;
        for key in [Key::INITIAL_SEED, Key::PLANT_SEED, Key::PLANT_MODE] {
            if let Some(i) = sweep.param_index(&key.name()) {
                fixed[i] = None;
            }
        }
        // The replicate column, where there is one.
        fixed.resize(sweep.columns().len(), None);
        RowFormat {
            fixed,
            f32_metrics: precision == "f32",
        }
    }

    /// The same format, with the parameter at `index` written per row (a search's draws set
    /// `plant.seed`, which the sweep fixes).
    pub(crate) fn varying(mut self, index: usize) -> Self {
        self.fixed[index] = None;
        self
    }

    /// Whether the metrics were computed in `f32`.
    pub(crate) fn single(&self) -> bool {
        self.f32_metrics
    }

    /// The same format, with `n` more columns after the parameters, written per row.
    pub(crate) fn with_extra(mut self, n: usize) -> Self {
        self.fixed.resize(self.fixed.len() + n, None);
        self
    }

    /// Appends the results line (with its newline) of row `row`, whose parameter values are
    /// `params` and network `net`.
    pub fn line(&self, row: u64, params: &[Value], m: &Metrics, net: &Network, out: &mut String) {
        use std::fmt::Write as _;
        let _ = write!(out, "{row}");
        for (p, fixed) in params.iter().zip(&self.fixed) {
            out.push(',');
            match fixed {
                Some(c) => out.push_str(c),
                None => cell(&p.to_string(), out),
            }
        }
        let single = self.f32_metrics;
        for col in &METRIC_COLUMNS {
            out.push(',');
            match (col.cell)(m, net) {
                Cell::Value(Some(v)) => shortest(v, single, out),
                Cell::Time(Some(t)) => sample_time(t, &net.stepping, single, out),
                Cell::Value(None) | Cell::Time(None) => {}
                Cell::Count(k) => {
                    let _ = write!(out, "{k}");
                }
                Cell::Name(s) => out.push_str(s),
            }
        }
        out.push('\n');
    }
}

/// Appends the shortest decimal that reads back to `v` (to `v as f32` where `single`).
pub(crate) fn shortest(v: f64, single: bool, out: &mut String) {
    use std::fmt::Write as _;
    let _ = if single {
        write!(out, "{:?}", v as f32)
    } else {
        write!(out, "{v:?}")
    };
}

/// A sample time `t` (s) of a run stepped by `stepping` as it is written: for fixed steps
/// `k dt` from the step index, the decimal `k` times `dt`'s shortest decimal reads, rounded
/// once (or the duration, for the last, shortened step); for adaptive runs, or a time off the
/// grid, `t` itself (`single`: as f32).
pub(crate) fn clean_time(t: f64, stepping: &Stepping, single: bool) -> f64 {
    if !stepping.method.is_adaptive() && stepping.dt > 0.0 {
        let tol = if single {
            1e-6 * t.abs().max(stepping.dt)
        } else {
            0.0
        };
        if (t - stepping.duration).abs() <= tol {
            return stepping.duration;
        }
        let k = (t / stepping.dt).round();
        if (0.0..1e15).contains(&k) && (k * stepping.dt - t).abs() <= tol {
            if let Some(v) = decimal_multiple(k as u64, stepping.dt) {
                return v;
            }
        }
    }
    if single {
        f64::from(t as f32)
    } else {
        t
    }
}

/// Appends [`clean_time`]'s shortest decimal.
pub(crate) fn sample_time(t: f64, stepping: &Stepping, single: bool, out: &mut String) {
    use std::fmt::Write as _;
    let v = clean_time(t, stepping, single);
    if single && v == f64::from(t as f32) {
        shortest(v, true, out);
    } else {
        let _ = write!(out, "{v:?}");
    }
}

/// `k` times the value of `dt`'s shortest decimal, rounded once to `f64` (`82 * 0.01 = 0.82`).
fn decimal_multiple(k: u64, dt: f64) -> Option<f64> {
    // dt = digits * 10^exp, from its shortest decimal; the last dt's is kept per thread (rows
    // of a sweep mostly share one).
    thread_local! {
        static LAST: std::cell::Cell<(u64, u64, i32)> = const { std::cell::Cell::new((u64::MAX, 0, 0)) };
    }
    let (bits, mut digits, mut exp) = LAST.with(|c| c.get());
    if bits != dt.to_bits() {
        let text = format!("{dt:e}"); // "1e-2", "2.5e-3"
        let (mant, e) = text.split_once('e')?;
        let (int, frac) = mant.split_once('.').unwrap_or((mant, ""));
        digits = format!("{int}{frac}").parse().ok()?;
        exp = e.parse::<i32>().ok()? - frac.len() as i32;
        LAST.with(|c| c.set((dt.to_bits(), digits, exp)));
    }
    let scaled = digits.checked_mul(k)?;
    // An integer below 2^53 over an exact power of ten: one correctly rounded division.
    const POW10: [f64; 23] = [
        1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
        1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
    ];
    if scaled < (1 << 53) && (-22..=0).contains(&exp) {
        return Some(scaled as f64 / POW10[(-exp) as usize]);
    }
    format!("{scaled}e{exp}").parse().ok()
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
    /// Adds the counts of `other`.
    pub fn add_counts(&mut self, other: &StatusCounts) {
        self.ok += other.ok;
        self.diverged += other.diverged;
        self.singular += other.singular;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Method;

    fn stepping(method: Method, dt: f64, duration: f64) -> Stepping {
        Stepping {
            method,
            dt,
            duration,
            rtol: 1e-8,
            atol: 1e-10,
        }
    }

    fn time(t: f64, s: &Stepping, single: bool) -> String {
        let mut out = String::new();
        sample_time(t, s, single, &mut out);
        out
    }

    #[test]
    fn sample_times_are_step_multiples_as_decimals() {
        let s = stepping(Method::Rk4, 0.01, 4.0);
        assert_eq!(82.0 * 0.01, 0.8200000000000001);
        assert_eq!(time(82.0 * 0.01, &s, false), "0.82");
        assert_eq!(time(0.0, &s, false), "0.0");
        assert_eq!(time(4.0, &s, false), "4.0");
        assert_eq!(time(300.0 * 0.01, &s, false), "3.0");
        // The GPU's f32 clock.
        assert_eq!(time((82.0f32 * 0.01f32) as f64, &s, true), "0.82");
        // A shortened last step ends on the duration.
        let s = stepping(Method::Euler, 0.003, 0.01);
        assert_eq!(time(0.01, &s, false), "0.01");
        assert_eq!(time(3.0 * 0.003, &s, false), "0.009");
        // Adaptive runs: the time itself.
        let s = stepping(Method::Dopri5, 0.01, 4.0);
        assert_eq!(time(0.8200000000000001, &s, false), "0.8200000000000001");
    }

    #[test]
    fn a_tag_read_back_holds_the_same_rows_whatever_the_name() {
        let tag = FileTag {
            name: "my sweep".into(),
            hash: "ab".into(),
            total: 4,
            start: 0,
            end: 4,
            maker: super::super::provenance::Maker::this_build("cpu", "f64"),
            mixed: None,
            searches: None,
        };
        let back = FileTag::parse(&tag.line()).unwrap();
        assert_eq!(back.name, "my_sweep");
        assert!(back.same_rows(&tag) && tag.same_rows(&back));
        // A shard of a grid of searches says which, and is another shard's file to no one.
        let shard = |held: Vec<(u64, u64)>| FileTag {
            total: 0,
            end: 0,
            searches: Some(SearchBlock { held, of: 5 }),
            ..tag.clone()
        };
        let a = shard(vec![(0, 2), (3, 5)]);
        assert!(a.line().contains(" searches=0..2,3..5/5"), "{}", a.line());
        let back = FileTag::parse(&a.line()).unwrap();
        assert_eq!(back.searches, a.searches);
        assert!(back.same_rows(&a) && !back.same_rows(&shard(vec![(0, 2)])));
        assert!(FileTag::parse(&a.line().replace("/5", "/x")).is_none());
    }

    #[test]
    fn f32_values_are_written_as_f32() {
        let mut out = String::new();
        shortest(0.01f32 as f64, true, &mut out);
        assert_eq!(out, "0.01");
        out.clear();
        shortest(0.01f32 as f64, false, &mut out);
        assert_eq!(out, "0.009999999776482582");
    }
}
