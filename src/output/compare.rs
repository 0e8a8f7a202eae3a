//! `syncsweep compare`: for each pair of levels of one parameter (`network.topology`), with
//! every other parameter held equal, how much one metric differs between them, how sure that
//! is, and how often each level wins.
//!
//! Rows are grouped into *cells*: rows whose parameters agree everywhere but in the compared
//! column, the replicate and the drawn `initial.seed` and `plant.seed`. *Paired* (`--paired-on
//! sweep.replicate`): in each cell, the row of level A and the row of level B with the same
//! replicate make a pair; with common random numbers (`initial.seed_by = "replicate"`) they
//! share their start, so their difference is the parameter's alone. The estimate is the mean
//! of the pair differences `A - B`, with Student's t interval on them (n - 1 degrees of
//! freedom). *Unpaired*: every row of A against every row of B of the same cell; the estimate
//! is the mean over cells of `mean(A) - mean(B)`, with Welch's t interval on the rows after
//! each cell's mean is taken out of them (so that the cells' own differences are not noise).
//! The median is that of the differences (paired) or of all A x B differences in the cells
//! (unpaired); "wins" is the share of those differences in which a level has the better value
//! (lower by default). Rows that are not `ok` or whose metric is empty are left out, and
//! counted.

use super::error::{OutputError, Result};
use super::results::Table;
use crate::physics::metrics::METRIC_COLUMNS;
use crate::stats::holm::holm;
use crate::stats::ranks;
use crate::stats::student::{self, mean, variance};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Which test gives the p-values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Test {
    /// Student's t: on the pair differences (paired), Welch's on the cell-centred rows.
    #[default]
    T,
    /// The rank tests: Wilcoxon's signed ranks on the pair differences (paired), Mann-Whitney
    /// U on the cell-centred rows (aligned ranks; one cell: the plain U test).
    Wilcoxon,
}

/// What to compare.
#[derive(Clone, Debug)]
pub struct CompareOptions {
    /// The metric column (`sync_iae`).
    pub metric: String,
    /// The parameter whose levels are compared (`network.topology`).
    pub between: String,
    /// The column that pairs rows across levels (`sweep.replicate`), if any.
    pub paired_on: Option<String>,
    /// Whether a higher value of the metric is the better one.
    pub higher_is_better: bool,
    /// The interval's level, in (0, 1) (0.95).
    pub level: f64,
    /// The test of the p-values.
    pub test: Test,
}

/// The comparison of two levels.
#[derive(Clone, Debug, PartialEq)]
pub struct PairResult {
    /// The first level.
    pub a: String,
    /// The second level.
    pub b: String,
    /// Pairs (paired), or A x B combinations within cells (unpaired).
    pub n: usize,
    /// Of them, those that are not copies: pairs whose differences (paired), or values of a
    /// level (unpaired), agree within a cell to a relative [`COPY_TOL`] count once. The
    /// estimate and its interval are over these.
    pub distinct: usize,
    /// Why the interval is not to be read as the data's (their copies), where it is not.
    pub note: Option<String>,
    /// Cells that hold both levels.
    pub cells: usize,
    /// The estimate of `A - B` (the metric's unit).
    pub mean: f64,
    /// The median difference.
    pub median: f64,
    /// The interval of the estimate at the options' level (lower, upper): Student's t on the
    /// pair differences, or Welch's; NaN with too few values.
    pub ci: (f64, f64),
    /// The two-sided p-value of "no difference" by the options' test.
    pub p: f64,
    /// `p` adjusted by Holm's step-down over the pairs of this comparison.
    pub p_holm: f64,
    /// The rank test's null distribution (`exact`, `permutation`, `asymptotic`); `None`
    /// under the t test.
    pub null: Option<&'static str>,
    /// The share of differences in which A has the better value.
    pub a_wins: f64,
    /// The share in which B has.
    pub b_wins: f64,
}

/// Values that agree to this relative difference are copies of one run (the same start, the
/// same plant, a deterministic engine), not independent draws.
pub const COPY_TOL: f64 = 1e-12;

fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= COPY_TOL * a.abs().max(b.abs()).max(f64::MIN_POSITIVE)
}

/// `values` without the copies of an earlier one.
fn distinct(values: impl IntoIterator<Item = f64>) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for v in values {
        if !out.iter().any(|&u| same(u, v)) {
            out.push(v);
        }
    }
    out
}

