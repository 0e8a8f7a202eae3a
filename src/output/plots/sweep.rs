//! Plots of a sweep's result CSV: a metric against one parameter, or a heatmap over two.

mod axes;
mod convergence;
mod front;
mod heatmap;
mod indices;
mod line;

use super::legend::{Entry, Key, Shape};
use super::{register_embedded_font, render, Format, PlotError};
use crate::sweep::spec::column_label;
use axes::Axis;
use heatmap::heatmap;
use line::line_plot;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// The drawing area of a sweep figure, on any backend (PNG, SVG).
type Area<DB> = DrawingArea<DB, Shift>;

/// The colour of rows without a value (rings, hatching).
const NO_VALUE_GREY: RGBColor = RGBColor(110, 110, 110);

/// The CSV, as strings.
struct Table {
    /// The file, for messages.
    path: std::path::PathBuf,
    /// The identity line: what made the rows.
    tag: Option<crate::output::csv::FileTag>,
    /// The comment lines (identity, run records), with their `#`.
    comments: Vec<String>,
    headers: Vec<String>,
    /// Each row's line in the file (its place from 1 in a Parquet file), for messages.
    lines: Vec<u64>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// Reads a results file through the reader every command shares (so a damaged file is
    /// worded alike everywhere).
    fn read(path: &Path) -> Result<Table, PlotError> {
        let t = crate::output::results::Table::read(path)?;
        let file = path.to_path_buf();
        if t.header.iter().all(|h| h.is_empty()) {
            return Err(PlotError::NoHeader { file });
        }
        if t.rows.is_empty() {
            return Err(PlotError::NoRows { file });
        }
        Ok(Table {
            path: file,
            tag: t.tag,
            comments: t.comments,
            headers: t.header,
            lines: t.lines,
            rows: t.rows,
        })
    }

    /// The figure's foot: the file, and what made its rows (from its identity line).
    fn made_by(&self, file: &str) -> String {
        match &self.tag {
            Some(t) => format!(
                "{file}: made by {}; figure by syncsweep {}",
                t.maker.describe(),
                env!("CARGO_PKG_VERSION")
            ),
            None => format!(
                "{file} (no identity line); figure by syncsweep {}",
                env!("CARGO_PKG_VERSION")
            ),
        }
    }

    fn col(&self, column: &str) -> Result<usize, PlotError> {
        self.headers
            .iter()
            .position(|h| h == column)
            .ok_or_else(|| {
                let near =
                    crate::sweep::suggest::closest(column, self.headers.iter().map(String::as_str));
                PlotError::NoColumn {
                    file: self.path.clone(),
                    column: column.to_string(),
                    suggestion: near.map(str::to_string),
                    columns: self.headers.clone(),
                }
            })
    }

    fn cell(&self, row: usize, col: usize) -> &str {
        self.rows[row].get(col).map(String::as_str).unwrap_or("")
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
                        return Err(PlotError::NotNumeric {
                            file: t.path.clone(),
                            column: color.to_string(),
                            line: t.lines[r],
                            cell: cell.to_string(),
                        })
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

/// How the colour (or the value axis) of a sweep plot is scaled.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ColorScale {
    /// Logarithmic where the values are positive and span more than two decades (the legend
    /// says so), else linear.
    #[default]
    Auto,
    /// Linear.
    Linear,
    /// Logarithmic (every value must be positive).
    Log,
}

impl ColorScale {
    /// The command-line names, in the order of [`ColorScale::ALL`].
    pub const NAMES: [&'static str; 3] = ["auto", "linear", "log"];
    /// Every scale.
    pub const ALL: [ColorScale; 3] = [ColorScale::Auto, ColorScale::Linear, ColorScale::Log];

    /// The scale the command-line name `name` names.
    pub fn from_name(name: &str) -> Option<ColorScale> {
        let i = Self::NAMES.iter().position(|n| *n == name)?;
        Some(Self::ALL[i])
    }
}

/// The spread drawn beside each mean: error bars on a line plot, a second line of text in a
/// heatmap's cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Spread {
    /// Mean ± one (sample) standard deviation.
    Std,
    /// The interquartile range, first to third quartile.
    Iqr,
    /// The smallest and the largest value.
    MinMax,
}

impl Spread {
    /// The command-line names, in the order of [`Spread::ALL`].
    pub const NAMES: [&'static str; 3] = ["std", "iqr", "minmax"];
    /// Every spread.
    pub const ALL: [Spread; 3] = [Spread::Std, Spread::Iqr, Spread::MinMax];

    /// The spread the command-line name `name` names.
    pub fn from_name(name: &str) -> Option<Spread> {
        let i = Self::NAMES.iter().position(|n| *n == name)?;
        Some(Self::ALL[i])
    }

    /// What the bars or the cells' second line show, for the legend.
    fn meaning(self) -> &'static str {
        match self {
            Spread::Std => "mean \u{b1} 1 standard deviation",
            Spread::Iqr => "first to third quartile",
            Spread::MinMax => "smallest to largest value",
        }
    }

