//! Line and scatter plots written as SVG or PNG with plotters.
//!
//! PNG text is rasterised with the DejaVu Sans font embedded in the binary
//! (`assets/DejaVuSans.ttf`, licence in `assets/LICENSE-DejaVu.txt`), so the
//! output does not depend on the fonts installed on the machine. Files are
//! written atomically: a temporary file in the target directory is renamed
//! over the destination only once it is complete.
//!
//! Figure text is plain: the Markdown backticks of terminal messages (``spec `paper` ``) are
//! left out of titles and axis labels ([`plain`]). A log axis is labelled at its decades and,
//! where fewer than three of them fall inside it, also at 2 and 5 (or 1 to 9) times a power of
//! ten ([`log_ticks`]).

use plotters::coord::Shift;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Once;
use std::sync::atomic::{AtomicU64, Ordering};

pub mod study;

/// Pixel size of the written images (SVG user units for SVG).
pub const SIZE: (u32, u32) = (1000, 600);

/// One named curve or point set.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// How the series are drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PlotKind {
    /// Polylines through the points.
    #[default]
    Line,
    /// Markers only, with a vertical reference line at x = 0 that is always in
    /// view: meant for eigenvalues in the complex plane (x = Re λ, y = Im λ),
    /// where it is the stability boundary.
    Scatter,
}

/// A complete figure. Non-finite points are skipped; with `log_y`, points
/// with y <= 0 are skipped as well and lines break there.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Figure {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_y: bool,
    pub kind: PlotKind,
    pub series: Vec<Series>,
}

/// Why a plot could not be written.
#[derive(Debug)]
pub enum PlotError {
    /// Creating, writing or renaming the file failed.
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// plotters failed while drawing or encoding.
    Draw { path: PathBuf, message: String },
}

impl fmt::Display for PlotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlotError::Io { path, source } => {
                write!(f, "cannot write plot {}: {source}", path.display())
            }
            PlotError::Draw { path, message } => {
                write!(f, "cannot draw plot {}: {message}", path.display())
            }
        }
    }
}

impl std::error::Error for PlotError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            PlotError::Io { source, .. } => Some(source),
            PlotError::Draw { .. } => None,
        }
    }
}

/// Something drawable on any plotters backend: a [`Figure`] here, the study figures in
/// [`study`].
trait Draw {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

impl Draw for Figure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        draw(root, self)
    }
}

/// Writes `figure` at `path` (atomically), as PNG when `png`, else as SVG.
fn write_as<F: Draw>(figure: &F, path: &Path, png: bool) -> Result<(), PlotError> {
    register_font();
    if png {
        return write_atomically(path, |tmp| {
            let root = BitMapBackend::new(tmp, SIZE).into_drawing_area();
            figure.draw(&root).map_err(|m| draw_error(path, m))?;
            // present() encodes and saves; dropping without it would hide errors.
            root.present().map_err(|e| draw_error(path, e.to_string()))
        });
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        figure.draw(&root).map_err(|m| draw_error(path, m))?;
        root.present()
            .map_err(|e| draw_error(path, e.to_string()))?;
    }
    write_atomically(path, |tmp| {
        std::fs::write(tmp, svg.as_bytes()).map_err(|source| PlotError::Io {
            path: path.to_path_buf(),
            source,
        })
    })
}

/// Writes `fig` as an SVG file at `path` (atomically).
pub fn write_svg(fig: &Figure, path: &Path) -> Result<(), PlotError> {
    write_as(fig, path, false)
}

/// Writes `fig` as a PNG file at `path` (atomically).
pub fn write_png(fig: &Figure, path: &Path) -> Result<(), PlotError> {
    write_as(fig, path, true)
}

/// Registers the embedded font for the "sans-serif" family used by every
/// text element. plotters needs it for text layout in SVG too.
fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a fixed, valid TTF: failure would be a build defect.
        plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            include_bytes!("../assets/DejaVuSans.ttf"),
        )
        .unwrap_or_else(|_| panic!("embedded DejaVuSans.ttf is not a valid font"));
    });
}

fn draw_error(path: &Path, message: String) -> PlotError {
    PlotError::Draw {
        path: path.to_path_buf(),
        message,
    }
}

