//! The filter dialog (`f`) over the front view.

use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Clear, Paragraph};
use ratatui::Frame;

use super::{pane, style};
use crate::tui::app::App;
use crate::tui::filter::FIELDS;
use crate::tui::layout;
use crate::tui::theme::Role;

pub fn draw(frame: &mut Frame, app: &App, area: Rect) {
    let Some(dialog) = &app.filter_dialog else {
        return;
    };
    let rect = layout::centered(area, 52, FIELDS.len() as u16 + 6);
    let mut lines: Vec<Line> = FIELDS
        .iter()
        .zip(&dialog.fields)
        .enumerate()
        .map(|(k, (label, text))| {
            let focused = k == dialog.focus;
            let mut spans = vec![
                Span::styled(format!(" {label:<22}"), style(app, Role::Title)),
                Span::raw(text.clone()),
            ];
            if focused {
                spans.push(Span::styled("█", style(app, Role::Focus)));
            }
            Line::from(spans)
        })
        .collect();
    lines.push(Line::raw(""));
    lines.push(match &dialog.error {
        Some(e) => Line::styled(format!(" {e}"), style(app, Role::Bad)),
        None => Line::styled(" blank: no bound · e.g. 90 or 2.5e6", style(app, Role::Dim)),
    });
    lines.push(Line::styled(
        " Tab next · Enter applies · Esc cancels · x clears",
        style(app, Role::Dim),
    ));
    frame.render_widget(Clear, rect);
    frame.render_widget(
        Paragraph::new(lines).block(pane(app, " Filter ", true)),
        rect,
    );
}
