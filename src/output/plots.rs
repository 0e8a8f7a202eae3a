//! Figures: the paper's Figs. 4-6 for one traced network ([`plot_trace`]), an animation of the
//! mechanisms ([`animate_trace`]) and plots of a sweep's result CSV ([`plot_sweep`]).
//!
//! Everything is drawn with `plotters` into PNG or SVG files (by the extension; GIF for the
//! animation). There are no system fonts on the machines this runs on, so DejaVu Sans is
//! embedded (`assets/DejaVuSans.ttf`, licence beside it) and registered once as the
//! `sans-serif` family; every text of every PNG uses it, and an SVG names the same family.
//!
//! What a trace figure draws is exactly what [`trace_series`] extracts from the [`Trace`], which
//! is also what `Trace::write_csv` writes, so a figure shows what the trace CSV says.
//!
//! [`Trace`]: crate::output::trace::Trace

mod anim;
mod error;
pub(crate) mod legend;
mod sweep;
mod trace_errors;
mod trace_figs;
pub(crate) mod trace_parts;
mod trace_paths;
mod workspace;

pub use anim::{animate_trace, animation_frame};
pub use error::PlotError;
pub use sweep::{
    plot_convergence, plot_front, plot_indices, plot_sweep, plot_sweep_styled, ColorScale,
    PlotStyle, Spread,
};
pub use trace_errors::LOG_FLOOR;
pub use trace_figs::{plot_trace, plot_trace_with};
pub use trace_parts::{trace_series, TraceFigures, TraceSeries, TRACE_FIGURES};
pub use workspace::{workspace_contains, workspace_outline};

use plotters::style::{FontStyle, HSLColor, IntoFont, RGBColor};

/// Size of every PNG figure (width, height) in pixels.
pub const FIG_SIZE: (u32, u32) = (1000, 700);

/// Size of the animation's frames (width, height) in pixels.
pub const GIF_SIZE: (u32, u32) = (800, 600);

/// The font family every text is drawn in (the embedded DejaVu Sans is registered under it).
pub(crate) const FONT: &str = "sans-serif";

/// DejaVu Sans 2.37 (Bitstream Vera licence, see `assets/DejaVuSans-LICENSE.txt`).
static DEJAVU_SANS: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Registers the embedded font with plotters (once per process; later calls do nothing).
pub(crate) fn register_embedded_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        for family in [FONT, "DejaVu Sans"] {
            for style in [FontStyle::Normal, FontStyle::Bold] {
                // The bytes are a valid TTF, checked by the tests; a failure leaves plotters
                // without the family and the first text drawn reports it.
                let _ = plotters::style::register_font(family, style, DEJAVU_SANS);
            }
        }
    });
}

/// The file format of a figure, chosen by its extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// `.png`: a bitmap of [`FIG_SIZE`] pixels.
    Png,
    /// `.svg`: vector graphics of the same size, for papers (convert to PDF with any SVG tool).
    Svg,
}

impl Format {
    /// The format `path`'s extension names; an error naming the file and the extensions
    /// that work otherwise.
    pub fn of(path: &std::path::Path) -> Result<Format, PlotError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref().and_then(Format::from_extension) {
            Some(f) => Ok(f),
            None => Err(PlotError::Format {
                path: path.to_path_buf(),
                extension: ext,
            }),
        }
    }

    /// The format of the extension `ext` (without its dot, lower case), if it is one.
    pub fn from_extension(ext: &str) -> Option<Format> {
        [Format::Png, Format::Svg]
            .into_iter()
            .find(|f| f.extension() == ext)
    }

    /// The extension, without its dot.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Svg => "svg",
        }
    }
}

