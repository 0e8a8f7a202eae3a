//! A metric against one parameter: every row as a point, the mean of the ok rows at each x as a
//! line (a bar per category on a categorical axis).

use super::super::legend::{Entry, Key, Shape};
use super::super::{padded_range, DrawResult};
use super::axes::{draw_marker_abs, mesh, title_and_legend, Axis, Chart, Dodge, Tf};
use super::{
    status_color, status_entries, Area, Class, ColorScale, PlotStyle, Spread, NO_VALUE_GREY,
};
use plotters::prelude::*;

/// The colour of the ok rows and of their mean.
const OK_BLUE: RGBColor = RGBColor(31, 119, 180);

pub(super) fn line_plot<DB>(
    area: &Area<DB>,
    file: &str,
    (xn, xa): (&str, &Axis),
    color: &str,
    cl: &[Class],
    style: PlotStyle,
) -> DrawResult
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let yt = match style.scale {
        ColorScale::Auto => Tf::auto(values(cl)),
        ColorScale::Linear => Tf::LINEAR,
        ColorScale::Log => Tf::LOG,
    };
    let x = xa.coords();
    let (mean, dup) = means_by_x(cl, &x.pos, yt, style.spread);
    let xr = x.range(0.05);
    let bars = mean
        .iter()
        .filter_map(|m| m.spread)
        .flat_map(|(a, b)| [a, b]);
    let yr = padded_range(values(cl).map(|v| yt.fwd(v)).chain(bars), 0.08).unwrap_or((0.0, 1.0));
    let title = format!("{color} against {xn} ({} rows of {file})", cl.len());
    let body = title_and_legend(area, &title, 22, &line_entries(cl, dup, style.spread))?;
    let mut chart = ChartBuilder::on(&body)
        .margin_right(25)
        .margin_top(10)
        .x_label_area_size(50)
        .y_label_area_size(90)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
    let (pw, _) = chart.plotting_area().dim_in_pixel();
    mesh(
        &mut chart,
        &x.tf.label(xn),
        &yt.label(color),
        &x.formatter(xr),
        &yt.fmt(yr),
        x.ticks(pw, true),
        10,
        true,
    )?;
    draw_means(&mut chart, &mean, x.labels.is_some())?;
    draw_rows(&chart, cl, &x.pos, yt, yr)
}

/// The ok rows at one x: their mean and, asked for, their spread (both transformed by the value
/// axis; a low end that a log axis cannot show is left out).
struct Mean {
    x: f64,
    mean: f64,
    spread: Option<(f64, f64)>,
}

/// The value of every row that has one, ok or not.
fn values(cl: &[Class]) -> impl Iterator<Item = f64> + Clone + '_ {
    cl.iter().filter_map(|c| match c {
        Class::Ok(v) | Class::Bad(_, Some(v)) => Some(*v),
        _ => None,
    })
}

/// The mean (and spread) of the ok rows at each x, in x order, transformed by `yt`, and
/// whether any x has more than one ok row.
fn means_by_x(cl: &[Class], xs: &[f64], yt: Tf, spread: Option<Spread>) -> (Vec<Mean>, bool) {
    let mut by_x: Vec<(f64, Vec<f64>)> = Vec::new();
    for (c, &x) in cl.iter().zip(xs) {
        if let Class::Ok(v) = c {
            match by_x.iter_mut().find(|e| e.0 == x) {
                Some(e) => e.1.push(*v),
                None => by_x.push((x, vec![*v])),
            }
        }
    }
    by_x.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
    let dup = by_x.iter().any(|e| e.1.len() > 1);
    let mean = by_x
        .iter()
        .map(|(x, v)| {
            let m = v.iter().sum::<f64>() / v.len() as f64;
            let spread = spread.filter(|_| v.len() > 1).map(|s| {
                let (lo, hi) = s.of(v);
                let lo = if yt.is_log() && lo <= 0.0 {
                    f64::NAN
                } else {
                    yt.fwd(lo)
                };
                (lo, yt.fwd(hi))
            });
            Mean {
                x: *x,
                mean: yt.fwd(m),
                spread,
            }
        })
        .collect();
    (mean, dup)
}

/// The legend: ok rows, their line (a mean where an x has several), the other statuses.
fn line_entries(cl: &[Class], dup: bool, spread: Option<Spread>) -> Vec<Entry> {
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
    if let (true, Some(s)) = (dup, spread) {
        entries.push(Entry::new(
            Key::Line {
                color: OK_BLUE,
                width: 1,
                dashed: false,
            },
            format!("bars: {} of the ok rows at each x", s.meaning()),
        ));
    }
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
/// order to join; then the spreads as error bars with caps.
fn draw_means<DB>(chart: &mut Chart<DB>, mean: &[Mean], categorical: bool) -> DrawResult
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    if categorical {
        chart.draw_series(mean.iter().map(|m| {
            PathElement::new(
                vec![(m.x - 0.3, m.mean), (m.x + 0.3, m.mean)],
                OK_BLUE.stroke_width(3),
            )
        }))?;
    } else if mean.len() > 1 {
        let line: Vec<(f64, f64)> = mean.iter().map(|m| (m.x, m.mean)).collect();
        chart.draw_series(LineSeries::new(line, OK_BLUE.stroke_width(2)))?;
    }
    let (y_lo, _) = (chart.y_range().start, chart.y_range().end);
    let plot = chart.plotting_area().clone();
    for m in mean {
        let Some((lo, hi)) = m.spread else { continue };
        let lo = if lo.is_nan() { y_lo } else { lo };
        let (a, b) = (
            plot.map_coordinate(&(m.x, lo)),
            plot.map_coordinate(&(m.x, hi)),
        );
        let base = plot.strip_coord_spec();
        let (ox, oy) = base.get_base_pixel();
        let (a, b) = ((a.0 - ox, a.1 - oy), (b.0 - ox, b.1 - oy));
        let ink = OK_BLUE.stroke_width(2);
        base.draw(&PathElement::new(vec![a, b], ink))?;
        for p in [a, b] {
            base.draw(&PathElement::new(vec![(p.0 - 6, p.1), (p.0 + 6, p.1)], ink))?;
        }
    }
    Ok(())
}

/// Every row as a marker at its x: ok rows as dots at their value, the others as crosses (at
/// their value, if any) or rings on the bottom edge, stacked upwards where they would overlap.
fn draw_rows<DB>(chart: &Chart<DB>, cl: &[Class], xs: &[f64], yt: Tf, yr: (f64, f64)) -> DrawResult
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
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
