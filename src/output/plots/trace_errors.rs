//! The paper's Fig. 5 for one traced network: the tracking and synchronisation errors on
//! logarithmic axes.

use super::legend::{Entry, Key};
use super::trace_parts::{
    figure, line_panel, robot_entries, robots_word, time_range, Line, TraceFigures, TraceSeries,
};
use super::{num_label, robot_color, PlotError};
use crate::output::trace::Trace;
use plotters::prelude::*;
use std::path::Path;

/// Values under this are drawn at it on logarithmic axes (m): errors can be exactly 0 (one
/// robot, perfect synchronisation).
pub const LOG_FLOOR: f64 = 1e-12;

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

/// One logarithmic panel of Fig. 5: its axis and its lines, values under the axis drawn at it.
struct LogPanel {
    /// `[lo, hi]` of the axis (m).
    range: (f64, f64),
    /// Whether any value falls under `lo`.
    under: bool,
    lines: Vec<Line>,
}

/// Fig. 5: `errors.png`.
pub(super) fn errors_fig(
    trace: &Trace,
    s: &TraceSeries,
    path: &Path,
    opts: &TraceFigures,
) -> Result<(), PlotError> {
    let n = trace.robots;
    let entries = errors_entries(trace);
    let title = format!(
        "Fig. 5: tracking and synchronisation errors of {}",
        robots_word(n)
    );
    let t = time_range(s);
    let track = track_panel(trace, s, t);
    let sync = sync_panel(trace, s, t);
    let ((tlo, thi), t_under) = (track.range, track.under);
    let ((slo, shi), s_under) = (sync.range, sync.under);
    let cap_t = format!(
        "(a) tracking error |P_i - P_des|{}",
        floor_note(t_under, tlo)
    );
    let cap_s = if n < 2 {
        format!(
            "(b) synchronisation error max |P_i - P_j|: one robot, no pairs{}",
            floor_note(s_under, slo)
        )
    } else {
        format!(
            "(b) synchronisation error max over pairs |P_i - P_j|{}",
            floor_note(s_under, slo)
        )
    };
    figure!(path, &title, opts, &entries, |area| {
        let panels = area.split_evenly((2, 1));
        line_panel(
            &panels[0],
            &cap_t,
            "t [s]",
            "error [m]",
            t,
            (tlo..thi).log_scale(),
            &log_fmt,
            &track.lines,
        )?;
        line_panel(
            &panels[1],
            &cap_s,
            "t [s]",
            "error [m]",
            t,
            (slo..shi).log_scale(),
            &log_fmt,
            &sync.lines,
        )?;
        Ok(())
    })
}

/// Fig. 5's legend: the robots, the synchronisation error and the thresholds (one entry when
/// they are equal).
fn errors_entries(trace: &Trace) -> Vec<Entry> {
    let mut entries = robot_entries(trace.robots);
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
    entries
}

/// `v`, or `lo` where `v` is under it: a logarithmic axis cannot show it lower.
fn at_floor(v: f64, lo: f64) -> f64 {
    if v.is_finite() && v < lo {
        lo
    } else {
        v
    }
}

/// The caption's note that some values are drawn at the floor `lo`, where `under`.
fn floor_note(under: bool, lo: f64) -> String {
    if under {
        format!(" (values under {} m drawn at the axis floor)", log_fmt(&lo))
    } else {
        String::new()
    }
}

/// Panel (a) of Fig. 5: every robot's tracking error, then the `eps_track` line.
fn track_panel(trace: &Trace, s: &TraceSeries, t: (f64, f64)) -> LogPanel {
    let n = trace.robots;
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
                .map(|(&t, &v)| (t, at_floor(v, tlo)))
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
    LogPanel {
        range: (tlo, thi),
        under: t_under,
        lines: track,
    }
}

/// Panel (b) of Fig. 5: the synchronisation error, then the `eps_sync` line.
fn sync_panel(trace: &Trace, s: &TraceSeries, t: (f64, f64)) -> LogPanel {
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
                .map(|(&t, &v)| (t, at_floor(v, slo)))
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
    LogPanel {
        range: (slo, shi),
        under: s_under,
        lines: sync,
    }
}
