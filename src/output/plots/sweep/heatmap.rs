//! A metric over two parameters: a grid of cells where the parameters take few distinct values
//! (rows sharing a cell averaged over their ok rows), else a scatter of coloured points; and
//! the colour bar of either.

use super::super::legend::{Entry, Key, Shape};
use super::super::{centred_lines, wrap_lines, DrawResult, FONT};
use super::axes::{
    cat_fmt, cat_ticks, draw_marker_abs, label_area_for, mesh, sig3, title_and_legend, Axis, Chart,
    Dodge, Tf,
};
use super::{
    status_color, status_entries, Area, Class, ColorScale, PlotStyle, Spread, NO_VALUE_GREY,
};
use crate::sweep::spec::column_label;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::collections::HashMap;

/// Per cell: the ok values, the ok rows without a value, and the non-ok statuses.
#[derive(Default)]
struct Cell {
    vals: Vec<f64>,
    no_value: usize,
    bad: Vec<String>,
}

impl Cell {
    fn rows(&self) -> usize {
        self.vals.len() + self.no_value + self.bad.len()
    }
    fn mean(&self) -> Option<f64> {
        (!self.vals.is_empty()).then(|| self.vals.iter().sum::<f64>() / self.vals.len() as f64)
    }
    /// The spread of the ok values, where there are two or more.
    fn spread(&self, spread: Option<Spread>) -> Option<(f64, f64)> {
        spread
            .filter(|_| self.vals.len() > 1)
            .map(|s| s.of(&self.vals))
    }
    /// The colour of the cross over a cell with non-ok rows (black when statuses mix).
    fn cross(&self) -> Option<RGBColor> {
        let first = self.bad.first()?;
        Some(if self.bad.iter().all(|s| s == first) {
            status_color(first)
        } else {
            BLACK
        })
    }
}

/// The cells of a grid, by (x category, y category); only those with rows.
type Cells = HashMap<(usize, usize), Cell>;

/// Colour scale of the metric.
struct Scale {
    tf: Tf,
    lo: f64,
    hi: f64,
    /// Chosen logarithmic by [`ColorScale::Auto`] (the legend says so).
    auto_log: bool,
}

impl Scale {
    fn new(values: &[f64], asked: ColorScale) -> Scale {
        let tf = match asked {
            ColorScale::Auto => Tf::auto(values.iter().copied()),
            ColorScale::Linear => Tf::LINEAR,
            ColorScale::Log => Tf::LOG,
        };
        let (lo, hi) = values
            .iter()
            .map(|&v| tf.fwd(v))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        let (lo, hi) = if lo > hi {
            (0.0, 1.0)
        } else if hi > lo {
            (lo, hi)
        } else {
            let p = (lo.abs() * 0.05).max(1e-9);
            (lo - p, hi + p)
        };
        Scale {
            tf,
            lo,
            hi,
            auto_log: asked == ColorScale::Auto && tf.is_log(),
        }
    }
    fn norm(&self, v: f64) -> f64 {
        ((self.tf.fwd(v) - self.lo) / (self.hi - self.lo)).clamp(0.0, 1.0)
    }
    fn color(&self, v: f64) -> RGBColor {
        ViridisRGB::get_color(self.norm(v))
    }
}

/// The fill of a cell without an ok row.
const GREY: RGBColor = RGBColor(200, 200, 200);

pub(super) fn heatmap<DB>(
    area: &Area<DB>,
    file: &str,
    (xn, xa): (&str, &Axis),
    (yn, ya): (&str, &Axis),
    color: &str,
    cl: &[Class],
    style: PlotStyle,
) -> DrawResult
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let (xl, xi) = xa.categories();
    let (yl, yi) = ya.categories();
    let grid = is_grid(xa, ya, &xl, &yl, &xi, &yi);
    let cells = if grid {
        bin(cl, &xi, &yi)
    } else {
        Cells::new()
    };
    let shown = shown_values(grid, &cells, cl);
    let scale = Scale::new(&shown, style.scale);
    let title = heatmap_title(color, xn, yn, cl.len(), file, grid, &cells);
    let mut entries = heatmap_entries(cl, grid, &cells, xl.len() * yl.len());
    scale_entries(&mut entries, &scale, &shown, grid, style.spread);
    let body = title_and_legend(area, &title, 22, &entries)?;
    let (bw, _) = body.dim_in_pixel();
    let (plot_area, bar_area) = body.split_horizontally(bw.saturating_sub(150));
    if grid {
        draw_grid(
            &plot_area,
            (xn, &xl),
            (yn, &yl),
            &cells,
            &scale,
            style.spread,
        )?;
    } else {
        draw_scatter(&plot_area, (xn, xa), (yn, ya), cl, &scale)?;
    }
    colour_bar(&bar_area, color, &scale, !shown.is_empty())
}

