//! The paper's Fig. 4a for one traced network: the end-effector paths, zoomed on and within
//! the whole workspace.

use super::legend::{Entry, Key, Shape};
use super::trace_parts::{
    draw_lines, figure, links, robot_entries, robots_word, Area, Line, TraceFigures, TraceSeries,
};
use super::workspace::workspace_outline;
use super::{
    finite_runs, padded_range, robot_color, xy_chart, DrawResult, PlotError, XyChart, XyFrame, FONT,
};
use crate::output::trace::Trace;
use plotters::prelude::*;
use std::path::Path;

const WS_COLOR: RGBColor = RGBColor(120, 120, 120);

/// A robot's index and its first and last finite end-effector points.
type Ends = (usize, (f64, f64), (f64, f64));

/// The x and y ranges (m) a chart shows.
type Ranges = ((f64, f64), (f64, f64));

/// Fig. 4a: `paths.png`.
pub(super) fn paths_fig(
    trace: &Trace,
    s: &TraceSeries,
    path: &Path,
    opts: &TraceFigures,
) -> Result<(), PlotError> {
    let n = trace.robots;
    let entries = paths_entries(n);
    let title = format!(
        "Fig. 4a: end-effector paths of {}, {}",
        robots_word(n),
        trace.path_label
    );
    let outline = workspace_outline(&trace.robot, 160);
    let lines = path_lines(s, n, desired_path(trace));
    let zoom_x = padded_range(lines.iter().flat_map(|l| l.pts.iter().map(|p| p.0)), 0.08)
        .unwrap_or((-0.1, 0.4));
    let zoom_y = padded_range(lines.iter().flat_map(|l| l.pts.iter().map(|p| p.1)), 0.08)
        .unwrap_or((-0.1, 0.4));
    let ends = path_ends(s);
    let ws_lines: Vec<Line> = outline
        .iter()
        .map(|l| Line {
            pts: l.iter().map(|p| (p[0], p[1])).collect(),
            color: WS_COLOR,
            width: 2,
            dashed: false,
        })
        .collect();
    figure!(path, &title, opts, &entries, |area| {
        let (w, _) = area.dim_in_pixel();
        let (left, right) = area.split_horizontally((w as f64 * 0.6) as u32);
        let zoom = zoom_panel(&left, (zoom_x, zoom_y), &ws_lines, &lines, &ends, n)?;
        workspace_panel(&right, trace, s, &outline, zoom, &ws_lines, &lines)
    })
}

/// The legend: the robots, then the desired path, the outline and the markers the panels draw.
fn paths_entries(n: usize) -> Vec<Entry> {
    let mut entries = robot_entries(n);
    entries.push(Entry::new(
        Key::Line {
            color: BLACK,
            width: 2,
            dashed: true,
        },
        "desired path",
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
    entries
}

/// The desired path as the trace holds it, closed.
pub(super) fn desired_path(trace: &Trace) -> Vec<(f64, f64)> {
    trace.path.iter().map(|p| (p[0], p[1])).collect()
}

/// The lines both panels draw over the outline: every robot's path, then the desired path.
fn path_lines(s: &TraceSeries, n: usize, desired: Vec<(f64, f64)>) -> Vec<Line> {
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
        pts: desired,
        color: BLACK,
        width: 2,
        dashed: true,
    });
    lines
}

/// Where the start and end markers go: robots whose path has no finite point get none.
fn path_ends(s: &TraceSeries) -> Vec<Ends> {
    s.p.iter()
        .enumerate()
        .filter_map(|(i, pi)| {
            let f = finite_runs(pi.iter().map(|p| (p[0], p[1])));
            let first = *f.first()?.first()?;
            let last = *f.last()?.last()?;
            Some((i, first, last))
        })
        .collect()
}

/// The start (ring) and end (dot) markers of radius `r` pixels, in the robots' colours.
fn draw_ends<DB>(chart: &mut XyChart<'_, DB>, ends: &[Ends], n: usize, r: i32) -> DrawResult
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    for &(i, a, b) in ends {
        let c = robot_color(i, n);
        chart.draw_series(std::iter::once(Circle::new(a, r, c.stroke_width(2))))?;
        chart.draw_series(std::iter::once(Circle::new(b, r - 1, c.filled())))?;
    }
    Ok(())
}

/// The left panel, close enough to tell the paths apart; returns the ranges it shows, which
/// the right panel frames.
fn zoom_panel<DB>(
    area: &Area<DB>,
    (zoom_x, zoom_y): Ranges,
    ws_lines: &[Line],
    lines: &[Line],
    ends: &[Ends],
    n: usize,
) -> DrawResult<Ranges>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    // Left: zoom on the paths.
    let left = area.titled("paths (zoom)", (FONT, 18))?;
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
    draw_lines(&mut chart, ws_lines, Some((zx, zy)))?;
    draw_lines(&mut chart, lines, Some((zx, zy)))?;
    draw_ends(&mut chart, ends, n, 6)?;
    Ok((zx, zy))
}

/// The right panel, the paths in their context: the whole workspace, the mechanisms at the
/// start and the box the zoom shows.
fn workspace_panel<DB>(
    area: &Area<DB>,
    trace: &Trace,
    s: &TraceSeries,
    outline: &[Vec<[f64; 2]>],
    (zx, zy): Ranges,
    ws_lines: &[Line],
    lines: &[Line],
) -> DrawResult
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let n = trace.robots;
    // Right: the whole workspace, the links at t = 0 and where the zoom is.
    let right = area.titled("workspace, links at t = 0", (FONT, 18))?;
    let l = trace.robot.l;
    let start_links: Vec<(usize, [(f64, f64); 5])> =
        s.q.iter()
            .enumerate()
            .filter_map(|(i, qi)| Some((i, links(trace, *qi.first()?)?)))
            .collect();
    let (ws_x, ws_y) = workspace_ranges(outline, (zx, zy), &start_links);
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
    draw_lines(&mut chart, ws_lines, Some((wx, wy)))?;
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
    draw_lines(&mut chart, lines, Some((wx, wy)))?;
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
}

/// The right panel's ranges: the outline, the zoom's box and the links at the start all fit.
fn workspace_ranges(
    outline: &[Vec<[f64; 2]>],
    (zx, zy): Ranges,
    start_links: &[(usize, [(f64, f64); 5])],
) -> Ranges {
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
    (ws_x, ws_y)
}
