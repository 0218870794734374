//! The design view: motors, gains and objectives, the re-simulated signals of one joint, and
//! the constraint margins.

use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span, Text};
use ratatui::widgets::{Axis, Block, Cell, Chart, Dataset, GraphType, Paragraph, Row, Table, Tabs};
use ratatui::Frame;

use super::front::AXES;
use super::{num, pane, signed, status, style, tick};
use crate::design::decision::gain;
use crate::design::{Constraint as Limit, Margin, Outcome};
use crate::sim::trace::{JointSeries, Trace};
use crate::sim::RunEnd;
use crate::tui::app::{App, Inspect, SimState, DESIGN_PANES, TICK_SECONDS};
use crate::tui::layout::{self, is_wide};
use crate::tui::theme::Role;

/// Gain names and units, in the order of `GAIN_FAMILIES`.
const GAINS: [(&str, &str); 6] = [
    ("Kp,q", "V/A"),
    ("Kp,d", "V/A"),
    ("KI,q", "V/(A s)"),
    ("KI,d", "V/(A s)"),
    ("K1", "1/s²"),
    ("K2", "1/s"),
];
/// Width of the objectives box: label and two columns of numbers.
const OBJECTIVES_WIDTH: u16 = 32;
/// Width of a margin row's constraint name.
const LIMIT_NAME_WIDTH: u16 = 23;
/// A margin cell this wide also prints value / limit and unit.
const DETAILED_CELL_WIDTH: u16 = 30;
/// Room for the widest detailed margin text, e.g. `+0.027 1.6e-3/1.6e-3 rad`.
const DETAILED_TEXT_WIDTH: u16 = 24;
/// Margins below this are shown as a warning.
const THIN_MARGIN: f64 = 0.1;
const SPINNER: [&str; 4] = ["-", "\\", "|", "/"];

/// The named signals of one time plot.
type Series<'a> = Vec<(&'static str, &'a Vec<f64>)>;

pub fn draw(frame: &mut Frame, app: &App, area: Rect) {
    let l = layout::design(area, app.n_joints(), app.design_focus);
    status::draw(frame, app, l.status);
    let Some(inspect) = &app.inspect else {
        return;
    };
    if let Some(tabs) = l.tabs {
        let titles = DESIGN_PANES.iter().map(|p| format!(" {p} "));
        let t = Tabs::new(titles)
            .select(app.design_focus)
            .style(style(app, Role::Dim))
            .highlight_style(style(app, Role::Focus));
        frame.render_widget(t, tabs);
    }
    let [summary, signals, margins] = l.panes;
    if let Some(r) = summary {
        draw_summary(frame, app, inspect, r, is_wide(area));
    }
    if let Some(r) = signals {
        draw_signals(frame, app, inspect, r);
    }
    if let Some(r) = margins {
        draw_margins(frame, app, inspect, r);
    }
}

fn focused(app: &App, pane: usize) -> bool {
    app.design_focus == pane
}

fn draw_summary(frame: &mut Frame, app: &App, inspect: &Inspect, area: Rect, wide: bool) {
    let n = app.n_joints() as u16;
    let gains_width = 13 + 11 * n;
    let (motors, gains, objectives) = if wide {
        let [m, g, o] = Layout::horizontal([
            Constraint::Fill(1),
            Constraint::Length(gains_width),
            Constraint::Length(OBJECTIVES_WIDTH),
        ])
        .areas(area);
        (m, g, o)
    } else {
        let [m, rest] =
            Layout::vertical([Constraint::Length(2 * n + 2), Constraint::Fill(1)]).areas(area);
        let [g, o] =
            Layout::horizontal([Constraint::Length(gains_width), Constraint::Fill(1)]).areas(rest);
        (m, g, o)
    };
    let title = format!(
        " Design {} · gen {} ",
        crate::design::front::id_label(inspect.id),
        inspect.generation
    );
    let block = pane(app, title, focused(app, 0));
    frame.render_widget(motor_table(app, inspect).block(block), motors);
    frame.render_widget(gain_table(app, inspect).block(plain(app, " Gains ")), gains);
    let obj = Paragraph::new(objective_lines(app, inspect)).block(plain(app, " Objectives "));
    frame.render_widget(obj, objectives);
}