/// Runs `write(tmp)` on a temporary path next to `path` and renames it into
/// place; the temporary file is removed on failure. The temporary name keeps
/// the extension because the PNG encoder picks the format from it.
fn write_atomically(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), PlotError>,
) -> Result<(), PlotError> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let io_err = |source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file_name = path.file_name().ok_or_else(|| {
        io_err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "path has no file name",
        ))
    })?;
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("tmp");
    let tmp_name = format!(
        ".{}.{}-{}.tmp.{ext}",
        file_name.to_string_lossy(),
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    );
    let tmp = path.with_file_name(tmp_name);
    let result = write(&tmp).and_then(|()| std::fs::rename(&tmp, path).map_err(io_err));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Colour-blind-friendly "Tableau 10" palette, cycled.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

fn usable(fig: &Figure, (x, y): (f64, f64)) -> bool {
    x.is_finite() && y.is_finite() && (!fig.log_y || y > 0.0)
}

/// Data range with a margin, widened if degenerate.
fn padded(lo: f64, hi: f64, log: bool) -> Range<f64> {
    // No usable points: lo = +inf, hi = -inf.
    if lo > hi {
        return if log { 1.0..10.0 } else { 0.0..1.0 };
    }
    if log {
        // A little headroom keeps curves off the frame; the axis then ends on whole decades,
        // so that every decade the data reaches into is labelled.
        let (l, h) = (lo.log10(), hi.log10());
        let pad = ((h - l) * 0.02).max(0.05);
        // Within the normal doubles: a subnormal bound stalls the log scale.
        return 10f64.powf((l - pad).floor().max(-307.0))..10f64.powf((h + pad).ceil().min(307.0));
    }
    if hi - lo <= f64::EPSILON * lo.abs().max(hi.abs()) {
        let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return lo - d..hi + d;
    }
    let pad = 0.05 * (hi - lo);
    lo - pad..hi + pad
}

fn ranges(fig: &Figure) -> (Range<f64>, Range<f64>) {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in fig.series.iter().flat_map(|s| &s.points) {
        if usable(fig, (x, y)) {
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
    }
    if fig.kind == PlotKind::Scatter && x0 <= x1 {
        // Keep the Re = 0 line in view.
        (x0, x1) = (x0.min(0.0), x1.max(0.0));
    }
    (padded(x0, x1, false), padded(y0, y1, fig.log_y))
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (xr, yr) = ranges(fig);
    let mut builder = ChartBuilder::on(root);
    builder
        .caption(plain(&fig.title), ("sans-serif", 28))
        .margin(20)
        .x_label_area_size(55)
        .y_label_area_size(90);
    if fig.log_y {
        let ticks = log_ticks(&yr, decades(&yr));
        let chart = builder
            .build_cartesian_2d(xr, yr.log_scale().with_key_points(ticks))
            .map_err(|e| e.to_string())?;
        draw_chart(chart, fig)
    } else {
        let chart = builder
            .build_cartesian_2d(xr, yr)
            .map_err(|e| e.to_string())?;
        draw_chart(chart, fig)
    }
}

fn draw_chart<'a, DB, Y>(
    mut chart: ChartContext<'a, DB, Cartesian2d<RangedCoordf64, Y>>,
    fig: &Figure,
) -> Result<(), String>
where
    DB: DrawingBackend + 'a,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    chart
        .configure_mesh()
        .x_desc(plain(&fig.x_label))
        .y_desc(plain(&fig.y_label))
        .axis_desc_style(("sans-serif", 20))
        .label_style(("sans-serif", 16))
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&|v| {
            if fig.log_y {
                log_label(*v)
            } else {
                tick_label(*v)
            }
        })
        .light_line_style(RGBColor(0, 0, 0).mix(0.05))
        .draw()
        .map_err(e)?;

    if fig.kind == PlotKind::Scatter {
        let y = chart.y_range();
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(0.0, y.start), (0.0, y.end)],
                BLACK.mix(0.6).stroke_width(1),
            )))
            .map_err(e)?;
    }

    for (i, s) in fig.series.iter().enumerate() {
        let c = colour(i);
        let anno = match fig.kind {
            PlotKind::Line => {
                // One polyline per run of usable points, so that skipped
                // points (log of 0, NaN) break the line instead of bridging.
                let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
                let mut run = Vec::new();
                for &p in &s.points {
                    if usable(fig, p) {
                        run.push(p);
                    } else if !run.is_empty() {
                        runs.push(std::mem::take(&mut run));
                    }
                }
                runs.push(run);
                chart
                    .draw_series(
                        runs.into_iter()
                            .map(|r| PathElement::new(r, c.stroke_width(2))),
                    )
                    .map_err(e)?
            }
            PlotKind::Scatter => chart
                .draw_series(
                    s.points
                        .iter()
                        .filter(|&&p| usable(fig, p))
                        .map(|&p| Circle::new(p, 4, c.filled())),
                )
                .map_err(e)?,
        };
        if !s.label.is_empty() {
            anno.label(s.label.clone());
            match fig.kind {
                PlotKind::Line => anno.legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(3))
                }),
                PlotKind::Scatter => {
                    anno.legend(move |(x, y)| Circle::new((x + 12, y), 4, c.filled()))
                }
            };
        }
    }

    if fig.series.iter().any(|s| !s.label.is_empty()) {
        chart
            .configure_series_labels()
            .position(legend_corner(fig))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.5))
            .label_font(("sans-serif", 18))
            .draw()
            .map_err(e)?;
    }
    Ok(())
}

