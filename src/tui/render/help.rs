//! The help overlay: every key, by where it works, and what the plot marks mean.

use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Clear, Paragraph};
use ratatui::Frame;

use super::front::{INFEASIBLE_MARK, PICK_MARKS, PIN_MARK, SELECTED_MARK};
use super::{pane, style};
use crate::tui::app::App;
use crate::tui::layout;
use crate::tui::theme::Role;

/// (keys, what they do); a key of "" starts a section named by the description.
pub const KEYS: &[(&str, &str)] = &[
    ("", "Anywhere"),
    (
        "?",
        "this help (↑↓ PgUp PgDn scroll it, any other key closes it)",
    ),
    (
        "q  Ctrl-C",
        "quit, saving the run (asks if unsaved; Ctrl-C twice forces)",
    ),
    ("space", "pause / resume the optimizer"),
    ("r", "restart with the next seed, in a new run directory"),
    (
        "e",
        "export the selected design as TOML (edit the path, Enter)",
    ),
    ("Tab  S-Tab", "next / previous pane"),
    ("m", "toggle mouse capture (off: the terminal selects text)"),
    ("", "Front view"),
    (
        "↑↓  j k",
        "table: previous / next row; plot: along its y axis",
    ),
    ("←→  h l", "plot: along its x axis"),
    ("PgUp PgDn g G", "table: page up / down, first / last row"),
    (
        "1 2 3 4 i",
        "sort by f1 / f2 / f3 / worst margin / id (again: reverse)",
    ),
    ("b  B", "pin or unpin the selected design / list the pins"),
    (
        "f  x",
        "filter: caps on f1 f2 f3, a minimum worst margin / clear it",
    ),
    (
        "s  t  n",
        "select S1 (least energy) / S2 (least tracking) / knee",
    ),
    ("Enter", "open the selected design (re-simulates it)"),
    (
        "c",
        "compare the pins, or the selection with S1, S2 and the knee",
    ),
    ("click", "select the nearest design or the clicked row"),
    ("", "Design and compare views"),
    ("←→  h l", "previous / next joint's signals"),
    ("c", "next load case (margins and signals), with several"),
    (
        "↑↓ j k  z",
        "select a plot, z: it full height (compare sheet: scroll)",
    ),
    ("+ -  [ ]  0", "time window: zoom in / out, pan, whole run"),
    ("v", "time plots / torque-speed plane"),
    ("Esc  Backspace", "back to the front"),
];

/// Draws the keys over the view, unwrapped (each line fits 78 columns), scrolled by
/// `app.help_scroll` where the terminal is shorter than the list.
pub fn draw(frame: &mut Frame, app: &App, area: Rect) {
    let key_style = style(app, Role::Focus);
    let mut lines: Vec<Line> = KEYS
        .iter()
        .map(|&(keys, what)| {
            if keys.is_empty() {
                Line::styled(what, style(app, Role::Title))
            } else {
                Line::from(vec![
                    Span::styled(format!("  {keys:<15}"), key_style),
                    Span::raw(what),
                ])
            }
        })
        .collect();
    // Only a scenario with catalog reducers has a reducer output to show.
    if super::design::chooses_reducers(app) {
        let after_v = KEYS
            .iter()
            .position(|(k, _)| *k == "v")
            .map_or(lines.len(), |i| i + 1);
        lines.insert(
            after_v,
            Line::from(vec![
                Span::styled(format!("  {:<15}", "o"), key_style),
                Span::raw("torque-speed plane at the motor / at the reducer output"),
            ]),
        );
    }
    lines.push(Line::raw(""));
    lines.push(Line::styled(
        format!(
            "Plots: {} S1, {} S2, {} knee (nearest the ideal point, objectives scaled 0..1),",
            PICK_MARKS[0], PICK_MARKS[1], PICK_MARKS[2]
        ),
        style(app, Role::Dim),
    ));
    lines.push(Line::styled(
        format!("       {SELECTED_MARK} selected, {PIN_MARK} pinned, {INFEASIBLE_MARK} infeasible"),
        style(app, Role::Dim),
    ));
    let rect = layout::centered(area, 80, lines.len() as u16 + 2);
    let shown = rect.height.saturating_sub(2);
    let hidden = (lines.len() as u16).saturating_sub(shown);
    let scroll = app.help_scroll.min(hidden);
    let title = if hidden > 0 {
        format!(
            " Keys · {}-{} of {} · ↑↓ scroll ",
            scroll + 1,
            scroll + shown,
            lines.len()
        )
    } else {
        " Keys ".to_string()
    };
    frame.render_widget(Clear, rect);
    let help = Paragraph::new(lines)
        .scroll((scroll, 0))
        .block(pane(app, title, true));
    frame.render_widget(help, rect);
}
