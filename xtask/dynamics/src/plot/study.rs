//! The figures of a design study: a metric against one parameter with its optimum marked
//! ([`Profile`]), a metric over two parameters as a heat map ([`HeatMap`]), and the
//! distribution of a metric over Monte Carlo samples ([`Histogram`]). SVG or PNG by the file's
//! extension, written atomically like the other plots.
//!
//! A heat map has a colour bar beside it (the metric's scale), and its optimum is marked above
//! the cells, so that a ring at a corner of the grid is not clipped by the plotting area.

use super::{Draw, PlotError, SIZE, colour, log_label, log_ticks, plain, tick_label, write_as};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;

/// A metric against one parameter.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Profile {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Logarithmic x axis (a log-spaced parameter).
    pub log_x: bool,
    /// The points, in parameter order; non-finite values are skipped.
    pub points: Vec<(f64, f64)>,
    /// The optimum, marked and labelled.
    pub best: Option<(f64, f64)>,
}

/// A metric over a grid of two parameters.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HeatMap {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    pub log_y: bool,
    /// The quantity the colours show (the colour bar's label), e.g. `decay_rate [1/s]`.
    pub value_label: String,
    /// The grid values of the first parameter.
    pub xs: Vec<f64>,
    /// The grid values of the second parameter.
    pub ys: Vec<f64>,
    /// `values[ix * ys.len() + iy]`; `None` where the metric is undefined (drawn grey).
    pub values: Vec<Option<f64>>,
    /// The optimum, marked.
    pub best: Option<(f64, f64)>,
}

/// The distribution of a metric.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Histogram {
    pub title: String,
    pub x_label: String,
    /// The samples; non-finite ones are left out.
    pub values: Vec<f64>,
    /// Number of bins.
    pub bins: usize,
}

/// Writes `figure` as SVG or PNG by the extension of `path`.
fn write<F: Draw>(figure: &F, path: &Path) -> Result<(), PlotError> {
    let png = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    write_as(figure, path, png)
}

/// Writes a profile.
pub fn write_profile(p: &Profile, path: &Path) -> Result<(), PlotError> {
    write(p, path)
}

/// Writes a heat map.
pub fn write_heat_map(h: &HeatMap, path: &Path) -> Result<(), PlotError> {
    write(h, path)
}

/// Writes a histogram.
pub fn write_histogram(h: &Histogram, path: &Path) -> Result<(), PlotError> {
    write(h, path)
}

/// `lo..hi` with 5 % margins, or around the value when degenerate; in log space when `log`.
fn span(values: impl Iterator<Item = f64>, log: bool) -> std::ops::Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return if log { 1.0..10.0 } else { 0.0..1.0 };
    }
    if log {
        let (l, h) = (lo.log10(), hi.log10());
        let pad = ((h - l) * 0.03).max(0.05);
        // Within the normal doubles: a subnormal bound stalls the log scale.
        return 10f64.powf((l - pad).max(-307.0))..10f64.powf((h + pad).min(307.0));
    }
    if hi - lo <= f64::EPSILON * lo.abs().max(hi.abs()) {
        let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return lo - d..hi + d;
    }
    let pad = 0.05 * (hi - lo);
    lo - pad..hi + pad
}

fn label(v: f64, log: bool) -> String {
    if log { log_label(v) } else { tick_label(v) }
}

/// The decades inside a log axis' range, at most 13 (every second, third, ... beyond), as its
/// tick positions: plotters' own log key points take forever on ranges of hundreds of decades.
/// Fewer than three decades get the intermediate ticks of [`log_ticks`].
fn decade_ticks(range: &std::ops::Range<f64>) -> Vec<f64> {
    let (lo, hi) = (
        range.start.log10().ceil() as i32,
        range.end.log10().floor() as i32,
    );
    let decades = if lo > hi {
        vec![range.start, range.end]
    } else {
        let stride = ((hi - lo) / 12 + 1).max(1) as usize;
        (lo..=hi)
            .step_by(stride)
            .map(|k| format!("1e{k}").parse().unwrap_or(f64::NAN))
            .collect()
    };
    log_ticks(range, decades)
}

/// Builds the chart on `x` (linear or log) and hands it to `body`.
macro_rules! with_x_axis {
    ($builder:expr, $log:expr, $xr:expr, $yr:expr, $body:expr) => {
        if $log {
            let ticks = decade_ticks(&$xr);
            let chart = $builder
                .build_cartesian_2d($xr.log_scale().with_key_points(ticks), $yr)
                .map_err(|e| e.to_string())?;
            $body(chart)
        } else {
            let chart = $builder
                .build_cartesian_2d($xr, $yr)
                .map_err(|e| e.to_string())?;
            $body(chart)
        }
    };
}