/// What [`compare`] found.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// The options it ran with.
    pub options: CompareOptions,
    /// The unit of the metric ("" where the column has none).
    pub unit: &'static str,
    /// Rows read.
    pub rows: usize,
    /// Rows left out (not `ok`, or an empty metric).
    pub left_out: usize,
    /// One entry per pair of levels, in the order the levels first appear.
    pub pairs: Vec<PairResult>,
}

/// Compares the levels of `opts.between` in the results file `path` (CSV or Parquet).
pub fn compare(path: &Path, opts: &CompareOptions) -> Result<Comparison> {
    if !(opts.level > 0.0 && opts.level < 1.0) {
        return Err(OutputError::Invalid(format!(
            "--level {}: the interval's level is a share between 0 and 1 (0.95 for 95 %)",
            opts.level
        )));
    }
    let t = Table::read(path)?;
    let metric = t.column(&opts.metric, path)?;
    let between = t.column(&opts.between, path)?;
    let paired = opts
        .paired_on
        .as_deref()
        .map(|c| t.column(c, path))
        .transpose()?;
    let status = t.column("status", path)?;
    let unit = METRIC_COLUMNS
        .iter()
        .find(|c| c.name == opts.metric)
        .map(|c| c.unit)
        .ok_or_else(|| {
            let names = METRIC_COLUMNS.iter().map(|c| c.name);
            let near = crate::sweep::suggest::did_you_mean(&opts.metric, names);
            OutputError::Invalid(format!(
                "--metric {}: not a metric column{near}; metrics are: {}",
                opts.metric,
                METRIC_COLUMNS
                    .iter()
                    .map(|c| c.name)
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })?;
    let first_metric = t.column(METRIC_COLUMNS[0].name, path)?;
    if between >= first_metric {
        return Err(OutputError::Invalid(format!(
            "--between {}: a metric; compare the levels of a parameter (network.topology, network.scheme, control.law, ...)",
            opts.between
        )));
    }
    // The cell of a row: every parameter but the compared one, the pairing column, the
    // replicate and the drawn seed.
    let skip: Vec<&str> = [
        "row",
        opts.between.as_str(),
        "sweep.replicate",
        "initial.seed",
        "plant.seed",
    ]
    .into_iter()
    .chain(opts.paired_on.as_deref())
    .collect();
    let key_cols: Vec<usize> = (0..first_metric)
        .filter(|&c| !skip.contains(&t.header[c].as_str()))
        .collect();
    let mut levels: Vec<String> = Vec::new();
    // cell -> level -> (pairing value, metric)
    type Cells = BTreeMap<Vec<String>, BTreeMap<String, Vec<(String, f64)>>>;
    let mut cells: Cells = BTreeMap::new();
    let mut left_out = 0;
    for r in &t.rows {
        let value = r[metric].parse::<f64>().ok().filter(|x| x.is_finite());
        let (true, Some(v)) = (r[status] == "ok", value) else {
            left_out += 1;
            continue;
        };
        let level = &r[between];
        if !levels.contains(level) {
            levels.push(level.clone());
        }
        let key: Vec<String> = key_cols.iter().map(|&c| r[c].clone()).collect();
        let pair_value = paired.map(|c| r[c].clone()).unwrap_or_default();
        cells
            .entry(key)
            .or_default()
            .entry(level.clone())
            .or_default()
            .push((pair_value, v));
    }
    if levels.len() < 2 {
        return Err(OutputError::Invalid(format!(
            "--between {}: {} holds {} level(s) among its ok rows; a comparison needs two",
            opts.between,
            path.display(),
            levels.len()
        )));
    }
    let better = |d: f64| {
        if opts.higher_is_better {
            d > 0.0
        } else {
            d < 0.0
        }
    };
    let mut pairs = Vec::new();
    for i in 0..levels.len() {
        for j in i + 1..levels.len() {
            let (a, b) = (&levels[i], &levels[j]);
            let mut diffs = Vec::new();
            let mut kept = Vec::new();
            let (mut centred_a, mut centred_b, mut cell_means) =
                (Vec::new(), Vec::new(), Vec::new());
            let (mut n_cells, mut all, mut most_each) = (0, 0, 0);
            for by_level in cells.values() {
                let (Some(xa), Some(xb)) = (by_level.get(a), by_level.get(b)) else {
                    continue;
                };
                n_cells += 1;
                if paired.is_some() {
                    let mut cell = Vec::new();
                    for (p, va) in xa {
                        if let Some((_, vb)) = xb.iter().find(|(q, _)| q == p) {
                            cell.push(va - vb);
                        }
                    }
                    all += cell.len();
                    most_each = most_each.max(cell.len());
                    diffs.extend(cell.iter().copied());
                    kept.extend(distinct(cell));
                } else {
                    let da = distinct(xa.iter().map(|x| x.1));
                    let db = distinct(xb.iter().map(|x| x.1));
                    all += xa.len().max(xb.len());
                    most_each = most_each.max(xa.len().max(xb.len()));
                    let ma = mean(&da);
                    let mb = mean(&db);
                    cell_means.push(ma - mb);
                    let m = mean(&[da.as_slice(), db.as_slice()].concat());
                    centred_a.extend(da.iter().map(|x| x - m));
                    centred_b.extend(db.iter().map(|x| x - m));
                    for va in &da {
                        for vb in &db {
                            diffs.push(va - vb);
                            kept.push(va - vb);
                        }
                    }
                }
            }
            let (t, rank) = if paired.is_some() {
                let rank = (opts.test == Test::Wilcoxon).then(|| ranks::wilcoxon(&kept));
                (student::paired(&kept), rank)
            } else {
                let m = mean(&cell_means);
                let (na, nb) = (centred_a.len(), centred_b.len());
                let t = student::welch_from(
                    m,
                    (variance(&centred_a) / na as f64, na),
                    (variance(&centred_b) / nb as f64, nb),
                );
                let rank = (opts.test == Test::Wilcoxon)
                    .then(|| ranks::mann_whitney(&centred_a, &centred_b));
                (t, rank)
            };
            let (estimate, ci) = (t.estimate, t.interval(opts.level));
            let unique = if paired.is_some() {
                kept.len()
            } else {
                centred_a.len().max(centred_b.len())
            };
            let note = (unique < all).then(|| {
                let what = if paired.is_some() {
                    format!("{all} pairs give {unique} distinct differences")
                } else {
                    format!("{all} rows per level give {unique} distinct values")
                };
                if unique <= n_cells {
                    format!(
                        "{what}: the {most_each} replicates of a cell are copies (1 distinct \
                         {} per cell), so the interval is not meaningful; make the replicates \
                         differ where the metric is scored (a random start scored from the start, \
                         a plant spread or sensor noise with plant.seed_by = \"replicate\")",
                        if paired.is_some() {
                            "difference"
                        } else {
                            "value"
                        }
                    )
                } else {
                    format!("{what}: copies (equal to a relative {COPY_TOL:e}) count once")
                }
            });
            let n = diffs.len();
            let wins = |f: &dyn Fn(f64) -> bool| {
                kept.iter().filter(|&&d| f(d)).count() as f64 / kept.len().max(1) as f64
            };
            pairs.push(PairResult {
                a: a.clone(),
                b: b.clone(),
                n,
                distinct: unique,
                note,
                cells: n_cells,
                mean: estimate,
                median: median(&mut kept.clone()),
                ci,
                p: rank.map_or_else(|| t.p(), |r| r.p),
                p_holm: f64::NAN,
                null: rank.map(|r| r.null.name()),
                a_wins: wins(&|d| better(d)),
                b_wins: wins(&|d| better(-d)),
            });
        }
    }
    let adjusted = holm(&pairs.iter().map(|p| p.p).collect::<Vec<_>>());
    for (p, h) in pairs.iter_mut().zip(adjusted) {
        p.p_holm = h;
    }
    Ok(Comparison {
        options: opts.clone(),
        unit,
        rows: t.rows.len(),
        left_out,
        pairs,
    })
}

fn median(x: &mut [f64]) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    x.sort_by(f64::total_cmp);
    let n = x.len();
    if n % 2 == 1 {
        x[n / 2]
    } else {
        0.5 * (x[n / 2 - 1] + x[n / 2])
    }
}

impl Comparison {
    /// The test's name, as the JSON gives it.
    fn test_name(&self) -> &'static str {
        match (self.options.test, self.options.paired_on.is_some()) {
            (Test::T, true) => "student_t_paired",
            (Test::T, false) => "welch_t_cell_centred",
            (Test::Wilcoxon, true) => "wilcoxon_signed_rank",
            (Test::Wilcoxon, false) => "mann_whitney_u_cell_centred",
        }
    }

    /// The table `syncsweep compare` prints.
    pub fn text(&self) -> String {
        let o = &self.options;
        let u = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" ({})", self.unit)
        };
        let level = format!("{} %", 100.0 * o.level);
        let test = match (o.test, o.paired_on.is_some()) {
            (Test::T, _) => "the same t",
            (Test::Wilcoxon, true) => "Wilcoxon's signed ranks on the pair differences",
            (Test::Wilcoxon, false) => "Mann-Whitney U on the rows, cell means taken out",
        };
        let mut s = String::new();
        let _ =
            writeln!(
            s,
            "{} between levels of {}, {}; {} rows, {} left out (not ok, or empty); {} is better",
            o.metric,
            o.between,
            match &o.paired_on {
                Some(p) => format!("paired on {p}"),
                None => "unpaired".into(),
            },
            self.rows,
            self.left_out,
            if o.higher_is_better { "higher" } else { "lower" }
        );
        let _ = writeln!(
            s,
            "interval: {level}, {}; p: two-sided, {test}; p Holm: Holm's step-down over the {} \
             pair{}",
            if o.paired_on.is_some() {
                "Student's t on the pair differences"
            } else {
                "Welch's t, cell means taken out"
            },
            self.pairs.len(),
            if self.pairs.len() == 1 { "" } else { "s" }
        );
        let _ = writeln!(
            s,
            "{:<14} {:<14} {:>6} {:>6} {:>13} {:>13} {:>27} {:>10} {:>10} {:>7} {:>7}",
            "A",
            "B",
            "n",
            "cells",
            format!("mean A-B{u}"),
            "median",
            format!("{level} interval"),
            "p",
            "p Holm",
            "A wins",
            "B wins"
        );
        for p in &self.pairs {
            let _ = writeln!(
                s,
                "{:<14} {:<14} {:>6} {:>6} {:>13.5e} {:>13.5e} [{:>12.5e}, {:>12.5e}] {:>10.3e} {:>10.3e} {:>6.1}% {:>6.1}%",
                p.a,
                p.b,
                p.n,
                p.cells,
                p.mean,
                p.median,
                p.ci.0,
                p.ci.1,
                p.p,
                p.p_holm,
                100.0 * p.a_wins,
                100.0 * p.b_wins
            );
        }
        let notes: Vec<&PairResult> = self.pairs.iter().filter(|p| p.note.is_some()).collect();
        let one =
            notes.len() == self.pairs.len() && notes.windows(2).all(|w| w[0].note == w[1].note);
        if let (true, Some(p)) = (one && notes.len() > 1, notes.first()) {
            let _ = writeln!(s, "note, every pair: {}", p.note.as_deref().unwrap_or(""));
        } else {
            for p in notes {
                let n = p.note.as_deref().unwrap_or("");
                let _ = writeln!(s, "note, {} against {}: {n}", p.a, p.b);
            }
        }
        s
    }

    /// The same as JSON, for scripts.
    pub fn json(&self) -> String {
        let num = |x: f64| {
            if x.is_finite() {
                format!("{x:?}")
            } else {
                "null".into()
            }
        };
        let str_ = |x: &str| format!("\"{}\"", x.replace('\\', "\\\\").replace('"', "\\\""));
        let o = &self.options;
        let pairs: Vec<String> = self
            .pairs
            .iter()
            .map(|p| {
                format!(
                    "{{\"a\": {}, \"b\": {}, \"n\": {}, \"distinct\": {}, \"note\": {}, \"cells\": {}, \"mean\": {}, \"median\": {}, \"ci\": [{}, {}], \"level\": {}, \"p\": {}, \"p_holm\": {}, \"p_method\": {}, \"a_wins\": {}, \"b_wins\": {}}}",
                    str_(&p.a),
                    str_(&p.b),
                    p.n,
                    p.distinct,
                    p.note.as_deref().map_or("null".into(), str_),
                    p.cells,
                    num(p.mean),
                    num(p.median),
                    num(p.ci.0),
                    num(p.ci.1),
                    num(o.level),
                    num(p.p),
                    num(p.p_holm),
                    p.null.map_or("null".into(), str_),
                    num(p.a_wins),
                    num(p.b_wins)
                )
            })
            .collect();
        format!(
            "{{\"metric\": {}, \"unit\": {}, \"between\": {}, \"paired_on\": {}, \"interval\": {}, \"level\": {}, \"test\": {}, \"correction\": \"holm\", \"better\": {}, \"rows\": {}, \"left_out\": {}, \"pairs\": [{}]}}\n",
            str_(&o.metric),
            str_(self.unit),
            str_(&o.between),
            o.paired_on.as_deref().map_or("null".into(), str_),
            str_(if o.paired_on.is_some() { "student_t_paired" } else { "welch_t_cell_centred" }),
            num(o.level),
            str_(self.test_name()),
            str_(if o.higher_is_better { "higher" } else { "lower" }),
            self.rows,
            self.left_out,
            pairs.join(", ")
        )
    }
}
