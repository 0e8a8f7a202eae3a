//! The parts every figure of a traced network is made of: the series it draws, its lines and
//! panels, its title, subtitle and legend strip, and what names it. Below the figures
//! (`trace_figs`, `trace_errors`, `trace_paths`), which import from here and not from each
//! other.

use super::legend::{self, Entry, Key};
use super::{
    axis_fmt, clip_polyline, finite_runs, padded_range, robot_color, DrawResult, Format, FONT,
};
use crate::output::trace::Trace;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// The series a trace's figures draw, all taken from the [`Trace`] as `Trace::write_csv` writes
/// it.
#[derive(Clone, Debug, PartialEq)]
pub struct TraceSeries {
    /// Sample times (s); CSV column `t`.
    pub t: Vec<f64>,
    /// Desired point per sample (m); CSV columns `xd`, `yd`.
    pub desired: Vec<[f64; 2]>,
    /// Per robot, end effector per sample (m); CSV columns `x_i`, `y_i`.
    pub p: Vec<Vec<[f64; 2]>>,
    /// Per robot, joint torques per sample (N m); CSV columns `tau1_i`, `tau2_i`.
    pub tau: Vec<Vec<[f64; 2]>>,
    /// Per robot, actuated joint angles per sample (rad); CSV columns `q1_i`, `q2_i`.
    pub q: Vec<Vec<[f64; 2]>>,
    /// Per robot, tracking error `|P_i - P_des|` per sample (m), from the columns above.
    pub track_err: Vec<Vec<f64>>,
    /// `max_i |P_i - P_des|` per sample (m); CSV column `track_err`.
    pub track_err_max: Vec<f64>,
    /// `max_{i<j} |P_i - P_j|` per sample (m); CSV column `sync_err`.
    pub sync_err: Vec<f64>,
}

/// Extracts the plotted series from a trace.
pub fn trace_series(trace: &Trace) -> TraceSeries {
    let n = trace.robots;
    let per_robot = |f: &dyn Fn(&crate::output::trace::TracePoint, usize) -> [f64; 2]| {
        (0..n)
            .map(|i| trace.points.iter().map(|pt| f(pt, i)).collect::<Vec<_>>())
            .collect::<Vec<_>>()
    };
    let p = per_robot(&|pt, i| pt.p[i]);
    let desired: Vec<[f64; 2]> = trace.points.iter().map(|pt| pt.p_des).collect();
    let track_err = p
        .iter()
        .map(|pi| {
            pi.iter()
                .zip(&desired)
                .map(|(a, d)| {
                    let (dx, dy) = (a[0] - d[0], a[1] - d[1]);
                    (dx * dx + dy * dy).sqrt()
                })
                .collect()
        })
        .collect();
    TraceSeries {
        // The times as the trace CSV writes them (k dt from the step index).
        t: trace
            .points
            .iter()
            .map(|pt| crate::output::csv::clean_time(pt.t, &trace.stepping, false))
            .collect(),
        desired,
        tau: per_robot(&|pt, i| pt.tau[i]),
        q: per_robot(&|pt, i| pt.q[i]),
        p,
        track_err,
        track_err_max: trace.points.iter().map(|pt| pt.track_err).collect(),
        sync_err: trace.points.iter().map(|pt| pt.sync_err).collect(),
    }
}

pub(super) type Area<DB> = DrawingArea<DB, Shift>;

/// One line of a panel.
pub(crate) struct Line {
    pub pts: Vec<(f64, f64)>,
    pub color: RGBColor,
    pub width: u32,
    pub dashed: bool,
}

pub(crate) fn robot_entries(n: usize) -> Vec<Entry> {
    const SHOWN: usize = 12;
    let entry = |i: usize| {
        Entry::new(
            Key::Line {
                color: robot_color(i, n),
                width: 3,
                dashed: false,
            },
            format!("robot {}", i + 1),
        )
    };
    if n <= SHOWN {
        return (0..n).map(entry).collect();
    }
    // Too many to name: the first few, then the last; the hue runs with the index.
    let mut e: Vec<Entry> = (0..SHOWN - 2).map(entry).collect();
    e.push(Entry::new(Key::Note, "..."));
    e.push(entry(n - 1));
    e
}

/// Draws the lines, clipped to `clip` (x range, y range) where given.
pub(crate) fn draw_lines<DB, CT>(
    chart: &mut ChartContext<'_, DB, CT>,
    lines: &[Line],
    clip: Option<((f64, f64), (f64, f64))>,
) -> DrawResult
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
    CT: CoordTranslate<From = (f64, f64)>,
{
    for l in lines {
        let runs = finite_runs(l.pts.iter().copied());
        let runs = match clip {
            Some((x, y)) => runs.iter().flat_map(|r| clip_polyline(r, x, y)).collect(),
            None => runs,
        };
        for run in runs {
            let style = l.color.stroke_width(l.width);
            if l.dashed {
                chart.draw_series(DashedLineSeries::new(run, 10, 6, style))?;
            } else {
                chart.draw_series(LineSeries::new(run, style))?;
            }
        }
    }
    Ok(())
}