    /// `(low, high)` of `v` (sorted or not; at least one value).
    fn of(self, v: &[f64]) -> (f64, f64) {
        let mut s = v.to_vec();
        s.sort_by(f64::total_cmp);
        let n = s.len();
        match self {
            Spread::Std => {
                let m = s.iter().sum::<f64>() / n as f64;
                let var = if n > 1 {
                    s.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64
                } else {
                    0.0
                };
                (m - var.sqrt(), m + var.sqrt())
            }
            Spread::Iqr => (quantile(&s, 0.25), quantile(&s, 0.75)),
            Spread::MinMax => (s[0], s[n - 1]),
        }
    }
}

/// The `p` quantile of sorted `s` (linear between order statistics, as numpy's default).
fn quantile(s: &[f64], p: f64) -> f64 {
    let h = p * (s.len() - 1) as f64;
    let (i, f) = (h.floor() as usize, h - h.floor());
    if i + 1 < s.len() {
        s[i] + f * (s[i + 1] - s[i])
    } else {
        s[i]
    }
}

/// How a sweep plot is drawn, beyond its columns.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PlotStyle {
    /// The colour scale of a heatmap, the value axis of a line plot.
    pub scale: ColorScale,
    /// A spread beside each mean, or none.
    pub spread: Option<Spread>,
}

/// Plots a sweep result CSV with the default [`PlotStyle`]; see [`plot_sweep_styled`].
pub fn plot_sweep(
    csv: &Path,
    x: &str,
    y: Option<&str>,
    color: &str,
    out: &Path,
) -> Result<(), PlotError> {
    plot_sweep_styled(csv, x, y, color, PlotStyle::default(), out)
}

/// Plots a sweep results file (CSV or Parquet; lines of a CSV starting with `#` are skipped,
/// then a header) into `out`, a PNG or an SVG by its extension.
///
/// With `y`, a heatmap over `(x, y)` coloured by the metric `color`, with a colour bar named
/// after it: a grid of cells where the parameters take few distinct values (rows sharing a
/// cell are averaged over their ok rows, and the title says so), otherwise a scatter of
/// coloured points. Without `y`, `color` against `x`: every row as a point, the mean of the
/// ok rows at each `x` as a line. `x` and `y` may be numeric or string-valued (categorical
/// axes, e.g. `network.topology`). Rows whose status is not ok are drawn distinctly (crosses in
/// the status's colour, grey cells where a cell has no ok row, named in the legend); rows with
/// no value are hatched cells or rings at the bottom edge; no row is dropped. Every axis and the
/// colour bar carry their column's unit (from the key catalogue and the metric columns); the
/// foot of the figure says which file and which syncsweep made it.
pub fn plot_sweep_styled(
    csv: &Path,
    x: &str,
    y: Option<&str>,
    color: &str,
    style: PlotStyle,
    out: &Path,
) -> Result<(), PlotError> {
    register_embedded_font();
    let format = Format::of(out)?;
    let t = Table::read(csv)?;
    if crate::output::search_file::is_front(&t.headers) {
        return front_figure(&t, (x, y), format, out);
    }
    if crate::output::search_file::is_search(&t.headers) {
        return plot_candidates(&t, (x, y, color), style, format, out);
    }
    let xc = t.col(x)?;
    let yc = y.map(|y| t.col(y)).transpose()?;
    let cl = classes(&t, color)?;
    check_scale(&t, color, &cl, style.scale)?;
    let xa = Axis::of(&t, xc);
    let ya = y.zip(yc.map(|c| Axis::of(&t, c)));
    create_parent(out)?;
    let file = short_name(csv);
    let foot = t.made_by(&file);
    render!(format, out, &foot, |area| match &ya {
        Some((yn, ya)) => heatmap(area, &file, (x, &xa), (yn, ya), color, &cl, style),
        None => line_plot(area, &file, (x, &xa), color, &cl, style),
    })
}

