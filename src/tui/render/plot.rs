//! Signal plots on a canvas, readable without colour: every curve of a plot with more than
//! one carries its tag letter along its length and in the legend (`q` i_q, `d` i_d, `a b c`
//! for the phases, `1 2 3` for compared designs), and limits are dotted lines named at their
//! right end, so `NO_COLOR` and the dot and block markers keep the series apart.

use ratatui::layout::Rect;
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::canvas::{Canvas, Context, Line as Segment, Points};
use ratatui::widgets::{Block, Paragraph};
use ratatui::Frame;

use super::{style, tick};
use crate::tui::app::App;
use crate::tui::layout::{self, PlotLayout};
use crate::tui::theme::Role;

/// A limit is drawn, and the value axis stretched to it, only while the signal reaches at
/// least this fraction of it: a far limit would flatten the signal into a line.
const LIMIT_IN_VIEW: f64 = 0.25;
/// Cells between the tags printed along a curve.
const TAG_SPACING: u16 = 24;
/// Cells between the dots of a limit line.
const LIMIT_DOT_SPACING: f64 = 2.0;

/// One curve of a plot.
pub struct Curve<'a> {
    /// Printed along the curve and before its name in the legend.
    pub tag: char,
    pub name: String,
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub role: Role,
}

/// A horizontal limit line.
#[derive(Debug, Clone, PartialEq)]
pub struct Limit {
    pub name: String,
    pub value: f64,
    /// Drawn at -value too.
    pub both_signs: bool,
    /// Drawn from this x on (the settling band holds from t_e).
    pub from: f64,
}

/// One plot of signals against time.
pub struct TimePlot<'a> {
    pub unit: &'static str,
    pub curves: Vec<Curve<'a>>,
    pub limits: Vec<Limit>,
}

/// Draws `plot` over the time window `window` (seconds).
pub fn time_plot(
    frame: &mut Frame,
    app: &App,
    plot: &TimePlot,
    window: (f64, f64),
    focused: bool,
    area: Rect,
) {
    let (t0, t1) = (window.0, window.1.max(window.0 + f64::MIN_POSITIVE));
    // Each curve's samples in the window (x and y of unequal length are cut to the shorter).
    let visible: Vec<(usize, usize)> = plot
        .curves
        .iter()
        .map(|c| in_window(&c.x[..c.x.len().min(c.y.len())], t0, t1))
        .collect();
    let (lo, hi) = value_range(
        plot.curves
            .iter()
            .zip(&visible)
            .flat_map(|(c, &(a, b))| c.y[a..b].iter().copied()),
    );
    let reach = lo.abs().max(hi.abs());
    let shown: Vec<&Limit> = plot
        .limits
        .iter()
        .filter(|l| l.from <= t1 && l.value.abs() * LIMIT_IN_VIEW <= reach)
        .collect();
    let (lo, hi) = shown.iter().fold((lo, hi), |(lo, hi), l| {
        let low = if l.both_signs { -l.value } else { l.value };
        (lo.min(low - pad(l.value)), hi.max(l.value + pad(l.value)))
    });
    let border = if focused { Role::Focus } else { Role::Dim };
    let block = Block::bordered()
        .border_style(style(app, border))
        .title(legend(app, plot))
        .title_bottom(limit_legend(app, &plot.limits, &shown, area.width));
    let inner = block.inner(area);
    frame.render_widget(block, area);
    let l = layout::plot(inner);
    if l.canvas.width < 2 || l.canvas.height < 1 {
        return;
    }
    axes(frame, app, &l, (t0, t1), (lo, hi), |t| {
        format!("{} s", tick(t))
    });
    let tags = plot.curves.len() > 1;
    let text = TextGrid::new(app.marker, l.canvas, (t0, t1), (lo, hi));
    let canvas = Canvas::default()
        .marker(app.marker)
        .x_bounds([t0, t1])
        .y_bounds([lo, hi])
        .paint(|ctx| {
            for limit in &shown {
                dotted(ctx, app, limit, limit.from.max(t0), &text);
            }
            for (c, &(a, b)) in plot.curves.iter().zip(&visible) {
                let points = decimate(&c.x[a..b], &c.y[a..b], 2 * usize::from(l.canvas.width));
                polyline(ctx, &points, app.theme.color(c.role));
            }
            if tags {
                let n = plot.curves.len();
                for (i, (c, &(a, b))) in plot.curves.iter().zip(&visible).enumerate() {
                    tag_along(ctx, app, c, (a, b), (i, n), &text);
                }
            }
            // Last, so that a tag never hides what a limit is.
            for limit in &shown {
                limit_names(ctx, app, limit, &text);
            }
        });
    frame.render_widget(canvas, l.canvas);
}