/// What the legend says of the colour scale (when it is logarithmic because the values span
/// more than two decades) and of the cells' second line (the spread).
fn scale_entries(
    entries: &mut Vec<Entry>,
    scale: &Scale,
    shown: &[f64],
    grid: bool,
    spread: Option<Spread>,
) {
    if scale.auto_log {
        let (lo, hi) = shown
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
        entries.push(Entry::new(
            Key::Note,
            format!(
                "colour: log scale, as the values span {:.1} decades (--color-scale linear for a linear one)",
                (hi / lo).log10()
            ),
        ));
    }
    if let (true, Some(s)) = (grid, spread) {
        entries.push(Entry::new(
            Key::Note,
            format!("second line of a cell: {} of its ok rows", s.meaning()),
        ));
    }
}

/// Whether to draw cells: few categories along each axis, and either one axis categorical or
/// at least half the cells with rows (a sampled sweep would leave a grid mostly empty).
fn is_grid(xa: &Axis, ya: &Axis, xl: &[String], yl: &[String], xi: &[usize], yi: &[usize]) -> bool {
    let used: std::collections::HashSet<(usize, usize)> =
        xi.iter().copied().zip(yi.iter().copied()).collect();
    let any_cat = matches!(xa, Axis::Cat { .. }) || matches!(ya, Axis::Cat { .. });
    xl.len() <= 40 && yl.len() <= 40 && (any_cat || used.len() * 2 >= xl.len() * yl.len())
}

/// Each row into the cell of its categories.
fn bin(cl: &[Class], xi: &[usize], yi: &[usize]) -> Cells {
    let mut cells = Cells::new();
    for (r, c) in cl.iter().enumerate() {
        let cell = cells.entry((xi[r], yi[r])).or_default();
        match c {
            Class::Ok(v) => cell.vals.push(*v),
            Class::NoValue => cell.no_value += 1,
            Class::Bad(s, _) => cell.bad.push(s.clone()),
        }
    }
    cells
}

/// The values the colour scale spans: the cells' means, or the ok rows' values in a scatter.
fn shown_values(grid: bool, cells: &Cells, cl: &[Class]) -> Vec<f64> {
    if grid {
        cells.values().filter_map(Cell::mean).collect()
    } else {
        cl.iter()
            .filter_map(|c| if let Class::Ok(v) = c { Some(*v) } else { None })
            .collect()
    }
}

/// The title; it says when cells average several rows.
fn heatmap_title(
    color: &str,
    xn: &str,
    yn: &str,
    n: usize,
    file: &str,
    grid: bool,
    cells: &Cells,
) -> String {
    let max_rows = cells.values().map(Cell::rows).max().unwrap_or(1);
    let title = format!("{color} over {xn} and {yn} ({n} rows of {file})");
    if grid && max_rows > 1 {
        format!("{title}; cells: mean of the ok rows (up to {max_rows} rows per cell)")
    } else {
        title
    }
}

/// The legend: the non-ok statuses and missing values, and what the kinds of cell that occur
/// mean (or, for a scatter, that each point is a row). `places` is the number of cells the grid
/// has room for.
fn heatmap_entries(cl: &[Class], grid: bool, cells: &Cells, places: usize) -> Vec<Entry> {
    let mut entries = status_entries(cl, grid);
    if grid
        && cells
            .values()
            .any(|c| !c.bad.is_empty() && c.rows() > c.bad.len())
    {
        entries.push(Entry::new(
            Key::Note,
            "(small cross: the cell also has ok rows)",
        ));
    }
    if grid
        && cells
            .values()
            .any(|c| c.vals.is_empty() && !c.bad.is_empty())
    {
        entries.push(Entry::new(
            Key::Fill {
                color: GREY,
                cross: false,
            },
            "cell without an ok row",
        ));
    }
    if grid && cells.len() < places {
        entries.push(Entry::new(
            Key::Fill {
                color: WHITE,
                cross: false,
            },
            "no row",
        ));
    }
    if !grid {
        entries.insert(0, Entry::new(Key::Note, "one point per row:"));
    }
    entries
}

