//! Plots of a sweep's result CSV: a metric against one parameter, or a heatmap over two.

mod axes;
mod convergence;
mod heatmap;
mod line;

use super::legend::{Entry, Key, Shape};
use super::{register_embedded_font, DrawResult, PlotError, FIG_SIZE};
use axes::Axis;
use heatmap::heatmap;
use line::line_plot;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// The colour of rows without a value (rings, hatching).
const NO_VALUE_GREY: RGBColor = RGBColor(110, 110, 110);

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
            let t =
                crate::output::results::Table::read(path).map_err(|e| PlotError(e.to_string()))?;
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
                let near =
                    crate::sweep::suggest::closest(column, self.headers.iter().map(String::as_str));
                match near {
                    Some(c) => PlotError(format!(
                        "no column '{column}' in {}; did you mean {c}?",
                        self.name
                    )),
                    None => PlotError(format!(
                        "no column '{column}' in {}; its columns are: {}",
                        self.name,
                        self.headers.join(", ")
                    )),
                }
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
    let ya = y.zip(yc.map(|c| Axis::of(&t, c)));
    create_parent(out)?;
    let file = short_name(csv);
    draw_png(out, |area| match &ya {
        Some((yn, ya)) => heatmap(area, &file, x, &xa, yn, ya, color, &cl),
        None => line_plot(area, &file, x, &xa, color, &cl),
    })
}

/// Plots a search's evaluations file (`syncsweep optimize`): the best feasible objective so
/// far against the evaluations spent, one line per search. `metric` names the objective on
/// the axis (with its unit from the metric columns); without it the axis says `opt.objective`.
pub fn plot_convergence(csv: &Path, metric: Option<&str>, out: &Path) -> Result<(), PlotError> {
    register_embedded_font();
    let t = Table::read(csv)?;
    let label = match metric {
        None => "opt.objective".to_string(),
        Some(m) => {
            let c = crate::physics::metrics::METRIC_COLUMNS
                .iter()
                .find(|c| c.name == m)
                .ok_or_else(|| PlotError(format!("--color {m}: not a metric column")))?;
            format!("{m} ({})", c.unit)
        }
    };
    create_parent(out)?;
    let file = short_name(csv);
    draw_png(out, |area| {
        convergence::convergence_plot(area, &t, &file, &label)
    })
}

/// Creates the folder `out` goes into, if it has one.
fn create_parent(out: &Path) -> Result<(), PlotError> {
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| PlotError(format!("cannot create {}: {e}", dir.display())))?;
    }
    Ok(())
}

/// A white figure of [`FIG_SIZE`] with `draw`'s chart inside its margins, written to `out`
/// (PNG).
fn draw_png(out: &Path, draw: impl FnOnce(&Area) -> DrawResult) -> Result<(), PlotError> {
    let figure = || -> DrawResult {
        let root = BitMapBackend::new(out, FIG_SIZE).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root.margin(6, 6, 8, 8))?;
        root.present()?;
        Ok(())
    };
    figure().map_err(|e| PlotError::drawing(out, e))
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