fn plain<'a>(app: &App, title: &'a str) -> Block<'a> {
    pane(app, title, false)
}

/// Two lines per joint: the catalog id with the mass, then brand and model.
fn motor_table(app: &App, inspect: &Inspect) -> Table<'static> {
    let catalog = &app.loaded.catalog.motors;
    let rows = inspect.design.motors.iter().enumerate().map(|(k, &m)| {
        let joint = Cell::from(format!("J{}", k + 1)).style(style(app, Role::Title));
        let cells = match catalog.get(m) {
            Some(m) => vec![
                joint,
                Cell::from(Text::from(vec![
                    Line::raw(m.id.clone()),
                    Line::styled(format!("{} {}", m.brand, m.model), style(app, Role::Dim)),
                ])),
                Cell::from(format!("{:.2} kg", m.mass)),
            ],
            None => vec![joint, Cell::from(format!("catalog #{m}?"))],
        };
        Row::new(cells).height(2)
    });
    let widths = [
        Constraint::Length(2),
        Constraint::Fill(1),
        Constraint::Length(9),
    ];
    Table::new(rows, widths)
}

fn gain_table(app: &App, inspect: &Inspect) -> Table<'static> {
    let g = &inspect.design.gains;
    let rows = GAINS.iter().enumerate().map(|(f, (name, unit))| {
        let mut cells = vec![name.to_string(), unit.to_string()];
        cells.extend(g.iter().map(|j| num(gain(j, f))));
        Row::new(cells)
    });
    let mut widths = vec![Constraint::Length(4), Constraint::Length(7)];
    widths.extend(g.iter().map(|_| Constraint::Length(10)));
    let mut header = vec![String::new(), String::new()];
    header.extend((1..=g.len()).map(|k| format!("J{k}")));
    Table::new(rows, widths).header(Row::new(header).style(style(app, Role::Title)))
}

fn objective_lines(app: &App, inspect: &Inspect) -> Vec<Line<'static>> {
    let sim = match &inspect.sim {
        SimState::Done(s) => Some(&s.outcome),
        _ => None,
    };
    let mut lines = vec![Line::styled(
        format!("{:<8}{:>10}{:>11}", "", "optimizer", "simulated"),
        style(app, Role::Title),
    )];
    let got = sim.map(|o| o.objectives.as_array());
    for (k, (name, unit)) in AXES.iter().enumerate() {
        let shown = got.map(|g| num(g[k])).unwrap_or_else(|| "...".into());
        let label = format!("{} {unit}", &name[..2]);
        lines.push(Line::raw(format!(
            "{label:<8}{:>10}{shown:>11}",
            num(inspect.entry.objectives[k])
        )));
    }
    match sim {
        Some(o) => lines.extend(verdict(app, o)),
        None => lines.push(Line::styled(progress(inspect), style(app, Role::Warn))),
    }
    lines
}

fn verdict(app: &App, o: &Outcome) -> [Line<'static>; 3] {
    let (text, role) = if o.feasible() {
        ("feasible", Role::Good)
    } else {
        ("infeasible", Role::Bad)
    };
    [
        Line::styled(text, style(app, role)),
        Line::raw(run_end(&o.end)),
        Line::raw(format!("worst margin {}", signed(worst_margin(o)))),
    ]
}

/// The smallest constraint margin, or the completion penalty when the run did not complete.
/// (A completed run's completion margin is 0, which would otherwise always be the worst.)
fn worst_margin(o: &Outcome) -> f64 {
    let worst = o
        .margins
        .iter()
        .map(|m| m.margin)
        .fold(f64::INFINITY, f64::min);
    if o.completion < 0.0 {
        worst.min(o.completion)
    } else {
        worst
    }
}

fn run_end(end: &RunEnd) -> String {
    match end {
        RunEnd::Completed => "completed".into(),
        RunEnd::Diverged { t } => format!("diverged at {t:.3} s"),
        RunEnd::StepLimit { t } => format!("step limit at {t:.3} s"),
    }
}

