//! `syncsweep summary`: what a results file found, at a glance.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

pub use super::results::Table;

fn stats(v: &mut [f64]) -> (f64, f64, f64, f64) {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    let mean = v.iter().sum::<f64>() / n as f64;
    let med = if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    (v[0], med, mean, v[n - 1])
}

/// What made a results file: its identity line and every run record, one field per line.
pub fn provenance(t: &Table) -> String {
    let mut s = String::new();
    for line in &t.comments {
        if let Some(tag) = super::csv::FileTag::parse(line) {
            let m = &tag.maker;
            let _ = writeln!(
                s,
                "  made by  syncsweep {} (commit {}), engine {}, precision {}",
                m.version, m.commit, m.engine, m.precision
            );
            let _ = writeln!(
                s,
                "  sweep    {} (sha256 {}), rows {}..{} of {}",
                tag.name, tag.hash, tag.start, tag.end, tag.total
            );
            if let Some(x) = &tag.mixed {
                let _ = writeln!(s, "  MIXED    {x}");
            }
            if let Some(h) = line.split(' ').find_map(|f| f.strip_prefix("holds=")) {
                let _ = writeln!(s, "  holds    rows {h} (a merge with gaps)");
            }
        } else if let Some(run) = line.strip_prefix("# run ") {
            let _ = writeln!(s, "  run      {run}");
        }
    }
    s
}

/// The summary text: counts by status, the best `top` rows by `by` (smallest first), and per
/// varying parameter the `by` metric's statistics for each of its values.
pub fn summary(path: &Path, by: &str, top: usize) -> super::error::Result<String> {
    let t = Table::read(path)?;
    let status = t.column("status", path)?;
    let byc = t.column(by, path)?;
    let row_c = t.column("row", path)?;
    let first_metric = t.column(crate::physics::metrics::METRIC_COLUMNS[0].name, path)?;
    let mut s = String::new();
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for r in &t.rows {
        *counts.entry(r[status].as_str()).or_default() += 1;
    }
    let _ = writeln!(s, "{}: {} rows", path.display(), t.rows.len());
    let _ = write!(s, "{}", provenance(&t));
    for (k, v) in &counts {
        let _ = writeln!(s, "  {k:<9} {v}");
    }
    let num = |r: &Vec<String>| r[byc].parse::<f64>().ok().filter(|x| x.is_finite());
    let mut ranked: Vec<(f64, &Vec<String>)> = t
        .rows
        .iter()
        .filter(|r| r[status] == "ok")
        .filter_map(|r| num(r).map(|x| (x, r)))
        .collect();
    ranked.sort_by(|a, b| a.0.total_cmp(&b.0));
    let varying: Vec<usize> = (row_c + 1..first_metric)
        .filter(|&c| {
            let first = t.rows.first().map(|r| &r[c]);
            t.rows.iter().any(|r| Some(&r[c]) != first)
        })
        .collect();
    let _ = writeln!(
        s,
        "\nbest {} ok rows by {by} (smallest first; rows without a value left out):",
        top.min(ranked.len())
    );
    for (x, r) in ranked.iter().take(top) {
        let params: Vec<String> = varying
            .iter()
            .map(|&c| format!("{}={}", t.header[c], r[c]))
            .collect();
        let _ = writeln!(
            s,
            "  row {:>8}  {by} = {x:<12.6e} {}",
            r[row_c],
            params.join(" ")
        );
    }
    if varying.is_empty() {
        let _ = writeln!(s, "\nno parameter varies");
        return Ok(s);
    }
    let _ = writeln!(
        s,
        "\nmarginals of {by} over the ok rows, per varying parameter:"
    );
    for &c in &varying {
        let mut groups: BTreeMap<String, (usize, usize, Vec<f64>)> = BTreeMap::new();
        for r in &t.rows {
            let g = groups.entry(r[c].clone()).or_default();
            g.0 += 1;
            if r[status] == "ok" {
                g.1 += 1;
                if let Some(x) = num(r) {
                    g.2.push(x);
                }
            }
        }
        let _ = writeln!(s, "  {}:", t.header[c]);
        if groups.len() > 12 {
            let mut all: Vec<f64> = t
                .rows
                .iter()
                .filter_map(|r| r[c].parse::<f64>().ok())
                .collect();
            if all.is_empty() {
                let _ = writeln!(s, "    {} distinct values", groups.len());
            } else {
                let (lo, med, _, hi) = stats(&mut all);
                let _ = writeln!(
                    s,
                    "    {} distinct values from {lo:.6e} to {hi:.6e} (median {med:.6e})",
                    groups.len()
                );
            }
            continue;
        }
        let _ = writeln!(
            s,
            "    {:<16} {:>7} {:>7} {:>13} {:>13} {:>13} {:>13}",
            "value", "rows", "ok", "min", "median", "mean", "max"
        );
        let mut entries: Vec<_> = groups.into_iter().collect();
        entries.sort_by(|a, b| match (a.0.parse::<f64>(), b.0.parse::<f64>()) {
            (Ok(x), Ok(y)) => x.total_cmp(&y),
            _ => a.0.cmp(&b.0),
        });
        for (k, (n, ok, v)) in entries.iter_mut() {
            if v.is_empty() {
                let _ = writeln!(s, "    {k:<16} {n:>7} {ok:>7} {:>13}", "-");
            } else {
                let (lo, med, mean, hi) = stats(v);
                let _ = writeln!(
                    s,
                    "    {k:<16} {n:>7} {ok:>7} {lo:>13.6e} {med:>13.6e} {mean:>13.6e} {hi:>13.6e}"
                );
            }
        }
    }
    Ok(s)
}