/// Tag letters and names, each in its curve's style, then the unit.
fn legend(app: &App, plot: &TimePlot) -> Line<'static> {
    let mut spans = vec![Span::raw(" ")];
    for c in &plot.curves {
        if plot.curves.len() > 1 {
            spans.push(Span::styled(c.tag.to_string(), style(app, c.role)));
            spans.push(Span::styled(":", style(app, Role::Dim)));
        }
        spans.push(Span::styled(c.name.clone(), style(app, c.role)));
        spans.push(Span::raw(" "));
    }
    spans.push(Span::styled(
        format!("[{}] ", plot.unit),
        style(app, Role::Title),
    ));
    Line::from(spans)
}

/// The limits, drawn ones as `┄ name ±value`, then the names of those off the scale, left
/// out when they do not fit in `width`.
fn limit_legend(app: &App, limits: &[Limit], shown: &[&Limit], width: u16) -> Line<'static> {
    let drawn: Vec<String> = shown
        .iter()
        .map(|l| {
            let sign = if l.both_signs { "±" } else { "" };
            format!("{} {sign}{}", l.name, tick(l.value))
        })
        .collect();
    let off: Vec<&str> = limits
        .iter()
        .filter(|l| !shown.contains(l))
        .map(|l| l.name.as_str())
        .collect();
    let mut spans = Vec::new();
    if !drawn.is_empty() {
        spans.push(Span::styled(
            format!(" ┄ {} ", drawn.join(" · ")),
            style(app, Role::Bad),
        ));
    }
    let used: usize = spans.iter().map(|s| s.width()).sum();
    let off = format!(" off scale: {} ", off.join(", "));
    if !limits.iter().all(|l| shown.contains(&l))
        && used + off.chars().count() + 2 <= usize::from(width)
    {
        spans.push(Span::styled(off, style(app, Role::Dim)));
    }
    Line::from(spans).right_aligned()
}

/// The half-open range of samples with x in [x0, x1], widened by one sample on each side so
/// that the curve runs to the window's edges.
fn in_window(x: &[f64], x0: f64, x1: f64) -> (usize, usize) {
    let a = x.partition_point(|&v| v < x0).saturating_sub(1);
    let b = (x.partition_point(|&v| v <= x1) + 1).min(x.len());
    (a.min(b), b)
}

/// At most about `2 * buckets` points: the smallest and largest value of each bucket, in
/// time order, so that a peak narrower than a cell still reaches its height.
pub fn decimate(x: &[f64], y: &[f64], buckets: usize) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    if n <= 2 * buckets.max(1) {
        return x.iter().copied().zip(y.iter().copied()).take(n).collect();
    }
    let mut out = Vec::with_capacity(2 * buckets + 1);
    for b in 0..buckets {
        let (s, e) = (b * n / buckets, ((b + 1) * n / buckets).min(n));
        if s >= e {
            continue;
        }
        let (mut lo, mut hi) = (s, s);
        for i in s..e {
            if y[i] < y[lo] {
                lo = i;
            }
            if y[i] > y[hi] {
                hi = i;
            }
        }
        let (first, second) = (lo.min(hi), lo.max(hi));
        out.push((x[first], y[first]));
        if second != first {
            out.push((x[second], y[second]));
        }
    }
    out
}

/// Straight segments between successive finite points.
pub fn polyline(ctx: &mut Context, points: &[(f64, f64)], color: ratatui::style::Color) {
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    if points.len() == 1 && finite(&points[0]) {
        ctx.draw(&Points {
            coords: points,
            color,
        });
    }
    for w in points.windows(2) {
        if finite(&w[0]) && finite(&w[1]) {
            ctx.draw(&Segment::new(w[0].0, w[0].1, w[1].0, w[1].1, color));
        }
    }
}

fn levels(limit: &Limit) -> Vec<f64> {
    if limit.both_signs {
        vec![limit.value, -limit.value]
    } else {
        vec![limit.value]
    }
}

/// A dotted horizontal line at the limit (and its negative) from `x0` to the window's end.
fn dotted(ctx: &mut Context, app: &App, limit: &Limit, x0: f64, text: &TextGrid) {
    let (_, x1) = text.x;
    let step = LIMIT_DOT_SPACING * text.cell_width();
    if step.is_nan() || step <= 0.0 || x0 >= x1 {
        return;
    }
    for y in levels(limit) {
        let coords: Vec<(f64, f64)> = (0..)
            .map(|k| x0 + (f64::from(k) + 0.5) * step)
            .take_while(|&x| x <= x1)
            .map(|x| (x, y))
            .collect();
        ctx.draw(&Points {
            coords: &coords,
            color: app.theme.color(Role::Bad),
        });
    }
}