/// The grid of cells over the categories `xl` (named `xn`) and `yl` (named `yn`), with white
/// borders.
fn draw_grid<DB>(
    area: &Area<DB>,
    (xn, xl): (&str, &[String]),
    (yn, yl): (&str, &[String]),
    cells: &Cells,
    scale: &Scale,
    spread: Option<Spread>,
) -> DrawResult
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .margin_right(15)
        .margin_top(10)
        .x_label_area_size(50)
        .y_label_area_size(label_area_for(yl))
        .build_cartesian_2d(-0.5..xl.len() as f64 - 0.5, -0.5..yl.len() as f64 - 0.5)?;
    let (pw, ph) = chart.plotting_area().dim_in_pixel();
    let (xf, yf) = (cat_fmt(xl), cat_fmt(yl));
    mesh(
        &mut chart,
        &column_label(xn),
        &column_label(yn),
        &xf,
        &yf,
        cat_ticks(xl, pw, true),
        cat_ticks(yl, ph, false),
        false,
    )?;
    // Cell size in pixels: values are written only where they fit.
    let cw = pw as f64 / xl.len() as f64;
    let chh = ph as f64 / yl.len() as f64;
    let text = xl.len() * yl.len() <= 100 && cw >= 48.0 && chh >= 22.0;
    for (&at, c) in cells {
        draw_cell(&mut chart, at, c, scale, text.then_some(chh), spread)?;
        if let Some(cc) = c.cross() {
            draw_cross(&mut chart, at, c, cc, (cw, chh))?;
        }
    }
    chart.draw_series(cells.keys().map(|&(i, j)| {
        Rectangle::new(
            [
                (i as f64 - 0.5, j as f64 - 0.5),
                (i as f64 + 0.5, j as f64 + 0.5),
            ],
            WHITE.stroke_width(1),
        )
    }))?;
    Ok(())
}

/// One cell's fill: its mean's colour (and the value, given `text`, the cell's height in
/// pixels); hatched where its ok rows have no value; grey where no row is ok.
fn draw_cell<DB>(
    chart: &mut Chart<DB>,
    (i, j): (usize, usize),
    c: &Cell,
    scale: &Scale,
    text: Option<f64>,
    spread: Option<Spread>,
) -> DrawResult
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let (x0, x1, y0, y1) = (
        i as f64 - 0.5,
        i as f64 + 0.5,
        j as f64 - 0.5,
        j as f64 + 0.5,
    );
    let rect = [(x0, y0), (x1, y1)];
    match c.mean() {
        Some(m) => {
            chart.draw_series(std::iter::once(Rectangle::new(
                rect,
                scale.color(m).filled(),
            )))?;
            if let Some(chh) = text {
                draw_cell_value(chart, (i, j), c, m, scale, chh, spread)?;
            }
        }
        None if c.bad.is_empty() => {
            // Ok rows without a value: hatched.
            chart.draw_series(std::iter::once(Rectangle::new(rect, WHITE.filled())))?;
            let k = 8;
            chart.draw_series((1..2 * k).map(|s| {
                let f = s as f64 / k as f64;
                let p0 = (x0 + f.min(1.0), y0 + (f - 1.0).max(0.0));
                let p1 = (x0 + (f - 1.0).max(0.0), y0 + f.min(1.0));
                PathElement::new(vec![p0, p1], NO_VALUE_GREY.stroke_width(1))
            }))?;
        }
        None => {
            chart.draw_series(std::iter::once(Rectangle::new(rect, GREY.filled())))?;
        }
    }
    Ok(())
}

/// The mean `m` written in its cell, in ink that shows on its colour; under it the spread
/// (given one) and "mean of k of n rows" where not every row of the cell is ok, as many of
/// these lines as the cell's height `chh` (pixels) has room for.
fn draw_cell_value<DB>(
    chart: &mut Chart<DB>,
    (i, j): (usize, usize),
    c: &Cell,
    m: f64,
    scale: &Scale,
    chh: f64,
    spread: Option<Spread>,
) -> DrawResult
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let ink = if scale.norm(m) < 0.6 { WHITE } else { BLACK };
    let style = (FONT, 14)
        .into_font()
        .color(&ink)
        .pos(Pos::new(HPos::Center, VPos::Center));
    let mut lines = vec![sig3(m)];
    if let (Some((lo, hi)), Some(s)) = (c.spread(spread), spread) {
        lines.push(match s {
            Spread::Std => format!("\u{b1} {}", sig3(0.5 * (hi - lo))),
            Spread::Iqr | Spread::MinMax => format!("{} to {}", sig3(lo), sig3(hi)),
        });
    }
    if c.vals.len() < c.rows() {
        lines.push(format!("mean of {} of {} rows", c.vals.len(), c.rows()));
    }
    let fit = ((chh / 17.0).floor() as usize).clamp(1, lines.len());
    lines.truncate(fit);
    // Lines 17 pixels apart, centred on the cell.
    let step = 17.0 / chh;
    let top = j as f64 + 0.5 * step * (lines.len() - 1) as f64;
    for (k, l) in lines.into_iter().enumerate() {
        chart.draw_series(std::iter::once(Text::new(
            l,
            (i as f64, top - k as f64 * step),
            style.clone(),
        )))?;
    }
    Ok(())
}

