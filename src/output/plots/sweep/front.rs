//! A search's fronts (`syncsweep optimize --front`): each front point at its two objectives'
//! aggregates, one colour per search (named by its grid point), its knee ringed.

use super::super::legend::{Entry, Key, Shape};
use super::super::{padded_range, robot_color, DrawResult, PlotError};
use super::axes::{mesh, title_and_legend, Tf};
use super::{Area, Table};
use plotters::prelude::*;

/// The column of a front file that `name` means: itself, or the objective column of the
/// metric `name` (`sync_iae` -> `opt.minimize.sync_iae`).
pub(super) fn column(t: &Table, name: &str) -> Result<usize, PlotError> {
    let hit = t.headers.iter().position(|h| {
        h == name || crate::output::schema::objective_of_column(h).is_some_and(|o| o.0 == name)
    });
    match hit {
        Some(i) => Ok(i),
        None => t.col(name),
    }
}

/// Each search's name in a front file: its number and the columns between `opt.search` and
/// `opt.generation` that are the same within every search and differ between searches.
fn names(t: &Table) -> Result<Vec<(String, String)>, PlotError> {
    let (s, g) = (t.col("opt.search")?, t.col("opt.generation")?);
    let mut searches: Vec<String> = Vec::new();
    for r in &t.rows {
        if !searches.contains(&r[s]) {
            searches.push(r[s].clone());
        }
    }
    let grid: Vec<usize> = (s + 1..g)
        .filter(|&i| {
            let within = searches.iter().all(|k| {
                let mut v = t.rows.iter().filter(|r| &r[s] == k).map(|r| &r[i]);
                let first = v.next();
                v.all(|x| Some(x) == first)
            });
            let first = &t.rows[0][i];
            within && t.rows.iter().any(|r| &r[i] != first)
        })
        .collect();
    Ok(searches
        .into_iter()
        .map(|k| {
            let r = t.rows.iter().find(|r| r[s] == k).expect("a row of it");
            let name = if grid.is_empty() {
                format!("search {k}")
            } else {
                grid.iter()
                    .map(|&i| format!("{} = {}", t.headers[i], r[i]))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            (k, name)
        })
        .collect())
}

/// The figure: x and y two objective columns of the front file `t`.
pub(super) fn front_plot<DB>(
    area: &Area<DB>,
    t: &Table,
    file: &str,
    (xc, yc): (usize, usize),
) -> DrawResult
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let (s, knee) = (t.col("opt.search")?, t.col("opt.knee")?);
    let searches = names(t)?;
    let value = |r: usize, c: usize| -> Result<f64, PlotError> {
        t.cell(r, c)
            .parse::<f64>()
            .map_err(|_| PlotError::NotANumber {
                file: t.path.clone(),
                line: t.lines[r],
                column: t.headers[c].clone(),
                cell: t.cell(r, c).to_string(),
            })
    };
    let mut pts: Vec<(usize, f64, f64, bool)> = Vec::new();
    for r in 0..t.rows.len() {
        let k = searches
            .iter()
            .position(|(n, _)| n == t.cell(r, s))
            .expect("named above");
        pts.push((k, value(r, xc)?, value(r, yc)?, t.cell(r, knee) == "true"));
    }
    let (xt, yt) = (
        Tf::auto(pts.iter().map(|p| p.1)),
        Tf::auto(pts.iter().map(|p| p.2)),
    );
    let xr = padded_range(pts.iter().map(|p| xt.fwd(p.1)), 0.06).unwrap_or((0.0, 1.0));
    let yr = padded_range(pts.iter().map(|p| yt.fwd(p.2)), 0.06).unwrap_or((0.0, 1.0));
    let n = searches.len();
    let mut entries: Vec<Entry> = searches
        .iter()
        .enumerate()
        .map(|(i, (_, name))| {
            let key = Key::Marker {
                color: robot_color(i, n),
                shape: Shape::Dot,
            };
            Entry::new(key, name.clone())
        })
        .collect();
    entries.push(Entry::new(
        Key::Marker {
            color: BLACK,
            shape: Shape::Ring,
        },
        "knee".to_string(),
    ));
    let metric = |c: usize| {
        crate::output::schema::objective_of_column(&t.headers[c])
            .map_or(t.headers[c].clone(), |(m, max)| {
                format!("{m} ({})", if max { "maximised" } else { "minimised" })
            })
    };
    let title = format!(
        "front: {} against {} ({n} search{} of {file})",
        metric(yc),
        metric(xc),
        if n == 1 { "" } else { "es" }
    );
    let body = title_and_legend(area, &title, 22, &entries)?;
    let mut chart = ChartBuilder::on(&body)
        .margin_right(25)
        .margin_top(10)
        .x_label_area_size(50)
        .y_label_area_size(90)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
    let label = |c: usize, tf: Tf| {
        let name = crate::output::schema::objective_of_column(&t.headers[c])
            .map_or(t.headers[c].as_str(), |o| o.0);
        let l = crate::sweep::spec::column_label(name);
        if tf.is_log() {
            format!("{l}, log scale")
        } else {
            l
        }
    };
    mesh(
        &mut chart,
        &label(xc, xt),
        &label(yc, yt),
        &xt.fmt(xr),
        &yt.fmt(yr),
        8,
        10,
        true,
    )?;
    for (i, _) in searches.iter().enumerate() {
        // The front as a staircase through its points, in the x order.
        let mut mine: Vec<(f64, f64)> = pts
            .iter()
            .filter(|p| p.0 == i)
            .map(|p| (xt.fwd(p.1), yt.fwd(p.2)))
            .collect();
        mine.sort_by(|a, b| a.0.total_cmp(&b.0));
        let color = robot_color(i, n);
        chart.draw_series(LineSeries::new(
            mine.clone(),
            color.mix(0.5).stroke_width(1),
        ))?;
        chart.draw_series(mine.iter().map(|p| Circle::new(*p, 4, color.filled())))?;
    }
    chart.draw_series(
        pts.iter()
            .filter(|p| p.3)
            .map(|p| Circle::new((xt.fwd(p.1), yt.fwd(p.2)), 9, BLACK.stroke_width(2))),
    )?;
    Ok(())
}
