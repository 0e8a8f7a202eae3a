//! A metric over two parameters: a grid of cells where the parameters take few distinct values
//! (rows sharing a cell averaged over their ok rows), else a scatter of coloured points; and
//! the colour bar of either.

use super::super::legend::{Entry, Key, Shape};
use super::super::{DrawResult, FONT};
use super::axes::{
    cat_fmt, cat_ticks, draw_marker_abs, label_area_for, mesh, sig3, title_and_legend, Axis, Chart,
    Dodge, Tf,
};
use super::{status_color, status_entries, Area, Class, NO_VALUE_GREY};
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
}

impl Scale {
    fn new(values: &[f64]) -> Scale {
        let tf = Tf::auto(values.iter().copied());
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
        Scale { tf, lo, hi }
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

#[allow(clippy::too_many_arguments)]
pub(super) fn heatmap(
    area: &Area,
    file: &str,
    xn: &str,
    xa: &Axis,
    yn: &str,
    ya: &Axis,
    color: &str,
    cl: &[Class],
) -> DrawResult {
    let (xl, xi) = xa.categories();
    let (yl, yi) = ya.categories();
    let grid = is_grid(xa, ya, &xl, &yl, &xi, &yi);
    let cells = if grid {
        bin(cl, &xi, &yi)
    } else {
        Cells::new()
    };
    let shown = shown_values(grid, &cells, cl);
    let scale = Scale::new(&shown);
    let title = heatmap_title(color, xn, yn, cl.len(), file, grid, &cells);
    let entries = heatmap_entries(cl, grid, &cells, xl.len() * yl.len());
    let title_size = if title.len() > 90 { 18 } else { 22 };
    let body = title_and_legend(area, &title, title_size, &entries)?;
    let (bw, _) = body.dim_in_pixel();
    let (plot_area, bar_area) = body.split_horizontally(bw.saturating_sub(150));
    if grid {
        draw_grid(&plot_area, (xn, &xl), (yn, &yl), &cells, &scale)?;
    } else {
        draw_scatter(&plot_area, (xn, xa), (yn, ya), cl, &scale)?;
    }
    colour_bar(&bar_area, color, &scale, !shown.is_empty())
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
fn draw_grid(
    area: &Area,
    (xn, xl): (&str, &[String]),
    (yn, yl): (&str, &[String]),
    cells: &Cells,
    scale: &Scale,
) -> DrawResult {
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
        xn,
        yn,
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
        draw_cell(&mut chart, at, c, scale, text.then_some(chh))?;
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
fn draw_cell(
    chart: &mut Chart,
    (i, j): (usize, usize),
    c: &Cell,
    scale: &Scale,
    text: Option<f64>,
) -> DrawResult {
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
                draw_cell_value(chart, (i, j), c, m, scale, chh)?;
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

/// The mean `m` written in its cell, in ink that shows on its colour; over "mean of k of n
/// rows" where not every row of the cell is ok. `chh` is the cell's height in pixels.
fn draw_cell_value(
    chart: &mut Chart,
    (i, j): (usize, usize),
    c: &Cell,
    m: f64,
    scale: &Scale,
    chh: f64,
) -> DrawResult {
    let ink = if scale.norm(m) < 0.6 { WHITE } else { BLACK };
    let style = (FONT, 14)
        .into_font()
        .color(&ink)
        .pos(Pos::new(HPos::Center, VPos::Center));
    let partial = c.vals.len() < c.rows();
    let dy = if partial { 9.0 / chh } else { 0.0 };
    chart.draw_series(std::iter::once(Text::new(
        sig3(m),
        (i as f64, j as f64 + dy),
        style.clone(),
    )))?;
    if partial {
        chart.draw_series(std::iter::once(Text::new(
            format!("mean of {} of {} rows", c.vals.len(), c.rows()),
            (i as f64, j as f64 - dy),
            style,
        )))?;
    }
    Ok(())
}

/// The cross, in colour `cc`, of a cell with non-ok rows: over the whole cell when no row is
/// ok; else small, in the top right corner. `(cw, chh)` is the cell's size in pixels.
fn draw_cross(
    chart: &mut Chart,
    (i, j): (usize, usize),
    c: &Cell,
    cc: RGBColor,
    (cw, chh): (f64, f64),
) -> DrawResult {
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
fn draw_scatter(
    area: &Area,
    (xn, xa): (&str, &Axis),
    (yn, ya): (&str, &Axis),
    cl: &[Class],
    scale: &Scale,
) -> DrawResult {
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
        &format!("{xn}{}", x.tf.suffix()),
        &format!("{yn}{}", y.tf.suffix()),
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
fn draw_points(
    chart: &Chart,
    cl: &[Class],
    (xs, ys): (&[f64], &[f64]),
    scale: &Scale,
) -> DrawResult {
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

/// The colour bar beside the chart, named after the metric; "no ok value" when nothing is
/// coloured.
fn colour_bar(area: &Area, color: &str, scale: &Scale, any: bool) -> DrawResult {
    let name = format!("{color}{}", scale.tf.suffix());
    let size = if name.len() > 16 { 13 } else { 15 };
    let area = area.titled(&name, (FONT, size))?;
    let mut chart = ChartBuilder::on(&area)
        .margin_top(10)
        .margin_bottom(50)
        .margin_left(10)
        .right_y_label_area_size(80)
        .build_cartesian_2d(0.0..1.0, scale.lo..scale.hi)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_x_axis()
        .disable_y_mesh()
        .label_style((FONT, 13))
        .y_label_formatter(&scale.tf.fmt((scale.lo, scale.hi)))
        .y_labels(8)
        .draw()?;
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
    chart.draw_series(std::iter::once(Rectangle::new(
        [(0.0, scale.lo), (1.0, scale.hi)],
        BLACK.stroke_width(1),
    )))?;
    Ok(())
}