/// A short tick label: the value rounded to 6 significant digits, printed in its shortest
/// form, in scientific notation below 1e-3 or from 1e5 on (log axes otherwise print
/// `9.999999999e-5`).
fn tick_label(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let rounded: f64 = format!("{v:.5e}").parse().unwrap_or(v);
    if (1e-3..1e5).contains(&rounded.abs()) {
        format!("{rounded}")
    } else {
        format!("{rounded:e}")
    }
}

/// The powers of ten in a log axis' range (whose ends are powers of ten, see [`padded`]),
/// every one of them while there are at most 13, else every second, third, ... so that the
/// labels stay legible, counted down from the top decade.
fn decades(range: &Range<f64>) -> Vec<f64> {
    let (lo, hi) = (
        range.start.log10().round() as i32,
        range.end.log10().round() as i32,
    );
    let stride = ((hi - lo) / 12 + 1).max(1);
    let mut ks: Vec<i32> = (0..)
        .map(|i| hi - i * stride)
        .take_while(|&k| k >= lo)
        .collect();
    ks.reverse();
    // Parsed from text: the double nearest to 10^k (powi is off by an ulp far from 1).
    ks.into_iter()
        .map(|k| format!("1e{k}").parse().unwrap_or(f64::NAN))
        .collect()
}

/// Text for a figure: the backticks that quote names in terminal messages (``spec `paper` ``)
/// are Markdown, which a figure would show literally; they are left out.
pub fn plain(text: &str) -> String {
    text.chars().filter(|&c| c != '`').collect()
}

/// `m * 10^k` for the mantissa `m` and exponent `k`, as the double nearest to it (parsed from
/// text: `powi` is off by an ulp far from 1).
fn scaled(m: u32, k: i32) -> f64 {
    format!("{m}e{k}").parse().unwrap_or(f64::NAN)
}

/// The ticks of a log axis over `range`: `decades` (the powers of ten chosen inside it) when
/// there are at least three; otherwise 1, 2 and 5 times the powers of ten inside the range, or,
/// if those are still fewer than three, every 1 to 9 times a power of ten, so that an axis
/// spanning a decade or less is still readable. When nothing of that falls inside, the
/// decades (or the range's ends) stay.
pub(crate) fn log_ticks(range: &Range<f64>, decades: Vec<f64>) -> Vec<f64> {
    if decades.len() >= 3 || !(range.start > 0.0 && range.end > range.start) {
        return decades;
    }
    // A relative slack, so that ends that are themselves powers of ten count as inside.
    let inside = |v: f64| v >= range.start * (1.0 - 1e-12) && v <= range.end * (1.0 + 1e-12);
    let (lo, hi) = (
        range.start.log10().floor() as i32,
        range.end.log10().ceil() as i32,
    );
    let mantissas: [&[u32]; 2] = [&[1, 2, 5], &[1, 2, 3, 4, 5, 6, 7, 8, 9]];
    let mut best = decades;
    for set in mantissas {
        let ticks: Vec<f64> = (lo..=hi)
            .flat_map(|k| set.iter().map(move |&m| scaled(m, k)))
            .filter(|&v| inside(v))
            .collect();
        if ticks.len() > best.len() {
            best = ticks;
        }
        if best.len() >= 3 {
            break;
        }
    }
    best
}

/// A log axis' tick label, all in one format: `1e-3`, `1e0`, `2e0`, `5e1` (the mantissa of a
/// tick `m * 10^k` with `m` in 1 to 9); other values as [`tick_label`].
pub(crate) fn log_label(v: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return tick_label(v);
    }
    let k = v.log10().floor() as i32;
    // The mantissa, with the exponent corrected where the logarithm rounds across a decade.
    for k in [k, k + 1, k - 1] {
        let m = (v / scaled(1, k)).round();
        if (1.0..=9.0).contains(&m) && (v - scaled(m as u32, k)).abs() <= 1e-9 * v {
            return format!("{m}e{k}");
        }
    }
    tick_label(v)
}

