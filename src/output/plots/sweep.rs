//! Plots of a sweep's result CSV: a metric against one parameter, or a heatmap over two.

use super::legend::{self, draw_marker, Entry, Key, Shape};
use super::{
    num_label, padded_range, register_embedded_font, DrawResult, PlotError, FIG_SIZE, FONT,
};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::collections::HashMap;
use std::path::Path;

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// The CSV, as strings.
struct Table {
    name: String,
    headers: Vec<String>,
    rows: Vec<Vec<String>>,
    /// Line of each row in the file (1-based), for messages.
    lines: Vec<u64>,
}

impl Table {
    fn read(path: &Path) -> Result<Table, PlotError> {
        let name = path.display().to_string();
        if crate::output::results::is_parquet(path) {
            // Parquet has rows, not lines: messages count rows from 1.
            let t = crate::output::results::Table::read(path).map_err(PlotError)?;
            if t.rows.is_empty() {
                return Err(PlotError(format!("{name} has no rows to plot")));
            }
            return Ok(Table {
                name,
                headers: t.header,
                lines: (1..=t.rows.len() as u64).collect(),
                rows: t.rows,
            });
        }
        let mut rd = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .from_path(path)
            .map_err(|e| PlotError(format!("cannot read sweep file {name}: {}", io_msg(&e))))?;
        let headers: Vec<String> = rd
            .headers()
            .map_err(|e| PlotError(format!("cannot read the header of {name}: {e}")))?
            .iter()
            .map(str::to_string)
            .collect();
        if headers.iter().all(|h| h.is_empty()) {
            return Err(PlotError(format!("{name} has no header line")));
        }
        let mut rows = Vec::new();
        let mut lines = Vec::new();
        for rec in rd.records() {
            let rec = rec.map_err(|e| PlotError(format!("cannot read {name}: {e}")))?;
            lines.push(rec.position().map(|p| p.line()).unwrap_or(0));
            rows.push(rec.iter().map(str::to_string).collect());
        }
        if rows.is_empty() {
            return Err(PlotError(format!("{name} has no rows to plot")));
        }
        Ok(Table {
            name,
            headers,
            rows,
            lines,
        })
    }

    fn col(&self, column: &str) -> Result<usize, PlotError> {
        self.headers
            .iter()
            .position(|h| h == column)
            .ok_or_else(|| {
                PlotError(format!(
                    "no column '{column}' in {}; columns are: {}",
                    self.name,
                    self.headers.join(", ")
                ))
            })
    }

    fn cell(&self, row: usize, col: usize) -> &str {
        self.rows[row].get(col).map(String::as_str).unwrap_or("")
    }
}

fn io_msg(e: &csv::Error) -> String {
    match e.kind() {
        csv::ErrorKind::Io(io) => io.to_string(),
        _ => e.to_string(),
    }
}

/// A parameter axis: numbers, or categories (strings, or numbers with gaps).
enum Axis {
    Num(Vec<f64>),
    Cat {
        labels: Vec<String>,
        idx: Vec<usize>,
    },
}