/// A panel of lines against `x`, with a caption above it; `y` may be linear or logarithmic.
#[allow(clippy::too_many_arguments)]
pub(super) fn line_panel<DB, Y>(
    area: &Area<DB>,
    caption: &str,
    x_label: &str,
    y_label: &str,
    x: (f64, f64),
    y: Y,
    y_fmt: &dyn Fn(&f64) -> String,
    lines: &[Line],
) -> DrawResult
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let area = area.titled(caption, (FONT, 18))?;
    let mut chart = ChartBuilder::on(&area)
        .margin_left(10)
        .margin_right(25)
        .margin_bottom(5)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(x.0..x.1, y)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 16))
        .y_label_formatter(y_fmt)
        .x_label_formatter(&axis_fmt(x))
        .y_labels(8)
        .light_line_style(BLACK.mix(0.05))
        .bold_line_style(BLACK.mix(0.15))
        .draw()?;
    draw_lines(&mut chart, lines, None)?;
    Ok(())
}

/// How a traced network's figures are drawn: what they say of it (a subtitle naming the
/// sweep file, the row and the parameters that define it; a foot saying what made the trace)
/// and their file format.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TraceFigures {
    /// Under the title, e.g. `sweeps/gains.toml, row 7: control.kp = 100 1/s^2`.
    pub subtitle: String,
    /// Along the bottom edge, e.g. `made by syncsweep 0.1.0 (commit abc1234), engine cpu, ...`.
    pub made_by: String,
    /// PNG or SVG: the figures are `paths.png`, ... or `paths.svg`, ...
    pub format: Format,
}

impl Default for TraceFigures {
    fn default() -> Self {
        TraceFigures {
            subtitle: String::new(),
            made_by: String::new(),
            format: Format::Png,
        }
    }
}

impl TraceFigures {
    /// The files the figures go to in `dir`, in the order of [`TRACE_FIGURES`].
    pub fn files(&self, dir: &Path) -> Vec<PathBuf> {
        TRACE_FIGURES
            .iter()
            .map(|n| dir.join(format!("{n}.{}", self.format.extension())))
            .collect()
    }
}

/// Draws a figure into `$path` in `$opts.format`: the page with its foot, the title (and the
/// subtitle under it), a legend strip, then `$body` (over the drawing area `$area`, generic
/// over the backend) in the rest. A macro because the body is instantiated once per backend.
macro_rules! figure {
    ($path:expr, $title:expr, $opts:expr, $entries:expr, |$area:ident| $body:expr) => {{
        let opts: &$crate::output::plots::TraceFigures = $opts;
        let (title, entries): (&str, &[$crate::output::plots::legend::Entry]) = ($title, $entries);
        $crate::output::plots::render!(opts.format, $path, &opts.made_by, |page| {
            $crate::output::plots::trace_parts::titled(page, title, &opts.subtitle, entries)
                .and_then(|rest| {
                    let $area = &rest;
                    $body
                })
        })
    }};
}
pub(super) use figure;

/// The title (and the subtitle under it, cut to fit) and a legend strip over `page`; returns
/// the rest.
pub(super) fn titled<DB>(
    page: &Area<DB>,
    title: &str,
    subtitle: &str,
    entries: &[Entry],
) -> DrawResult<Area<DB>>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let (w, _) = page.dim_in_pixel();
    let main = page.titled(title, (FONT, 24))?;
    let main = if subtitle.is_empty() {
        main
    } else {
        let sub = super::fit_line(&main, subtitle, 16, w.saturating_sub(20));
        main.titled(&sub, (FONT, 16).into_font().color(&RGBColor(60, 60, 60)))?
    };
    let h = legend::height(&main, entries, w, 16);
    let (leg, rest) = main.split_vertically(h);
    legend::draw(&leg, entries, 16)?;
    Ok(rest)
}

pub(super) fn time_range(s: &TraceSeries) -> (f64, f64) {
    let (a, b) = padded_range(s.t.iter().copied(), 0.0).unwrap_or((0.0, 1.0));
    if b > a {
        (a, b)
    } else {
        (a - 0.5, a + 0.5)
    }
}

pub(super) fn lin_range(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    padded_range(values, 0.06).unwrap_or((-1.0, 1.0))
}

pub(super) fn robots_word(n: usize) -> String {
    if n == 1 {
        "1 robot".into()
    } else {
        format!("{n} robots")
    }
}

/// The links `A B P D E` of robot `i` at sample `k`, where it assembles.
pub(crate) fn links(trace: &Trace, q: [f64; 2]) -> Option<[(f64, f64); 5]> {
    let (pose, unassemblable) =
        crate::model::robot::forward_kinematics(&trace.robot, &crate::real::Vec2::new(q[0], q[1]));
    if unassemblable {
        return None;
    }
    let l5 = trace.robot.l[4];
    Some([
        (0.0, 0.0),
        (pose.b[0], pose.b[1]),
        (pose.p[0], pose.p[1]),
        (pose.d[0], pose.d[1]),
        (l5, 0.0),
    ])
}

/// The names (without extension) of the figures [`super::plot_trace`] writes into its folder.
pub const TRACE_FIGURES: [&str; 4] = ["paths", "xy_time", "errors", "torques"];
