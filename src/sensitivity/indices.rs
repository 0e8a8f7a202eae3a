//! The indices of a samples file: per grid point and metric, Sobol' indices or Morris's
//! screening over the factors, from the rows in the order the design placed them
//! ([`crate::stats::sobol`], [`crate::stats::morris`]), as a table whose columns are the grid
//! point's and [`crate::output::schema::INDEX_COLUMNS`].

use super::spec::{Method, SensitivitySpec};
use crate::error::{Error, Result};
use crate::output::batch::RowBatch;
use crate::output::results::Table;
use crate::output::schema::{column_type, Column, ColumnType};
use crate::sweep::Sweep;
use std::path::Path;

/// The indices of every grid point and metric, and what was left out on the way.
#[derive(Clone, Debug)]
pub struct Analysis {
    /// One row per grid point, metric and factor (and pair of factors, for second order).
    pub batch: RowBatch,
    /// Base samples (trajectories) left out (`drop = "base_sample"`) and metrics that could
    /// not be analysed at a grid point (no variance, empty cells), one line each.
    pub notes: Vec<String>,
    /// A line per grid point and metric ranking the factors (total order, or `mu_star`).
    pub ranking: Vec<String>,
}

/// The index columns a file of `spec`'s method has, in order.
fn index_columns(spec: &SensitivitySpec) -> Vec<&'static str> {
    match spec.method {
        Method::Sobol { second_order, .. } => {
            let mut c = vec!["metric", "parameter"];
            if second_order {
                c.push("parameter_2");
            }
            c.extend(["base_samples", "S1", "S1_conf", "ST", "ST_conf"]);
            if second_order {
                c.extend(["S2", "S2_conf"]);
            }
            c.push("level");
            c
        }
        Method::Morris { .. } => vec![
            "metric",
            "parameter",
            "trajectories",
            "mu",
            "mu_star",
            "sigma",
            "mu_star_conf",
            "level",
        ],
    }
}

/// The grid axes' parameters of `sweep` (positions in its params).
fn grid_params(sweep: &Sweep) -> Vec<usize> {
    (0..sweep.params.len())
        .filter(|&i| sweep.params[i].values.is_axis())
        .collect()
}

/// The columns of an indices file of `sweep`: its grid axes, then the index columns.
pub fn indices_schema(sweep: &Sweep, spec: &SensitivitySpec) -> Vec<Column> {
    let mut cols: Vec<Column> = grid_params(sweep)
        .into_iter()
        .map(|i| {
            let name = sweep.params[i].def.name.clone();
            let ty = column_type(&name).unwrap_or(ColumnType::Text);
            Column { name, ty }
        })
        .collect();
    cols.extend(index_columns(spec).into_iter().map(|n| Column {
        name: n.into(),
        ty: column_type(n).expect("an index column"),
    }));
    cols
}

/// The columns of a samples file the indices read: `row`, `status`, the grid axes, the
/// factors and the metrics.
pub fn read_columns(sweep: &Sweep) -> Vec<&str> {
    let mut c = vec!["row", "status"];
    let params = grid_params(sweep)
        .into_iter()
        .chain(sweep.sampled().iter().copied());
    c.extend(params.map(|i| sweep.params[i].def.name.as_str()));
    if let Some(spec) = &sweep.sensitivity {
        c.extend(spec.metrics.iter().copied());
    }
    c
}

/// A cell as a number: `None` for an empty or unreadable cell, or one not finite.
fn number(cell: &str) -> Option<f64> {
    cell.parse::<f64>().ok().filter(|x| x.is_finite())
}

/// An index as text, or an empty cell where it is not defined.
fn cell(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        String::new()
    }
}