impl Draw for Profile {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let xr = span(self.points.iter().map(|p| p.0), self.log_x);
        let yr = span(self.points.iter().map(|p| p.1), false);
        let mut builder = ChartBuilder::on(root);
        builder
            .caption(plain(&self.title), ("sans-serif", 26))
            .margin(20)
            .x_label_area_size(55)
            .y_label_area_size(90);
        with_x_axis!(builder, self.log_x, xr, yr, |chart| self.lines(chart))
    }
}

impl Profile {
    fn lines<'a, DB, X>(
        &self,
        mut chart: ChartContext<'a, DB, Cartesian2d<X, RangedCoordf64>>,
    ) -> Result<(), String>
    where
        DB: DrawingBackend + 'a,
        X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let log_x = self.log_x;
        chart
            .configure_mesh()
            .x_desc(plain(&self.x_label))
            .y_desc(plain(&self.y_label))
            .axis_desc_style(("sans-serif", 20))
            .label_style(("sans-serif", 16))
            .x_label_formatter(&|v| label(*v, log_x))
            .y_label_formatter(&|v| tick_label(*v))
            .light_line_style(RGBColor(0, 0, 0).mix(0.05))
            .draw()
            .map_err(e)?;
        // Break the line where the metric is undefined.
        let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        for &p in &self.points {
            if p.0.is_finite() && p.1.is_finite() {
                runs.last_mut().unwrap_or(&mut Vec::new()).push(p);
            } else if runs.last().is_some_and(|r| !r.is_empty()) {
                runs.push(Vec::new());
            }
        }
        let c = colour(0);
        chart
            .draw_series(
                runs.into_iter()
                    .map(|r| PathElement::new(r, c.stroke_width(2))),
            )
            .map_err(e)?
            .label(plain(&self.y_label))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(3)));
        if let Some(best) = self.best {
            let red = colour(3);
            chart
                .draw_series(std::iter::once(Circle::new(best, 7, red.filled())))
                .map_err(e)?
                .label(format!(
                    "optimum: {} at {}",
                    tick_label(best.1),
                    tick_label(best.0)
                ))
                .legend(move |(x, y)| Circle::new((x + 12, y), 6, red.filled()));
        }
        // The legend goes to the upper corner away from the optimum, which it would hide.
        let right_half = self.best.is_some_and(|(bx, _)| {
            let (lo, hi) = self
                .points
                .iter()
                .filter(|p| p.0.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                    (l.min(p.0), h.max(p.0))
                });
            let mid = if self.log_x {
                (lo * hi).sqrt()
            } else {
                0.5 * (lo + hi)
            };
            bx > mid
        });
        chart
            .configure_series_labels()
            .position(if right_half {
                SeriesLabelPosition::UpperLeft
            } else {
                SeriesLabelPosition::UpperRight
            })
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.5))
            .label_font(("sans-serif", 18))
            .draw()
            .map_err(e)?;
        Ok(())
    }
}

/// Cell edges around grid values: midpoints (geometric on a log axis), the ends extended by
/// half a step.
fn edges(values: &[f64], log: bool) -> Vec<f64> {
    let f = |v: f64| if log { v.ln() } else { v };
    let g = |v: f64| if log { v.exp() } else { v };
    let t: Vec<f64> = values.iter().map(|&v| f(v)).collect();
    if t.len() == 1 {
        let d = if t[0] == 0.0 {
            0.5
        } else {
            0.1 * t[0].abs().max(0.5)
        };
        return vec![g(t[0] - d), g(t[0] + d)];
    }
    let mut out = vec![g(t[0] - 0.5 * (t[1] - t[0]))];
    out.extend(t.windows(2).map(|w| g(0.5 * (w[0] + w[1]))));
    let n = t.len();
    out.push(g(t[n - 1] + 0.5 * (t[n - 1] - t[n - 2])));
    out
}