impl Axis {
    fn of(t: &Table, col: usize) -> Axis {
        let nums: Option<Vec<f64>> = (0..t.rows.len())
            .map(|r| t.cell(r, col).parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect();
        if let Some(v) = nums {
            return Axis::Num(v);
        }
        let mut labels: Vec<String> = Vec::new();
        let idx = (0..t.rows.len())
            .map(|r| {
                let c = t.cell(r, col);
                let c = if c.is_empty() { "(empty)" } else { c };
                labels.iter().position(|l| l == c).unwrap_or_else(|| {
                    labels.push(c.to_string());
                    labels.len() - 1
                })
            })
            .collect();
        Axis::Cat { labels, idx }
    }

    /// Distinct values as categories: (labels, category of each row).
    fn categories(&self) -> (Vec<String>, Vec<usize>) {
        match self {
            Axis::Cat { labels, idx } => (labels.clone(), idx.clone()),
            Axis::Num(v) => {
                let mut d = v.clone();
                d.sort_by(|a, b| a.partial_cmp(b).unwrap());
                d.dedup();
                let idx = v
                    .iter()
                    .map(|x| d.iter().position(|y| y == x).unwrap())
                    .collect();
                (d.iter().map(|&x| num_label(x)).collect(), idx)
            }
        }
    }
}

/// A value axis: linear, or logarithmic (drawn as `log10` on a linear axis).
#[derive(Clone, Copy)]
struct Tf {
    log: bool,
}

impl Tf {
    fn auto(values: impl IntoIterator<Item = f64> + Clone) -> Tf {
        let fin = values.into_iter().filter(|v| v.is_finite());
        let (mut lo, mut hi, mut any) = (f64::INFINITY, f64::NEG_INFINITY, false);
        for v in fin {
            any = true;
            lo = lo.min(v);
            hi = hi.max(v);
        }
        Tf {
            log: any && lo > 0.0 && hi / lo >= 100.0,
        }
    }
    fn fwd(&self, v: f64) -> f64 {
        if self.log {
            v.log10()
        } else {
            v
        }
    }
    /// Tick labels for an axis over `range` (in the transformed coordinate): on a log axis
    /// that spans two decades or more, only whole decades are labelled.
    fn fmt(self, range: (f64, f64)) -> impl Fn(&f64) -> String {
        let span = (range.1 - range.0).abs();
        move |&u: &f64| {
            if self.log {
                let r = u.round();
                if (u - r).abs() < 1e-9 {
                    format!("1e{}", r as i32)
                } else if span >= 2.0 {
                    String::new()
                } else {
                    sig3(10f64.powf(u))
                }
            } else if u.abs() <= 1e-9 * span {
                "0".into()
            } else {
                num_label(u)
            }
        }
    }
    fn suffix(&self) -> &'static str {
        if self.log {
            " (log scale)"
        } else {
            ""
        }
    }
}

/// Three significant digits.
fn sig3(v: f64) -> String {
    let s = format!("{v:.2e}");
    match s.split_once('e') {
        Some((m, e)) => {
            let x: f64 = format!("{m}e{e}").parse().unwrap_or(v);
            num_label(x)
        }
        None => s,
    }
}

/// What one row shows.
#[derive(Clone, Debug, PartialEq)]
enum Class {
    /// `status` ok and a value.
    Ok(f64),
    /// `status` ok, no value (an empty cell: e.g. a time never reached).
    NoValue,
    /// Another status (diverged, singular, ...), with its value if it has one.
    Bad(String, Option<f64>),
}

fn status_color(s: &str) -> RGBColor {
    match s {
        "diverged" => RED,
        "singular" => full_palette::ORANGE_800,
        _ => full_palette::PURPLE,
    }
}

fn classes(t: &Table, color: &str) -> Result<Vec<Class>, PlotError> {
    let c = t.col(color)?;
    let s = t.headers.iter().position(|h| h == "status");
    (0..t.rows.len())
        .map(|r| {
            let cell = t.cell(r, c);
            let v = if cell.is_empty() {
                None
            } else {
                match cell.parse::<f64>() {
                    Ok(v) if v.is_finite() => Some(v),
                    Ok(_) => None,
                    Err(_) => {
                        return Err(PlotError(format!(
                            "column '{color}' in {} is not numeric (line {} has '{cell}'); \
                             the colour / value of a sweep plot must be a number, such as a metric",
                            t.name, t.lines[r]
                        )))
                    }
                }
            };
            let status = s.map(|s| t.cell(r, s)).unwrap_or("ok");
            Ok(match (status, v) {
                ("ok", Some(v)) => Class::Ok(v),
                ("ok", None) => Class::NoValue,
                (st, v) => Class::Bad(
                    if st.is_empty() {
                        "no status".into()
                    } else {
                        st.to_string()
                    },
                    v,
                ),
            })
        })
        .collect()
}

/// Rows per non-ok status, in order of first appearance.
fn bad_counts(cl: &[Class]) -> Vec<(String, usize)> {
    let mut out: Vec<(String, usize)> = Vec::new();
    for c in cl {
        if let Class::Bad(s, _) = c {
            match out.iter_mut().find(|(n, _)| n == s) {
                Some(e) => e.1 += 1,
                None => out.push((s.clone(), 1)),
            }
        }
    }
    out
}

