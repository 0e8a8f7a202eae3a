//! A metric against one parameter: every row as a point, the mean of the ok rows at each x as a
//! line (a bar per category on a categorical axis).

use super::super::legend::{Entry, Key, Shape};
use super::super::{padded_range, DrawResult};
use super::axes::{draw_marker_abs, mesh, title_and_legend, Axis, Chart, Dodge, Tf};
use super::{status_color, status_entries, Area, Class, NO_VALUE_GREY};
use plotters::prelude::*;

/// The colour of the ok rows and of their mean.
const OK_BLUE: RGBColor = RGBColor(31, 119, 180);

pub(super) fn line_plot(
    area: &Area,
    file: &str,
    xn: &str,
    xa: &Axis,
    color: &str,
    cl: &[Class],
) -> DrawResult {
    let yt = Tf::auto(values(cl));
    let x = xa.coords();
    let (mean, dup) = means_by_x(cl, &x.pos, yt);
    let xr = x.range(0.05);
    let yr = padded_range(values(cl).map(|v| yt.fwd(v)), 0.08).unwrap_or((0.0, 1.0));
    let title = format!("{color} against {xn} ({} rows of {file})", cl.len());
    let body = title_and_legend(area, &title, 22, &line_entries(cl, dup))?;
    let mut chart = ChartBuilder::on(&body)
        .margin_right(25)
        .margin_top(10)
        .x_label_area_size(50)
        .y_label_area_size(90)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
    let (pw, _) = chart.plotting_area().dim_in_pixel();
    mesh(
        &mut chart,
        &format!("{xn}{}", x.tf.suffix()),
        &format!("{color}{}", yt.suffix()),
        &x.formatter(xr),
        &yt.fmt(yr),
        x.ticks(pw, true),
        10,
        true,
    )?;
    draw_means(&mut chart, &mean, x.labels.is_some())?;
    draw_rows(&chart, cl, &x.pos, yt, yr)
}

/// The value of every row that has one, ok or not.
fn values(cl: &[Class]) -> impl Iterator<Item = f64> + Clone + '_ {
    cl.iter().filter_map(|c| match c {
        Class::Ok(v) | Class::Bad(_, Some(v)) => Some(*v),
        _ => None,
    })
}

/// The mean of the ok rows at each x, in x order (the mean transformed by `yt`), and whether
/// any x has more than one ok row.
fn means_by_x(cl: &[Class], xs: &[f64], yt: Tf) -> (Vec<(f64, f64)>, bool) {
    let mut by_x: Vec<(f64, f64, usize)> = Vec::new();
    for (c, &x) in cl.iter().zip(xs) {
        if let Class::Ok(v) = c {
            match by_x.iter_mut().find(|e| e.0 == x) {
                Some(e) => {
                    e.1 += v;
                    e.2 += 1;
                }
                None => by_x.push((x, *v, 1)),
            }
        }
    }
    by_x.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
    let dup = by_x.iter().any(|e| e.2 > 1);
    let mean = by_x
        .iter()
        .map(|e| (e.0, yt.fwd(e.1 / e.2 as f64)))
        .collect();
    (mean, dup)
}

/// The legend: ok rows, their line (a mean where an x has several), the other statuses.
fn line_entries(cl: &[Class], dup: bool) -> Vec<Entry> {
    let mut entries = vec![Entry::new(
        Key::Marker {
            color: OK_BLUE,
            shape: Shape::Dot,
        },
        "ok rows",
    )];
    entries.push(Entry::new(
        Key::Line {
            color: OK_BLUE,
            width: 2,
            dashed: false,
        },
        if dup {
            "mean of the ok rows at each x"
        } else {
            "ok rows, joined"
        },
    ));
    entries.extend(status_entries(cl, false));
    if cl
        .iter()
        .any(|c| matches!(c, Class::NoValue | Class::Bad(_, None)))
    {
        entries.push(Entry::new(
            Key::Note,
            "(rows without a value sit on the bottom edge)",
        ));
    }
    entries
}

/// The means: joined along a numeric x; a bar at each category's mean, as categories have no
/// order to join.
fn draw_means(chart: &mut Chart, mean: &[(f64, f64)], categorical: bool) -> DrawResult {
    if categorical {
        chart.draw_series(mean.iter().map(|&(x, m)| {
            PathElement::new(vec![(x - 0.3, m), (x + 0.3, m)], OK_BLUE.stroke_width(3))
        }))?;
    } else if mean.len() > 1 {
        chart.draw_series(LineSeries::new(mean.to_vec(), OK_BLUE.stroke_width(2)))?;
    }
    Ok(())
}

/// Every row as a marker at its x: ok rows as dots at their value, the others as crosses (at
/// their value, if any) or rings on the bottom edge, moved aside where they would overlap.
fn draw_rows(chart: &Chart, cl: &[Class], xs: &[f64], yt: Tf, yr: (f64, f64)) -> DrawResult {
    let bottom = yr.0 + 0.015 * (yr.1 - yr.0);
    let plot = chart.plotting_area().clone();
    let mut dodge = Dodge::default();
    for (c, &x) in cl.iter().zip(xs) {
        let (pos, shape, col) = match c {
            Class::Ok(v) => ((x, yt.fwd(*v)), Shape::Dot, OK_BLUE.mix(0.75).to_rgba()),
            Class::NoValue => ((x, bottom), Shape::Ring, NO_VALUE_GREY.to_rgba()),
            Class::Bad(s, v) => (
                (x, v.map(|v| yt.fwd(v)).unwrap_or(bottom)),
                Shape::Cross,
                status_color(s).to_rgba(),
            ),
        };
        let mut px = plot.map_coordinate(&pos);
        if shape != Shape::Dot {
            px = dodge.place(px);
        }
        draw_marker_abs(&plot, px, shape, RGBColor(col.0, col.1, col.2))?;
    }
    Ok(())
}