/// A perceptually ordered colour for `u` in [0, 1] (dark blue, teal, green, yellow).
fn ramp(u: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let u = u.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (u.floor() as usize).min(STOPS.len() - 2);
    let t = u - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |x: f64, y: f64| (x + t * (y - x)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The width of a heat map's colour bar strip, in pixels of [`SIZE`].
const COLOUR_BAR_WIDTH: u32 = 150;

impl Draw for HeatMap {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (xe, ye) = (edges(&self.xs, self.log_x), edges(&self.ys, self.log_y));
        let (lo, hi) = self
            .values
            .iter()
            .flatten()
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
                (l.min(v), h.max(v))
            });
        let (area, bar) = root.split_horizontally(SIZE.0 - COLOUR_BAR_WIDTH);
        let mut builder = ChartBuilder::on(&area);
        builder
            .caption(plain(&self.title), ("sans-serif", 24))
            .margin(20)
            .x_label_area_size(55)
            .y_label_area_size(90);
        let xr = xe[0]..xe[xe.len() - 1];
        let yr = ye[0]..ye[ye.len() - 1];
        // Both axes may be logarithmic: four chart types, one drawing routine.
        match (self.log_x, self.log_y) {
            (false, false) => {
                let c = builder
                    .build_cartesian_2d(xr, yr)
                    .map_err(|e| e.to_string())?;
                self.cells(c, &area, &xe, &ye, lo, hi)?;
            }
            (true, false) => {
                let xk = decade_ticks(&xr);
                let c = builder
                    .build_cartesian_2d(xr.log_scale().with_key_points(xk), yr)
                    .map_err(|e| e.to_string())?;
                self.cells(c, &area, &xe, &ye, lo, hi)?;
            }
            (false, true) => {
                let yk = decade_ticks(&yr);
                let c = builder
                    .build_cartesian_2d(xr, yr.log_scale().with_key_points(yk))
                    .map_err(|e| e.to_string())?;
                self.cells(c, &area, &xe, &ye, lo, hi)?;
            }
            (true, true) => {
                let (xk, yk) = (decade_ticks(&xr), decade_ticks(&yr));
                let c = builder
                    .build_cartesian_2d(
                        xr.log_scale().with_key_points(xk),
                        yr.log_scale().with_key_points(yk),
                    )
                    .map_err(|e| e.to_string())?;
                self.cells(c, &area, &xe, &ye, lo, hi)?;
            }
        }
        if lo <= hi {
            colour_bar(&bar, lo, hi, &plain(&self.value_label))?;
        }
        Ok(())
    }
}

/// The colour bar of a heat map: the ramp from `lo` (bottom) to `hi` (top), labelled on its
/// right with the metric's values and `label`. Its top and bottom margins match the heat map's
/// caption and x-axis area, so that it stands beside the cells.
fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lo: f64,
    hi: f64,
    label: &str,
) -> Result<(), String> {
    // A constant metric still gets a bar around its one value.
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        let d = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
        (lo - d, hi + d)
    };
    let mut chart = ChartBuilder::on(area)
        .margin_top(60)
        .margin_bottom(20)
        .margin_left(10)
        .margin_right(10)
        .x_label_area_size(55)
        .right_y_label_area_size(95)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(label)
        .axis_desc_style(("sans-serif", 18))
        .label_style(("sans-serif", 16))
        .y_label_formatter(&|v| tick_label(*v))
        .draw()
        .map_err(|e| e.to_string())?;
    const STEPS: usize = 128;
    let step = (hi - lo) / STEPS as f64;
    chart
        .draw_series((0..STEPS).map(|i| {
            let v = lo + i as f64 * step;
            let fill = ramp((i as f64 + 0.5) / STEPS as f64);
            Rectangle::new([(0.0, v), (1.0, v + step)], fill.filled())
        }))
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// The radius of the optimum's ring, in pixels.
const OPTIMUM_RADIUS: i32 = 9;