/// Draws one figure of [`FIG_SIZE`] into `$out` in `$format`: a white page, the foot line
/// `$foot` (what made it) along its bottom edge, and `$body` (an expression over the drawing
/// area `$area`, generic over the backend) above it. Written as a macro because the body is
/// instantiated once per backend.
macro_rules! render {
    ($format:expr, $out:expr, $foot:expr, |$area:ident| $body:expr) => {{
        let out: &std::path::Path = $out;
        let result: $crate::output::plots::DrawResult = match $format {
            $crate::output::plots::Format::Png => (|| {
                let root =
                    plotters::prelude::BitMapBackend::new(out, $crate::output::plots::FIG_SIZE)
                        .into_drawing_area();
                let $area = &$crate::output::plots::page(&root, $foot)?;
                $body?;
                root.present()?;
                Ok(())
            })(),
            $crate::output::plots::Format::Svg => (|| {
                let root = plotters::prelude::SVGBackend::new(out, $crate::output::plots::FIG_SIZE)
                    .into_drawing_area();
                let $area = &$crate::output::plots::page(&root, $foot)?;
                $body?;
                root.present()?;
                Ok(())
            })(),
        };
        result.map_err(|e| $crate::output::plots::PlotError::drawing(out, e))
    }};
}
pub(crate) use render;

/// Fills the page white, writes `foot` small and grey along its bottom edge, and returns the
/// area above it, inside the margins.
pub(crate) fn page<DB>(
    root: &plotters::drawing::DrawingArea<DB, plotters::coord::Shift>,
    foot: &str,
) -> DrawResult<plotters::drawing::DrawingArea<DB, plotters::coord::Shift>>
where
    DB: plotters::prelude::DrawingBackend,
    DB::ErrorType: 'static,
{
    use plotters::prelude::*;
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    root.fill(&WHITE)?;
    let (w, h) = root.dim_in_pixel();
    let style = (FONT, 12)
        .into_font()
        .color(&RGBColor(110, 110, 110))
        .pos(Pos::new(HPos::Right, VPos::Bottom));
    root.draw(&Text::new(
        fit_line(root, foot, 12, w.saturating_sub(16)),
        (w as i32 - 8, h as i32 - 4),
        style,
    ))?;
    let (body, _) = root.split_vertically(h.saturating_sub(18));
    Ok(body.margin(6, 0, 8, 8))
}

/// Draws `lines` centred across the top of `area`, `line_h` pixels apart in `size`, in a strip
/// of `line_h` per line plus `pad`; returns the area under the strip.
pub(crate) fn centred_lines<DB>(
    area: &plotters::drawing::DrawingArea<DB, plotters::coord::Shift>,
    lines: &[String],
    (size, line_h, pad): (u32, u32, u32),
) -> DrawResult<plotters::drawing::DrawingArea<DB, plotters::coord::Shift>>
where
    DB: plotters::prelude::DrawingBackend,
    DB::ErrorType: 'static,
{
    use plotters::prelude::*;
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let (w, _) = area.dim_in_pixel();
    let (head, rest) = area.split_vertically(line_h * lines.len() as u32 + pad);
    let style = (FONT, size)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Top));
    for (i, l) in lines.iter().enumerate() {
        head.draw(&Text::new(
            l.as_str(),
            ((w / 2) as i32, 4 + (i as u32 * line_h) as i32),
            style.clone(),
        ))?;
    }
    Ok(rest)
}

/// `text` cut at a word, with an ellipsis, so that it fits `width` pixels at `size`.
pub(crate) fn fit_line<DB: plotters::prelude::DrawingBackend>(
    area: &plotters::drawing::DrawingArea<DB, plotters::coord::Shift>,
    text: &str,
    size: u32,
    width: u32,
) -> String {
    let font: plotters::style::TextStyle = (FONT, size).into_font().into();
    let fits = |t: &str| {
        area.estimate_text_size(t, &font)
            .map(|(w, _)| w <= width)
            .unwrap_or(true)
    };
    if fits(text) {
        return text.to_string();
    }
    let mut words: Vec<&str> = text.split(' ').collect();
    while words.len() > 1 {
        words.pop();
        let t = format!("{} ...", words.join(" "));
        if fits(&t) {
            return t;
        }
    }
    text.to_string()
}

