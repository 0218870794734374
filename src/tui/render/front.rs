//! The front view: the three pairwise projections and the table of the front.

use ratatui::layout::{Constraint, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::canvas::{Canvas, Points};
use ratatui::widgets::{Cell, Paragraph, Row, Table, TableState};
use ratatui::Frame;

use super::plot::y_axis;
use super::{num_within, pane, signed, status, style, tick};
use crate::design::front::id_label;
use crate::scenario::Motor;
use crate::tui::app::App;
use crate::tui::front::{Column, Front, Scale};
use crate::tui::layout::{self, PlotLayout, PROJECTIONS};
use crate::tui::theme::Role;

/// Axis names and units of the objectives.
pub const AXES: [(&str, &str); 3] = [
    ("f1 energy", "W²s"),
    ("f2 tracking", "rad²s"),
    ("f3 drive train", "kg"),
];

/// Width of the id column: `e` and six digits (a million evaluations) fit.
const ID_WIDTH: u16 = 7;
/// The wide table's width besides its motors column: borders, highlight symbol, id, mark,
/// the four numbers and the spaces between the seven columns.
const WIDE_FIXED_WIDTH: u16 = 2 + 1 + ID_WIDTH + 2 + (9 + 9 + 6 + 7) + 6;
/// The widths of f1, f2, f3 and the worst margin (or violation): wide and compact table.
const WIDE_NUMBERS: [u16; 4] = [9, 9, 6, 7];
const COMPACT_NUMBERS: [u16; 4] = [7, 5, 5, 6];

/// The worst-case column's header in the wide table, and its widest name there.
const CASE_HEADER: &str = "case";
const CASE_NAME_WIDTH: u16 = 12;

/// How S1, S2 and the knee are marked on the plots and in the table.
pub const PICK_MARKS: [&str; 3] = ["1", "2", "K"];
/// How the selected design is marked on the plots.
pub const SELECTED_MARK: &str = "◆";
/// How an infeasible design is marked on the plots.
pub const INFEASIBLE_MARK: &str = "×";
/// How a pinned design is marked on the plots and in the table.
pub const PIN_MARK: &str = "P";

pub fn draw(frame: &mut Frame, app: &App, area: Rect) {
    let l = layout::front(area, app.shown_plot);
    status::draw(frame, app, l.status);
    for &(projection, rect) in &l.plots {
        plot(frame, app, projection, rect);
    }
    table(frame, app, l.table);
}

fn axis_title(objective: usize, scale: Option<Scale>) -> String {
    let (name, unit) = AXES[objective];
    let log = if scale.is_some_and(|s| s.log) {
        " log"
    } else {
        ""
    };
    format!(" {name} [{unit}]{log} ")
}

fn plot(frame: &mut Frame, app: &App, projection: usize, rect: Rect) {
    let (a, b) = PROJECTIONS[projection];
    let front = app.front.as_ref();
    let scale = |k: usize| front.map(|f| f.scales[k]);
    let block = pane(
        app,
        axis_title(b, scale(b)),
        app.front_focus == projection + 1,
    )
    .title_bottom(Line::from(axis_title(a, scale(a))).right_aligned());
    let inner = block.inner(rect);
    frame.render_widget(block, rect);
    let Some(front) = front else {
        let wait =
            Paragraph::new("waiting for the first generation...").style(style(app, Role::Dim));
        frame.render_widget(wait, inner);
        return;
    };
    let l = layout::plot(inner);
    axes(frame, app, &l, front.scales[a], front.scales[b]);
    scatter(frame, app, front, projection, l.canvas);
}

/// Tick labels at the centres of the first, middle and last rows and columns.
fn axes(frame: &mut Frame, app: &App, l: &PlotLayout, x: Scale, y: Scale) {
    let [y0, y1] = y.bounds();
    y_axis(frame, app, l, (y0, y1), |v| label(v, y));
    let dim = style(app, Role::Dim);
    frame.render_widget(
        Paragraph::new(x_ticks(l.canvas.width, x)).style(dim),
        l.x_ticks,
    );
}

/// The x tick row: left, middle and right labels under their columns, after the corner.
fn x_ticks(width: u16, x: Scale) -> String {
    let w = usize::from(width);
    let [x0, x1] = x.bounds();
    let at = |c: usize| label(x0 + (c as f64 + 0.5) / w as f64 * (x1 - x0), x);
    let (left, mid, right) = (at(0), at(w / 2), at(w.saturating_sub(1)));
    let mut row = format!("└{left}");
    let mid_start = (w / 2).saturating_sub(mid.len() / 2);
    if mid_start > row.chars().count() + 1 && mid_start + mid.len() + right.len() + 2 < w {
        row.push_str(&" ".repeat(mid_start + 1 - row.chars().count()));
        row.push_str(&mid);
    }
    let pad = (w + 1).saturating_sub(row.chars().count() + right.len());
    if pad >= 2 {
        row.push_str(&" ".repeat(pad));
        row.push_str(&right);
    }
    row
}

fn label(v: f64, scale: Scale) -> String {
    tick(if scale.log { 10f64.powf(v) } else { v })
}

fn scatter(frame: &mut Frame, app: &App, front: &Front, projection: usize, area: Rect) {
    let (a, b) = PROJECTIONS[projection];
    let at = |i: usize| (front.plot_value(i, a), front.plot_value(i, b));
    let point = |o: &[f64; 3]| (front.scales[a].to_plot(o[a]), front.scales[b].to_plot(o[b]));
    let shown = &front.order;
    let feasible: Vec<(f64, f64)> = shown
        .iter()
        .copied()
        .filter(|&i| front.entries[i].feasible)
        .map(at)
        .collect();
    let infeasible: Vec<(f64, f64)> = shown
        .iter()
        .copied()
        .filter(|&i| !front.entries[i].feasible)
        .map(at)
        .collect();
    let p = front.picks;
    let mut marks: Vec<((f64, f64), &'static str, Role)> = [p.s1, p.s2, p.knee]
        .into_iter()
        .zip(PICK_MARKS)
        .filter_map(|(i, mark)| Some((at(i?), mark, Role::Pick)))
        .collect();
    // Pins where they are now, or where they were last when off the front; a pin the
    // filter hides stays hidden.
    for pin in &app.pins {
        let entry = front
            .find(pin.number())
            .map_or(&pin.entry, |i| &front.entries[i]);
        if front.filter.passes(entry) {
            marks.push((point(&entry.objectives), PIN_MARK, Role::Focus));
        }
    }
    // Drawn last, so that the selection is never hidden under another mark; off the front
    // it is drawn where it was last.
    if let Some(e) = app.selected_entry() {
        marks.push((point(&e.objectives), SELECTED_MARK, Role::Selected));
    }
    let theme = app.theme;
    let canvas = Canvas::default()
        .marker(app.marker)
        .x_bounds(front.scales[a].bounds())
        .y_bounds(front.scales[b].bounds())
        .paint(move |ctx| {
            ctx.draw(&Points {
                coords: &feasible,
                color: theme.color(Role::Feasible),
            });
            for &(x, y) in &infeasible {
                ctx.print(
                    x,
                    y,
                    Span::styled(INFEASIBLE_MARK, theme.style(Role::Infeasible)),
                );
            }
            for &((x, y), mark, role) in &marks {
                ctx.print(x, y, Span::styled(mark, theme.style(role)));
            }
        });
    frame.render_widget(canvas, area);
}

fn table(frame: &mut Frame, app: &App, rect: Rect) {
    let focused = app.front_focus == 0;
    let Some(front) = &app.front else {
        frame.render_widget(pane(app, " Front ", focused), rect);
        return;
    };
    let title = if front.no_feasible {
        Line::styled(
            format!(
                " Least infeasible · gen {} · {} designs ",
                front.generation,
                front.entries.len()
            ),
            style(app, Role::Bad),
        )
    } else {
        Line::from(format!(
            " Front · gen {} · {} designs ",
            front.generation,
            front.entries.len()
        ))
    };
    let wide = rect.width > layout::COMPACT_TABLE_WIDTH;
    let title = if front.filter.is_empty() {
        title
    } else {
        let shown = format!(
            " {} of {} shown by the filter ",
            front.order.len(),
            front.entries.len()
        );
        let mut spans = title.spans;
        spans.push(Span::styled(shown, style(app, Role::Warn)));
        Line::from(spans)
    };
    let visible = usize::from(layout::table_body(rect).height);
    let selected = app.selected_row();
    let offset = layout::table_offset(selected.unwrap_or(0), visible, front.order.len());
    let case = case_width(app, wide);
    // Full motor ids where they fit the wide table (the paper's three do), else short ones.
    let room = usize::from(
        rect.width
            .saturating_sub(WIDE_FIXED_WIDTH + case.map_or(0, |w| w + 1)),
    );
    let full_ids = wide
        && front.order[offset..]
            .iter()
            .take(visible)
            .all(|&i| motor_ids(app, &front.entries[i].x).chars().count() <= room);
    let rows: Vec<Row> = front.order[offset..]
        .iter()
        .take(visible)
        .map(|&i| table_row(app, front, i, wide, full_ids, case.is_some()))
        .collect();
    let mut state = TableState::default().with_selected(selected.map(|s| s - offset));
    let id_width = front.order[offset..]
        .iter()
        .take(visible)
        .map(|&i| id_label(front.entries[i].id).len() as u16)
        .fold(3, u16::max);
    let table = Table::new(rows, widths(wide, id_width, case))
        .header(header(front, wide, case.is_some()).style(style(app, Role::Title)))
        .block(pane(app, title, focused))
        .row_highlight_style(style(app, Role::Selected))
        .highlight_symbol("▶");
    frame.render_stateful_widget(table, rect, &mut state);
}

/// The width of the worst-case column, shown only when the scenario has `[[cases]]` (so the
/// paper's table keeps its columns): the longest case name in the wide table (at most
/// [`CASE_NAME_WIDTH`]), the case's number in the compact one.
fn case_width(app: &App, wide: bool) -> Option<u16> {
    let cases = &app.loaded.scenario.cases;
    if cases.is_empty() {
        return None;
    }
    Some(if wide {
        cases
            .iter()
            .map(|c| c.name.chars().count() as u16)
            .fold(CASE_HEADER.len() as u16, u16::max)
            .min(CASE_NAME_WIDTH)
    } else {
        cases.len().to_string().len().max(1) as u16
    })
}

/// The worst case's name (wide table, cut to the column) or 1-based number (compact), as
/// the design view's `c` key counts the cases.
fn case_cell(app: &App, label: u32, wide: bool) -> String {
    let cases = &app.loaded.scenario.cases;
    let Some(case) = cases.get(label as usize) else {
        return "?".to_string();
    };
    if wide {
        case.name
            .chars()
            .take(usize::from(CASE_NAME_WIDTH))
            .collect()
    } else {
        (label + 1).to_string()
    }
}

/// Column widths; the compact table (80x24) gives the motors every column it can spare: ids
/// as wide as the longest shown, objectives without units, the weight to one decimal.
fn widths(wide: bool, id_width: u16, case: Option<u16>) -> Vec<Constraint> {
    let id = if wide { ID_WIDTH } else { id_width };
    let mut w = vec![Constraint::Length(id), Constraint::Length(2)];
    w.extend(number_widths(wide).map(Constraint::Length));
    w.extend(case.map(Constraint::Length));
    w.push(Constraint::Fill(1));
    w
}

fn number_widths(wide: bool) -> [u16; 4] {
    if wide {
        WIDE_NUMBERS
    } else {
        COMPACT_NUMBERS
    }
}

fn header(front: &Front, wide: bool, cases: bool) -> Row<'static> {
    let arrow = |column: Column| match (front.sort.column == column, front.sort.descending) {
        (false, _) => "",
        (true, false) => "▲",
        (true, true) => "▼",
    };
    let objective = |k: usize| {
        let (_, unit) = AXES[k];
        let unit = if wide {
            format!(" {unit}")
        } else {
            String::new()
        };
        format!("f{}{unit}{}", k + 1, arrow(Column::Objective(k)))
    };
    let last = if front.no_feasible {
        "violat."
    } else {
        "worst"
    };
    let mut cells = vec![
        format!("id{}", arrow(Column::Id)),
        String::new(),
        objective(0),
        objective(1),
        objective(2),
        format!("{last}{}", arrow(Column::WorstMargin)),
    ];
    if cases {
        cells.push(if wide { CASE_HEADER } else { "c" }.to_string());
    }
    cells.push("motors".to_string());
    Row::new(cells)
}

fn table_row(
    app: &App,
    front: &Front,
    i: usize,
    wide: bool,
    full_ids: bool,
    cases: bool,
) -> Row<'static> {
    let e = &front.entries[i];
    let p = front.picks;
    let mut mark = [p.s1, p.s2, p.knee]
        .iter()
        .zip(PICK_MARKS)
        .filter(|(pick, _)| **pick == Some(i))
        .map(|(_, m)| m)
        .collect::<String>();
    if app.is_pinned(e.id) {
        mark.insert_str(0, PIN_MARK);
    }
    let w = number_widths(wide).map(usize::from);
    let last = if e.feasible {
        signed(e.worst_margin)
    } else {
        num_within(e.violation, w[3])
    };
    let mut cells = vec![
        Cell::from(id_label(e.id)),
        Cell::from(Span::styled(mark, style(app, Role::Pick))),
        Cell::from(num_within(e.objectives[0], w[0])),
        Cell::from(num_within(e.objectives[1], w[1])),
        Cell::from(if wide {
            format!("{:.2}", e.objectives[2])
        } else {
            format!("{:.1}", e.objectives[2])
        }),
        Cell::from(last),
    ];
    if cases {
        cells.push(Cell::from(case_cell(app, e.label, wide)));
    }
    cells.push(Cell::from(if full_ids {
        motor_ids(app, &e.x)
    } else {
        short_motor_ids(app, &e.x)
    }));
    let role = if e.feasible {
        Role::Plain
    } else {
        Role::Infeasible
    };
    Row::new(cells).style(style(app, role))
}

