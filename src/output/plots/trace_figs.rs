//! The paper's Figs. 4-6 for one traced network.

use super::legend::{self, Entry, Key, Shape};
use super::workspace::workspace_outline;
use super::{
    axis_fmt, clip_polyline, finite_runs, num_label, padded_range, register_embedded_font,
    robot_color, xy_chart, DrawResult, PlotError, XyFrame, FIG_SIZE, FONT,
};
use crate::output::trace::Trace;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Values under this are drawn at it on logarithmic axes (m): errors can be exactly 0 (one
/// robot, perfect synchronisation).
pub const LOG_FLOOR: f64 = 1e-12;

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

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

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
fn line_panel<Y>(
    area: &Area,
    caption: &str,
    x_label: &str,
    y_label: &str,
    x: (f64, f64),
    y: Y,
    y_fmt: &dyn Fn(&f64) -> String,
    lines: &[Line],
) -> DrawResult
where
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

/// Draws a figure: title, a legend strip, then `body` in the rest.
fn figure(
    path: &Path,
    title: &str,
    entries: &[Entry],
    body: impl FnOnce(&Area) -> DrawResult,
) -> Result<(), PlotError> {
    let draw = || -> DrawResult {
        let root = BitMapBackend::new(path, FIG_SIZE).into_drawing_area();
        root.fill(&WHITE)?;
        let root2 = root.margin(6, 4, 6, 6);
        let main = root2.titled(title, (FONT, 24))?;
        let (w, _) = main.dim_in_pixel();
        let h = legend::height(&main, entries, w, 16);
        let (leg, rest) = main.split_vertically(h);
        legend::draw(&leg, entries, 16)?;
        body(&rest)?;
        root.present()?;
        Ok(())
    };
    draw().map_err(|e| PlotError::drawing(path, e))
}

fn time_range(s: &TraceSeries) -> (f64, f64) {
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

/// `[lo, hi]` of a logarithmic axis for positive `values` (zeros and values under
/// [`LOG_FLOOR`] are drawn at `lo`), and whether any value falls under `lo`.
fn log_range(values: impl IntoIterator<Item = f64>) -> ((f64, f64), bool) {
    let values: Vec<f64> = values.into_iter().collect();
    let pos = values.iter().copied().filter(|v| v.is_finite() && *v > 0.0);
    let min_pos = pos.clone().fold(f64::INFINITY, f64::min);
    let max = pos.fold(0.0f64, f64::max);
    let lo = if min_pos.is_finite() {
        (min_pos / 3.0).max(LOG_FLOOR)
    } else {
        LOG_FLOOR
    };
    let lo = 10f64.powf(lo.log10().floor());
    let hi = if max > 0.0 { max * 3.0 } else { lo * 1e3 };
    let hi = 10f64.powf(hi.log10().ceil()).max(lo * 10.0);
    let under = values.into_iter().any(|v| v.is_finite() && v < lo);
    ((lo, hi), under)
}

fn log_fmt(v: &f64) -> String {
    let e = v.log10().round() as i32;
    if (v / 10f64.powi(e) - 1.0).abs() < 1e-6 {
        format!("1e{e}")
    } else {
        format!("{v:.0e}")
    }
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
/// Every figure is [`FIG_SIZE`] pixels. Returns the paths written.
pub fn plot_trace(trace: &Trace, dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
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
    for (name, f) in [
        (
            "paths.png",
            paths_fig as fn(&Trace, &TraceSeries, &Path) -> Result<(), PlotError>,
        ),
        ("xy_time.png", xy_time_fig),
        ("errors.png", errors_fig),
        ("torques.png", torques_fig),
    ] {
        let path = dir.join(name);
        f(trace, &s, &path)?;
        out.push(path);
    }
    Ok(out)
}

fn robots_word(n: usize) -> String {
    if n == 1 {
        "1 robot".into()
    } else {
        format!("{n} robots")
    }
}

fn desired_circle(trace: &Trace, samples: usize) -> Vec<(f64, f64)> {
    let ([cx, cy], r) = trace.circle;
    (0..=samples)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / samples as f64;
            (cx + r * a.cos(), cy + r * a.sin())
        })
        .collect()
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

const WS_COLOR: RGBColor = RGBColor(120, 120, 120);

fn paths_fig(trace: &Trace, s: &TraceSeries, path: &Path) -> Result<(), PlotError> {
    let n = trace.robots;
    let mut entries = robot_entries(n);
    entries.push(Entry::new(
        Key::Line {
            color: BLACK,
            width: 2,
            dashed: true,
        },
        "desired circle",
    ));
    entries.push(Entry::new(
        Key::Line {
            color: WS_COLOR,
            width: 2,
            dashed: false,
        },
        "workspace outline",
    ));
    entries.push(Entry::new(
        Key::Marker {
            color: BLACK,
            shape: Shape::Ring,
        },
        "start",
    ));
    entries.push(Entry::new(
        Key::Marker {
            color: BLACK,
            shape: Shape::Dot,
        },
        "end",
    ));
    let title = format!(
        "Fig. 4a: end-effector paths of {}, circle centre ({}, {}) m, radius {} m",
        robots_word(n),
        num_label(trace.circle.0[0]),
        num_label(trace.circle.0[1]),
        num_label(trace.circle.1)
    );
    let outline = workspace_outline(&trace.robot, 160);
    let circle = desired_circle(trace, 240);
    let mut lines: Vec<Line> =
        s.p.iter()
            .enumerate()
            .map(|(i, pi)| Line {
                pts: pi.iter().map(|p| (p[0], p[1])).collect(),
                color: robot_color(i, n),
                width: 2,
                dashed: false,
            })
            .collect();
    lines.push(Line {
        pts: circle.clone(),
        color: BLACK,
        width: 2,
        dashed: true,
    });
    let zoom_x = padded_range(lines.iter().flat_map(|l| l.pts.iter().map(|p| p.0)), 0.08)
        .unwrap_or((-0.1, 0.4));
    let zoom_y = padded_range(lines.iter().flat_map(|l| l.pts.iter().map(|p| p.1)), 0.08)
        .unwrap_or((-0.1, 0.4));
    type Ends = (usize, (f64, f64), (f64, f64));
    let ends: Vec<Ends> =
        s.p.iter()
            .enumerate()
            .filter_map(|(i, pi)| {
                let f = finite_runs(pi.iter().map(|p| (p[0], p[1])));
                let first = *f.first()?.first()?;
                let last = *f.last()?.last()?;
                Some((i, first, last))
            })
            .collect();
    let ws_lines: Vec<Line> = outline
        .iter()
        .map(|l| Line {
            pts: l.iter().map(|p| (p[0], p[1])).collect(),
            color: WS_COLOR,
            width: 2,
            dashed: false,
        })
        .collect();
    let marks = |chart: &mut ChartContext<
        '_,
        BitMapBackend<'_>,
        Cartesian2d<RangedCoordf64, RangedCoordf64>,
    >,
                 r: i32|
     -> DrawResult {
        for &(i, a, b) in &ends {
            let c = robot_color(i, n);
            chart.draw_series(std::iter::once(Circle::new(a, r, c.stroke_width(2))))?;
            chart.draw_series(std::iter::once(Circle::new(b, r - 1, c.filled())))?;
        }
        Ok(())
    };
    figure(path, &title, &entries, |area| {
        let (w, _) = area.dim_in_pixel();
        let (left, right) = area.split_horizontally((w as f64 * 0.6) as u32);

        // Left: zoom on the paths.
        let left = left.titled("paths (zoom)", (FONT, 18))?;
        let frame = XyFrame {
            left: 10,
            right: 20,
            x_area: 45,
            y_area: 70,
            label: 15,
            desc: 16,
            grid: (0.05, 0.15),
            labels: None,
        };
        let (mut chart, zx, zy) = xy_chart(&left, zoom_x, zoom_y, &frame)?;
        draw_lines(&mut chart, &ws_lines, Some((zx, zy)))?;
        draw_lines(&mut chart, &lines, Some((zx, zy)))?;
        marks(&mut chart, 6)?;

        // Right: the whole workspace, the links at t = 0 and where the zoom is.
        let right = right.titled("workspace, links at t = 0", (FONT, 18))?;
        let l = trace.robot.l;
        let start_links: Vec<(usize, [(f64, f64); 5])> =
            s.q.iter()
                .enumerate()
                .filter_map(|(i, qi)| Some((i, links(trace, *qi.first()?)?)))
                .collect();
        let link_pts = || start_links.iter().flat_map(|(_, k)| k.iter().copied());
        let ws_x = padded_range(
            outline
                .iter()
                .flatten()
                .map(|p| p[0])
                .chain([zx.0, zx.1])
                .chain(link_pts().map(|p| p.0)),
            0.05,
        )
        .unwrap_or((-0.4, 0.7));
        let ws_y = padded_range(
            outline
                .iter()
                .flatten()
                .map(|p| p[1])
                .chain([zy.0, zy.1])
                .chain(link_pts().map(|p| p.1)),
            0.05,
        )
        .unwrap_or((-0.4, 0.4));
        let frame = XyFrame {
            left: 5,
            right: 15,
            x_area: 45,
            y_area: 60,
            label: 15,
            desc: 16,
            grid: (0.05, 0.15),
            labels: Some((6, 8)),
        };
        let (mut chart, wx, wy) = xy_chart(&right, ws_x, ws_y, &frame)?;
        draw_lines(&mut chart, &ws_lines, Some((wx, wy)))?;
        for (i, k) in &start_links {
            chart.draw_series(std::iter::once(PathElement::new(
                k.to_vec(),
                robot_color(*i, n).mix(0.8).stroke_width(2),
            )))?;
            chart.draw_series(
                k[1..4]
                    .iter()
                    .map(|&c| Circle::new(c, 3, robot_color(*i, n).filled())),
            )?;
        }
        draw_lines(&mut chart, &lines, Some((wx, wy)))?;
        chart.draw_series([(0.0, 0.0), (l[4], 0.0)].iter().map(|&c| {
            Rectangle::new(
                [(c.0 - 0.008, c.1 - 0.008), (c.0 + 0.008, c.1 + 0.008)],
                BLACK.filled(),
            )
        }))?;
        chart.draw_series(
            [("A", 0.0), ("E", l[4])]
                .iter()
                .map(|&(name, x)| Text::new(name, (x - 0.012, -0.022), (FONT, 15).into_font())),
        )?;
        chart.draw_series(std::iter::once(Rectangle::new(
            [(zx.0, zy.0), (zx.1, zy.1)],
            BLACK.mix(0.6).stroke_width(1),
        )))?;
        Ok(())
    })
}

fn xy_time_fig(trace: &Trace, s: &TraceSeries, path: &Path) -> Result<(), PlotError> {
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
    figure(path, &title, &entries, |area| {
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

fn errors_fig(trace: &Trace, s: &TraceSeries, path: &Path) -> Result<(), PlotError> {
    let n = trace.robots;
    let mut entries = robot_entries(n);
    entries.push(Entry::new(
        Key::Line {
            color: BLACK,
            width: 2,
            dashed: false,
        },
        "sync. error",
    ));
    entries.push(Entry::new(
        Key::Line {
            color: RED,
            width: 2,
            dashed: true,
        },
        if trace.eps_track == trace.eps_sync {
            format!(
                "threshold eps_track = eps_sync = {} m",
                num_label(trace.eps_track)
            )
        } else {
            format!(
                "thresholds: eps_track = {} m, eps_sync = {} m",
                num_label(trace.eps_track),
                num_label(trace.eps_sync)
            )
        },
    ));
    let title = format!(
        "Fig. 5: tracking and synchronisation errors of {}",
        robots_word(n)
    );
    let t = time_range(s);
    let floor = |v: f64, lo: f64| if v.is_finite() && v < lo { lo } else { v };

    let ((tlo, thi), t_under) = log_range(
        s.track_err
            .iter()
            .flatten()
            .copied()
            .chain(std::iter::once(trace.eps_track)),
    );
    let mut track: Vec<Line> = s
        .track_err
        .iter()
        .enumerate()
        .map(|(i, e)| Line {
            pts: s
                .t
                .iter()
                .zip(e)
                .map(|(&t, &v)| (t, floor(v, tlo)))
                .collect(),
            color: robot_color(i, n),
            width: 2,
            dashed: false,
        })
        .collect();
    track.push(Line {
        pts: vec![(t.0, trace.eps_track), (t.1, trace.eps_track)],
        color: RED,
        width: 2,
        dashed: true,
    });

    let ((slo, shi), s_under) = log_range(
        s.sync_err
            .iter()
            .copied()
            .chain(std::iter::once(trace.eps_sync)),
    );
    let sync = vec![
        Line {
            pts: s
                .t
                .iter()
                .zip(&s.sync_err)
                .map(|(&t, &v)| (t, floor(v, slo)))
                .collect(),
            color: BLACK,
            width: 2,
            dashed: false,
        },
        Line {
            pts: vec![(t.0, trace.eps_sync), (t.1, trace.eps_sync)],
            color: RED,
            width: 2,
            dashed: true,
        },
    ];
    let note = |under: bool, lo: f64| {
        if under {
            format!(" (values under {} m drawn at the axis floor)", log_fmt(&lo))
        } else {
            String::new()
        }
    };
    let cap_t = format!("(a) tracking error |P_i - P_des|{}", note(t_under, tlo));
    let cap_s = if n < 2 {
        format!(
            "(b) synchronisation error max |P_i - P_j|: one robot, no pairs{}",
            note(s_under, slo)
        )
    } else {
        format!(
            "(b) synchronisation error max over pairs |P_i - P_j|{}",
            note(s_under, slo)
        )
    };
    figure(path, &title, &entries, |area| {
        let panels = area.split_evenly((2, 1));
        line_panel(
            &panels[0],
            &cap_t,
            "t [s]",
            "error [m]",
            t,
            (tlo..thi).log_scale(),
            &log_fmt,
            &track,
        )?;
        line_panel(
            &panels[1],
            &cap_s,
            "t [s]",
            "error [m]",
            t,
            (slo..shi).log_scale(),
            &log_fmt,
            &sync,
        )?;
        Ok(())
    })
}

fn torques_fig(trace: &Trace, s: &TraceSeries, path: &Path) -> Result<(), PlotError> {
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
    figure(path, &title, &entries, |area| {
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