fn short_name(path: &Path) -> String {
    path.file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string())
}

/// Plots a sweep result CSV (lines starting with `#` are skipped; then a header).
///
/// With `y`, a heatmap over `(x, y)` coloured by the metric `color`, with a colour bar named
/// after it: a grid of cells where the parameters take few distinct values (rows sharing a
/// cell are averaged over their ok rows, and the title says so), otherwise a scatter of
/// coloured points. Without `y`, `color` against `x`: every row as a point, the mean of the
/// ok rows at each `x` as a line. `x` and `y` may be numeric or string-valued (categorical
/// axes, e.g. `network.topology`). Rows whose status is not ok are drawn distinctly (crosses in
/// the status's colour, grey cells where a cell has no ok row, named in the legend); rows with
/// no value are hatched cells or rings at the bottom edge; no row is dropped.
pub fn plot_sweep(
    csv: &Path,
    x: &str,
    y: Option<&str>,
    color: &str,
    out: &Path,
) -> Result<(), PlotError> {
    register_embedded_font();
    let t = Table::read(csv)?;
    let xc = t.col(x)?;
    let yc = y.map(|y| t.col(y)).transpose()?;
    let cl = classes(&t, color)?;
    let xa = Axis::of(&t, xc);
    let ya = yc.map(|c| Axis::of(&t, c));
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| PlotError(format!("cannot create {}: {e}", dir.display())))?;
    }
    let file = short_name(csv);
    let draw = || -> DrawResult {
        let root = BitMapBackend::new(out, FIG_SIZE).into_drawing_area();
        root.fill(&WHITE)?;
        let area = root.margin(6, 6, 8, 8);
        match (&ya, y) {
            (Some(ya), Some(yn)) => heatmap(&area, &file, x, &xa, yn, ya, color, &cl)?,
            _ => line_plot(&area, &file, x, &xa, color, &cl)?,
        }
        root.present()?;
        Ok(())
    };
    draw().map_err(|e| PlotError::drawing(out, e))
}

/// Legend entries for the non-ok statuses and missing values that occur.
fn status_entries(cl: &[Class], cells: bool) -> Vec<Entry> {
    let mut e = Vec::new();
    for (s, n) in bad_counts(cl) {
        e.push(Entry::new(
            Key::Marker {
                color: status_color(&s),
                shape: Shape::Cross,
            },
            format!("{s} ({n} row{})", if n == 1 { "" } else { "s" }),
        ));
    }
    let nv = cl.iter().filter(|c| **c == Class::NoValue).count();
    if nv > 0 {
        let what = format!("ok, no value ({nv} row{})", if nv == 1 { "" } else { "s" });
        e.push(if cells {
            Entry::new(
                Key::Hatch {
                    color: RGBColor(110, 110, 110),
                },
                what,
            )
        } else {
            Entry::new(
                Key::Marker {
                    color: RGBColor(110, 110, 110),
                    shape: Shape::Ring,
                },
                what,
            )
        });
    }
    e
}

#[allow(clippy::too_many_arguments)]
fn mesh<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    x_desc: &str,
    y_desc: &str,
    xf: &dyn Fn(&f64) -> String,
    yf: &dyn Fn(&f64) -> String,
    x_labels: usize,
    y_labels: usize,
    grid: bool,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let mut m = chart.configure_mesh();
    m.x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 16))
        .x_label_formatter(xf)
        .y_label_formatter(yf)
        .x_labels(x_labels)
        .y_labels(y_labels)
        .light_line_style(BLACK.mix(0.04))
        .bold_line_style(BLACK.mix(0.14));
    if !grid {
        m.disable_mesh();
    }
    m.draw()?;
    Ok(())
}

/// A label formatter for a categorical axis (categories at integer positions).
fn cat_fmt(labels: &[String]) -> impl Fn(&f64) -> String + '_ {
    move |v: &f64| {
        let r = v.round();
        if (v - r).abs() < 1e-6 && r >= 0.0 && (r as usize) < labels.len() {
            labels[r as usize].clone()
        } else {
            String::new()
        }
    }
}

