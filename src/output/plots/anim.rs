//! An animated GIF of the mechanisms moving.

use super::legend::{self, Entry, Key, Shape};
use super::trace_parts::{draw_lines, links, robot_entries, trace_series, Area, Line, TraceSeries};
use super::workspace::workspace_outline;
use super::{
    padded_range, register_embedded_font, robot_color, xy_chart, DrawResult, PlotError, XyChart,
    XyFrame, FONT, GIF_SIZE,
};
use crate::output::trace::Trace;
use plotters::prelude::*;
use std::path::Path;

/// Writes an animated GIF ([`GIF_SIZE`] pixels) of the mechanisms moving: every robot's links
/// `A B P D E` and joints, the path of each end effector so far, the desired path and point,
/// and the workspace outline. `frames` samples of the trace are shown, evenly spread from the
/// first to the last; the frame delay follows the simulated time (clamped to 20..500 ms).
pub fn animate_trace(trace: &Trace, path: &Path, frames: usize) -> Result<(), PlotError> {
    render(trace, path, frames, None)
}

/// Writes frame `frame` (0-based) of the `frames` that [`animate_trace`] draws as a PNG
/// ([`GIF_SIZE`] pixels): a still of the animation.
pub fn animation_frame(
    trace: &Trace,
    path: &Path,
    frames: usize,
    frame: usize,
) -> Result<(), PlotError> {
    if frame >= frames {
        return Err(PlotError::NoFrame {
            frame,
            frames,
            path: path.to_path_buf(),
        });
    }
    render(trace, path, frames, Some(frame))
}

/// The links `A B P D E` of one robot in one frame; `None` where it does not assemble.
type Links = Option<[(f64, f64); 5]>;

/// What every frame draws the same: the series, the legend, the fixed lines and the view.
struct Scene {
    s: TraceSeries,
    n: usize,
    l5: f64,
    entries: Vec<Entry>,
    outline: Vec<Vec<[f64; 2]>>,
    desired: Vec<(f64, f64)>,
    /// The x and y ranges (m) every frame covers, so that the view stands still.
    x: (f64, f64),
    y: (f64, f64),
}

fn render(
    trace: &Trace,
    path: &Path,
    frames: usize,
    still: Option<usize>,
) -> Result<(), PlotError> {
    register_embedded_font();
    check_request(trace, path, frames)?;
    let s = trace_series(trace);
    let n = trace.robots;
    let np = trace.points.len();
    let idx = frame_samples(np, frames);
    let delay = frame_delay(&s.t, idx.len());

    let l5 = trace.robot.l[4];
    let mech: Vec<Vec<Links>> = idx
        .iter()
        .map(|&k| (0..n).map(|i| links(trace, s.q[i][k])).collect())
        .collect();
    let outline = workspace_outline(&trace.robot, 160);
    let (x, y) = view(trace, &mech, &outline);
    let desired = super::trace_paths::desired_path(trace);
    let scene = Scene {
        s,
        n,
        l5,
        entries: anim_entries(n),
        outline,
        desired,
        x,
        y,
    };

    let draw = || -> DrawResult {
        let root = match still {
            None => BitMapBackend::gif(path, GIF_SIZE, delay)?,
            Some(_) => BitMapBackend::new(path, GIF_SIZE),
        }
        .into_drawing_area();
        for (f, &k) in idx.iter().enumerate() {
            if still.is_some_and(|s| s != f) {
                continue;
            }
            draw_frame(&root, &scene, k, &mech[f])?;
            root.present()?;
        }
        Ok(())
    };
    draw().map_err(|e| PlotError::drawing(path, e))
}

/// Refuses what cannot be animated before anything is drawn, and makes the output's folder.
fn check_request(trace: &Trace, path: &Path, frames: usize) -> Result<(), PlotError> {
    if trace.points.is_empty() {
        return Err(PlotError::NoSamples {
            what: "animate",
            path: path.to_path_buf(),
        });
    }
    if frames == 0 {
        return Err(PlotError::NoFrames {
            path: path.to_path_buf(),
        });
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| PlotError::folder(dir, e))?;
    }
    Ok(())
}

/// The samples the frames show, evenly spread over the `np` samples from the first to the
/// last (only the last for a single frame or sample).
fn frame_samples(np: usize, frames: usize) -> Vec<usize> {
    if frames == 1 || np == 1 {
        vec![np - 1]
    } else {
        (0..frames)
            .map(|k| ((k as f64) * (np - 1) as f64 / (frames - 1) as f64).round() as usize)
            .collect()
    }
}

/// The delay between `shown` frames (ms) so that the animation runs at the simulated time's
/// pace, clamped to what a GIF viewer plays.
fn frame_delay(t: &[f64], shown: usize) -> u32 {
    let t_span = t[t.len() - 1] - t[0];
    if shown > 1 {
        (t_span / (shown - 1) as f64 * 1000.0).clamp(20.0, 500.0) as u32
    } else {
        500
    }
}

