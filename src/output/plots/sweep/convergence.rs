//! A search's convergence: the best feasible objective so far against the evaluations spent,
//! one line per search (grid point) of an evaluations file (`syncsweep optimize`); for a
//! search of several objectives, the hypervolume of its front so far.

use super::super::legend::{Entry, Key};
use super::super::{padded_range, robot_color, DrawResult, PlotError};
use super::axes::{mesh, title_and_legend, Tf};
use super::{Area, Table};
use plotters::prelude::*;

/// One search's line: `(evaluations so far, best feasible objective so far)` at each
/// improvement.
type Curve = (u64, Vec<(f64, f64)>);

/// One search while its rows are read: its line, its rows so far, its best so far.
type Reading = (u64, Vec<(f64, f64)>, u64, f64);

/// Per search, its [`Curve`] in file order; the last point carries the line to the search's
/// end.
fn curves(t: &Table) -> Result<Vec<Curve>, PlotError> {
    let (s, g, o, f) = (
        t.col("opt.search")?,
        t.col("opt.generation")?,
        t.col("opt.objective")?,
        t.col("opt.feasible")?,
    );
    let mut out: Vec<Reading> = Vec::new();
    for r in 0..t.rows.len() {
        let bad = |c: usize| PlotError::NotANumber {
            file: t.path.clone(),
            line: t.lines[r],
            column: t.headers[c].clone(),
            cell: t.cell(r, c).to_string(),
        };
        let search: u64 = t.cell(r, s).parse().map_err(|_| bad(s))?;
        let _: u64 = t.cell(r, g).parse().map_err(|_| bad(g))?;
        let k = match out.iter().position(|c| c.0 == search) {
            Some(k) => k,
            None => {
                out.push((search, Vec::new(), 0, f64::INFINITY));
                out.len() - 1
            }
        };
        let c = &mut out[k];
        c.2 += 1;
        if t.cell(r, f) == "true" {
            if let Ok(v) = t.cell(r, o).parse::<f64>() {
                if v < c.3 {
                    c.3 = v;
                    c.1.push((c.2 as f64, v));
                }
            }
        }
    }
    Ok(out
        .into_iter()
        .map(|(s, mut pts, n, best)| {
            if best.is_finite() {
                pts.push((n as f64, best));
            }
            (s, pts)
        })
        .collect())
}

/// The figure: x the evaluations (rows: candidate x draw) of each search, y the best
/// objective, log scale where it spans two decades or more.
pub(super) fn convergence_plot<DB>(
    area: &Area<DB>,
    t: &Table,
    (file, label): (&str, &str),
    searches: &crate::output::search_file::SearchFile,
    scale: super::ColorScale,
) -> DrawResult
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let several = searches.objectives.len() > 1;
    let hash = t.tag.as_ref().map_or("", |tag| tag.hash.as_str());
    let reference = crate::output::search_file::reference_point_of(&t.comments, hash);
    let curves = if several {
        searches
            .searches
            .iter()
            .map(|(s, _)| {
                let v = searches.volumes(*s, reference.as_deref());
                (*s, v.into_iter().map(|(n, h)| (n as f64, h)).collect())
            })
            .collect()
    } else {
        curves(t)?
    };
    let label = if several {
        let metrics: Vec<&str> = searches
            .objectives
            .iter()
            .map(|c| crate::output::schema::objective_of_column(c).map_or(c.as_str(), |o| o.0))
            .collect();
        let units: Vec<&str> = metrics
            .iter()
            .map(|m| crate::sweep::spec::column_unit(m).unwrap_or("1"))
            .collect();
        format!(
            "hypervolume of the front of {} ({})",
            metrics.join(" and "),
            units.join(" x ")
        )
    } else {
        format!("best {label}")
    };
    let all: Vec<f64> = curves
        .iter()
        .flat_map(|c| c.1.iter().map(|p| p.1))
        .collect();
    let yt = match scale {
        super::ColorScale::Auto => Tf::auto(all.iter().copied()),
        super::ColorScale::Linear => Tf::LINEAR,
        super::ColorScale::Log => Tf::LOG,
    };
    let yr = padded_range(all.iter().map(|v| yt.fwd(*v)), 0.08).unwrap_or((0.0, 1.0));
    let n_max = curves
        .iter()
        .flat_map(|c| c.1.last().map(|p| p.0))
        .fold(1.0f64, f64::max);
    let n = curves.len();
    let entries: Vec<Entry> = curves
        .iter()
        .enumerate()
        .map(|(i, (s, _))| {
            let key = Key::Line {
                color: robot_color(i, n),
                width: 2,
                dashed: false,
            };
            Entry::new(key, searches.name(*s).to_string())
        })
        .collect();
    let title = format!(
        "{label}{} against evaluations ({n} search{} of {file})",
        if several {
            format!(
                ", {}",
                crate::output::search_file::corner_words(reference.as_deref())
            )
        } else {
            String::new()
        },
        if n == 1 { "" } else { "es" }
    );
    let body = title_and_legend(area, &title, 22, &entries)?;
    let mut chart = ChartBuilder::on(&body)
        .margin_right(25)
        .margin_top(10)
        .x_label_area_size(50)
        .y_label_area_size(90)
        .build_cartesian_2d(0.0..n_max * 1.02, yr.0..yr.1)?;
    mesh(
        &mut chart,
        "evaluations (candidates x draws, per search)",
        &format!("{label}{}", if yt.is_log() { ", log scale" } else { "" }),
        &|v: &f64| format!("{v:.0}"),
        &yt.fmt(yr),
        8,
        10,
        true,
    )?;
    for (i, (_, pts)) in curves.iter().enumerate() {
        // A staircase: the best holds until the next improvement.
        let mut stairs = Vec::new();
        for (k, p) in pts.iter().enumerate() {
            if k > 0 {
                stairs.push((p.0, yt.fwd(pts[k - 1].1)));
            }
            stairs.push((p.0, yt.fwd(p.1)));
        }
        chart.draw_series(LineSeries::new(stairs, robot_color(i, n).stroke_width(2)))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_search_keeps_its_best_feasible_objective_by_its_own_evaluations() {
        let cells = [
            // search, generation, objective, feasible
            ("0", "0", "5.0", "true"),
            ("1", "0", "9.0", "true"),
            ("0", "1", "1.0", "false"), // infeasible: not a best
            ("1", "1", "2.0", "true"),
            ("0", "2", "3.0", "true"),
            ("0", "3", "4.0", "true"), // worse: the line holds
        ];
        let t = Table {
            path: "e.csv".into(),
            headers: [
                "opt.search",
                "opt.generation",
                "opt.objective",
                "opt.feasible",
            ]
            .map(String::from)
            .to_vec(),
            rows: cells
                .iter()
                .map(|c| [c.0, c.1, c.2, c.3].map(String::from).to_vec())
                .collect(),
            tag: None,
            comments: Vec::new(),
            lines: (2..8).collect(),
        };
        let c = curves(&t).unwrap();
        assert_eq!(c[0], (0, vec![(1.0, 5.0), (3.0, 3.0), (4.0, 3.0)]));
        assert_eq!(c[1], (1, vec![(1.0, 9.0), (2.0, 2.0), (2.0, 2.0)]));
    }
}