/// Plots a search's front file (`syncsweep optimize --front`): its points in two objectives
/// (`x`, `y`: metrics or the file's objective columns), one colour per search, each knee
/// ringed. Refuses a file that is not a front, and one axis.
pub fn plot_front(file: &Path, x: &str, y: Option<&str>, out: &Path) -> Result<(), PlotError> {
    register_embedded_font();
    let format = Format::of(out)?;
    let t = Table::read(file)?;
    if !crate::output::search_file::is_front(&t.headers) {
        return Err(PlotError::NoColor {
            file: t.path.clone(),
        });
    }
    front_figure(&t, (x, y), format, out)
}

fn front_figure(
    t: &Table,
    (x, y): (&str, Option<&str>),
    format: Format,
    out: &Path,
) -> Result<(), PlotError> {
    let y = y.ok_or_else(|| PlotError::FrontNeedsY {
        file: t.path.clone(),
    })?;
    let (xc, yc) = (front::column(t, x)?, front::column(t, y)?);
    create_parent(out)?;
    let file = short_name(&t.path);
    let foot = t.made_by(&file);
    render!(format, out, &foot, |area| front::front_plot(
        area,
        t,
        &file,
        (xc, yc)
    ))
}

/// Plots an indices file (`syncsweep sensitivity --indices`): one panel per metric, the
/// factors along x, a bar per grid point with its interval. Refuses a file that is not one.
pub fn plot_indices(file: &Path, out: &Path) -> Result<(), PlotError> {
    register_embedded_font();
    let format = Format::of(out)?;
    let t = Table::read(file)?;
    if !crate::output::schema::is_indices(&t.headers) {
        return Err(PlotError::NotIndices {
            file: t.path.clone(),
        });
    }
    create_parent(out)?;
    let name = short_name(&t.path);
    let foot = t.made_by(&name);
    render!(format, out, &foot, |area| indices::indices_plot(
        area, &t, &name
    ))
}