/// How many categorical labels fit along `pixels`, as a tick-count request.
fn cat_ticks(labels: &[String], pixels: u32, horizontal: bool) -> usize {
    let each = if horizontal {
        labels.iter().map(|l| l.chars().count()).max().unwrap_or(1) as u32 * 8 + 14
    } else {
        22
    };
    let fit = (pixels / each.max(1)).max(2) as usize;
    fit.min(labels.len() + 1)
}

fn label_area_for(labels: &[String]) -> u32 {
    (labels.iter().map(|l| l.chars().count()).max().unwrap_or(1) as u32 * 9 + 24).clamp(60, 220)
}

#[allow(clippy::too_many_arguments)]
fn line_plot(
    area: &Area,
    file: &str,
    xn: &str,
    xa: &Axis,
    color: &str,
    cl: &[Class],
) -> DrawResult {
    let n = cl.len();
    let values = cl.iter().filter_map(|c| match c {
        Class::Ok(v) | Class::Bad(_, Some(v)) => Some(*v),
        _ => None,
    });
    let yt = Tf::auto(values.clone());
    let (xs, xt, xlabels): (Vec<f64>, Tf, Option<Vec<String>>) = match xa {
        Axis::Num(v) => {
            let tf = Tf::auto(v.iter().copied());
            (v.iter().map(|&x| tf.fwd(x)).collect(), tf, None)
        }
        Axis::Cat { labels, idx } => (
            idx.iter().map(|&i| i as f64).collect(),
            Tf { log: false },
            Some(labels.clone()),
        ),
    };
    // Mean of the ok rows at each x.
    let mut by_x: Vec<(f64, f64, usize)> = Vec::new();
    for (c, &x) in cl.iter().zip(&xs) {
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
    let mean: Vec<(f64, f64)> = by_x
        .iter()
        .map(|e| (e.0, yt.fwd(e.1 / e.2 as f64)))
        .collect();

    let xr = match &xlabels {
        Some(l) => (-0.5, l.len() as f64 - 0.5),
        None => padded_range(xs.iter().copied(), 0.05).unwrap_or((0.0, 1.0)),
    };
    let yr = padded_range(values.map(|v| yt.fwd(v)), 0.08).unwrap_or((0.0, 1.0));
    let ok_color = RGBColor(31, 119, 180);
    let mut entries = vec![Entry::new(
        Key::Marker {
            color: ok_color,
            shape: Shape::Dot,
        },
        "ok rows",
    )];
    entries.push(Entry::new(
        Key::Line {
            color: ok_color,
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
    let title = format!("{color} against {xn} ({n} rows of {file})");
    let main = area.titled(&title, (FONT, 22))?;
    let (w, _) = main.dim_in_pixel();
    let h = legend::height(&main, &entries, w, 15);
    let (leg, body) = main.split_vertically(h);
    legend::draw(&leg, &entries, 15)?;

    let y_area = 90;
    let mut chart = ChartBuilder::on(&body)
        .margin_right(25)
        .margin_top(10)
        .x_label_area_size(50)
        .y_label_area_size(y_area)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
    let (pw, _) = chart.plotting_area().dim_in_pixel();
    let xf: Box<dyn Fn(&f64) -> String> = match &xlabels {
        Some(l) => Box::new(cat_fmt(l)),
        None => Box::new(xt.fmt(xr)),
    };
    let xticks = xlabels
        .as_ref()
        .map(|l| cat_ticks(l, pw, true))
        .unwrap_or(10);
    mesh(
        &mut chart,
        &format!("{xn}{}", xt.suffix()),
        &format!("{color}{}", yt.suffix()),
        &xf,
        &yt.fmt(yr),
        xticks,
        10,
        true,
    )?;
    if xlabels.is_some() {
        // Categories have no order to join: a bar at each category's mean.
        chart.draw_series(mean.iter().map(|&(x, m)| {
            PathElement::new(vec![(x - 0.3, m), (x + 0.3, m)], ok_color.stroke_width(3))
        }))?;
    } else if mean.len() > 1 {
        chart.draw_series(LineSeries::new(mean.clone(), ok_color.stroke_width(2)))?;
    }
    let bottom = yr.0 + 0.015 * (yr.1 - yr.0);
    let plot = chart.plotting_area().clone();
    let mut dodge = Dodge::default();
    for (c, &x) in cl.iter().zip(&xs) {
        let (pos, shape, col) = match c {
            Class::Ok(v) => ((x, yt.fwd(*v)), Shape::Dot, ok_color.mix(0.75).to_rgba()),
            Class::NoValue => ((x, bottom), Shape::Ring, RGBColor(110, 110, 110).to_rgba()),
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

/// Moves markers that would land on one another sideways: 0, +17, -17, +34, ... pixels.
#[derive(Default)]
struct Dodge(HashMap<(i32, i32), i32>);

impl Dodge {
    fn place(&mut self, px: (i32, i32)) -> (i32, i32) {
        let k = self.0.entry(px).or_insert(0);
        let off = if *k % 2 == 1 {
            (*k + 1) / 2 * 17
        } else {
            -(*k / 2) * 17
        };
        *k += 1;
        (px.0 + off, px.1)
    }
}

/// Draws a marker at an absolute pixel of the chart's plotting area.
fn draw_marker_abs<DB: DrawingBackend, CT: CoordTranslate>(
    plot: &DrawingArea<DB, CT>,
    px: (i32, i32),
    shape: Shape,
    color: RGBColor,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let base = plot.strip_coord_spec();
    let (ox, oy) = base.get_base_pixel();
    draw_marker(&base, (px.0 - ox, px.1 - oy), shape, color, 6)
}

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

const GREY: RGBColor = RGBColor(200, 200, 200);

#[allow(clippy::too_many_arguments)]
fn heatmap(
    area: &Area,
    file: &str,
    xn: &str,
    xa: &Axis,
    yn: &str,
    ya: &Axis,
    color: &str,
    cl: &[Class],
) -> DrawResult {
    let n = cl.len();
    let (xl, xi) = xa.categories();
    let (yl, yi) = ya.categories();
    let used: std::collections::HashSet<(usize, usize)> =
        xi.iter().copied().zip(yi.iter().copied()).collect();
    let any_cat = matches!(xa, Axis::Cat { .. }) || matches!(ya, Axis::Cat { .. });
    let grid =
        xl.len() <= 40 && yl.len() <= 40 && (any_cat || used.len() * 2 >= xl.len() * yl.len());

    let mut cells: HashMap<(usize, usize), Cell> = HashMap::new();
    if grid {
        for (r, c) in cl.iter().enumerate() {
            let cell = cells.entry((xi[r], yi[r])).or_default();
            match c {
                Class::Ok(v) => cell.vals.push(*v),
                Class::NoValue => cell.no_value += 1,
                Class::Bad(s, _) => cell.bad.push(s.clone()),
            }
        }
    }
    let shown: Vec<f64> = if grid {
        cells.values().filter_map(Cell::mean).collect()
    } else {
        cl.iter()
            .filter_map(|c| if let Class::Ok(v) = c { Some(*v) } else { None })
            .collect()
    };
    let scale = Scale::new(&shown);
    let max_rows = cells.values().map(Cell::rows).max().unwrap_or(1);

    let mut title = format!("{color} over {xn} and {yn} ({n} rows of {file})");
    if grid && max_rows > 1 {
        title = format!("{title}; cells: mean of the ok rows (up to {max_rows} rows per cell)");
    }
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
    if grid && cells.len() < xl.len() * yl.len() {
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
    let title_size = if title.len() > 90 { 18 } else { 22 };
    let main = area.titled(&title, (FONT, title_size))?;
    let (w, _) = main.dim_in_pixel();
    let h = if entries.is_empty() {
        0
    } else {
        legend::height(&main, &entries, w, 15)
    };
    let (leg, body) = main.split_vertically(h);
    if !entries.is_empty() {
        legend::draw(&leg, &entries, 15)?;
    }
    let (bw, _) = body.dim_in_pixel();
    let (plot_area, bar_area) = body.split_horizontally(bw.saturating_sub(150));

    if grid {
        let mut chart = ChartBuilder::on(&plot_area)
            .margin_right(15)
            .margin_top(10)
            .x_label_area_size(50)
            .y_label_area_size(label_area_for(&yl))
            .build_cartesian_2d(-0.5..xl.len() as f64 - 0.5, -0.5..yl.len() as f64 - 0.5)?;
        let (pw, ph) = chart.plotting_area().dim_in_pixel();
        let (xf, yf) = (cat_fmt(&xl), cat_fmt(&yl));
        mesh(
            &mut chart,
            xn,
            yn,
            &xf,
            &yf,
            cat_ticks(&xl, pw, true),
            cat_ticks(&yl, ph, false),
            false,
        )?;
        let cw = pw as f64 / xl.len() as f64;
        let chh = ph as f64 / yl.len() as f64;
        let text = xl.len() * yl.len() <= 100 && cw >= 48.0 && chh >= 22.0;
        for (&(i, j), c) in &cells {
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
                    if text {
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
                        PathElement::new(vec![p0, p1], RGBColor(110, 110, 110).stroke_width(1))
                    }))?;
                }
                None => {
                    chart.draw_series(std::iter::once(Rectangle::new(rect, GREY.filled())))?;
                }
            }
            if let Some(cc) = c.cross() {
                // Over the whole cell when no row is ok; else small, in the top right corner.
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
            }
        }
        // Cell borders.
        chart.draw_series(cells.keys().map(|&(i, j)| {
            Rectangle::new(
                [
                    (i as f64 - 0.5, j as f64 - 0.5),
                    (i as f64 + 0.5, j as f64 + 0.5),
                ],
                WHITE.stroke_width(1),
            )
        }))?;
    } else {
        // Scatter: one point per row at its parameter values.
        let coord = |a: &Axis| -> (Vec<f64>, Tf, Option<Vec<String>>) {
            match a {
                Axis::Num(v) => {
                    let tf = Tf::auto(v.iter().copied());
                    (v.iter().map(|&x| tf.fwd(x)).collect(), tf, None)
                }
                Axis::Cat { labels, idx } => (
                    idx.iter().map(|&i| i as f64).collect(),
                    Tf { log: false },
                    Some(labels.clone()),
                ),
            }
        };
        let (xs, xt, xlab) = coord(xa);
        let (ys, yt, ylab) = coord(ya);
        let range = |v: &[f64], lab: &Option<Vec<String>>| match lab {
            Some(l) => (-0.5, l.len() as f64 - 0.5),
            None => padded_range(v.iter().copied(), 0.05).unwrap_or((0.0, 1.0)),
        };
        let (xr, yr) = (range(&xs, &xlab), range(&ys, &ylab));
        let mut chart = ChartBuilder::on(&plot_area)
            .margin_right(15)
            .margin_top(10)
            .x_label_area_size(50)
            .y_label_area_size(ylab.as_ref().map(|l| label_area_for(l)).unwrap_or(80))
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
        let (pw, ph) = chart.plotting_area().dim_in_pixel();
        let xf: Box<dyn Fn(&f64) -> String> = match &xlab {
            Some(l) => Box::new(cat_fmt(l)),
            None => Box::new(xt.fmt(xr)),
        };
        let yf: Box<dyn Fn(&f64) -> String> = match &ylab {
            Some(l) => Box::new(cat_fmt(l)),
            None => Box::new(yt.fmt(yr)),
        };
        mesh(
            &mut chart,
            &format!("{xn}{}", xt.suffix()),
            &format!("{yn}{}", yt.suffix()),
            &xf,
            &yf,
            xlab.as_ref().map(|l| cat_ticks(l, pw, true)).unwrap_or(10),
            ylab.as_ref().map(|l| cat_ticks(l, ph, false)).unwrap_or(10),
            true,
        )?;
        let plot = chart.plotting_area().clone();
        let mut dodge = Dodge::default();
        // Ok points first, then the others on top.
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
                    (1, Class::NoValue) => draw_marker_abs(
                        &plot,
                        dodge.place(px),
                        Shape::Ring,
                        RGBColor(110, 110, 110),
                    )?,
                    (1, Class::Bad(s, _)) => {
                        draw_marker_abs(&plot, dodge.place(px), Shape::Cross, status_color(s))?
                    }
                    _ => {}
                }
            }
        }
    }
    colour_bar(&bar_area, color, &scale, !shown.is_empty())
}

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
