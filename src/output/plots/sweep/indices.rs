//! A sensitivity analysis's indices (`syncsweep sensitivity --indices`): one panel per metric,
//! the factors along x, one colour per grid point; Sobol' indices as a solid bar (first
//! order) beside a light one (total order), Morris's `mu_star` as a bar with `sigma` as a
//! ring; each bar with its interval.

use super::super::legend::{Entry, Key};
use super::super::{padded_range, robot_color, DrawResult, PlotError};
use super::axes::{cat_fmt, cat_ticks, mesh, title_and_legend, Tf};
use super::{Area, Table};
use plotters::prelude::*;

/// One bar: where, how tall, its interval's half-width.
struct Bar {
    point: usize,
    factor: usize,
    value: f64,
    conf: f64,
    /// Sobol' total order (drawn light, to the right of first order) or Morris's sigma.
    second: f64,
    second_conf: f64,
}

/// The figure: one panel per metric of the indices file `t`.
pub(super) fn indices_plot<DB>(area: &Area<DB>, t: &Table, file: &str) -> DrawResult
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let (mc, pc) = (t.col("metric")?, t.col("parameter")?);
    let sobol = t.headers.iter().any(|h| h == "ST");
    let pair = t.headers.iter().position(|h| h == "parameter_2");
    // The grid point's columns come first, up to `metric`.
    let point_of = |r: usize| -> String {
        (0..mc)
            .map(|c| format!("{} = {}", t.headers[c], t.cell(r, c)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let rows: Vec<usize> = (0..t.rows.len())
        .filter(|&r| pair.is_none_or(|c| t.cell(r, c).is_empty()))
        .collect();
    let mut metrics: Vec<String> = Vec::new();
    let mut factors: Vec<String> = Vec::new();
    let mut points: Vec<String> = Vec::new();
    for &r in &rows {
        for (list, v) in [
            (&mut metrics, t.cell(r, mc).to_string()),
            (&mut factors, t.cell(r, pc).to_string()),
            (&mut points, point_of(r)),
        ] {
            if !list.contains(&v) {
                list.push(v);
            }
        }
    }
    let num = |r: usize, name: &str| -> Result<f64, PlotError> {
        let c = t.col(name)?;
        Ok(t.cell(r, c).parse::<f64>().unwrap_or(f64::NAN))
    };
    let (first, first_conf, second, second_conf) = if sobol {
        ("S1", "S1_conf", "ST", "ST_conf")
    } else {
        ("mu_star", "mu_star_conf", "sigma", "")
    };
    let mut panels: Vec<(String, Vec<Bar>)> =
        metrics.iter().map(|m| (m.clone(), Vec::new())).collect();
    for &r in &rows {
        let m = metrics
            .iter()
            .position(|m| m == t.cell(r, mc))
            .expect("listed");
        panels[m].1.push(Bar {
            point: points
                .iter()
                .position(|p| *p == point_of(r))
                .expect("listed"),
            factor: factors
                .iter()
                .position(|f| f == t.cell(r, pc))
                .expect("listed"),
            value: num(r, first)?,
            conf: num(r, first_conf)?,
            second: num(r, second)?,
            second_conf: if second_conf.is_empty() {
                0.0
            } else {
                num(r, second_conf)?
            },
        });
    }
    let n = points.len();
    let mut entries: Vec<Entry> = points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let name = if p.is_empty() {
                "the sweep".to_string()
            } else {
                p.clone()
            };
            Entry::new(
                Key::Fill {
                    color: robot_color(i, n),
                    cross: false,
                },
                name,
            )
        })
        .collect();
    let (a, b) = if sobol {
        ("solid: first order S1", "light: total order ST")
    } else {
        (
            "bar: mu* (mean |effect|)",
            "ring: sigma (spread of the effects)",
        )
    };
    entries.push(Entry::new(
        Key::Note,
        format!("{a}; {b}; whiskers: the {} interval", level(t)),
    ));
    let title = format!(
        "{} of {} over {} factor{} ({file})",
        if sobol {
            "Sobol' indices"
        } else {
            "Morris screening"
        },
        metrics.join(", "),
        factors.len(),
        if factors.len() == 1 { "" } else { "s" }
    );
    let body = title_and_legend(area, &title, 22, &entries)?;
    let cols = panels.len().clamp(1, 3);
    let grid_rows = panels.len().div_ceil(cols);
    let cells = body.split_evenly((grid_rows, cols));
    for (cell, (metric, bars)) in cells.iter().zip(&panels) {
        panel(cell, metric, bars, (&factors, n), sobol)?;
    }
    Ok(())
}