/// The limit's name at the right end of its line(s).
fn limit_names(ctx: &mut Context, app: &App, limit: &Limit, text: &TextGrid) {
    let len = limit.name.chars().count() as u16;
    let Some(col) = text.cols.checked_sub(len + 1) else {
        return;
    };
    for y in levels(limit) {
        let (x, y) = (text.col_x(col), text.row_y(y));
        ctx.print(
            x,
            y,
            Span::styled(limit.name.clone(), style(app, Role::Bad)),
        );
    }
}

/// The curve's tag every [`TAG_SPACING`] cells, staggered between the `n` curves of a plot so
/// that the tags of curves lying on each other do not overwrite one another.
fn tag_along(
    ctx: &mut Context,
    app: &App,
    c: &Curve,
    (a, b): (usize, usize),
    (i, n): (usize, usize),
    text: &TextGrid,
) {
    let count = (text.cols / TAG_SPACING).max(1);
    for k in 0..count {
        let offset = (i as f64 + 0.5) / n as f64 * f64::from(TAG_SPACING.min(text.cols));
        let col = (f64::from(k * TAG_SPACING) + offset) as u16;
        let x = text.x.0 + (f64::from(col) + 0.5) * text.cell_width();
        let at = a + c.x[a..b].partition_point(|&v| v < x);
        let Some(&y) = c.y.get(at.min(b.saturating_sub(1))) else {
            continue;
        };
        if y.is_finite() && y >= text.y.0 && y <= text.y.1 {
            let tag = Span::styled(c.tag.to_string(), style(app, c.role));
            ctx.print(text.col_x(col), text.row_y(y), tag);
        }
    }
}

/// Where text printed on a canvas lands. `Context::print` puts text by the cell grid while
/// the painter rounds points on the marker's finer grid, so text meant to sit on a drawn line
/// is placed here by the painter's rule.
#[derive(Debug, Clone, Copy)]
pub struct TextGrid {
    pub x: (f64, f64),
    pub y: (f64, f64),
    pub cols: u16,
    pub rows: u16,
    /// Marker pixels per cell, across and down.
    sub: (u16, u16),
}

impl TextGrid {
    pub fn new(marker: Marker, canvas: Rect, x: (f64, f64), y: (f64, f64)) -> Self {
        let sub = match marker {
            Marker::Braille | Marker::Octant => (2, 4),
            Marker::Quadrant => (2, 2),
            Marker::Sextant => (2, 3),
            Marker::HalfBlock => (1, 2),
            _ => (1, 1),
        };
        TextGrid {
            x,
            y,
            cols: canvas.width,
            rows: canvas.height,
            sub,
        }
    }

    pub fn cell_width(&self) -> f64 {
        (self.x.1 - self.x.0) / f64::from(self.cols.max(1))
    }

    pub fn cell_height(&self) -> f64 {
        (self.y.1 - self.y.0) / f64::from(self.rows.max(1))
    }

    /// The x that `print` maps onto column `col`.
    pub fn col_x(&self, col: u16) -> f64 {
        text_coord(col, self.x, self.cols, false)
    }

    /// The y that `print` maps onto the row where the painter draws value `y`.
    pub fn row_y(&self, y: f64) -> f64 {
        let (lo, hi) = self.y;
        let row = painter_cell((hi - y) / (hi - lo), self.rows, self.sub.1);
        text_coord(row, self.y, self.rows, true)
    }

    /// The column in which the painter draws `x`.
    pub fn col_of(&self, x: f64) -> u16 {
        let (lo, hi) = self.x;
        painter_cell((x - lo) / (hi - lo), self.cols, self.sub.0)
    }
}

/// The cell in which the painter puts a point a fraction `f` across the canvas (from the
/// left, or for y from the top): it rounds onto `cells * sub` pixels.
fn painter_cell(f: f64, cells: u16, sub: u16) -> u16 {
    let res = f64::from(cells) * f64::from(sub);
    let pixel = (f.clamp(0.0, 1.0) * (res - 1.0)).round().max(0.0);
    (pixel / f64::from(sub)) as u16
}

/// The coordinate that `print` maps onto cell `cell`: it truncates `f * (cells - 1)`, f the
/// fraction across from the left or, with `from_top`, down from the top.
fn text_coord(cell: u16, (lo, hi): (f64, f64), cells: u16, from_top: bool) -> f64 {
    if cells <= 1 {
        return if from_top { hi } else { lo };
    }
    // The last cell by the edge itself: a value a rounding error inside it would truncate
    // into the cell before.
    if cell + 1 >= cells {
        return if from_top { lo } else { hi };
    }
    let f = ((f64::from(cell) + 0.5) / f64::from(cells - 1)).min(1.0);
    let v = if from_top {
        hi - f * (hi - lo)
    } else {
        lo + f * (hi - lo)
    };
    v.clamp(lo, hi)
}