/// Each motor by the shortest tail of its catalog id (`-` separated) that no other motor of
/// the catalog shares: `4150` for `abb-bsm100n-4150` when no other id ends so.
fn short_motor_ids(app: &App, x: &[f64]) -> String {
    let motors = &app.loaded.catalog.motors;
    let design = app.genes.design(x);
    let reducers = app.loaded.scenario.reducer_catalog.as_ref();
    design
        .motors
        .iter()
        .enumerate()
        .filter_map(|(k, &m)| motors.get(m).map(|m| (k, m.id.as_str())))
        .map(|(k, id)| {
            let short = short_id(motors, id);
            // a chosen reducer shows as its ratio: `4150/121`
            let chosen = design
                .reducer(k)
                .and_then(|i| reducers.and_then(|c| c.reducers.get(i)));
            match chosen {
                Some(r) => format!("{short}/{:.0}", r.ratio),
                None => short.to_string(),
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Each motor's catalog id, and a chosen reducer's id after it: `abb-bsm100n-4150+rv-42n`.
/// The shortest tail of catalog id `id` (`-` separated) that no other motor of `motors`
/// shares; the whole id when every tail is shared.
pub fn short_id<'a>(motors: &[Motor], id: &'a str) -> &'a str {
    let cuts = id.match_indices('-').map(|(i, _)| i + 1).rev();
    cuts.map(|i| &id[i..])
        .find(|tail| {
            motors
                .iter()
                .filter(|m| {
                    m.id.ends_with(tail)
                        && m.id.as_bytes().get(m.id.len() - tail.len() - 1) == Some(&b'-')
                })
                .count()
                == 1
        })
        .unwrap_or(id)
}

fn motor_ids(app: &App, x: &[f64]) -> String {
    let motors = &app.loaded.catalog.motors;
    let design = app.genes.design(x);
    let reducers = app.loaded.scenario.reducer_catalog.as_ref();
    design
        .motors
        .iter()
        .enumerate()
        .filter_map(|(k, &m)| motors.get(m).map(|m| (k, m.id.as_str())))
        .map(|(k, id)| {
            let chosen = design
                .reducer(k)
                .and_then(|i| reducers.and_then(|c| c.reducers.get(i)));
            match chosen {
                Some(r) => format!("{id}+{}", r.id),
                None => id.to_string(),
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}