/// The intervals' level, as the file's `level` column says (`95 %`).
fn level(t: &Table) -> String {
    t.headers
        .iter()
        .position(|h| h == "level")
        .and_then(|c| t.cell(0, c).parse::<f64>().ok())
        .map_or("bootstrap".into(), |l| format!("{} % bootstrap", l * 100.0))
}

fn panel<DB>(
    area: &Area<DB>,
    metric: &str,
    bars: &[Bar],
    (factors, points): (&[String], usize),
    sobol: bool,
) -> DrawResult
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let tops = bars.iter().flat_map(|b| {
        [
            b.value + b.conf,
            b.value - b.conf,
            b.second + b.second_conf,
            0.0,
        ]
    });
    let yr = padded_range(tops.filter(|v| v.is_finite()), 0.06).unwrap_or((0.0, 1.0));
    let xr = (-0.5, factors.len() as f64 - 0.5);
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
    let (pw, _) = chart.plotting_area().dim_in_pixel();
    let label = crate::sweep::spec::column_label(metric);
    // A share of variance has no unit; an effect has the metric's per unit of range.
    let y = if sobol {
        format!("index of {metric} (share of its variance)")
    } else {
        match crate::sweep::spec::column_unit(metric) {
            Some(u) if u != "1" => format!("{metric} ({u} per unit of normalised range)"),
            _ => format!("{label} per unit of normalised range"),
        }
    };
    let short: Vec<String> = factors
        .iter()
        .map(|f| f.rsplit('.').next().unwrap_or(f).to_string())
        .collect();
    mesh(
        &mut chart,
        "factor",
        &y,
        &cat_fmt(&short),
        &Tf::LINEAR.fmt(yr),
        // Enough labels asked for that plotters puts one at every category.
        cat_ticks(&short, pw, true).max(2 * short.len() + 2),
        8,
        true,
    )?;
    // Each factor's slot split among the grid points; Sobol's two orders side by side.
    let slot = 0.8 / points.max(1) as f64;
    let halves = if sobol { 2.0 } else { 1.0 };
    let whisker = |chart: &mut ChartContext<'_, DB, _>, x: f64, v: f64, c: f64| -> DrawResult {
        if c > 0.0 && v.is_finite() {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x, v - c), (x, v + c)],
                RGBColor(40, 40, 40).stroke_width(1),
            )))?;
        }
        Ok(())
    };
    for b in bars {
        let color = robot_color(b.point, points);
        let left = b.factor as f64 - 0.4 + b.point as f64 * slot;
        let w = slot / halves;
        if b.value.is_finite() {
            chart.draw_series(std::iter::once(Rectangle::new(
                [(left + 0.1 * w, 0.0), (left + 0.9 * w, b.value)],
                color.filled(),
            )))?;
        }
        whisker(&mut chart, left + 0.5 * w, b.value, b.conf)?;
        if b.second.is_finite() {
            let s = b.second;
            if sobol {
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(left + 1.1 * w, 0.0), (left + 1.9 * w, s)],
                    color.mix(0.4).filled(),
                )))?;
                whisker(&mut chart, left + 1.5 * w, s, b.second_conf)?;
            } else {
                chart.draw_series(std::iter::once(Circle::new(
                    (left + 0.5 * w, s),
                    5,
                    BLACK.stroke_width(2),
                )))?;
            }
        }
    }
    Ok(())
}
