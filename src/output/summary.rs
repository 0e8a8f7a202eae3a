//! `syncsweep summary`: what a results file found, at a glance. Values are printed in their
//! units (from [`METRIC_COLUMNS`]) with four significant digits, every statistic with the
//! number of rows it is taken over, and empty cells counted with what they mean.

use crate::physics::metrics::{Agreement, Threshold, METRIC_COLUMNS};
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

/// The summary of a search's evaluations file: what it holds (searches, generations,
/// candidates, draws), and each search's best `top` candidates, feasible first, by the
/// objective their draws give together.
fn search_summary(path: &Path, t: &Table, top: usize) -> super::error::Result<String> {
    use super::search_file::{objective_of, SearchFile};
    let f = SearchFile::of(path, &t.header, &t.rows)?;
    let mut s = String::new();
    let draws = f.candidates.first().map_or(0, |c| c.draws);
    let _ = writeln!(
        s,
        "{}: a search's evaluations: {} searches, {} generations, {} candidates on {} draws each ({} evaluations)",
        path.display(),
        f.searches.len(),
        f.generations,
        f.candidates.len(),
        draws,
        f.evaluations
    );
    let _ = write!(s, "{}", provenance(t));
    let hash = t.tag.as_ref().map_or("", |tag| tag.hash.as_str());
    if f.objectives.len() > 1 {
        let reference = super::search_file::reference_point_of(&t.comments, hash);
        return Ok(s + &front_summary(&f, top, reference.as_deref()));
    }
    let (metric, maximize) = match objective_of(&t.comments, hash) {
        Some((m, max)) => {
            let _ = writeln!(
                s,
                "  objective {m}{}, {} (the search file's [optimize])",
                unit_of(&m).map(|u| format!(" ({u})")).unwrap_or_default(),
                if max { "maximised" } else { "minimised" }
            );
            (m, max)
        }
        None => {
            let _ = writeln!(
                s,
                "  objective opt.objective, ranked smallest first (the search file that would say \
                 more is not at hand)"
            );
            ("opt.objective".to_string(), false)
        }
    };
    let unit = unit_of(&metric)
        .map(|u| format!(" {u}"))
        .unwrap_or_default();
    for (search, name) in &f.searches {
        let ranked = f.ranked(*search, maximize);
        let feasible = ranked.iter().filter(|c| c.feasible).count();
        let _ = writeln!(
            s,
            "\n{name}: {} candidates, {feasible} feasible; the best {}:",
            ranked.len(),
            top.min(ranked.len())
        );
        let mut head = format!(
            "  {:>4} {:>10} {:>9} {:>14} {:>8} {:>9}",
            "rank", "generation", "candidate", "objective", "feasible", "violation"
        );
        for k in &f.keys {
            let _ = write!(head, " {k:>16}");
        }
        let _ = writeln!(s, "{head}");
        for (i, c) in ranked.iter().take(top).enumerate() {
            let objective = c
                .objective()
                .map_or("none".to_string(), |o| format!("{}{unit}", number(o)));
            let mut line = format!(
                "  {:>4} {:>10} {:>9} {:>14} {:>8} {:>9}",
                i + 1,
                c.generation,
                c.candidate,
                objective,
                if c.feasible { "yes" } else { "no" },
                number(c.violation)
            );
            for v in &c.keys {
                let _ = write!(line, " {:>16}", number(*v));
            }
            let _ = writeln!(s, "{line}");
        }
    }
    Ok(s)
}

/// The summary of a front file (`optimize --front`): what made it, and per search its points
/// and its knee.
fn front_file_summary(path: &Path, t: &Table) -> String {
    let mut s = String::new();
    let col = |n: &str| t.header.iter().position(|h| h == n);
    let (search, knee) = (col("opt.search"), col(super::schema::KNEE_COLUMN.0));
    let mut searches: Vec<&str> = Vec::new();
    if let Some(c) = search {
        for r in &t.rows {
            if !searches.contains(&r[c].as_str()) {
                searches.push(&r[c]);
            }
        }
    }
    let _ = writeln!(
        s,
        "{}: a search's fronts: {} searches, {} points",
        path.display(),
        searches.len(),
        t.rows.len()
    );
    let _ = write!(s, "{}", provenance(t));
    for k in &searches {
        let mine: Vec<&Vec<String>> = t
            .rows
            .iter()
            .filter(|r| search.is_some_and(|c| r[c] == *k))
            .collect();
        let _ = writeln!(s, "\nsearch {k}: {} points", mine.len());
        if let Some(r) = mine.iter().find(|r| knee.is_some_and(|c| r[c] == "true")) {
            let cells: Vec<String> = t
                .header
                .iter()
                .zip(r.iter())
                .filter(|(h, _)| {
                    h.as_str() != "opt.search" && h.as_str() != super::schema::KNEE_COLUMN.0
                })
                .map(|(h, v)| format!("{h} = {v}"))
                .collect();
            let _ = writeln!(s, "  knee: {}", cells.join(", "));
        }
    }
    s
}

