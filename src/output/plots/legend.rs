//! A legend drawn in its own strip, outside the plot panels, so that it never hides data.

use super::{DrawResult, FONT};
use plotters::coord::Shift;
use plotters::prelude::*;

/// What an entry's sample looks like.
#[derive(Clone, Copy, Debug)]
pub enum Key {
    /// A line, solid or dashed.
    Line {
        color: RGBColor,
        width: u32,
        dashed: bool,
    },
    /// A point marker.
    Marker { color: RGBColor, shape: Shape },
    /// A filled cell; `cross` adds an X over it.
    Fill { color: RGBColor, cross: bool },
    /// A cell with diagonal hatching.
    Hatch { color: RGBColor },
    /// No sample: the label alone.
    Note,
}

/// Point marker shapes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Shape {
    Dot,
    Ring,
    Cross,
}

#[derive(Clone, Debug)]
pub(crate) struct Entry {
    pub key: Key,
    pub label: String,
}

impl Entry {
    pub fn new(key: Key, label: impl Into<String>) -> Self {
        Self {
            key,
            label: label.into(),
        }
    }
}

const SAMPLE: i32 = 34;
const GAP: i32 = 6;
const SPACING: i32 = 22;
const PAD: i32 = 8;

fn font(size: u32) -> TextStyle<'static> {
    (FONT, size as f64).into_font().color(&BLACK)
}

/// Top-left pixel of each entry, and the total height, flowing left to right in rows of
/// `width` pixels.
fn layout<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    width: u32,
    size: u32,
) -> (Vec<(i32, i32)>, u32) {
    let row_h = size as i32 + 10;
    let (mut x, mut y) = (PAD, PAD);
    let mut at = Vec::with_capacity(entries.len());
    for e in entries {
        let tw = area
            .estimate_text_size(&e.label, &font(size))
            .map(|(w, _)| w as i32)
            .unwrap_or(8 * e.label.len() as i32);
        let sample = if matches!(e.key, Key::Note) {
            0
        } else {
            SAMPLE + GAP
        };
        let w = sample + tw;
        if x > PAD && x + w > width as i32 - PAD {
            x = PAD;
            y += row_h;
        }
        at.push((x, y));
        x += w + SPACING;
    }
    let h = if entries.is_empty() {
        0
    } else {
        y + row_h + PAD / 2
    };
    (at, h.max(0) as u32)
}

/// Height (pixels) that [`draw`] needs for `entries` in a strip `width` pixels wide.
pub(crate) fn height<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    width: u32,
    size: u32,
) -> u32 {
    layout(area, entries, width, size).1
}

/// Draws the entries into `area` (the strip that [`height`] measured).
pub(crate) fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    size: u32,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (w, _) = area.dim_in_pixel();
    let (at, _) = layout(area, entries, w, size);
    let row_h = size as i32 + 10;
    for (e, &(x, y)) in entries.iter().zip(&at) {
        let yc = y + row_h / 2 - 2;
        let mut tx = x + SAMPLE + GAP;
        match e.key {
            Key::Line {
                color,
                width,
                dashed,
            } => {
                let style = color.stroke_width(width);
                if dashed {
                    for k in 0..3 {
                        let x0 = x + k * 12;
                        area.draw(&PathElement::new(vec![(x0, yc), (x0 + 8, yc)], style))?;
                    }
                } else {
                    area.draw(&PathElement::new(vec![(x, yc), (x + SAMPLE, yc)], style))?;
                }
            }
            Key::Marker { color, shape } => {
                draw_marker(area, (x + SAMPLE / 2, yc), shape, color, 6)?;
            }
            Key::Fill { color, cross } => {
                let (a, b) = ((x + 6, yc - 8), (x + SAMPLE - 6, yc + 8));
                area.draw(&Rectangle::new([a, b], color.filled()))?;
                area.draw(&Rectangle::new([a, b], BLACK.mix(0.5).stroke_width(1)))?;
                if cross {
                    area.draw(&PathElement::new(vec![a, b], BLACK.stroke_width(2)))?;
                    area.draw(&PathElement::new(
                        vec![(a.0, b.1), (b.0, a.1)],
                        BLACK.stroke_width(2),
                    ))?;
                }
            }
            Key::Hatch { color } => {
                let (a, b) = ((x + 6, yc - 8), (x + SAMPLE - 6, yc + 8));
                area.draw(&Rectangle::new([a, b], WHITE.filled()))?;
                for k in (0..(b.0 - a.0 + b.1 - a.1)).step_by(5) {
                    // Diagonal from the left/top edges to the bottom/right, clipped by hand.
                    let p0 = (a.0 + k.min(b.0 - a.0), a.1 + (k - (b.0 - a.0)).max(0));
                    let p1 = (a.0 + (k - (b.1 - a.1)).max(0), a.1 + k.min(b.1 - a.1));
                    area.draw(&PathElement::new(vec![p0, p1], color.stroke_width(1)))?;
                }
                area.draw(&Rectangle::new([a, b], BLACK.mix(0.5).stroke_width(1)))?;
            }
            Key::Note => tx = x,
        }
        area.draw(&Text::new(
            e.label.clone(),
            (tx, yc - (size as i32) / 2),
            font(size),
        ))?;
    }
    Ok(())
}

/// Draws one marker centred on pixel `c`.
pub(crate) fn draw_marker<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    c: (i32, i32),
    shape: Shape,
    color: RGBColor,
    size: i32,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    match shape {
        Shape::Dot => area.draw(&Circle::new(c, size, color.filled()))?,
        Shape::Ring => area.draw(&Circle::new(c, size, color.stroke_width(2)))?,
        Shape::Cross => area.draw(&Cross::new(c, size, color.stroke_width(3)))?,
    }
    Ok(())
}