fn progress(inspect: &Inspect) -> String {
    match &inspect.sim {
        SimState::Running { ticks } => format!(
            "[{}] simulating, {:.1} s",
            SPINNER[*ticks as usize % SPINNER.len()],
            f64::from(*ticks) * TICK_SECONDS
        ),
        SimState::Failed(e) => format!("simulation failed: {e}"),
        SimState::Done(_) => String::new(),
    }
}

fn draw_signals(frame: &mut Frame, app: &App, inspect: &Inspect, area: Rect) {
    let title = format!(
        " Signals · joint J{} of {} (←/→) ",
        app.joint + 1,
        app.n_joints()
    );
    let block = pane(app, title, focused(app, 1));
    let inner = block.inner(area);
    frame.render_widget(block, area);
    let SimState::Done(sim) = &inspect.sim else {
        frame.render_widget(
            Paragraph::new(progress(inspect)).style(style(app, Role::Warn)),
            inner,
        );
        return;
    };
    let Some(joint) = sim.trace.joints.get(app.joint) else {
        return;
    };
    let [top, bottom] = Layout::vertical([Constraint::Ratio(1, 2); 2]).areas(inner);
    let [a, b] = Layout::horizontal([Constraint::Ratio(1, 2); 2]).areas(top);
    let [c, d] = Layout::horizontal([Constraint::Ratio(1, 2); 2]).areas(bottom);
    let t = &sim.trace.t;
    let charts: [(&str, Series, Rect); 4] = [
        ("rad", vec![("e", &joint.e)], a),
        ("A", vec![("i_q", &joint.iq), ("i_d", &joint.id)], b),
        ("V", phases(joint), c),
        ("N m", vec![("T_m", &joint.tm)], d),
    ];
    for (unit, series, rect) in charts {
        time_chart(frame, app, &sim.trace, t, unit, &series, rect);
    }
}

fn phases(j: &JointSeries) -> Series<'_> {
    vec![
        ("v_a", &j.v_abc[0]),
        ("v_b", &j.v_abc[1]),
        ("v_c", &j.v_abc[2]),
    ]
}

fn time_chart(
    frame: &mut Frame,
    app: &App,
    trace: &Trace,
    t: &[f64],
    unit: &str,
    series: &[(&str, &Vec<f64>)],
    area: Rect,
) {
    let data: Vec<Vec<(f64, f64)>> = series
        .iter()
        .map(|(_, v)| t.iter().copied().zip(v.iter().copied()).collect())
        .collect();
    let (lo, hi) = value_range(series.iter().flat_map(|(_, v)| v.iter().copied()));
    let datasets = series
        .iter()
        .zip(&data)
        .enumerate()
        .map(|(i, ((name, _), points))| {
            Dataset::default()
                .name(name.to_string())
                .marker(app.marker)
                .graph_type(GraphType::Line)
                .style(style(app, Role::Series(i as u8)))
                .data(points)
        })
        .collect();
    let end = trace
        .t
        .last()
        .copied()
        .unwrap_or(1.0)
        .max(f64::MIN_POSITIVE);
    let x = Axis::default()
        .bounds([0.0, end])
        .labels([
            "0 s".to_string(),
            format!("{} s", tick(end / 2.0)),
            format!("{} s", tick(end)),
        ])
        .style(style(app, Role::Dim));
    let y = Axis::default()
        .bounds([lo, hi])
        .labels([tick(lo), tick(0.5 * (lo + hi)), tick(hi)])
        .style(style(app, Role::Dim));
    // The series names, each in its line's style, stand in for a legend, which would cover
    // the lines in a small chart.
    let mut title = vec![Span::raw(" ")];
    for (i, (name, _)) in series.iter().enumerate() {
        title.push(Span::styled(
            name.to_string(),
            style(app, Role::Series(i as u8)),
        ));
        title.push(Span::raw(" "));
    }
    title.push(Span::styled(format!("[{unit}] "), style(app, Role::Title)));
    let block = Block::bordered()
        .border_style(style(app, Role::Dim))
        .title(Line::from(title));
    let chart = Chart::new(datasets)
        .block(block)
        .x_axis(x)
        .y_axis(y)
        .legend_position(None);
    frame.render_widget(chart, area);
}

