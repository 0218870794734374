//! The pins list (`B`): every pinned design with its objectives, worst margin and motors,
//! whether it is still on the front, and the keys that select, open or unpin it.

use ratatui::layout::{Constraint, Rect};
use ratatui::text::Line;
use ratatui::widgets::{Cell, Clear, Row, Table, TableState};
use ratatui::Frame;

use super::{num, pane, signed, style};
use crate::tui::app::App;
use crate::tui::layout;
use crate::tui::theme::Role;

pub fn draw(frame: &mut Frame, app: &App, area: Rect) {
    let Some(at) = app.pin_list else { return };
    let width = area.width.saturating_sub(4).min(110);
    let height = (app.pins.len() as u16 + 4).min(area.height.saturating_sub(2));
    let rect = layout::centered(area, width, height);
    let wide = width >= 90;
    let front = app.front.as_ref();
    let rows: Vec<Row> = app
        .pins
        .iter()
        .map(|p| {
            let on_front = front.is_some_and(|f| f.find(p.number()).is_some());
            let worst = p
                .margins
                .iter()
                .map(|&(_, m)| m)
                .fold(f64::INFINITY, f64::min);
            let mut cells = vec![
                Cell::from(p.id.clone()),
                Cell::from(if on_front { "front" } else { "off" }),
                Cell::from(num(p.objectives[0])),
                Cell::from(num(p.objectives[1])),
                Cell::from(format!("{:.2}", p.objectives[2])),
                Cell::from(signed(worst)),
            ];
            if wide {
                cells.push(Cell::from(p.motors.join(" ")));
            }
            Row::new(cells)
        })
        .collect();
    let mut widths = [7, 5, 9, 9, 7, 7].map(Constraint::Length).to_vec();
    let mut header = vec!["id", "now", "f1 W²s", "f2 rad²s", "f3 kg", "worst"];
    if wide {
        widths.push(Constraint::Fill(1));
        header.push("motors");
    }
    let title = Line::from(" Pins · Enter selects · o opens · b unpins · Esc closes ");
    let table = Table::new(rows, widths)
        .header(Row::new(header).style(style(app, Role::Title)))
        .block(pane(app, title, true))
        .row_highlight_style(style(app, Role::Selected))
        .highlight_symbol("▶");
    let mut state = TableState::default().with_selected(Some(at));
    frame.render_widget(Clear, rect);
    frame.render_stateful_widget(table, rect, &mut state);
}
