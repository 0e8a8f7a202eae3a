//! What the line plot and the heatmap share: parameter axes and their coordinates, value
//! scales, tick labels and the mesh, the title and legend over a chart, and markers placed by
//! pixel.

use super::super::legend::{self, draw_marker, Entry, Shape};
use super::super::{centred_lines, num_label, padded_range, wrap_lines, DrawResult, FONT};
use super::{Area, Table};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::collections::HashMap;

/// A chart of a sweep plot, in its drawn coordinates (transformed where logarithmic; category
/// indices on a categorical axis).
pub(super) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A parameter axis: numbers, or categories (strings, or numbers with gaps).
pub(super) enum Axis {
    Num(Vec<f64>),
    Cat {
        labels: Vec<String>,
        idx: Vec<usize>,
    },
}

impl Axis {
    pub(super) fn of(t: &Table, col: usize) -> Axis {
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
    pub(super) fn categories(&self) -> (Vec<String>, Vec<usize>) {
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

    /// Where each row sits along a chart axis of this parameter.
    pub(super) fn coords(&self) -> Coords {
        match self {
            Axis::Num(v) => {
                let tf = Tf::auto(v.iter().copied());
                Coords {
                    pos: v.iter().map(|&x| tf.fwd(x)).collect(),
                    tf,
                    labels: None,
                }
            }
            Axis::Cat { labels, idx } => Coords {
                pos: idx.iter().map(|&i| i as f64).collect(),
                tf: Tf { log: false },
                labels: Some(labels.clone()),
            },
        }
    }
}

/// A chart axis of a parameter: each row's position (transformed on a log axis; the category's
/// index on a categorical one), the transform, and the categories' labels.
pub(super) struct Coords {
    pub(super) pos: Vec<f64>,
    pub(super) tf: Tf,
    pub(super) labels: Option<Vec<String>>,
}

impl Coords {
    /// The axis range: the categories with half a step either side, or the positions padded by
    /// `pad` of their span.
    pub(super) fn range(&self, pad: f64) -> (f64, f64) {
        match &self.labels {
            Some(l) => (-0.5, l.len() as f64 - 0.5),
            None => padded_range(self.pos.iter().copied(), pad).unwrap_or((0.0, 1.0)),
        }
    }

    /// Tick labels over `range`.
    pub(super) fn formatter(&self, range: (f64, f64)) -> Box<dyn Fn(&f64) -> String + '_> {
        match &self.labels {
            Some(l) => Box::new(cat_fmt(l)),
            None => Box::new(self.tf.fmt(range)),
        }
    }

    /// How many ticks to ask for along `pixels`.
    pub(super) fn ticks(&self, pixels: u32, horizontal: bool) -> usize {
        self.labels
            .as_ref()
            .map(|l| cat_ticks(l, pixels, horizontal))
            .unwrap_or(10)
    }
}

/// A value axis: linear, or logarithmic (drawn as `log10` on a linear axis).
#[derive(Clone, Copy)]
pub(super) struct Tf {
    log: bool,
}

impl Tf {
    /// A linear axis.
    pub(super) const LINEAR: Tf = Tf { log: false };
    /// A logarithmic axis.
    pub(super) const LOG: Tf = Tf { log: true };

    /// Whether the axis is logarithmic.
    pub(super) fn is_log(self) -> bool {
        self.log
    }