/// The values' range, widened when flat so that a constant signal still draws.
fn value_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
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

fn draw_margins(frame: &mut Frame, app: &App, inspect: &Inspect, area: Rect) {
    let SimState::Done(sim) = &inspect.sim else {
        let block = pane(app, " Margins ", focused(app, 2));
        let inner = block.inner(area);
        frame.render_widget(block, area);
        frame.render_widget(
            Paragraph::new(progress(inspect)).style(style(app, Role::Warn)),
            inner,
        );
        return;
    };
    let o = &sim.outcome;
    let mut title = vec![Span::raw(" Margins (limit - value) / limit · ")];
    title.push(match o.end {
        RunEnd::Completed => Span::styled("completed ", style(app, Role::Good)),
        _ => Span::styled(format!("{} ", run_end(&o.end)), style(app, Role::Bad)),
    });
    let block = pane(app, Line::from(title), focused(app, 2));
    let inner = block.inner(area);
    frame.render_widget(block, area);
    let n = app.n_joints();
    let mut columns = vec![Constraint::Length(LIMIT_NAME_WIDTH)];
    columns.extend((0..n).map(|_| Constraint::Ratio(1, n as u32)));
    let rows = Layout::vertical(vec![Constraint::Length(1); Limit::ALL.len() + 1]).split(inner);
    let header = Layout::horizontal(columns.clone())
        .spacing(1)
        .split(rows[0]);
    frame.render_widget(
        Paragraph::new("constraint (eq.)").style(style(app, Role::Title)),
        header[0],
    );
    for k in 0..n {
        frame.render_widget(
            Paragraph::new(format!("J{}", k + 1))
                .centered()
                .style(style(app, Role::Title)),
            header[k + 1],
        );
    }
    for (c, row) in Limit::ALL.iter().zip(rows.iter().skip(1)) {
        let cells = Layout::horizontal(columns.clone()).spacing(1).split(*row);
        frame.render_widget(
            Paragraph::new(format!("{} {}", c.key(), c.equation())),
            cells[0],
        );
        for k in 0..n {
            if let Some(m) = o
                .margins
                .iter()
                .find(|m| m.constraint == *c && m.joint == k)
            {
                margin_cell(frame, app, m, cells[k + 1]);
            }
        }
    }
}

/// A bar `ratio` (0..=1) of `width` cells long, to an eighth of a cell. (ratatui's `Gauge`
/// blanks the cell under its label even when the label is empty.)
fn gauge(ratio: f64, width: u16) -> String {
    const EIGHTHS: [&str; 8] = ["", "▏", "▎", "▍", "▌", "▋", "▊", "▉"];
    let eighths = (ratio * f64::from(width) * 8.0).round() as usize;
    let mut bar = "█".repeat(eighths / 8);
    bar.push_str(EIGHTHS[eighths % 8]);
    bar
}

/// A bar of the margin clamped to 0..1 (a violated constraint shows an empty bar), then the
/// margin itself and, where there is room, value / limit.
fn margin_cell(frame: &mut Frame, app: &App, m: &Margin, area: Rect) {
    let role = if m.margin < 0.0 {
        Role::Bad
    } else if m.margin < THIN_MARGIN {
        Role::Warn
    } else {
        Role::Good
    };
    let detailed = area.width >= DETAILED_CELL_WIDTH;
    let text = if detailed {
        format!(
            "{} {}/{} {}",
            signed(m.margin),
            tick(m.value),
            tick(m.limit),
            m.constraint.unit()
        )
    } else {
        signed(m.margin)
    };
    let text_width = if detailed { DETAILED_TEXT_WIDTH } else { 7 };
    let [bar, label] = Layout::horizontal([Constraint::Fill(1), Constraint::Length(text_width)])
        .spacing(1)
        .areas(area);
    let gauge = Paragraph::new(gauge(m.margin.clamp(0.0, 1.0), bar.width)).style(style(app, role));
    frame.render_widget(gauge, bar);
    let label_role = if m.margin < 0.0 {
        Role::Bad
    } else {
        Role::Plain
    };
    frame.render_widget(Paragraph::new(text).style(style(app, label_role)), label);
}