/// [`plot_sweep_styled`] of a search's evaluations file: one point per candidate (the mean of
/// its draws, its aggregate for `opt.objective`), feasible candidates as ok rows and the others
/// marked `infeasible`, one panel per search named by its grid point.
fn plot_candidates(
    t: &Table,
    (x, y, color): (&str, Option<&str>, &str),
    style: PlotStyle,
    format: Format,
    out: &Path,
) -> Result<(), PlotError> {
    let f = crate::output::search_file::SearchFile::of(&t.path, &t.headers, &t.rows)?;
    let panels: Vec<(String, Table)> = f
        .searches
        .iter()
        .map(|(s, name)| {
            let (rows, lines) = f.candidate_rows(*s, &t.headers, &t.rows, &t.lines);
            let p = Table {
                path: t.path.clone(),
                tag: t.tag.clone(),
                comments: t.comments.clone(),
                headers: t.headers.clone(),
                lines,
                rows,
            };
            (name.clone(), p)
        })
        .collect();
    let mut prepared = Vec::new();
    for (name, p) in &panels {
        let xc = p.col(x)?;
        let yc = y.map(|y| p.col(y)).transpose()?;
        let cl = classes(p, color)?;
        check_scale(p, color, &cl, style.scale)?;
        let xa = Axis::of(p, xc);
        let ya = y.zip(yc.map(|c| Axis::of(p, c)));
        prepared.push((name, cl, xa, ya));
    }
    create_parent(out)?;
    let file = short_name(&t.path);
    let foot = t.made_by(&file);
    render!(format, out, &foot, |area| {
        let cells = area.split_evenly((1, prepared.len().max(1)));
        for (cell, (name, cl, xa, ya)) in cells.iter().zip(&prepared) {
            let label = format!("{file}, {name}: candidates");
            match ya {
                Some((yn, ya)) => heatmap(cell, &label, (x, xa), (yn, ya), color, cl, style)?,
                None => line_plot(cell, &label, (x, xa), color, cl, style)?,
            }
        }
        Ok::<(), Box<dyn std::error::Error>>(())
    })
}

/// A log scale asked for on values that are not all positive is refused, naming the column.
fn check_scale(t: &Table, color: &str, cl: &[Class], scale: ColorScale) -> Result<(), PlotError> {
    if scale != ColorScale::Log {
        return Ok(());
    }
    let bad = cl.iter().find_map(|c| match c {
        Class::Ok(v) | Class::Bad(_, Some(v)) if *v <= 0.0 => Some(*v),
        _ => None,
    });
    match bad {
        Some(v) => Err(PlotError::NotPositive {
            file: t.path.clone(),
            column: color.to_string(),
            value: v,
        }),
        None => Ok(()),
    }
}

/// Plots a search's evaluations file (`syncsweep optimize`): the best feasible objective so
/// far against the evaluations spent, one line per search. `metric` names the objective on
/// the axis (with its unit from the metric columns); without it the axis says `opt.objective`.
/// `out` is a PNG or an SVG by its extension.
pub fn plot_convergence(
    csv: &Path,
    metric: Option<&str>,
    scale: ColorScale,
    out: &Path,
) -> Result<(), PlotError> {
    register_embedded_font();
    let format = Format::of(out)?;
    let t = Table::read(csv)?;
    let label = match metric {
        None => "opt.objective".to_string(),
        Some(m) => {
            if !crate::physics::metrics::METRIC_COLUMNS
                .iter()
                .any(|c| c.name == m)
            {
                return Err(PlotError::NotAMetric {
                    column: m.to_string(),
                });
            }
            column_label(m)
        }
    };
    create_parent(out)?;
    let file = short_name(csv);
    let foot = t.made_by(&file);
    let names = crate::output::search_file::SearchFile::of(&t.path, &t.headers, &t.rows)?;
    if scale == ColorScale::Log {
        let objective = names.candidates.iter().filter(|c| c.feasible);
        if let Some(v) = objective.filter_map(|c| c.objective()).find(|v| *v <= 0.0) {
            return Err(PlotError::NotPositive {
                file: t.path.clone(),
                column: "opt.objective".into(),
                value: v,
            });
        }
    }
    render!(format, out, &foot, |area| convergence::convergence_plot(
        area,
        &t,
        (&file, &label),
        &names,
        scale
    ))
}

/// Creates the folder `out` goes into, if it has one.
pub(crate) fn create_parent(out: &Path) -> Result<(), PlotError> {
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| PlotError::folder(dir, e))?;
    }
    Ok(())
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
                    color: NO_VALUE_GREY,
                },
                what,
            )
        } else {
            Entry::new(
                Key::Marker {
                    color: NO_VALUE_GREY,
                    shape: Shape::Ring,
                },
                what,
            )
        });
    }
    e
}