/// The indices of the samples file `path` (read as `t`) of `sweep`. Refuses a file of
/// another sweep, one that lacks rows (a shard, an interrupted run), and, unless
/// `drop = "base_sample"`, a grid point with a row that is not `ok`.
pub fn analyze(sweep: &Sweep, t: &Table, path: &Path) -> Result<Analysis> {
    let spec = sweep
        .sensitivity
        .as_ref()
        .ok_or_else(|| Error::Invalid(format!("{} has no [sensitivity] table", sweep.file)))?;
    let label = path.display();
    if let Some(tag) = &t.tag {
        if tag.hash != sweep.hash {
            return Err(Error::Invalid(format!(
                "{label}: the samples of another file (sweep {}, SHA-256 {}), not of {}: give \
                 the samples file this sensitivity file made",
                tag.name,
                &tag.hash[..12.min(tag.hash.len())],
                sweep.file
            )));
        }
    }
    let col = |name: &str| t.column(name, path).map_err(Error::from);
    let row_c = col("row")?;
    let status_c = col("status")?;
    let d = sweep.sampled().len();
    let factors: Vec<usize> = sweep
        .sampled()
        .iter()
        .map(|&i| col(&sweep.params[i].def.name))
        .collect::<Result<_>>()?;
    let metrics: Vec<(&str, usize)> = spec
        .metrics
        .iter()
        .map(|&m| col(m).map(|c| (m, c)))
        .collect::<Result<_>>()?;
    // Rows by number: every row of the sweep, once.
    let rows = sweep.rows() as usize;
    let mut at: Vec<Option<usize>> = vec![None; rows];
    for (k, r) in t.rows.iter().enumerate() {
        let i = r[row_c].parse::<usize>().ok().filter(|&i| i < rows);
        match i {
            Some(i) if at[i].is_none() => at[i] = Some(k),
            _ => {
                return Err(Error::Invalid(format!(
                    "{label}, line {}: row \"{}\" is not a row of {} (0..{rows}) or is there \
                     twice",
                    t.lines[k], r[row_c], sweep.file
                )))
            }
        }
    }
    let missing = at.iter().filter(|a| a.is_none()).count();
    if missing > 0 {
        let first = at.iter().position(Option::is_none).unwrap_or(0);
        return Err(Error::Invalid(format!(
            "{label} lacks {missing} of the {rows} rows (the first, row {first}): the indices \
             need every row; finish it with --resume, or merge the shards (`syncsweep merge`) \
             and run `syncsweep sensitivity {} -o MERGED --resume --indices ...`",
            sweep.file
        )));
    }
    let at: Vec<usize> = at.into_iter().map(|a| a.expect("every row")).collect();
    let per_point = sweep.samples as usize;
    let unit = spec.unit_rows(d) as usize;
    let units = per_point / unit;
    let grid = grid_params(sweep);
    let schema = indices_schema(sweep, spec);
    let mut batch = RowBatch::new(&schema);
    let (mut notes, mut ranking, mut refused) = (Vec::new(), Vec::new(), Vec::new());
    let mut jobs: Vec<Job> = Vec::new();
    let what = spec.unit_name();
    for g in 0..rows / per_point {
        let row = |u: usize, k: usize| &t.rows[at[g * per_point + u * unit + k]];
        let first = row(0, 0);
        let point: Vec<String> = grid
            .iter()
            .map(|&i| {
                let c = t.column(&sweep.params[i].def.name, path).unwrap_or(0);
                first[c].clone()
            })
            .collect();
        let point_name = match grid.is_empty() {
            true => "the sweep".to_string(),
            false => grid
                .iter()
                .zip(&point)
                .map(|(&i, v)| format!("{} = {v}", sweep.params[i].def.name))
                .collect::<Vec<_>>()
                .join(", "),
        };
        // Units holding a row that is not ok, and those rows' statuses.
        let mut not_ok: Vec<(u64, String)> = Vec::new();
        let mut bad_units = vec![false; units];
        for (u, bad) in bad_units.iter_mut().enumerate() {
            for k in 0..unit {
                let r = row(u, k);
                if r[status_c] != "ok" {
                    *bad = true;
                    not_ok.push(((g * per_point + u * unit + k) as u64, r[status_c].clone()));
                }
            }
        }
        if !not_ok.is_empty() {
            let held = bad_units.iter().filter(|&&b| b).count();
            let mut by: std::collections::BTreeMap<&str, usize> = Default::default();
            for (_, s) in &not_ok {
                *by.entry(s.as_str()).or_default() += 1;
            }
            let counts = by
                .iter()
                .map(|(s, n)| format!("{n} {s}"))
                .collect::<Vec<_>>()
                .join(", ");
            if !spec.drop_base_samples {
                refused.push(format!(
                    "{point_name}: {} rows not ok ({counts}; the first, row {}), in {held} of \
                     {units} {what}s",
                    not_ok.len(),
                    not_ok[0].0
                ));
                continue;
            }
            notes.push(format!(
                "{point_name}: left out {held} of {units} {what}s (drop = \"base_sample\") for \
                 their {} rows not ok ({counts})",
                not_ok.len()
            ));
        }
        for &(m, mc) in &metrics {
            // A unit whose rows are ok but whose metric cell is empty (a settling time never
            // reached) cannot be read either.
            let kept: Vec<usize> = (0..units)
                .filter(|&u| !bad_units[u] && (0..unit).all(|k| number(&row(u, k)[mc]).is_some()))
                .collect();
            let empty = units - bad_units.iter().filter(|&&b| b).count() - kept.len();
            if empty > 0 && !spec.drop_base_samples {
                notes.push(format!(
                    "{point_name}: {m} not analysed: it is empty on some row of {empty} {what}s \
                     (drop = \"base_sample\" leaves them out)"
                ));
                continue;
            }
            if empty > 0 {
                notes.push(format!(
                    "{point_name}: {m}: left out {empty} more {what}s where it is empty"
                ));
            }
            let y: Vec<f64> = kept
                .iter()
                .flat_map(|&u| (0..unit).map(move |k| (u, k)))
                .map(|(u, k)| number(&row(u, k)[mc]).expect("kept"))
                .collect();
            let x: Vec<Vec<f64>> = match spec.method {
                Method::Sobol { .. } => Vec::new(),
                Method::Morris { .. } => kept
                    .iter()
                    .flat_map(|&u| (0..unit).map(move |k| (u, k)))
                    .map(|(u, k)| {
                        factors
                            .iter()
                            .map(|&c| number(&row(u, k)[c]).unwrap_or(f64::NAN))
                            .collect()
                    })
                    .collect(),
            };
            jobs.push(Job {
                point: point.clone(),
                point_name: point_name.clone(),
                metric: m,
                units: kept.len(),
                y,
                x,
                seed: crate::sweep::design::derive_seed(spec.seed ^ 0xB007, g as u64),
            });
        }
    }
    if !refused.is_empty() {
        return Err(Error::Invalid(format!(
            "{label}: an estimator needs every row of a grid point, and {} grid point{} {} rows \
             that are not ok: {}; its rows stay in {label}; set sensitivity.drop = \
             \"base_sample\" to leave out the {what}s that hold them (and say how many), then \
             run again with --resume (the samples stay this analysis's: only the indices \
             are computed again)",
            refused.len(),
            if refused.len() == 1 { "" } else { "s" },
            if refused.len() == 1 { "has" } else { "have" },
            refused.join("; ")
        )));
    }
    // The estimators, one analysis (grid point and metric) per task.
    let estimates: Vec<std::result::Result<Estimate, String>> = {
        use rayon::prelude::*;
        jobs.par_iter().map(|j| estimate(spec, d, j)).collect()
    };
    let name = |j: usize| sweep.params[sweep.sampled()[j]].def.name.clone();
    let level = cell(spec.level);
    for (job, e) in jobs.iter().zip(estimates) {
        let (point_name, m) = (&job.point_name, job.metric);
        let mut out = |cells: Vec<String>| {
            let mut all = job.point.clone();
            all.extend(cells);
            batch
                .push_cells(all.iter().map(String::as_str))
                .map_err(|e| Error::Invalid(format!("indices: {e}")))
        };
        let n = job.units.to_string();
        match e {
            Err(e) => notes.push(format!("{point_name}: {m} not analysed: {e}")),
            Ok(Estimate::Sobol(s, second_order)) => {
                for j in 0..d {
                    let mut c = vec![m.to_string(), name(j)];
                    if second_order {
                        c.push(String::new());
                    }
                    c.extend([n.clone(), cell(s.s1[j]), cell(s.s1_conf[j])]);
                    c.extend([cell(s.st[j]), cell(s.st_conf[j])]);
                    if second_order {
                        c.extend([String::new(), String::new()]);
                    }
                    c.push(level.clone());
                    out(c)?;
                }
                let pairs = (0..d).flat_map(|j| (j + 1..d).map(move |k| (j, k)));
                for (p, (j, k)) in pairs.enumerate().take(s.s2.len()) {
                    let mut c = vec![m.to_string(), name(j), name(k), n.clone()];
                    c.extend(std::iter::repeat_n(String::new(), 4));
                    c.extend([cell(s.s2[p]), cell(s.s2_conf[p]), level.clone()]);
                    out(c)?;
                }
                let by = (0..d).map(|j| (name(j), s.st[j], s.st_conf[j]));
                ranking.push(crate::output::summary::rank_line(point_name, m, "ST", by));
            }
            Ok(Estimate::Morris(s)) => {
                for j in 0..d {
                    out(vec![
                        m.to_string(),
                        name(j),
                        n.clone(),
                        cell(s.mu[j]),
                        cell(s.mu_star[j]),
                        cell(s.sigma[j]),
                        cell(s.mu_star_conf[j]),
                        level.clone(),
                    ])?;
                }
                let by = (0..d).map(|j| (name(j), s.mu_star[j], s.mu_star_conf[j]));
                ranking.push(crate::output::summary::rank_line(
                    point_name, m, "mu_star", by,
                ));
            }
        }
    }
    Ok(Analysis {
        batch,
        notes,
        ranking,
    })
}

/// One analysis to run: a grid point's metric over its kept base samples (trajectories).
struct Job<'a> {
    point: Vec<String>,
    point_name: String,
    metric: &'a str,
    units: usize,
    /// The metric on the kept rows, in order.
    y: Vec<f64>,
    /// Morris: the factors' values on those rows.
    x: Vec<Vec<f64>>,
    /// The bootstrap's stream.
    seed: u64,
}

/// What an estimator gave.
enum Estimate {
    Sobol(crate::stats::sobol::SobolIndices, bool),
    Morris(crate::stats::morris::MorrisIndices),
}

fn estimate(spec: &SensitivitySpec, d: usize, j: &Job) -> std::result::Result<Estimate, String> {
    let boot = (spec.bootstrap, spec.level, j.seed);
    match spec.method {
        Method::Sobol { second_order, .. } => {
            crate::stats::sobol::analyze(&j.y, d, second_order, boot)
                .map(|s| Estimate::Sobol(s, second_order))
        }
        Method::Morris { levels, .. } => {
            crate::stats::morris::analyze(&j.x, &j.y, levels as usize, boot).map(Estimate::Morris)
        }
    }
}
