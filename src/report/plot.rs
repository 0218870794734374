//! SVG chart helpers shared by every figure of a report: one for line plots, one for 2-D
//! scatter plots and one for a 3-D scatter view. Each returns the SVG text.

use anyhow::{anyhow, Result};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::CoordTranslate;
use plotters::prelude::*;

const SIZE: (u32, u32) = (800, 480);
/// At most this many points of a line are drawn (the trace is decimated evenly).
const MAX_LINE_POINTS: usize = 1500;

const COLORS: [RGBColor; 9] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// Titles and axis labels of a 2-D chart. `log_x` means the x values are log10 of the
/// quantity; ticks are then labelled with the quantity itself.
#[derive(Debug, Clone)]
pub struct Axes {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
}

impl Axes {
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Axes {
            title: title.to_string(),
            x_label: x_label.to_string(),
            y_label: y_label.to_string(),
            log_x: false,
        }
    }

    pub fn log_x(mut self) -> Self {
        self.log_x = true;
        self
    }
}

/// One labelled line.
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    Dot,
    Circle,
    Triangle,
    Cross,
}

/// One labelled group of scatter points, in 2-D or 3-D.
#[derive(Debug, Clone)]
pub struct Group<P> {
    pub label: String,
    pub marker: Marker,
    pub points: Vec<P>,
}

type Chart2d<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("drawing a chart: {e}")
}

/// What a 2-D chart holds.
enum Content<'c> {
    Lines(&'c [Series]),
    Marks(&'c [Group<(f64, f64)>]),
}

/// A line plot of `series` against a shared x axis.
pub fn line_svg(axes: &Axes, series: &[Series]) -> Result<String> {
    let all = series.iter().flat_map(|s| s.points.iter().copied());
    let (xr, yr) = bounds(all.map(|(x, y)| [x, y]));
    chart_svg(axes, xr, yr, Content::Lines(series))
}

/// A scatter plot of labelled groups.
pub fn scatter_svg(axes: &Axes, groups: &[Group<(f64, f64)>]) -> Result<String> {
    let all = groups.iter().flat_map(|g| g.points.iter().copied());
    let (xr, yr) = bounds(all.map(|(x, y)| [x, y]));
    chart_svg(axes, xr, yr, Content::Marks(groups))
}

fn draw_lines(chart: &mut Chart2d, series: &[Series]) -> Result<()> {
    for (i, s) in series.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        chart
            .draw_series(LineSeries::new(decimate(&s.points), color.stroke_width(2)))
            .map_err(err)?
            .label(s.label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    Ok(())
}

/// A 3-D scatter view; `labels` name the x, y and z axes (with units).
pub fn scatter3d_svg(
    title: &str,
    labels: [&str; 3],
    groups: &[Group<(f64, f64, f64)>],
) -> Result<String> {
    let all = groups.iter().flat_map(|g| g.points.iter().copied());
    let (xr, yr, zr) = bounds3(all);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(20)
            .build_cartesian_3d(xr.0..xr.1, yr.0..yr.1, zr.0..zr.1)
            .map_err(err)?;
        chart.with_projection(|mut p| {
            p.yaw = 0.6;
            p.pitch = 0.35;
            p.scale = 0.8;
            p.into_matrix()
        });
        chart
            .configure_axes()
            .label_style(("sans-serif", 11))
            .max_light_lines(3)
            .draw()
            .map_err(err)?;
        let ends = [(xr.1, yr.0, zr.0), (xr.0, yr.1, zr.0), (xr.0, yr.0, zr.1)];
        for (label, at) in labels.iter().zip(ends) {
            let text = Text::new(label.to_string(), at, ("sans-serif", 14).into_font());
            chart.draw_series(std::iter::once(text)).map_err(err)?;
        }
        draw_groups(&mut chart, groups)?;
        draw_legend(&mut chart)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// The frame shared by 2-D charts: caption, mesh with axis labels, then the content, then the
/// legend.
fn chart_svg(axes: &Axes, xr: (f64, f64), yr: (f64, f64), content: Content) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&axes.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(err)?;
        let log_fmt = |v: &f64| format!("{:.1e}", 10f64.powf(*v));
        let (x_tick, y_tick) = (|v: &f64| tick(*v, xr), |v: &f64| tick(*v, yr));
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(axes.x_label.as_str())
            .y_desc(axes.y_label.as_str())
            .y_label_formatter(&y_tick)
            .x_label_formatter(&x_tick);
        if axes.log_x {
            mesh.x_label_formatter(&log_fmt);
        }
        mesh.draw().map_err(err)?;
        match content {
            Content::Lines(series) => draw_lines(&mut chart, series)?,
            Content::Marks(groups) => {
                draw_groups(&mut chart, groups)?;
            }
        }
        draw_legend(&mut chart)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

fn draw_legend<'a, 'b: 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, SVGBackend<'b>, CT>,
) -> Result<()> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(err)
}

/// Draws the non-empty groups, each in the colour of its position.
fn draw_groups<'a, 'b: 'a, CT>(
    chart: &mut ChartContext<'a, SVGBackend<'b>, CT>,
    groups: &[Group<CT::From>],
) -> Result<()>
where
    CT: CoordTranslate,
    CT::From: Clone + 'static,
{
    for (i, g) in groups.iter().enumerate() {
        if !g.points.is_empty() {
            draw_group(chart, g, COLORS[i % COLORS.len()])?;
        }
    }
    Ok(())
}