/// The fronts of an evaluations file of several objectives: per search, its front over every
/// candidate of the file, the front's hypervolume from 1.1 times the first generation's nadir
/// (as `optimize` measures it without `reference_point`), and its first `top` points by the
/// first objective.
fn front_summary(
    f: &super::search_file::SearchFile,
    top: usize,
    reference: Option<&[f64]>,
) -> String {
    let mut s = String::new();
    let metrics: Vec<String> = f
        .objectives
        .iter()
        .map(|c| super::schema::objective_of_column(c).map_or(c.clone(), |o| o.0.to_string()))
        .collect();
    let said: Vec<String> = metrics
        .iter()
        .zip(&f.maximize)
        .map(|(m, max)| {
            format!(
                "{m}{} {}",
                unit_of(m).map(|u| format!(" ({u})")).unwrap_or_default(),
                if *max { "maximised" } else { "minimised" }
            )
        })
        .collect();
    let _ = writeln!(s, "  objectives {}", said.join(", "));
    for (search, name) in &f.searches {
        let front = f.front(*search);
        let volume = f.volumes(*search, reference).last().map(|v| v.1);
        let _ = writeln!(
            s,
            "\n{name}: {} candidates, {} feasible; a front of {} points, hypervolume {} ({}); \
             the first {} by {}:",
            f.candidates.iter().filter(|c| c.search == *search).count(),
            f.candidates
                .iter()
                .filter(|c| c.search == *search && c.feasible)
                .count(),
            front.len(),
            volume.map_or("none".to_string(), number),
            super::search_file::corner_words(reference),
            top.min(front.len()),
            metrics[0]
        );
        let mut head = format!("  {:>10} {:>9}", "generation", "candidate");
        for m in &metrics {
            let _ = write!(head, " {m:>14}");
        }
        for k in &f.keys {
            let _ = write!(head, " {k:>16}");
        }
        let _ = writeln!(s, "{head}");
        for c in front.iter().take(top) {
            let mut line = format!("  {:>10} {:>9}", c.generation, c.candidate);
            for o in &c.objectives {
                let _ = write!(line, " {:>14}", o.map_or("none".to_string(), number));
            }
            for v in &c.keys {
                let _ = write!(line, " {:>16}", number(*v));
            }
            let _ = writeln!(s, "{line}");
        }
    }
    s
}

/// `v` with four significant digits: plain where `1e-3 <= |v| < 1e5` (`1.705`, `0.02`,
/// `12345`), else in short e-notation with three (`2.45e-3`, `1.2e7`); trailing zeros dropped.
pub fn number(v: f64) -> String {
    if !v.is_finite() {
        return v.to_string();
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let mag = a.log10().floor() as i32;
        let decimals = (3 - mag).max(0) as usize;
        let s = format!("{v:.decimals$}");
        // Rounding may carry into a fifth digit (99999.7 -> 100000): plain still.
        trim_zeros(&s)
    } else {
        let s = format!("{v:.2e}");
        match s.split_once('e') {
            Some((m, e)) => format!("{}e{e}", trim_zeros(m)),
            None => s,
        }
    }
}

fn trim_zeros(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

/// The unit of column `name` (a metric's or a parameter's, from the catalogues); none for
/// counts, names, dimensionless columns and columns the catalogues do not list.
fn unit_of(name: &str) -> Option<&'static str> {
    crate::sweep::spec::column_unit(name).filter(|u| *u != "1")
}