/// The cross, in colour `cc`, of a cell with non-ok rows: over the whole cell when no row is
/// ok; else small, in the top right corner. `(cw, chh)` is the cell's size in pixels.
fn draw_cross<DB>(
    chart: &mut Chart<DB>,
    (i, j): (usize, usize),
    c: &Cell,
    cc: RGBColor,
    (cw, chh): (f64, f64),
) -> DrawResult
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let (cx, cy, a, b) = if c.vals.is_empty() && c.no_value == 0 {
        (i as f64, j as f64, 0.32, 0.32)
    } else {
        let (a, b) = (0.09f64.min(11.0 / cw), 0.09f64.min(11.0 / chh));
        (i as f64 + 0.5 - 1.6 * a, j as f64 + 0.5 - 1.6 * b, a, b)
    };
    chart.draw_series([
        PathElement::new(vec![(cx - a, cy - b), (cx + a, cy + b)], cc.stroke_width(3)),
        PathElement::new(vec![(cx - a, cy + b), (cx + a, cy - b)], cc.stroke_width(3)),
    ])?;
    Ok(())
}

/// The scatter: one point per row at its parameter values `xa` (named `xn`) and `ya` (named
/// `yn`).
fn draw_scatter<DB>(
    area: &Area<DB>,
    (xn, xa): (&str, &Axis),
    (yn, ya): (&str, &Axis),
    cl: &[Class],
    scale: &Scale,
) -> DrawResult
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let (x, y) = (xa.coords(), ya.coords());
    let (xr, yr) = (x.range(0.05), y.range(0.05));
    let mut chart = ChartBuilder::on(area)
        .margin_right(15)
        .margin_top(10)
        .x_label_area_size(50)
        .y_label_area_size(y.labels.as_ref().map(|l| label_area_for(l)).unwrap_or(80))
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
    let (pw, ph) = chart.plotting_area().dim_in_pixel();
    mesh(
        &mut chart,
        &x.tf.label(xn),
        &y.tf.label(yn),
        &x.formatter(xr),
        &y.formatter(yr),
        x.ticks(pw, true),
        y.ticks(ph, false),
        true,
    )?;
    draw_points(&chart, cl, (&x.pos, &y.pos), scale)
}

/// The rows of a scatter: ok rows as dots in their value's colour, then the others on top
/// (rings without a value, crosses in their status's colour), moved aside where they overlap.
fn draw_points<DB>(
    chart: &Chart<DB>,
    cl: &[Class],
    (xs, ys): (&[f64], &[f64]),
    scale: &Scale,
) -> DrawResult
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let plot = chart.plotting_area().clone();
    let mut dodge = Dodge::default();
    for pass in 0..2 {
        for (r, c) in cl.iter().enumerate() {
            let px = plot.map_coordinate(&(xs[r], ys[r]));
            match (pass, c) {
                (0, Class::Ok(v)) => {
                    let base = plot.strip_coord_spec();
                    let (ox, oy) = base.get_base_pixel();
                    let p = (px.0 - ox, px.1 - oy);
                    base.draw(&Circle::new(p, 7, scale.color(*v).filled()))?;
                    base.draw(&Circle::new(p, 7, BLACK.mix(0.4).stroke_width(1)))?;
                }
                (1, Class::NoValue) => {
                    draw_marker_abs(&plot, dodge.place(px), Shape::Ring, NO_VALUE_GREY)?
                }
                (1, Class::Bad(s, _)) => {
                    draw_marker_abs(&plot, dodge.place(px), Shape::Cross, status_color(s))?
                }
                _ => {}
            }
        }
    }
    Ok(())
}

