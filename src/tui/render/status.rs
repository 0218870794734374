//! The two status rows: run progress with the hypervolume trend, then a message, the export
//! prompt or key hints.

use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Sparkline};
use ratatui::Frame;

use super::{num, style};
use crate::design::front::id_label;
use crate::tui::app::{App, Confirm, RunState, View};
use crate::tui::front::Filter;
use crate::tui::theme::Role;

/// Resolution of the sparkline's bars.
const SPARK_SCALE: f64 = 1000.0;

pub fn draw(frame: &mut Frame, app: &App, area: Rect) {
    let [top, bottom] = Layout::vertical([Constraint::Length(1); 2]).areas(area);
    let state = state_label(app);
    let spark_width = if area.width >= 100 { 24 } else { 6 };
    let [stats, spark, state_area] = Layout::horizontal([
        Constraint::Fill(1),
        Constraint::Length(spark_width),
        Constraint::Length(state.width() as u16 + 1),
    ])
    .areas(top);
    frame.render_widget(Paragraph::new(stats_line(app, area.width)), stats);
    frame.render_widget(sparkline(app, spark.width), spark);
    frame.render_widget(Paragraph::new(state).right_aligned(), state_area);
    frame.render_widget(Paragraph::new(second_line(app)), bottom);
}

fn stats_line(app: &App, width: u16) -> Line<'static> {
    let r = &app.run;
    let sep = || Span::styled(" · ", style(app, Role::Dim));
    let gen = match r.generation {
        Some(g) => format!("gen {g}/{}", app.generations),
        None => format!("gen -/{}", app.generations),
    };
    let unit = if width >= 100 { "eval/s" } else { "ev/s" };
    let rate = match r.rate {
        Some(v) => format!("{v:.0} {unit}"),
        None => format!("- {unit}"),
    };
    let hv = match r.hypervolume.last() {
        Some(v) => format!("HV {v:.4}"),
        None => "HV -".into(),
    };
    let feasible = if width >= 100 {
        format!("feasible {}/{}", r.feasible, app.population)
    } else {
        format!("feas {}/{}", r.feasible, app.population)
    };
    let bold = style(app, Role::Title);
    Line::from(vec![
        Span::raw(" "),
        Span::styled(gen, bold),
        sep(),
        Span::raw(rate),
        sep(),
        Span::raw(feasible),
        sep(),
        Span::raw(hv),
        Span::raw(" "),
    ])
}

/// The hypervolume history, newest on the right, scaled to its own maximum.
fn sparkline(app: &App, width: u16) -> Sparkline<'static> {
    let h = &app.run.hypervolume;
    let recent = &h[h.len().saturating_sub(usize::from(width))..];
    let top = recent.iter().copied().fold(0.0, f64::max);
    let bars: Vec<u64> = recent
        .iter()
        .map(|v| {
            if top > 0.0 {
                (v / top * SPARK_SCALE) as u64
            } else {
                0
            }
        })
        .collect();
    Sparkline::default()
        .data(bars)
        .max(SPARK_SCALE as u64)
        .style(style(app, Role::Feasible))
}

/// The run state; while running without a feasible design, that is what it says instead.
fn state_label(app: &App) -> Line<'static> {
    let no_feasible = app.front.as_ref().is_some_and(|f| f.no_feasible);
    let browsing = app.browse.as_ref().map(|b| b.follow);
    let (text, role) = match app.run.state {
        RunState::Running if browsing == Some(true) => ("following", Role::Good),
        RunState::Running if browsing == Some(false) => ("browsing", Role::Title),
        RunState::Running if no_feasible => ("no feasible design yet", Role::Bad),
        RunState::Starting => ("starting", Role::Warn),
        RunState::Running => ("running", Role::Good),
        RunState::Paused => ("paused", Role::Warn),
        RunState::Finished => ("finished", Role::Title),
        RunState::Failed => ("failed", Role::Bad),
    };
    let mut spans = vec![Span::styled(text, style(app, role)), Span::raw(" ")];
    // Mouse capture takes text selection away from the terminal: say so while it is on.
    if app.mouse {
        spans.insert(0, Span::styled("mouse · ", style(app, Role::Warn)));
    }
    Line::from(spans)
}

fn second_line(app: &App) -> Line<'static> {
    if let Some(confirm) = app.confirm {
        let what = match confirm {
            Confirm::Quit => "quit",
            Confirm::Restart => "restart",
        };
        let saved = match app.saved {
            Some(g) => format!("saved at gen {g}"),
            None => "not saved yet".into(),
        };
        return Line::from(vec![
            Span::styled(
                format!(" unsaved generations ({saved}): "),
                style(app, Role::Warn),
            ),
            Span::raw(format!(
                "y save and {what} · n {what} without saving · Esc stay"
            )),
        ]);
    }
    if let Some(p) = app.prompt.as_ref().filter(|p| p.confirm_overwrite) {
        return Line::from(vec![
            Span::styled(
                format!(" {} exists: replace it? ", p.path),
                style(app, Role::Warn),
            ),
            Span::styled("y replaces · n edits the path", style(app, Role::Dim)),
        ]);
    }
    if let Some(p) = &app.prompt {
        return Line::from(vec![
            Span::styled(" export to: ", style(app, Role::Title)),
            Span::raw(p.path.clone()),
            Span::styled("█", style(app, Role::Focus)),
            Span::styled("  Enter writes · Esc cancels", style(app, Role::Dim)),
        ]);
    }
    if let Some(err) = &app.run.error {
        return Line::styled(format!(" run failed: {err}"), style(app, Role::Bad));
    }
    if let Some(m) = &app.message {
        let role = if m.error { Role::Bad } else { Role::Good };
        return Line::styled(format!(" {}", m.text), style(app, role));
    }
    let s = &app.loaded.scenario;
    let mut line = vec![
        Span::styled(" ? help · q quit · ", style(app, Role::Dim)),
        Span::styled(
            format!("{} · seed {}", s.name, app.run.seed),
            style(app, Role::Dim),
        ),
    ];
    if !app.pins.is_empty() {
        line.push(Span::styled(
            format!(" · {} pins", app.pins.len()),
            style(app, Role::Dim),
        ));
    }
    if !app.filter.is_empty() {
        line.push(Span::styled(
            format!(" · filter {} (x clears)", filter_label(&app.filter)),
            style(app, Role::Warn),
        ));
    }
    if let Some(sel) = app.selection.as_ref().filter(|_| app.view == View::Front) {
        let e = &sel.entry;
        let pin = if app.is_pinned(e.id) { " pinned" } else { "" };
        line.push(Span::raw(format!(
            " ·{pin} {} ({}, {}, {})",
            id_label(e.id),
            num(e.objectives[0]),
            num(e.objectives[1]),
            num(e.objectives[2])
        )));
        if let Some(gen) = sel.off_since {
            line.push(Span::styled(
                format!(" off the front since gen {gen}"),
                style(app, Role::Warn),
            ));
        }
    }
    Line::from(line)
}

/// The filter as the status line shows it: `f1≤2e6 f3≤90 m≥0.05`.
pub fn filter_label(f: &Filter) -> String {
    let mut parts: Vec<String> = f
        .max
        .iter()
        .enumerate()
        .filter_map(|(k, cap)| cap.map(|c| format!("f{}≤{}", k + 1, num(c))))
        .collect();
    if let Some(m) = f.min_margin {
        parts.push(format!("margin≥{}", num(m)));
    }
    parts.join(" ")
}