/// `v` in the unit of column `name` (`1.705 s`).
fn with_unit(v: f64, name: &str) -> String {
    match unit_of(name) {
        Some(u) => format!("{} {u}", number(v)),
        None => number(v),
    }
}

/// What an empty cell of column `name` means (in an ok row).
fn empty_meaning(name: &str) -> &'static str {
    match METRIC_COLUMNS.iter().find(|c| c.name == name).map(|c| c.agreement) {
        Some(Agreement::SettleTime(Threshold::Sync)) => {
            "never synchronised (empty: the synchronisation error never stayed under metrics.eps_sync)"
        }
        Some(Agreement::SettleTime(Threshold::Track)) => {
            "never settled on the path (empty: the tracking error never stayed under metrics.eps_track)"
        }
        Some(Agreement::Network) => "have no coupling graph (empty: scheme none, or one robot)",
        _ => "are empty",
    }
}

/// `5 diverged, 1 singular`: the rows not ok, by status.
fn not_ok(counts: &BTreeMap<&str, usize>) -> String {
    counts
        .iter()
        .filter(|(k, _)| **k != "ok")
        .map(|(k, v)| format!("{v} {k}"))
        .collect::<Vec<_>>()
        .join(", ")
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
            if tag.total == 0 && tag.end == 0 {
                let _ = writeln!(
                    s,
                    "  search   {} (sha256 {}), its rows the evaluations as they came",
                    tag.name, tag.hash
                );
            } else {
                let _ = writeln!(
                    s,
                    "  sweep    {} (sha256 {}), rows {}..{} of {}",
                    tag.name, tag.hash, tag.start, tag.end, tag.total
                );
            }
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

/// The note on replicates that cannot differ: where the file has `sweep.replicate` with more
/// than one value and every set of rows that differ only in it (and `row`) has the same
/// metric cells, a line saying so and how to make them differ.
fn identical_replicates(t: &Table, params: std::ops::Range<usize>, rep: usize) -> Option<String> {
    let mut reps: Vec<i64> = t.rows.iter().filter_map(|r| r[rep].parse().ok()).collect();
    reps.sort_unstable();
    reps.dedup();
    if reps.len() < 2 {
        return None;
    }
    let first_metric = params.end;
    let mut groups: BTreeMap<Vec<&str>, &[String]> = BTreeMap::new();
    let mut repeated = false;
    for r in &t.rows {
        let key: Vec<&str> = params
            .clone()
            .filter(|&c| c != rep)
            .map(|c| r[c].as_str())
            .collect();
        let metrics = &r[first_metric..];
        match groups.get(&key) {
            Some(m) if *m != metrics => return None,
            Some(_) => repeated = true,
            None => {
                groups.insert(key, metrics);
            }
        }
    }
    if !repeated {
        return None;
    }
    let kind = t
        .header
        .iter()
        .position(|h| h == "initial.kind")
        .and_then(|c| t.rows.first().map(|r| r[c].clone()))
        .filter(|k| !k.is_empty())
        .unwrap_or_else(|| "paper".into());
    let (lo, hi) = (reps[0], reps[reps.len() - 1]);
    let why = if kind == "random" {
        "every replicate starts alike and nothing random tells them apart".to_string()
    } else {
        format!("initial.kind = {kind} is deterministic")
    };
    Some(format!(
        "note: replicates {lo}..{hi} of each point are identical ({why}); use initial.kind = \
         \"random\" (with the default initial.seed_by = \"row\") to vary the start"
    ))
}

/// `sync_iae at topology = ring, by ST: control.kp 0.61 ± 0.05, ...`, largest first.
pub(crate) fn rank_line(
    point: &str,
    metric: &str,
    by: &str,
    values: impl Iterator<Item = (String, f64, f64)>,
) -> String {
    let mut v: Vec<(String, f64, f64)> = values.collect();
    v.sort_by(|a, b| b.1.total_cmp(&a.1));
    let parts: Vec<String> = v
        .iter()
        .map(|(n, x, c)| format!("{n} {x:.3} ± {c:.3}"))
        .collect();
    format!("{metric} at {point}, by {by}: {}", parts.join(", "))
}

/// The summary of an indices file: what made it, how many grid points, metrics and factors
/// it holds, and per grid point and metric the factors ranked by total order (Morris:
/// `mu_star`), with their intervals.
fn indices_summary(path: &Path, t: &Table) -> super::error::Result<String> {
    let (mc, pc) = (t.column("metric", path)?, t.column("parameter", path)?);
    let pair = t.header.iter().position(|h| h == "parameter_2");
    let (by, conf) = if t.header.iter().any(|h| h == "ST") {
        ("ST", "ST_conf")
    } else {
        ("mu_star", "mu_star_conf")
    };
    let (bc, cc) = (t.column(by, path)?, t.column(conf, path)?);
    let num = |r: &[String], c: usize| r[c].parse::<f64>().unwrap_or(f64::NAN);
    // (grid point, metric) in the file's order, and their factors' rows: (grid point,
    // metric, [(factor, index, half-width)]).
    type Group = (String, String, Vec<(String, f64, f64)>);
    let mut groups: Vec<Group> = Vec::new();
    let mut factors: Vec<&str> = Vec::new();
    for r in &t.rows {
        if pair.is_some_and(|c| !r[c].is_empty()) {
            continue;
        }
        let point = match mc {
            0 => "the sweep".to_string(),
            _ => (0..mc)
                .map(|c| format!("{} = {}", t.header[c], r[c]))
                .collect::<Vec<_>>()
                .join(", "),
        };
        if !factors.contains(&r[pc].as_str()) {
            factors.push(&r[pc]);
        }
        let entry = (r[pc].clone(), num(r, bc), num(r, cc));
        match groups.iter_mut().find(|g| g.0 == point && g.1 == r[mc]) {
            Some(g) => g.2.push(entry),
            None => groups.push((point, r[mc].clone(), vec![entry])),
        }
    }
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: indices of a sensitivity analysis, {} analyses (grid point x metric) over {} \
         factors",
        path.display(),
        groups.len(),
        factors.len()
    );
    let _ = write!(s, "{}", provenance(t));
    for (point, metric, rows) in groups {
        let _ = writeln!(s, "{}", rank_line(&point, &metric, by, rows.into_iter()));
    }
    Ok(s)
}

