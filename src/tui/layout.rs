//! Where everything goes, as pure functions of the terminal size. Rendering and mouse
//! hit-testing both call these, so a click maps onto exactly what was drawn.

use ratatui::layout::{Constraint, Layout, Rect};

/// Rows of the status bar at the top of every view.
pub const STATUS_HEIGHT: u16 = 2;
/// Width of a plot's y tick labels.
pub const Y_TICKS_WIDTH: u16 = 7;

/// Width of the table beside the plot in a compact front view: its numeric columns and the
/// motors by short names.
pub const COMPACT_TABLE_WIDTH: u16 = 60;

/// The three pairwise projections of the front: (x objective, y objective).
pub const PROJECTIONS: [(usize, usize); 3] = [(0, 1), (0, 2), (1, 2)];

/// Room for all panes at once; below this a view shows its focused pane alone.
pub fn is_wide(area: Rect) -> bool {
    area.width >= 110 && area.height >= 32
}

#[derive(Debug, Clone, PartialEq)]
pub struct FrontLayout {
    pub status: Rect,
    /// (projection, outer rectangle) of each plot shown.
    pub plots: Vec<(usize, Rect)>,
    pub table: Rect,
}

/// `shown` is the projection a compact layout has room for.
pub fn front(area: Rect, shown: usize) -> FrontLayout {
    let [status, body] = split_status(area);
    if is_wide(area) {
        let [row, table] =
            Layout::vertical([Constraint::Percentage(55), Constraint::Fill(1)]).areas(body);
        let cells: [Rect; 3] = Layout::horizontal([Constraint::Ratio(1, 3); 3]).areas(row);
        FrontLayout {
            status,
            plots: cells.into_iter().enumerate().collect(),
            table,
        }
    } else {
        let [plot, table] =
            Layout::horizontal([Constraint::Fill(1), Constraint::Length(COMPACT_TABLE_WIDTH)])
                .areas(body);
        FrontLayout {
            status,
            plots: vec![(shown, plot)],
            table,
        }
    }
}

/// Inside a plot's border: y ticks, the axis line, the canvas and the x ticks below.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlotLayout {
    pub y_ticks: Rect,
    pub y_axis: Rect,
    pub canvas: Rect,
    pub x_ticks: Rect,
}

/// By arithmetic rather than the layout solver: every plot of every frame calls this.
pub fn plot(inner: Rect) -> PlotLayout {
    let h = inner.height.saturating_sub(1);
    let ticks = Y_TICKS_WIDTH.min(inner.width);
    let axis = 1.min(inner.width - ticks);
    let column = |x: u16, width: u16| Rect::new(inner.x + x, inner.y, width, h);
    let y_ticks = column(0, ticks);
    let y_axis = column(ticks, axis);
    let canvas = column(ticks + axis, inner.width - ticks - axis);
    let x_ticks = Rect::new(
        inner.x + ticks,
        inner.y + h,
        inner.width - ticks,
        inner.height.min(1),
    );
    PlotLayout {
        y_ticks,
        y_axis,
        canvas,
        x_ticks,
    }
}

/// The bordered block's inside.
pub fn inner(outer: Rect) -> Rect {
    outer.inner(ratatui::layout::Margin::new(1, 1))
}

#[derive(Debug, Clone, PartialEq)]
pub struct DesignLayout {
    pub status: Rect,
    /// The pane tabs of a compact layout.
    pub tabs: Option<Rect>,
    /// Rectangles of the summary, signals and margins panes; `None` when not shown.
    pub panes: [Option<Rect>; 3],
}