/// The x and y ranges every frame covers: every mechanism shown, the base, the desired path
/// and the workspace outline.
fn view(trace: &Trace, mech: &[Vec<Links>], outline: &[Vec<[f64; 2]>]) -> ((f64, f64), (f64, f64)) {
    let l5 = trace.robot.l[4];
    let xs = mech
        .iter()
        .flatten()
        .flatten()
        .flat_map(|m| m.iter().map(|p| p.0))
        .chain([0.0, l5])
        .chain(trace.path.iter().map(|p| p[0]))
        .chain(outline.iter().flatten().map(|p| p[0]));
    let ys = mech
        .iter()
        .flatten()
        .flatten()
        .flat_map(|m| m.iter().map(|p| p.1))
        .chain([0.0])
        .chain(trace.path.iter().map(|p| p[1]))
        .chain(outline.iter().flatten().map(|p| p[1]));
    let x = padded_range(xs, 0.08).unwrap_or((-0.2, 0.5));
    let y = padded_range(ys, 0.08).unwrap_or((-0.2, 0.4));
    (x, y)
}

/// The legend: the robots, then the desired path and point and the workspace.
fn anim_entries(n: usize) -> Vec<Entry> {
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
        Key::Marker {
            color: BLACK,
            shape: Shape::Ring,
        },
        "desired point",
    ));
    entries.push(Entry::new(
        Key::Line {
            color: RGBColor(170, 170, 170),
            width: 2,
            dashed: false,
        },
        "workspace",
    ));
    entries
}

/// One frame: sample `k`, with `mech` the mechanisms at it, over the paths so far.
fn draw_frame(root: &Area<BitMapBackend<'_>>, sc: &Scene, k: usize, mech: &[Links]) -> DrawResult {
    let (s, n) = (&sc.s, sc.n);
    root.fill(&WHITE)?;
    let main = root.margin(4, 4, 6, 6).titled(
        &format!("{} five-bar robots, t = {:.2} s", n, s.t[k]),
        (FONT, 20),
    )?;
    let (w, _) = main.dim_in_pixel();
    let h = legend::height(&main, &sc.entries, w, 14);
    let (leg, rest) = main.split_vertically(h);
    legend::draw(&leg, &sc.entries, 14)?;
    let frame = XyFrame {
        left: 0,
        right: 15,
        x_area: 40,
        y_area: 60,
        label: 13,
        desc: 15,
        grid: (0.04, 0.12),
        labels: None,
    };
    let (mut chart, ex, ey) = xy_chart(&rest, sc.x, sc.y, &frame)?;
    let mut lines: Vec<Line> = sc
        .outline
        .iter()
        .map(|l| Line {
            pts: l.iter().map(|p| (p[0], p[1])).collect(),
            color: RGBColor(170, 170, 170),
            width: 2,
            dashed: false,
        })
        .collect();
    lines.push(Line {
        pts: sc.desired.clone(),
        color: BLACK,
        width: 1,
        dashed: true,
    });
    for i in 0..n {
        lines.push(Line {
            pts: s.p[i][..=k].iter().map(|p| (p[0], p[1])).collect(),
            color: robot_color(i, n),
            width: 2,
            dashed: false,
        });
    }
    draw_lines(&mut chart, &lines, Some((ex, ey)))?;
    draw_mechanisms(&mut chart, mech, n, sc.l5)?;
    let d = s.desired[k];
    chart.draw_series(std::iter::once(Circle::new(
        (d[0], d[1]),
        7,
        BLACK.stroke_width(2),
    )))?;
    Ok(())
}

/// The base, then every robot that assembles (links and joints), then the fixed joints over
/// them.
fn draw_mechanisms(
    chart: &mut XyChart<'_, BitMapBackend<'_>>,
    mech: &[Links],
    n: usize,
    l5: f64,
) -> DrawResult {
    // Base.
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(0.0, 0.0), (l5, 0.0)],
        BLACK.mix(0.5).stroke_width(3),
    )))?;
    for (i, m) in mech.iter().enumerate() {
        let Some(m) = m else { continue };
        let c = robot_color(i, n);
        chart.draw_series(std::iter::once(PathElement::new(
            m.to_vec(),
            c.stroke_width(3),
        )))?;
        chart.draw_series(m[1..4].iter().map(|&p| Circle::new(p, 4, c.filled())))?;
    }
    chart.draw_series(
        [(0.0, 0.0), (l5, 0.0)]
            .iter()
            .map(|&p| TriangleMarker::new(p, 8, BLACK.filled())),
    )?;
    Ok(())
}