/// The corner of the plot that the data crowds least, for the legend box.
fn legend_corner(fig: &Figure) -> SeriesLabelPosition {
    let (xr, yr) = ranges(fig);
    let scale_y = |y: f64| if fig.log_y { y.log10() } else { y };
    let (y0, y1) = (scale_y(yr.start), scale_y(yr.end));
    let (x0, x1) = (xr.start, xr.end);
    let mut counts = [0usize; 4]; // upper right, upper left, lower right, lower left
    for s in &fig.series {
        for &p in s.points.iter().filter(|&&p| usable(fig, p)) {
            let u = (p.0 - x0) / (x1 - x0);
            let v = (scale_y(p.1) - y0) / (y1 - y0);
            // The legend box covers roughly a third of the width and of the height.
            let right = u > 0.6;
            let left = u < 0.4;
            let top = v > 0.65;
            let bottom = v < 0.35;
            counts[0] += usize::from(right && top);
            counts[1] += usize::from(left && top);
            counts[2] += usize::from(right && bottom);
            counts[3] += usize::from(left && bottom);
        }
    }
    let best = (0..4).min_by_key(|&i| counts[i]).unwrap_or(0);
    [
        SeriesLabelPosition::UpperRight,
        SeriesLabelPosition::UpperLeft,
        SeriesLabelPosition::LowerRight,
        SeriesLabelPosition::LowerLeft,
    ][best]
        .clone()
}

#[cfg(test)]
mod label_tests {
    use super::{decades, log_label, log_ticks, padded, plain, tick_label};

    /// Data from 3e-7 to 1.5 (a decaying norm): the axis runs from 1e-7 to 1e1, the decade
    /// above the data included, and every decade is labelled in the same format.
    #[test]
    fn log_axes_label_every_decade_alike() {
        let range = padded(3e-7, 1.5, true);
        assert_eq!(range.start, 1e-7);
        assert_eq!(range.end, 10.0);
        let labels: Vec<String> = log_ticks(&range, decades(&range))
            .into_iter()
            .map(log_label)
            .collect();
        assert_eq!(
            labels,
            [
                "1e-7", "1e-6", "1e-5", "1e-4", "1e-3", "1e-2", "1e-1", "1e0", "1e1"
            ]
        );
        // Thirty decades: every third, from the top.
        let wide = decades(&(1e-30..1.0));
        assert_eq!(wide.len(), 11);
        assert_eq!((wide[0], wide[10]), (1e-30, 1.0));
    }

    /// Data within one decade (a norm between 1.2 and 4): the axis runs from 1e0 to 1e1, whose
    /// two decades alone say little, so 2 and 5 are labelled as well; data between 2 and 4 on
    /// a range without a decade inside gets every integer mantissa.
    #[test]
    fn log_axes_within_a_decade_get_intermediate_ticks() {
        let range = padded(1.2, 4.0, true);
        assert_eq!((range.start, range.end), (1.0, 10.0));
        let decade_ticks = decades(&range);
        assert_eq!(decade_ticks.len(), 2);
        let labels: Vec<String> = log_ticks(&range, decade_ticks)
            .into_iter()
            .map(log_label)
            .collect();
        assert_eq!(labels, ["1e0", "2e0", "5e0", "1e1"]);
        let narrow = log_ticks(&(1.8..4.5), Vec::new());
        assert_eq!(narrow, [2.0, 3.0, 4.0]);
        // Three decades or more: only the decades.
        let wide = padded(0.05, 4.0, true);
        assert_eq!(log_ticks(&wide, decades(&wide)), decades(&wide));
        assert_eq!(log_label(3e-5), "3e-5");
        assert_eq!(log_label(1e-3), "1e-3");
    }

    #[test]
    fn figure_text_is_plain() {
        assert_eq!(
            plain("Closed loop ||X(t)||, spec `paper`"),
            "Closed loop ||X(t)||, spec paper"
        );
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick_label(9.999999999e-5), "1e-4");
        assert_eq!(tick_label(0.001), "0.001");
        assert_eq!(tick_label(1.0), "1");
        assert_eq!(tick_label(2.5), "2.5");
        assert_eq!(tick_label(40.0), "40");
        assert_eq!(tick_label(1e6), "1e6");
    }
}