    /// Logarithmic where the values are positive and span two decades or more.
    pub(super) fn auto(values: impl IntoIterator<Item = f64> + Clone) -> Tf {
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
    pub(super) fn fwd(&self, v: f64) -> f64 {
        if self.log {
            v.log10()
        } else {
            v
        }
    }
    /// Tick labels for an axis over `range` (in the transformed coordinate): on a log axis
    /// that spans two decades or more, only whole decades are labelled.
    pub(super) fn fmt(self, range: (f64, f64)) -> impl Fn(&f64) -> String {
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
    /// The axis label of column `name`: its unit from the catalogue, and the scale where it
    /// is logarithmic (`sync_time (s), log scale`).
    pub(super) fn label(&self, name: &str) -> String {
        let l = crate::sweep::spec::column_label(name);
        if self.log {
            format!("{l}, log scale")
        } else {
            l
        }
    }
}

/// Three significant digits.
pub(super) fn sig3(v: f64) -> String {
    let s = format!("{v:.2e}");
    match s.split_once('e') {
        Some((m, e)) => {
            let x: f64 = format!("{m}e{e}").parse().unwrap_or(v);
            num_label(x)
        }
        None => s,
    }
}

#[allow(clippy::too_many_arguments)]
pub(super) fn mesh<DB: DrawingBackend>(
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
pub(super) fn cat_fmt(labels: &[String]) -> impl Fn(&f64) -> String + '_ {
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
pub(super) fn cat_ticks(labels: &[String], pixels: u32, horizontal: bool) -> usize {
    let each = if horizontal {
        labels.iter().map(|l| l.chars().count()).max().unwrap_or(1) as u32 * 8 + 14
    } else {
        22
    };
    let fit = (pixels / each.max(1)).max(2) as usize;
    fit.min(labels.len() + 1)
}

pub(super) fn label_area_for(labels: &[String]) -> u32 {
    (labels.iter().map(|l| l.chars().count()).max().unwrap_or(1) as u32 * 9 + 24).clamp(60, 220)
}

/// Titles `area` (the title shrunk, then wrapped onto more lines, until it fits) and draws
/// the legend's rows under the title (none for no entries); returns what remains for the chart.
pub(super) fn title_and_legend<DB>(
    area: &Area<DB>,
    title: &str,
    title_size: u32,
    entries: &[Entry],
) -> DrawResult<Area<DB>>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let (w, _) = area.dim_in_pixel();
    let room = w.saturating_sub(20);
    let mut size = title_size;
    let mut lines = wrap_lines(area, title, size, room);
    while lines.len() > 1 && size > 16 {
        size -= 2;
        lines = wrap_lines(area, title, size, room);
    }
    let main = centred_lines(area, &lines, (size, size + 6, 8))?;
    let (w, _) = main.dim_in_pixel();
    let h = if entries.is_empty() {
        0
    } else {
        legend::height(&main, entries, w, 15)
    };
    let (leg, body) = main.split_vertically(h);
    if !entries.is_empty() {
        legend::draw(&leg, entries, 15)?;
    }
    Ok(body)
}

/// Stacks markers that would land on one another upwards, 14 pixels apart, so that each
/// stays at its own x (moving them sideways would put them over other x values).
#[derive(Default)]
pub(super) struct Dodge(HashMap<(i32, i32), i32>);

impl Dodge {
    pub(super) fn place(&mut self, px: (i32, i32)) -> (i32, i32) {
        let k = self.0.entry(px).or_insert(0);
        let off = *k * 14;
        *k += 1;
        (px.0, px.1 - off)
    }
}

/// Draws a marker at an absolute pixel of the chart's plotting area.
pub(super) fn draw_marker_abs<DB: DrawingBackend, CT: CoordTranslate>(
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dodged_markers_keep_their_x_and_stack_upwards() {
        let mut d = Dodge::default();
        let placed: Vec<(i32, i32)> = (0..4).map(|_| d.place((100, 500))).collect();
        assert_eq!(placed, [(100, 500), (100, 486), (100, 472), (100, 458)]);
        assert_eq!(d.place((130, 500)), (130, 500));
    }

    #[test]
    fn axis_labels_carry_the_unit_and_a_log_scale() {
        assert_eq!(Tf::LINEAR.label("control.kp"), "control.kp (1/s^2)");
        assert_eq!(Tf::LOG.label("sync_time"), "sync_time (s), log scale");
        assert_eq!(Tf::LINEAR.label("network.topology"), "network.topology");
        assert_eq!(Tf::LINEAR.label("not_a_column"), "not_a_column");
    }
}