/// The summary text: counts by status, what the `by` column holds, the best `top` rows by
/// `by` (smallest first), and per varying parameter the `by` column's statistics for each
/// of its values, each with the rows it is taken over.
pub fn summary(path: &Path, by: &str, top: usize) -> super::error::Result<String> {
    let t = Table::read(path)?;
    if super::search_file::is_search(&t.header) {
        return search_summary(path, &t, top);
    }
    if super::search_file::is_front(&t.header) {
        return Ok(front_file_summary(path, &t));
    }
    if super::schema::is_indices(&t.header) {
        return indices_summary(path, &t);
    }
    let status = t.column("status", path)?;
    let byc = t.column(by, path)?;
    let row_c = t.column("row", path)?;
    let first_metric = t.column(METRIC_COLUMNS[0].name, path)?;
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
    if let Some(rep) = t.header.iter().position(|h| h == "sweep.replicate") {
        if let Some(note) = identical_replicates(&t, row_c + 1..first_metric, rep) {
            let _ = writeln!(s, "{note}");
        }
    }
    let ok_rows = counts.get("ok").copied().unwrap_or(0);
    if ok_rows == 0 {
        let why = if t.rows.is_empty() {
            "the file has no rows".to_string()
        } else {
            not_ok(&counts)
        };
        let _ = writeln!(s, "\nno ok row: {why}; nothing to rank by {by}");
        return Ok(s);
    }
    let num = |r: &Vec<String>| r[byc].parse::<f64>().ok().filter(|x| x.is_finite());
    let mut ranked: Vec<(f64, &Vec<String>)> = t
        .rows
        .iter()
        .filter(|r| r[status] == "ok")
        .filter_map(|r| num(r).map(|x| (x, r)))
        .collect();
    ranked.sort_by(|a, b| a.0.total_cmp(&b.0));
    let unit = unit_of(by).map(|u| format!(" ({u})")).unwrap_or_default();

    // What the `by` column holds.
    let ok_iter = || t.rows.iter().filter(|r| r[status] == "ok");
    let empty = ok_iter().filter(|r| r[byc].is_empty()).count();
    let other = ok_rows - ranked.len() - empty;
    let mut line = format!(
        "\n{by}{unit}: {} of {ok_rows} ok rows have a value",
        ranked.len()
    );
    if empty > 0 {
        let _ = write!(line, "; {empty} {}", empty_meaning(by));
    }
    if other > 0 {
        let _ = write!(line, "; {other} hold no finite number");
    }
    let bad = not_ok(&counts);
    if !bad.is_empty() {
        let _ = write!(line, "; rows not ok, left out: {bad}");
    }
    let _ = writeln!(s, "{line}");
    if ranked.is_empty() {
        let _ = writeln!(s, "\nno ok row has a value of {by}: nothing to rank");
        return Ok(s);
    }
    let mut all: Vec<f64> = ranked.iter().map(|(x, _)| *x).collect();
    let (lo, med, mean, hi) = stats(&mut all);
    let _ = writeln!(
        s,
        "  over those {}: min {}, median {}, mean {}, max {}",
        ranked.len(),
        with_unit(lo, by),
        with_unit(med, by),
        with_unit(mean, by),
        with_unit(hi, by)
    );

    let varying: Vec<usize> = (row_c + 1..first_metric)
        .filter(|&c| {
            let first = t.rows.first().map(|r| &r[c]);
            t.rows.iter().any(|r| Some(&r[c]) != first)
        })
        .collect();
    let _ = writeln!(
        s,
        "\nbest {} of those {} by {by} (smallest first):",
        top.min(ranked.len()),
        ranked.len()
    );
    for (x, r) in ranked.iter().take(top) {
        let params: Vec<String> = varying
            .iter()
            .map(|&c| format!("{}={}", t.header[c], r[c]))
            .collect();
        let _ = writeln!(
            s,
            "  row {:>8}  {by} = {:<12} {}",
            r[row_c],
            with_unit(*x, by),
            params.join(" ")
        );
    }
    if varying.is_empty() {
        let _ = writeln!(s, "\nno parameter varies");
        return Ok(s);
    }
    let _ = writeln!(
        s,
        "\nmarginals of {by}{unit} per varying parameter: rows, ok rows, ok rows with a value \
         (the statistics' count), min, median, mean, max:"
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
                let n = all.len();
                let (lo, med, _, hi) = stats(&mut all);
                let _ = writeln!(
                    s,
                    "    {} distinct values from {} to {} (median {} over {n} rows)",
                    groups.len(),
                    number(lo),
                    number(hi),
                    number(med)
                );
            }
            continue;
        }
        let _ = writeln!(
            s,
            "    {:<16} {:>6} {:>6} {:>6} {:>10} {:>10} {:>10} {:>10}",
            "value", "rows", "ok", "values", "min", "median", "mean", "max"
        );
        let mut entries: Vec<_> = groups.into_iter().collect();
        entries.sort_by(|a, b| match (a.0.parse::<f64>(), b.0.parse::<f64>()) {
            (Ok(x), Ok(y)) => x.total_cmp(&y),
            _ => a.0.cmp(&b.0),
        });
        for (k, (n, ok, v)) in entries.iter_mut() {
            let count = v.len();
            if v.is_empty() {
                let _ = writeln!(s, "    {k:<16} {n:>6} {ok:>6} {count:>6} {:>10}", "-");
            } else {
                let (lo, med, mean, hi) = stats(v);
                let _ = writeln!(
                    s,
                    "    {k:<16} {n:>6} {ok:>6} {count:>6} {:>10} {:>10} {:>10} {:>10}",
                    number(lo),
                    number(med),
                    number(mean),
                    number(hi)
                );
            }
        }
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::number;

    #[test]
    fn numbers_have_four_digits_plain_in_the_middle_and_short_exponents_outside() {
        assert_eq!(number(1.705), "1.705");
        assert_eq!(number(1.70500001), "1.705");
        assert_eq!(number(0.02), "0.02");
        assert_eq!(number(0.001), "0.001");
        assert_eq!(number(12345.6), "12346");
        assert_eq!(number(100.0), "100");
        assert_eq!(number(0.0), "0");
        assert_eq!(number(-2.71234), "-2.712");
        assert_eq!(number(2.45e-3), "0.00245");
        assert_eq!(number(2.4512e-4), "2.45e-4");
        assert_eq!(number(1e-5), "1e-5");
        assert_eq!(number(1.2e7), "1.2e7");
    }
}