impl HeatMap {
    fn cells<'a, DB, X, Y>(
        &self,
        mut chart: ChartContext<'a, DB, Cartesian2d<X, Y>>,
        area: &DrawingArea<DB, Shift>,
        xe: &[f64],
        ye: &[f64],
        lo: f64,
        hi: f64,
    ) -> Result<(), String>
    where
        DB: DrawingBackend + 'a,
        X: Ranged<ValueType = f64> + ValueFormatter<f64>,
        Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let (log_x, log_y) = (self.log_x, self.log_y);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(plain(&self.x_label))
            .y_desc(plain(&self.y_label))
            .axis_desc_style(("sans-serif", 20))
            .label_style(("sans-serif", 16))
            .x_label_formatter(&|v| label(*v, log_x))
            .y_label_formatter(&|v| label(*v, log_y))
            .draw()
            .map_err(e)?;
        let ny = self.ys.len();
        let scale = if hi > lo { hi - lo } else { 1.0 };
        let cells = (0..self.xs.len()).flat_map(|ix| (0..ny).map(move |iy| (ix, iy)));
        chart
            .draw_series(cells.map(|(ix, iy)| {
                let fill = match self.values.get(ix * ny + iy).copied().flatten() {
                    Some(v) if v.is_finite() => ramp((v - lo) / scale),
                    _ => RGBColor(200, 200, 200),
                };
                Rectangle::new([(xe[ix], ye[iy]), (xe[ix + 1], ye[iy + 1])], fill.filled())
            }))
            .map_err(e)?;
        let Some(best) = self.best else {
            return Ok(());
        };
        // The ring is drawn on the figure's area, not in the plotting area, which would clip
        // the part of it beyond the grid when the optimum is a corner cell.
        let (px, py) = chart.backend_coord(&best);
        let (bx, by) = area.get_base_pixel();
        let at = (px - bx, py - by);
        area.draw(&Circle::new(at, OPTIMUM_RADIUS, WHITE.stroke_width(5)))
            .map_err(e)?;
        area.draw(&Circle::new(at, OPTIMUM_RADIUS, RED.stroke_width(3)))
            .map_err(e)?;
        // The legend names the ring, in the upper corner away from the optimum.
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(e)?
            .label(format!(
                "optimum at ({}, {})",
                tick_label(best.0),
                tick_label(best.1)
            ))
            .legend(|(x, y)| Circle::new((x + 12, y), 6, RED.stroke_width(3)));
        let (plot_x, _) = chart.plotting_area().get_pixel_range();
        let right_half = 2 * px > plot_x.start + plot_x.end;
        chart
            .configure_series_labels()
            .position(if right_half {
                SeriesLabelPosition::UpperLeft
            } else {
                SeriesLabelPosition::UpperRight
            })
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.5))
            .label_font(("sans-serif", 18))
            .draw()
            .map_err(e)?;
        Ok(())
    }
}

impl Draw for Histogram {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let values: Vec<f64> = self
            .values
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .collect();
        let bins = self.bins.max(1);
        let (lo, hi) = values
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
                (l.min(v), h.max(v))
            });
        let (lo, hi) = if lo > hi {
            (0.0, 1.0)
        } else if hi - lo <= f64::EPSILON * lo.abs().max(hi.abs()) {
            let d = if lo == 0.0 { 0.5 } else { 0.05 * lo.abs() };
            (lo - d, hi + d)
        } else {
            (lo, hi)
        };
        let width = (hi - lo) / bins as f64;
        let mut counts = vec![0usize; bins];
        for v in &values {
            let i = (((v - lo) / width) as usize).min(bins - 1);
            counts[i] += 1;
        }
        let top = counts.iter().copied().max().unwrap_or(0).max(1) as f64 * 1.08;
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("{} ({} samples)", plain(&self.title), values.len()),
                ("sans-serif", 26),
            )
            .margin(20)
            .x_label_area_size(55)
            .y_label_area_size(90)
            .build_cartesian_2d(lo..hi, 0.0..top)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(plain(&self.x_label))
            .y_desc("samples")
            .axis_desc_style(("sans-serif", 20))
            .label_style(("sans-serif", 16))
            .x_label_formatter(&|v| tick_label(*v))
            .y_label_formatter(&|v| tick_label(*v))
            .light_line_style(RGBColor(0, 0, 0).mix(0.05))
            .draw()
            .map_err(|e| e.to_string())?;
        let c = colour(0);
        chart
            .draw_series(counts.iter().enumerate().map(|(i, &n)| {
                let x0 = lo + i as f64 * width;
                Rectangle::new([(x0, 0.0), (x0 + width, n as f64)], c.mix(0.8).filled())
            }))
            .map_err(|e| e.to_string())?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hundreds of decades: a handful of ticks (plotters' own key points never finish there).
    #[test]
    fn wide_log_axes_get_few_ticks() {
        let ticks = decade_ticks(&(1e-307..1.0));
        assert!(ticks.len() <= 13 && ticks.len() >= 10, "{ticks:?}");
        // Two decades inside: 1, 2 and 5 times the powers of ten as well.
        assert_eq!(decade_ticks(&(0.5..20.0)), [0.5, 1.0, 2.0, 5.0, 10.0, 20.0]);
        // No decade inside: every integer mantissa.
        assert_eq!(decade_ticks(&(2.5..8.5)), [3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
        assert_eq!(label(2.0, true), "2e0");
    }

    #[test]
    fn cell_edges_surround_the_grid() {
        assert_eq!(edges(&[1.0, 2.0, 3.0], false), [0.5, 1.5, 2.5, 3.5]);
        let e = edges(&[1.0, 100.0], true);
        assert!((e[1] - 10.0).abs() < 1e-12 && (e[0] - 0.1).abs() < 1e-12);
        assert_eq!(ramp(0.0), RGBColor(68, 1, 84));
        assert_eq!(ramp(1.0), RGBColor(253, 231, 37));
    }
}