/// The colour bar beside the chart, titled with the metric and its unit (wrapped to fit);
/// "no ok value" when nothing is coloured. Its ticks point into the bar, so that a tick next
/// to a label cannot read as a minus sign.
fn colour_bar<DB>(area: &Area<DB>, color: &str, scale: &Scale, any: bool) -> DrawResult
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let (w, _) = area.dim_in_pixel();
    let mut lines = wrap_lines(area, &column_label(color), 14, w.saturating_sub(8));
    if scale.tf.is_log() {
        lines.push("log scale".into());
    }
    let area = centred_lines(area, &lines, (14, 20, 6))?;
    let mut chart = ChartBuilder::on(&area)
        .margin_top(10)
        .margin_bottom(50)
        .margin_left(10)
        .margin_right(84)
        .build_cartesian_2d(0.0..1.0, scale.lo..scale.hi)?;
    if any {
        let k = 120;
        chart.draw_series((0..k).map(|s| {
            let a = scale.lo + (scale.hi - scale.lo) * s as f64 / k as f64;
            let b = scale.lo + (scale.hi - scale.lo) * (s + 1) as f64 / k as f64;
            let f = (s as f64 + 0.5) / k as f64;
            Rectangle::new([(0.0, a), (1.0, b)], ViridisRGB::get_color(f).filled())
        }))?;
    } else {
        chart.draw_series(std::iter::once(Text::new(
            "no ok value",
            (0.05, 0.5 * (scale.lo + scale.hi)),
            (FONT, 13).into_font(),
        )))?;
    }
    // Ticks and labels drawn by hand: a 5-pixel tick out of the bar, then a gap of 5 pixels,
    // then the label, so that no tick touches its label.
    // On the whole bar area: the plotting area clips what lies outside the bar.
    let plot = chart.plotting_area().clone();
    let base = &area;
    let (ox, oy) = base.get_base_pixel();
    let label = (FONT, 13)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for (v, text) in bar_ticks(scale) {
        let (px, py) = plot.map_coordinate(&(1.0, v));
        let (px, py) = (px - ox, py - oy);
        base.draw(&PathElement::new(
            vec![(px, py), (px + 5, py)],
            BLACK.stroke_width(1),
        ))?;
        base.draw(&Text::new(text, (px + 10, py), label.clone()))?;
    }
    chart.draw_series(std::iter::once(Rectangle::new(
        [(0.0, scale.lo), (1.0, scale.hi)],
        BLACK.stroke_width(1),
    )))?;
    Ok(())
}

/// The colour bar's ticks: (position on the bar's axis, label). Whole decades on a log scale
/// (with 2 and 5 between them where it spans less than two decades), round numbers on a linear
/// one, about six of them.
fn bar_ticks(scale: &Scale) -> Vec<(f64, String)> {
    let (lo, hi) = (scale.lo, scale.hi);
    if scale.tf.is_log() {
        let mut t = Vec::new();
        let few = hi - lo < 2.0;
        for d in lo.floor() as i32..=hi.ceil() as i32 {
            let steps: &[f64] = if few { &[1.0, 2.0, 5.0] } else { &[1.0] };
            for &m in steps {
                let u = d as f64 + m.log10();
                if u >= lo - 1e-9 && u <= hi + 1e-9 {
                    t.push((u, sig3(m * 10f64.powi(d))));
                }
            }
        }
        // Too many decades: every other one.
        while t.len() > 9 {
            t = t.into_iter().step_by(2).collect();
        }
        return t;
    }
    let raw = (hi - lo) / 6.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut t = Vec::new();
    let mut k = (lo / step).ceil();
    while k * step <= hi + 1e-9 * step {
        let v = k * step;
        let v = if v.abs() < 1e-9 * step { 0.0 } else { v };
        t.push((v, sig3(v)));
        k += 1.0;
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ticks(values: &[f64], asked: ColorScale) -> Vec<String> {
        bar_ticks(&Scale::new(values, asked))
            .into_iter()
            .map(|t| t.1)
            .collect()
    }

    #[test]
    fn colour_bar_ticks_are_round_numbers_or_decades_inside_the_bar() {
        assert_eq!(
            ticks(&[0.0, 1.0], ColorScale::Linear),
            ["0", "0.2", "0.4", "0.6", "0.8", "1"]
        );
        assert_eq!(
            ticks(&[7e-5, 2.45e-3], ColorScale::Log),
            ["1e-4", "2e-4", "5e-4", "0.001", "0.002"]
        );
        assert_eq!(
            ticks(&[1e-6, 1e-1], ColorScale::Log),
            ["1e-6", "1e-5", "1e-4", "0.001", "0.01", "0.1"]
        );
        let s = Scale::new(&[3.0, 47.0], ColorScale::Linear);
        assert!(bar_ticks(&s).iter().all(|t| t.0 >= s.lo && t.0 <= s.hi));
    }
}