/// Tick labels at the centres of the first, middle and last rows, and the x axis's start,
/// middle and end.
pub fn axes(
    frame: &mut Frame,
    app: &App,
    l: &PlotLayout,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    x_label: impl Fn(f64) -> String,
) {
    y_axis(frame, app, l, (y0, y1), tick);
    let dim = style(app, Role::Dim);
    let w = usize::from(l.canvas.width);
    let row = tick_row(w, &x_label(x0), &x_label(0.5 * (x0 + x1)), &x_label(x1));
    frame.render_widget(Paragraph::new(row).style(dim), l.x_ticks);
}

/// The y axis and its tick labels, `y_label` of the value at the centres of the first, middle
/// and last rows.
pub fn y_axis(
    frame: &mut Frame,
    app: &App,
    l: &PlotLayout,
    (y0, y1): (f64, f64),
    y_label: impl Fn(f64) -> String,
) {
    let dim = style(app, Role::Dim);
    let h = l.canvas.height;
    let rows: Vec<u16> = if h >= 3 {
        vec![0, h / 2, h - 1]
    } else {
        vec![0]
    };
    let mut labels = vec![Line::raw(""); usize::from(h)];
    let mut axis = vec![Line::styled("│", dim); usize::from(h)];
    for &r in &rows {
        let v = y1 - (f64::from(r) + 0.5) / f64::from(h) * (y1 - y0);
        labels[usize::from(r)] = Line::raw(y_label(v)).right_aligned();
        axis[usize::from(r)] = Line::styled("┤", dim);
    }
    frame.render_widget(Paragraph::new(labels).style(dim), l.y_ticks);
    frame.render_widget(Paragraph::new(axis), l.y_axis);
}

/// `└left   mid   right` over a canvas `w` cells wide, leaving out what does not fit.
fn tick_row(w: usize, left: &str, mid: &str, right: &str) -> String {
    let mut row = format!("└{left}");
    let len = |s: &str| s.chars().count();
    let mid_start = (w / 2).saturating_sub(len(mid) / 2);
    if mid_start > len(&row) + 1 && mid_start + len(mid) + len(right) + 2 < w {
        row.push_str(&" ".repeat(mid_start + 1 - len(&row)));
        row.push_str(mid);
    }
    let room = (w + 1).saturating_sub(len(&row) + len(right));
    if room >= 2 {
        row.push_str(&" ".repeat(room));
        row.push_str(right);
    }
    row
}

fn pad(v: f64) -> f64 {
    0.05 * v.abs()
}

/// The values' range, widened when flat so that a constant signal still draws.
pub fn value_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    let pad = if span > 0.0 {
        0.05 * span
    } else {
        lo.abs().max(1e-9) * 0.1
    };
    (lo - pad, hi + pad)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_every_bucket_extreme_in_time_order() {
        let x: Vec<f64> = (0..1000).map(f64::from).collect();
        let mut y = vec![0.0; 1000];
        y[437] = 5.0; // a one-sample spike must survive
        y[438] = -2.0;
        let d = decimate(&x, &y, 50);
        assert!(d.len() <= 100);
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0));
        assert!(d.contains(&(437.0, 5.0)) && d.contains(&(438.0, -2.0)));
        assert_eq!(decimate(&x[..10], &y[..10], 50).len(), 10);
    }

    #[test]
    fn the_window_takes_one_sample_beyond_each_edge() {
        let x = [0.0, 1.0, 2.0, 3.0, 4.0];
        assert_eq!(in_window(&x, 1.5, 2.5), (1, 4));
        assert_eq!(in_window(&x, 0.0, 4.0), (0, 5));
        assert_eq!(in_window(&x, 9.0, 10.0), (4, 5));
        assert_eq!(in_window(&[], 0.0, 1.0), (0, 0));
    }

    #[test]
    fn tick_rows_fit_their_width() {
        assert_eq!(tick_row(20, "0 s", "1 s", "2 s"), "└0 s      1 s     2 s");
        assert_eq!(tick_row(6, "0 s", "1 s", "2 s"), "└0 s");
    }
}

#[cfg(test)]
mod text_tests {
    use super::*;

    #[test]
    fn text_lands_on_the_row_the_painter_draws() {
        for (marker, sub) in [
            (Marker::Braille, 4.0),
            (Marker::Dot, 1.0),
            (Marker::HalfBlock, 2.0),
        ] {
            let rows = 7u16;
            let g = TextGrid::new(marker, Rect::new(0, 0, 30, rows), (0.0, 1.0), (-3.0, 5.0));
            for k in 0..=80 {
                let v = -3.0 + 0.1 * f64::from(k);
                let res = f64::from(rows) * sub;
                let painted = (((5.0 - v) / 8.0 * (res - 1.0)).round() / sub).floor();
                let printed = ((5.0 - g.row_y(v)) * f64::from(rows - 1) / 8.0).floor();
                assert_eq!(printed, painted, "{marker:?} at {v}");
            }
        }
    }
}