/// Draws one scatter group with its marker and legend entry, in any coordinate system.
fn draw_group<'a, 'b: 'a, CT>(
    chart: &mut ChartContext<'a, SVGBackend<'b>, CT>,
    g: &Group<CT::From>,
    color: RGBColor,
) -> Result<()>
where
    CT: CoordTranslate,
    CT::From: Clone + 'static,
{
    let pts = g.points.iter().cloned();
    let label = g.label.clone();
    let anno = match g.marker {
        Marker::Dot => chart.draw_series(pts.map(|p| Circle::new(p, 3, color.mix(0.6).filled()))),
        Marker::Circle => chart.draw_series(pts.map(|p| Circle::new(p, 7, color.stroke_width(3)))),
        Marker::Triangle => {
            chart.draw_series(pts.map(|p| TriangleMarker::new(p, 8, color.filled())))
        }
        Marker::Cross => chart.draw_series(pts.map(|p| Cross::new(p, 7, color.stroke_width(3)))),
    }
    .map_err(err)?;
    let marker = g.marker;
    anno.label(label).legend(move |(x, y)| {
        let c = (x + 10, y);
        match marker {
            Marker::Dot => Circle::new(c, 3, color.filled()).into_dyn(),
            Marker::Circle => Circle::new(c, 6, color.stroke_width(3)).into_dyn(),
            Marker::Triangle => TriangleMarker::new(c, 7, color.filled()).into_dyn(),
            Marker::Cross => Cross::new(c, 6, color.stroke_width(3)).into_dyn(),
        }
    });
    Ok(())
}

/// A tick label on an axis spanning `range`: a tick that is zero but for the rounding of the
/// tick arithmetic (-5.55e-17 on a 0..1 axis) reads 0.
fn tick(v: f64, range: (f64, f64)) -> String {
    let span = (range.1 - range.0).abs();
    number(if v.abs() <= 1e-9 * span { 0.0 } else { v })
}

/// Tick labels: plain for moderate magnitudes, scientific otherwise.
fn number(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || (1e-2..1e4).contains(&a) {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.2e}")
    }
}

fn decimate(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let step = points.len().div_ceil(MAX_LINE_POINTS).max(1);
    let mut out: Vec<(f64, f64)> = points.iter().step_by(step).copied().collect();
    if let (Some(&last), Some(kept)) = (points.last(), out.last()) {
        if *kept != last {
            out.push(last);
        }
    }
    out
}

/// Range of each coordinate over finite values, padded by 5 %, never empty.
fn ranges<const N: usize>(points: impl Iterator<Item = [f64; N]>) -> [(f64, f64); N] {
    let mut r = [(f64::INFINITY, f64::NEG_INFINITY); N];
    for p in points {
        for (k, v) in p.iter().enumerate() {
            if v.is_finite() {
                r[k] = (r[k].0.min(*v), r[k].1.max(*v));
            }
        }
    }
    r.map(pad)
}

fn pad((lo, hi): (f64, f64)) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    let d = if span > 0.0 {
        0.05 * span
    } else {
        0.5 * lo.abs().max(1e-9)
    };
    (lo - d, hi + d)
}

fn bounds(points: impl Iterator<Item = [f64; 2]>) -> ((f64, f64), (f64, f64)) {
    let [x, y] = ranges(points);
    (x, y)
}

fn bounds3(points: impl Iterator<Item = (f64, f64, f64)>) -> ((f64, f64), (f64, f64), (f64, f64)) {
    let [x, y, z] = ranges(points.map(|(x, y, z)| [x, y, z]));
    (x, y, z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pads_empty_and_flat_ranges() {
        assert_eq!(pad((f64::INFINITY, f64::NEG_INFINITY)), (0.0, 1.0));
        let (lo, hi) = pad((2.0, 2.0));
        assert!(lo < 2.0 && hi > 2.0);
    }

    #[test]
    fn decimation_keeps_the_last_point() {
        let pts: Vec<(f64, f64)> = (0..4001).map(|i| (i as f64, 0.0)).collect();
        let d = decimate(&pts);
        assert!(d.len() <= MAX_LINE_POINTS + 1);
        assert_eq!(d.last(), pts.last());
    }

    #[test]
    fn rounding_noise_at_zero_reads_zero_but_small_axes_keep_their_ticks() {
        assert_eq!(tick(-5.551115123125783e-17, (-0.5, 1.5)), "0");
        assert_eq!(tick(0.25, (0.0, 1.0)), "0.25");
        assert_eq!(tick(2e-12, (0.0, 1e-11)), "2.00e-12");
    }
}
