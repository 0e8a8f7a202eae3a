//! The paper's Figs. 4-6 for one traced network.

use super::legend::{self, Entry, Key};
use super::trace_errors::errors_fig;
use super::trace_paths::paths_fig;
use super::{
    axis_fmt, clip_polyline, finite_runs, padded_range, register_embedded_font, robot_color,
    DrawResult, Format, PlotError, FONT,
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
            $crate::output::plots::trace_figs::titled(page, title, &opts.subtitle, entries)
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

fn lin_range(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    padded_range(values, 0.06).unwrap_or((-1.0, 1.0))
}

/// Writes the paper's figures for one traced network into `dir` (created if missing):
///
/// - `paths.png` (Fig. 4a): x-y paths of every robot, the desired circle and the workspace
///   outline, zoomed on the paths and, beside, the whole workspace with the links at `t = 0`;
/// - `xy_time.png` (Figs. 4b, 4c): `x(t)` and `y(t)` per robot and desired, two panels;
/// - `errors.png` (Fig. 5): tracking error per robot and synchronisation error vs `t` on
///   logarithmic axes, with the `eps_track` / `eps_sync` lines;
/// - `torques.png` (Fig. 6): `tau1` and `tau2` of every robot vs `t`, two panels.
///
/// Every figure is [`FIG_SIZE`](super::FIG_SIZE) pixels. Returns the paths written. See [`plot_trace_with`]
/// for SVG and for figures that say which network they show.
pub fn plot_trace(trace: &Trace, dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    plot_trace_with(trace, dir, &TraceFigures::default())
}

/// The names (without extension) of the figures [`plot_trace`] writes into its folder.
pub const TRACE_FIGURES: [&str; 4] = ["paths", "xy_time", "errors", "torques"];

/// [`plot_trace`] in `opts.format`, each figure with `opts`' subtitle under its title and its
/// foot.
pub fn plot_trace_with(
    trace: &Trace,
    dir: &Path,
    opts: &TraceFigures,
) -> Result<Vec<PathBuf>, PlotError> {
    register_embedded_font();
    if trace.points.is_empty() {
        return Err(PlotError(format!(
            "the trace has no samples: nothing to plot into {}",
            dir.display()
        )));
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| PlotError(format!("cannot create {}: {e}", dir.display())))?;
    let s = trace_series(trace);
    let mut out = Vec::new();
    type Fig = fn(&Trace, &TraceSeries, &Path, &TraceFigures) -> Result<(), PlotError>;
    let figs: [Fig; 4] = [paths_fig, xy_time_fig, errors_fig, torques_fig];
    for (path, f) in opts.files(dir).into_iter().zip(figs) {
        f(trace, &s, &path, opts)?;
        out.push(path);
    }
    Ok(out)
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

fn xy_time_fig(
    trace: &Trace,
    s: &TraceSeries,
    path: &Path,
    opts: &TraceFigures,
) -> Result<(), PlotError> {
    let n = trace.robots;
    let mut entries = robot_entries(n);
    entries.push(Entry::new(
        Key::Line {
            color: BLACK,
            width: 2,
            dashed: true,
        },
        "desired",
    ));
    let title = format!(
        "Figs. 4b, 4c: end-effector coordinates of {} against time",
        robots_word(n)
    );
    let t = time_range(s);
    let lines_of = |c: usize| -> Vec<Line> {
        let mut v: Vec<Line> =
            s.p.iter()
                .enumerate()
                .map(|(i, pi)| Line {
                    pts: s.t.iter().zip(pi).map(|(&t, p)| (t, p[c])).collect(),
                    color: robot_color(i, n),
                    width: 2,
                    dashed: false,
                })
                .collect();
        v.push(Line {
            pts: s
                .t
                .iter()
                .zip(&s.desired)
                .map(|(&t, p)| (t, p[c]))
                .collect(),
            color: BLACK,
            width: 2,
            dashed: true,
        });
        v
    };
    let (lx, ly) = (lines_of(0), lines_of(1));
    let range = |ls: &[Line]| lin_range(ls.iter().flat_map(|l| l.pts.iter().map(|p| p.1)));
    figure!(path, &title, opts, &entries, |area| {
        let panels = area.split_evenly((2, 1));
        let (rx, ry) = (range(&lx), range(&ly));
        line_panel(
            &panels[0],
            "(b) x(t)",
            "t [s]",
            "x [m]",
            t,
            rx.0..rx.1,
            &axis_fmt(rx),
            &lx,
        )?;
        line_panel(
            &panels[1],
            "(c) y(t)",
            "t [s]",
            "y [m]",
            t,
            ry.0..ry.1,
            &axis_fmt(ry),
            &ly,
        )?;
        Ok(())
    })
}

fn torques_fig(
    trace: &Trace,
    s: &TraceSeries,
    path: &Path,
    opts: &TraceFigures,
) -> Result<(), PlotError> {
    let n = trace.robots;
    let entries = robot_entries(n);
    let title = format!("Fig. 6: joint torques of {}", robots_word(n));
    let t = time_range(s);
    let lines_of = |c: usize| -> Vec<Line> {
        s.tau
            .iter()
            .enumerate()
            .map(|(i, ti)| Line {
                pts: s.t.iter().zip(ti).map(|(&t, v)| (t, v[c])).collect(),
                color: robot_color(i, n),
                width: 2,
                dashed: false,
            })
            .collect()
    };
    let (l1, l2) = (lines_of(0), lines_of(1));
    let range = |ls: &[Line]| lin_range(ls.iter().flat_map(|l| l.pts.iter().map(|p| p.1)));
    figure!(path, &title, opts, &entries, |area| {
        let panels = area.split_evenly((2, 1));
        let (r1, r2) = (range(&l1), range(&l2));
        line_panel(
            &panels[0],
            "(a) tau1, actuated joint at A",
            "t [s]",
            "tau1 [N m]",
            t,
            r1.0..r1.1,
            &axis_fmt(r1),
            &l1,
        )?;
        line_panel(
            &panels[1],
            "(b) tau2, actuated joint at E",
            "t [s]",
            "tau2 [N m]",
            t,
            r2.0..r2.1,
            &axis_fmt(r2),
            &l2,
        )?;
        Ok(())
    })
}
