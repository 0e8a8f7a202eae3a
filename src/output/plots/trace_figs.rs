//! The paper's Figs. 4-6 for one traced network: the four figures, drawn into a folder
//! (`errors` and `paths` in files of their own, the parts they share in `trace_parts`).

use super::legend::{Entry, Key};
use super::trace_errors::errors_fig;
use super::trace_parts::{
    figure, lin_range, line_panel, robot_entries, robots_word, time_range, trace_series, Line,
    TraceFigures, TraceSeries,
};
use super::trace_paths::paths_fig;
use super::{axis_fmt, register_embedded_font, robot_color, PlotError};
use crate::output::trace::Trace;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Writes the paper's figures for one traced network into `dir` (created if missing):
///
/// - `paths.png` (Fig. 4a): x-y paths of every robot, the desired path and the workspace
///   outline, zoomed on the paths and, beside, the whole workspace with the links at `t = 0`;
/// - `xy_time.png` (Figs. 4b, 4c): `x(t)` and `y(t)` per robot and desired, two panels;
/// - `errors.png` (Fig. 5): tracking error per robot and synchronisation error vs `t` on
///   logarithmic axes, with the `eps_track` / `eps_sync` lines;
/// - `torques.png` (Fig. 6): `tau1` and `tau2` of every robot vs `t`, two panels;
/// - under the adaptive law, `estimate.png`: each robot's payload estimate `m^` vs `t`, with
///   its true payload dashed.
///
/// Every figure is [`FIG_SIZE`](super::FIG_SIZE) pixels. Returns the paths written. See [`plot_trace_with`]
/// for SVG and for figures that say which network they show.
pub fn plot_trace(trace: &Trace, dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    plot_trace_with(trace, dir, &TraceFigures::default())
}

/// [`plot_trace`] in `opts.format`, each figure with `opts`' subtitle under its title and its
/// foot.
pub fn plot_trace_with(
    trace: &Trace,
    dir: &Path,
    opts: &TraceFigures,
) -> Result<Vec<PathBuf>, PlotError> {
    register_embedded_font();
    if trace.points.is_empty() {
        return Err(PlotError::NoSamples {
            what: "plot",
            path: dir.to_path_buf(),
        });
    }
    std::fs::create_dir_all(dir).map_err(|e| PlotError::folder(dir, e))?;
    let s = trace_series(trace);
    let mut out = Vec::new();
    type Fig = fn(&Trace, &TraceSeries, &Path, &TraceFigures) -> Result<(), PlotError>;
    let figs: [Fig; 4] = [paths_fig, xy_time_fig, errors_fig, torques_fig];
    for (path, f) in opts.files(dir).into_iter().zip(figs) {
        f(trace, &s, &path, opts)?;
        out.push(path);
    }
    if trace.estimates() {
        let path = dir.join(format!("estimate.{}", opts.format.extension()));
        estimate_fig(trace, &s, &path, opts)?;
        out.push(path);
    }
    Ok(out)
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

/// Each robot's payload estimate against time, its true payload dashed in its colour.
fn estimate_fig(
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
        "true payload",
    ));
    let title = format!(
        "payload estimates of {} against time (adaptive law)",
        robots_word(n)
    );
    let t = time_range(s);
    let mut lines: Vec<Line> = (0..n)
        .map(|i| Line {
            pts: trace.points.iter().map(|p| (p.t, p.m_hat[i])).collect(),
            color: robot_color(i, n),
            width: 2,
            dashed: false,
        })
        .collect();
    lines.extend(trace.payload.iter().enumerate().map(|(i, &m)| Line {
        pts: vec![(t.0, m), (t.1, m)],
        color: robot_color(i, n),
        width: 1,
        dashed: true,
    }));
    let r = lin_range(lines.iter().flat_map(|l| l.pts.iter().map(|p| p.1)));
    figure!(path, &title, opts, &entries, |area| {
        line_panel(
            area,
            "estimate m^ held by each robot's controller",
            "t [s]",
            "m^ [kg]",
            t,
            r.0..r.1,
            &axis_fmt(r),
            &lines,
        )
    })
}