/// `text` in lines that each fit `width` pixels at `size`, broken at spaces (a word longer than
/// the width gets a line of its own).
pub(crate) fn wrap_lines<DB: plotters::prelude::DrawingBackend>(
    area: &plotters::drawing::DrawingArea<DB, plotters::coord::Shift>,
    text: &str,
    size: u32,
    width: u32,
) -> Vec<String> {
    let font: plotters::style::TextStyle = (FONT, size).into_font().into();
    let w = |t: &str| area.estimate_text_size(t, &font).map(|s| s.0).unwrap_or(0);
    let mut lines: Vec<String> = Vec::new();
    for word in text.split(' ') {
        match lines.last_mut() {
            Some(l) if w(&format!("{l} {word}")) <= width => {
                l.push(' ');
                l.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

/// Result of the drawing code inside one figure; mapped to a [`PlotError`] naming the file.
pub(crate) type DrawResult<T = ()> = Result<T, Box<dyn std::error::Error>>;

/// Matplotlib's `tab10` without its grey (the grey of the workspace outline and of rows with
/// no value), used for up to nine robots.
const TAB10: [RGBColor; 9] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The colour of robot `i` (0-based) of `n`: `tab10` without its grey for up to nine robots,
/// evenly spaced saturated hues beyond (never a grey).
pub fn robot_color(i: usize, n: usize) -> RGBColor {
    if n <= TAB10.len() {
        TAB10[i % TAB10.len()]
    } else {
        let c =
            plotters::style::Color::to_rgba(&HSLColor((i as f64 / n as f64) * 0.85, 0.75, 0.42));
        RGBColor(c.0, c.1, c.2)
    }
}

/// Splits a polyline at its non-finite points, so that a diverged run draws what it has.
pub(crate) fn finite_runs(points: impl IntoIterator<Item = (f64, f64)>) -> Vec<Vec<(f64, f64)>> {
    let mut runs = vec![Vec::new()];
    for (x, y) in points {
        if x.is_finite() && y.is_finite() {
            runs.last_mut().unwrap().push((x, y));
        } else if !runs.last().unwrap().is_empty() {
            runs.push(Vec::new());
        }
    }
    runs.retain(|r| !r.is_empty());
    runs
}

/// `[lo, hi]` of the finite values, padded by `pad` of the span (or by a little when the span
/// is 0); `None` when there is no finite value.
pub(crate) fn padded_range(values: impl IntoIterator<Item = f64>, pad: f64) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if lo > hi {
        return None;
    }
    let span = hi - lo;
    let p = if span > 0.0 {
        span * pad
    } else {
        (lo.abs() * 0.05).max(1e-3)
    };
    Some((lo - p, hi + p))
}

/// Widens `(x, y)` ranges about their centres so that one metre is as long on both axes of a
/// plot area of `w x h` pixels.
pub(crate) fn equal_aspect(
    x: (f64, f64),
    y: (f64, f64),
    w: u32,
    h: u32,
) -> ((f64, f64), (f64, f64)) {
    let (w, h) = (w.max(1) as f64, h.max(1) as f64);
    let sx = (x.1 - x.0) / w;
    let sy = (y.1 - y.0) / h;
    let s = sx.max(sy);
    let cx = 0.5 * (x.0 + x.1);
    let cy = 0.5 * (y.0 + y.1);
    (
        (cx - 0.5 * s * w, cx + 0.5 * s * w),
        (cy - 0.5 * s * h, cy + 0.5 * s * h),
    )
}

/// Margins, label areas and text sizes of an x-y chart in metres (pixels).
pub(crate) struct XyFrame {
    pub left: u32,
    pub right: u32,
    pub x_area: u32,
    pub y_area: u32,
    pub label: u32,
    pub desc: u32,
    /// Opacity of the light and bold grid lines.
    pub grid: (f64, f64),
    /// Number of labels on (x, y), or the default.
    pub labels: Option<(usize, usize)>,
}

/// The chart type of every x-y figure.
pub(crate) type XyChart<'a, DB> = plotters::chart::ChartContext<
    'a,
    DB,
    plotters::coord::cartesian::Cartesian2d<
        plotters::coord::types::RangedCoordf64,
        plotters::coord::types::RangedCoordf64,
    >,
>;

/// An x-y chart with the x and y ranges (m) it shows.
pub(crate) type Framed<'a, DB> = (XyChart<'a, DB>, (f64, f64), (f64, f64));

/// An equal-aspect x-y chart (metres on both axes) on `area` covering at least `x` by `y`, its
/// mesh drawn; also returns the ranges it shows. The chart is built twice: once to learn the
/// plotting area's pixels, then with ranges widened to one metre per the same pixels.
pub(crate) fn xy_chart<'a, DB>(
    area: &'a plotters::drawing::DrawingArea<DB, plotters::coord::Shift>,
    x: (f64, f64),
    y: (f64, f64),
    f: &XyFrame,
) -> DrawResult<Framed<'a, DB>>
where
    DB: plotters::prelude::DrawingBackend + 'a,
    DB::ErrorType: 'static,
{
    use plotters::prelude::*;
    let build = |x: (f64, f64), y: (f64, f64)| {
        ChartBuilder::on(area)
            .margin_left(f.left)
            .margin_right(f.right)
            .margin_bottom(5)
            .x_label_area_size(f.x_area)
            .y_label_area_size(f.y_area)
            .build_cartesian_2d(x.0..x.1, y.0..y.1)
    };
    let (pw, ph) = build(x, y)?.plotting_area().dim_in_pixel();
    let (ex, ey) = equal_aspect(x, y, pw, ph);
    let mut chart = build(ex, ey)?;
    let (fx, fy) = (axis_fmt(ex), axis_fmt(ey));
    let mut mesh = chart.configure_mesh();
    mesh.x_desc("x [m]")
        .y_desc("y [m]")
        .label_style((FONT, f.label))
        .axis_desc_style((FONT, f.desc))
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .light_line_style(BLACK.mix(f.grid.0))
        .bold_line_style(BLACK.mix(f.grid.1));
    if let Some((nx, ny)) = f.labels {
        mesh.x_labels(nx).y_labels(ny);
    }
    mesh.draw()?;
    Ok((chart, ex, ey))
}

/// A compact label for a number on an axis or in a legend.
pub(crate) fn num_label(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.2e}");
        // 1.00e-4 -> 1e-4
        if let Some((m, e)) = s.split_once('e') {
            let m = m.trim_end_matches('0').trim_end_matches('.');
            return format!("{m}e{e}");
        }
        return s;
    }
    let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Clips segment `a -> b` to the box `x x y` (Liang-Barsky); `None` when it misses the box.
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    x: (f64, f64),
    y: (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - x.0),
        (dx, x.1 - a.0),
        (-dy, a.1 - y.0),
        (dy, y.1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            b
        } else {
            (a.0 + t * dx, a.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

/// Clips a polyline to the box `x x y`: plotters clamps points outside a chart onto its edge,
/// which would draw lines along the frame. Returns the pieces inside.
pub(crate) fn clip_polyline(
    pts: &[(f64, f64)],
    x: (f64, f64),
    y: (f64, f64),
) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut open = false;
    for w in pts.windows(2) {
        match clip_segment(w[0], w[1], x, y) {
            Some((c, d)) => {
                if open && c == w[0] {
                    out.last_mut().unwrap().push(d);
                } else {
                    out.push(vec![c, d]);
                }
                open = d == w[1];
            }
            None => open = false,
        }
    }
    if pts.len() == 1 {
        let p = pts[0];
        if (x.0..=x.1).contains(&p.0) && (y.0..=y.1).contains(&p.1) {
            out.push(vec![p]);
        }
    }
    out
}

/// A tick-label formatter for a linear axis over `range`: [`num_label`], with the round-off
/// residue of a tick at zero (`-2.8e-17`) shown as `0`.
pub(crate) fn axis_fmt(range: (f64, f64)) -> impl Fn(&f64) -> String {
    let tiny = 1e-9 * (range.1 - range.0).abs();
    move |v: &f64| {
        if v.abs() <= tiny {
            "0".to_string()
        } else {
            num_label(*v)
        }
    }
}

#[cfg(test)]
mod palette_tests {
    use super::*;

    #[test]
    fn no_robot_is_drawn_in_a_grey() {
        for n in [1, 4, 8, 9, 10, 64] {
            for i in 0..n {
                let RGBColor(r, g, b) = robot_color(i, n);
                let (hi, lo) = (r.max(g).max(b), r.min(g).min(b));
                assert!(
                    hi - lo > 40,
                    "robot {} of {n} is a grey: ({r}, {g}, {b})",
                    i + 1
                );
            }
        }
    }
}