/// `full`: the signals pane alone fills the body (`z`).
/// `margin_rows`: the constraints the margins pane lists (`Constraint::ALL` and any others
/// the margins carry, such as joint limits).
pub fn design(
    area: Rect,
    n_joints: usize,
    margin_rows: usize,
    focus: usize,
    full: bool,
) -> DesignLayout {
    let [status, body] = split_status(area);
    if full {
        DesignLayout {
            status,
            tabs: None,
            panes: [None, Some(body), None],
        }
    } else if is_wide(area) {
        let summary = (n_joints.max(6) + 3) as u16;
        let margins = (margin_rows + 3) as u16;
        // Fixed summary and margins, the signals between: the wide layout's height leaves
        // the signals at least 8 rows.
        let [a, rest] = rows(body, summary);
        let [b, c] = rows(rest, rest.height.saturating_sub(margins));
        DesignLayout {
            status,
            tabs: None,
            panes: [Some(a), Some(b), Some(c)],
        }
    } else {
        let [tabs, pane] =
            Layout::vertical([Constraint::Length(1), Constraint::Fill(1)]).areas(body);
        let mut panes = [None; 3];
        panes[focus.min(2)] = Some(pane);
        DesignLayout {
            status,
            tabs: Some(tabs),
            panes,
        }
    }
}

/// A centred box of at most `width` x `height`, for overlays.
pub fn centered(area: Rect, width: u16, height: u16) -> Rect {
    let w = width.min(area.width);
    let h = height.min(area.height);
    Rect::new(
        area.x + (area.width - w) / 2,
        area.y + (area.height - h) / 2,
        w,
        h,
    )
}

/// The status rows and the body below them.
fn split_status(area: Rect) -> [Rect; 2] {
    rows(area, STATUS_HEIGHT)
}

/// The first `top` rows of `area` (fewer when it is lower) and the rest: what
/// `Layout::vertical([Length(top), Fill(1)])` gives, without running the layout solver, which
/// takes much of a frame's time.
pub fn rows(area: Rect, top: u16) -> [Rect; 2] {
    let top = top.min(area.height);
    [
        Rect {
            height: top,
            ..area
        },
        Rect {
            y: area.y + top,
            height: area.height - top,
            ..area
        },
    ]
}

/// The rows of a bordered table with one header row.
pub fn table_body(outer: Rect) -> Rect {
    let inside = inner(outer);
    let [_, body] = Layout::vertical([Constraint::Length(1), Constraint::Fill(1)]).areas(inside);
    body
}

/// First table row shown: keeps the selected row in view, centred once the table scrolls,
/// so that the offset follows from the selection alone and needs no saved state.
pub fn table_offset(selected: usize, visible: usize, rows: usize) -> usize {
    selected
        .saturating_sub(visible / 2)
        .min(rows.saturating_sub(visible))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The arithmetic plot layout is the one the solver gives, for any plot with a canvas.
    #[test]
    fn rows_match_the_solver() {
        for (h, top) in [(40, 2), (24, 9), (1, 2), (0, 2), (13, 13)] {
            let area = Rect::new(2, 3, 50, h);
            let solved: [Rect; 2] =
                Layout::vertical([Constraint::Length(top), Constraint::Fill(1)]).areas(area);
            assert_eq!(rows(area, top), solved, "{h} rows, {top} on top");
        }
    }

    #[test]
    fn plot_layout_matches_the_solver() {
        for (w, h) in [(40, 12), (9, 3), (8, 2), (120, 38), (57, 5)] {
            let inner = Rect::new(3, 5, w, h);
            let [top, x_row] =
                Layout::vertical([Constraint::Fill(1), Constraint::Length(1)]).areas(inner);
            let [y_ticks, y_axis, canvas] = Layout::horizontal([
                Constraint::Length(Y_TICKS_WIDTH),
                Constraint::Length(1),
                Constraint::Fill(1),
            ])
            .areas(top);
            let [_, x_ticks] =
                Layout::horizontal([Constraint::Length(Y_TICKS_WIDTH), Constraint::Fill(1)])
                    .areas(x_row);
            let expected = PlotLayout {
                y_ticks,
                y_axis,
                canvas,
                x_ticks,
            };
            assert_eq!(plot(inner), expected, "{w}x{h}");
        }
    }
}
