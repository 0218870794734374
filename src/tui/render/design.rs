//! The design view: motors, gains and objectives, the re-simulated signals of one joint, and
//! the constraint margins.

use std::ops::Range;

use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span, Text};
use ratatui::widgets::{Block, Cell, Paragraph, Row, Table, Tabs};
use ratatui::Frame;

use super::front::AXES;
use super::joint_page;
use super::plot::{time_plot, Curve, Limit as PlotLimit, TimePlot};
use super::{num, pane, signed, status, style, tick, torque_speed};
use crate::design::decision::gain;
use crate::design::{Constraint as Limit, Design, Margin, Outcome};
use crate::scenario::CatalogReducer;
use crate::sim::RunEnd;
use crate::tui::app::{App, Inspect, SimState, DESIGN_PANES, TICK_SECONDS};
use crate::tui::event::Simulation;
use crate::tui::layout::{self, is_wide};
use crate::tui::margins::margin_rows;
use crate::tui::signals::Content;
use crate::tui::theme::Role;

/// Gain names and units, in the order of `GAIN_FAMILIES`.
pub const GAINS: [(&str, &str); 6] = [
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
pub const THIN_MARGIN: f64 = 0.1;
const SPINNER: [&str; 4] = ["-", "\\", "|", "/"];
/// The motors column keeps at least this width when the gains table pages (wide layout).
const MOTORS_MIN_WIDTH: u16 = 30;
/// A margin cell keeps at least this width (bar and signed margin) when the table pages.
const MARGIN_MIN_CELL_WIDTH: u16 = 12;

pub fn draw(frame: &mut Frame, app: &App, area: Rect) {
    let Some(inspect) = &app.inspect else {
        let l = layout::design(area, app.n_joints(), Limit::ALL.len(), 0, false);
        status::draw(frame, app, l.status);
        return;
    };
    let margin_count = match &inspect.sim {
        SimState::Done(sim) => margin_rows(&shown(app, sim).outcome.margins).len(),
        _ => Limit::ALL.len(),
    };
    let l = layout::design(
        area,
        app.n_joints(),
        margin_count,
        app.design_focus,
        app.signals.full,
    );
    status::draw(frame, app, l.status);
    if let Some(tabs) = l.tabs {
        pane_tabs(frame, app, &DESIGN_PANES, app.design_focus, tabs);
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

/// A view's pane names as tabs, the focused one highlighted.
pub fn pane_tabs(frame: &mut Frame, app: &App, panes: &[&str], focus: usize, area: Rect) {
    let titles = panes.iter().map(|p| format!(" {p} "));
    let t = Tabs::new(titles)
        .select(focus)
        .style(style(app, Role::Dim))
        .highlight_style(style(app, Role::Focus));
    frame.render_widget(t, area);
}

fn focused(app: &App, pane: usize) -> bool {
    app.design_focus == pane
}

fn draw_summary(frame: &mut Frame, app: &App, inspect: &Inspect, area: Rect, wide: bool) {
    let n = app.n_joints();
    let beside = if wide { MOTORS_MIN_WIDTH } else { 0 };
    let gains_room = joint_page::room(area.width.saturating_sub(OBJECTIVES_WIDTH + beside), 13, 11);
    let shown = joint_page::window(n, app.joint, gains_room);
    let gains_width = 13 + 11 * shown.len() as u16;
    let (motors, gains, objectives) = if wide {
        let [m, g, o] = Layout::horizontal([
            Constraint::Fill(1),
            Constraint::Length(gains_width),
            Constraint::Length(OBJECTIVES_WIDTH),
        ])
        .areas(area);
        (m, g, o)
    } else {
        let motor_rows = 2 * shown.len() as u16 + 2;
        let [m, rest] =
            Layout::vertical([Constraint::Length(motor_rows), Constraint::Fill(1)]).areas(area);
        let [g, o] =
            Layout::horizontal([Constraint::Length(gains_width), Constraint::Fill(1)]).areas(rest);
        (m, g, o)
    };
    // Two lines per motor when they fit, else one; a page of joints when even that does not.
    let motor_rows = usize::from(motors.height.saturating_sub(2));
    let two_lines = 2 * n <= motor_rows || motor_rows < 2;
    let per_row = if two_lines { 2 } else { 1 };
    let motors_shown = joint_page::window(n, app.joint, motor_rows / per_row);
    let title = format!(
        " Design {} · gen {}{} ",
        crate::design::front::id_label(inspect.id),
        inspect.generation,
        joint_page::note(&motors_shown, n)
    );
    let block = pane(app, title, focused(app, 0));
    let table = motor_table(app, inspect, motors_shown, two_lines);
    frame.render_widget(table.block(block), motors);
    let gains_title = format!(" Gains{} ", joint_page::note(&shown, n));
    let table = gain_table(app, inspect, shown);
    frame.render_widget(table.block(plain(app, &gains_title)), gains);
    let obj = Paragraph::new(objective_lines(app, inspect)).block(plain(app, " Objectives "));
    frame.render_widget(obj, objectives);
}

fn plain<'a>(app: &App, title: &'a str) -> Block<'a> {
    pane(app, title, false)
}

/// The catalog reducer joint `k` of `design` chooses, if it chooses one.
pub fn chosen_reducer<'a>(app: &'a App, design: &Design, k: usize) -> Option<&'a CatalogReducer> {
    let catalog = app.loaded.scenario.reducer_catalog.as_ref()?;
    catalog.reducers.get(design.reducer(k)?)
}

/// n_r of joint `k` as `design` has it: its chosen reducer's, else the scenario's fixed one.
pub fn ratio_of(app: &App, design: &Design, k: usize) -> f64 {
    match chosen_reducer(app, design, k) {
        Some(r) => r.ratio,
        None => app
            .loaded
            .scenario
            .actuators
            .get(k)
            .map_or(1.0, |a| a.reducer.ratio),
    }
}

/// Whether any joint chooses its reducer from a catalog: the tables then name it.
pub fn chooses_reducers(app: &App) -> bool {
    app.loaded
        .scenario
        .actuators
        .iter()
        .any(|a| !a.reducer_choices.is_empty())
}

/// One row per joint of `shown`: the catalog id with the mass, then (on a second line when
/// `two_lines`) brand and model; and the chosen reducer's id and ratio when the scenario
/// chooses reducers.
fn motor_table(
    app: &App,
    inspect: &Inspect,
    shown: Range<usize>,
    two_lines: bool,
) -> Table<'static> {
    let catalog = &app.loaded.catalog.motors;
    let reducers = chooses_reducers(app);
    let motors = inspect.design.motors.iter().enumerate();
    let rows = motors.skip(shown.start).take(shown.len()).map(|(k, &m)| {
        let joint = Cell::from(format!("J{}", k + 1)).style(style(app, Role::Title));
        let mut cells = match catalog.get(m) {
            Some(m) if two_lines => vec![
                joint,
                Cell::from(Text::from(vec![
                    Line::raw(m.id.clone()),
                    Line::styled(format!("{} {}", m.brand, m.model), style(app, Role::Dim)),
                ])),
                Cell::from(format!("{:.2} kg", m.mass)),
            ],
            // One line: the id's distinguishing tail first, so that a narrow column still
            // tells the motors apart (six `kollmorgen-tbm2g-…` ids cut at the same place).
            Some(m) => vec![
                joint,
                Cell::from(Line::from(vec![
                    Span::raw(format!("{} ", super::front::short_id(catalog, &m.id))),
                    Span::styled(format!("{} {}", m.brand, m.model), style(app, Role::Dim)),
                ])),
                Cell::from(format!("{:.2} kg", m.mass)),
            ],
            None => vec![joint, Cell::from(format!("catalog #{m}?")), Cell::from("")],
        };
        if reducers {
            cells.push(reducer_cell(app, &inspect.design, k));
        }
        Row::new(cells).height(if two_lines { 2 } else { 1 })
    });
    let mut widths = vec![
        Constraint::Length(2),
        Constraint::Fill(1),
        Constraint::Length(9),
    ];
    if reducers {
        widths.push(Constraint::Fill(1));
    }
    Table::new(rows, widths)
}

/// The reducer of joint `k`: the chosen one's model (its id less the brand, which fits a
/// narrow column), then ratio and mass; a fixed one's ratio.
fn reducer_cell(app: &App, design: &Design, k: usize) -> Cell<'static> {
    let ratio = ratio_of(app, design, k);
    match chosen_reducer(app, design, k) {
        Some(r) => Cell::from(Text::from(vec![
            Line::raw(r.model.clone()),
            Line::styled(
                format!("n {} · {:.1} kg", tick(ratio), r.mass),
                style(app, Role::Dim),
            ),
        ])),
        None => Cell::from(format!("fixed n {}", tick(ratio))),
    }
}

fn gain_table(app: &App, inspect: &Inspect, shown: Range<usize>) -> Table<'static> {
    let all = &inspect.design.gains;
    let g = &all[shown.start.min(all.len())..shown.end.min(all.len())];
    let rows = GAINS.iter().enumerate().map(|(f, (name, unit))| {
        let mut cells = vec![name.to_string(), unit.to_string()];
        cells.extend(g.iter().map(|j| num(gain(j, f))));
        Row::new(cells)
    });
    let mut widths = vec![Constraint::Length(4), Constraint::Length(7)];
    widths.extend(g.iter().map(|_| Constraint::Length(10)));
    let mut header = vec![String::new(), String::new()];
    header.extend((1..=g.len()).map(|k| format!("J{}", shown.start + k)));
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
        Line::raw(format!(
            "worst margin {}{}",
            signed(worst_margin(o)),
            governing(o)
        )),
    ]
}

/// " in <case>": the load case of the smallest margin, with several cases; else nothing.
fn governing(o: &Outcome) -> String {
    match o.cases.get(o.governing) {
        Some(c) if o.cases.len() > 1 => format!(" in {}", c.name),
        _ => String::new(),
    }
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
        RunEnd::StepLimit { t } => format!("did not finish (out of steps at {t:.3} s)"),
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

/// The simulation of the load case the view shows: with several cases, the selected one's
/// (`c`); with one, the design's.
fn shown<'a>(app: &App, sim: &'a Simulation) -> &'a Simulation {
    match sim.cases.len() {
        0 => sim,
        n => &sim.cases[app.case.min(n - 1)],
    }
}

/// " · case <name> (c: 2/3)" with several load cases, else nothing.
fn case_label(app: &App, sim: &Simulation) -> String {
    match sim.outcome.cases.len() {
        0 | 1 => String::new(),
        n => {
            let k = app.case.min(n - 1);
            format!("· case {} (c: {}/{n}) ", sim.outcome.cases[k].name, k + 1)
        }
    }
}

fn draw_signals(frame: &mut Frame, app: &App, inspect: &Inspect, area: Rect) {
    let block = pane(app, signals_title(app, area.width), focused(app, 1));
    let inner = block.inner(area);
    frame.render_widget(block, area);
    let SimState::Done(sim) = &inspect.sim else {
        frame.render_widget(
            Paragraph::new(progress(inspect)).style(style(app, Role::Warn)),
            inner,
        );
        return;
    };
    match app.signals.content {
        Content::TorqueSpeed => {
            let motor = inspect
                .design
                .motors
                .get(app.joint)
                .and_then(|&m| app.loaded.catalog.motors.get(m));
            if let Some(motor) = motor {
                let operating = case_operating(app, &inspect.design, sim, motor);
                torque_speed::draw(frame, app, &operating, app.joint, "case", inner);
            }
        }
        Content::Time => {
            if let Some(plots) = joint_plots(app, shown(app, sim), app.joint) {
                signal_grid(frame, app, &plots, focused(app, 1), inner);
            }
        }
    }
}

/// The design's run on the torque-speed plane: every load case's trajectory, numbered in the
/// scenario's order, or the one run when there are no cases.
fn case_operating<'a>(
    app: &'a App,
    design: &Design,
    sim: &'a Simulation,
    motor: &'a crate::scenario::Motor,
) -> Vec<torque_speed::Operating<'a>> {
    let runs: Vec<(&Simulation, String)> = if sim.cases.is_empty() {
        vec![(sim, String::new())]
    } else {
        let names = sim.outcome.cases.iter().map(|c| c.name.clone());
        sim.cases.iter().zip(names).collect()
    };
    runs.into_iter()
        .enumerate()
        .filter_map(|(i, (sim, name))| {
            Some(torque_speed::Operating {
                tag: char::from_digit(i as u32 + 1, 36)?,
                series: i as u8,
                sim,
                motor,
                name,
                ratio: ratio_of(app, design, app.joint),
                reducer: chosen_reducer(app, design, app.joint),
            })
        })
        .collect()
}

/// The joint, the time window and, where there is room, the keys that change them.
pub fn signals_title(app: &App, width: u16) -> String {
    let (t0, t1) = app.signals.window(app.loaded.scenario.task.duration());
    let (what, other) = match app.signals.content {
        Content::Time => ("Signals", "torque-speed"),
        Content::TorqueSpeed => ("Torque-speed", "signals"),
    };
    let mut title = format!(
        " {what} · joint J{} of {} (←/→) · {}–{} s ",
        app.joint + 1,
        app.n_joints(),
        tick(t0),
        tick(t1),
    );
    if width >= 100 {
        let full = if app.signals.full { "grid" } else { "full" };
        title.push_str(&format!("· + - [ ] 0 window · z {full} · v {other} "));
    }
    title
}

/// The four time plots in a 2x2 grid, the selected one emphasised when the pane has the
/// focus; or the selected one alone (`z`).
pub fn signal_grid(frame: &mut Frame, app: &App, plots: &[TimePlot; 4], focus: bool, area: Rect) {
    let window = app.signals.window(app.loaded.scenario.task.duration());
    let selected = app.signals.plot.min(plots.len() - 1);
    if app.signals.full {
        time_plot(frame, app, &plots[selected], window, true, area);
        return;
    }
    let [top, bottom] = Layout::vertical([Constraint::Ratio(1, 2); 2]).areas(area);
    let [a, b] = Layout::horizontal([Constraint::Ratio(1, 2); 2]).areas(top);
    let [c, d] = Layout::horizontal([Constraint::Ratio(1, 2); 2]).areas(bottom);
    for (i, (plot, rect)) in plots.iter().zip([a, b, c, d]).enumerate() {
        time_plot(frame, app, plot, window, focus && i == selected, rect);
    }
}

/// The limit that constraint `c` puts on joint `joint`, exactly as the margins computed it.
pub fn limit_of(o: &Outcome, c: Limit, joint: usize) -> Option<f64> {
    o.margins
        .iter()
        .find(|m| m.constraint == c && m.joint == joint)
        .map(|m| m.limit)
}

/// The name of the continuous current limit under the scenario's catalog convention.
pub fn rated_current_name(app: &App) -> String {
    let k = app.loaded.scenario.electrical.current_to_amplitude;
    if (k - std::f64::consts::SQRT_2).abs() < 1e-9 {
        "√2 I_N".into()
    } else if (k - 1.0).abs() < 1e-12 {
        "I_N".into()
    } else {
        format!("{} I_N", tick(k))
    }
}

/// A limit at ±value from time `from` on, when the margins know it.
fn plus_minus(name: impl Into<String>, value: Option<f64>, from: f64) -> Option<PlotLimit> {
    value.map(|value| PlotLimit {
        name: name.into(),
        value,
        both_signs: true,
        from,
    })
}

/// e with the settling band from t_e; i_q and i_d with I_max and the continuous current
/// (61), (60); the phase voltages with V_max (63); T_m with T_max (59).
fn joint_plots<'a>(app: &App, sim: &'a Simulation, joint: usize) -> Option<[TimePlot<'a>; 4]> {
    let j = sim.trace.joints.get(joint)?;
    let t = &sim.trace.t;
    let o = &sim.outcome;
    let curve = |tag: char, name: &str, y: &'a [f64], i: u8| Curve {
        tag,
        name: name.into(),
        x: t,
        y,
        role: Role::Series(i),
    };
    let t_e = app.loaded.scenario.task.last_settling_start();
    Some([
        TimePlot {
            unit: "rad",
            curves: vec![curve('e', "e", &j.e, 0)],
            limits: plus_minus("band", limit_of(o, Limit::Settling, joint), t_e)
                .into_iter()
                .collect(),
        },
        TimePlot {
            unit: "A",
            curves: vec![curve('q', "i_q", &j.iq, 0), curve('d', "i_d", &j.id, 1)],
            limits: [
                plus_minus("I_max", limit_of(o, Limit::MaxCurrent, joint), 0.0),
                plus_minus(
                    rated_current_name(app),
                    limit_of(o, Limit::ContinuousCurrent, joint),
                    0.0,
                ),
            ]
            .into_iter()
            .flatten()
            .collect(),
        },
        TimePlot {
            unit: "V",
            curves: vec![
                curve('a', "v_a", &j.v_abc[0], 0),
                curve('b', "v_b", &j.v_abc[1], 1),
                curve('c', "v_c", &j.v_abc[2], 2),
            ],
            limits: plus_minus("V_max", limit_of(o, Limit::MaxVoltage, joint), 0.0)
                .into_iter()
                .collect(),
        },
        TimePlot {
            unit: "N m",
            curves: vec![curve('T', "T_m", &j.tm, 0)],
            limits: plus_minus("T_max", limit_of(o, Limit::MaxTorque, joint), 0.0)
                .into_iter()
                .collect(),
        },
    ])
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
    let cases = case_label(app, sim);
    let o = &shown(app, sim).outcome;
    let n = app.n_joints();
    let inner_width = area.width.saturating_sub(2);
    let room = joint_page::room(inner_width, LIMIT_NAME_WIDTH, MARGIN_MIN_CELL_WIDTH + 1);
    let page = joint_page::window(n, app.joint, room);
    let mut title = vec![Span::raw(format!(
        " Margins (limit - value) / limit{} {cases}· ",
        joint_page::note(&page, n)
    ))];
    title.push(match o.end {
        RunEnd::Completed => Span::styled("completed ", style(app, Role::Good)),
        _ => Span::styled(format!("{} ", run_end(&o.end)), style(app, Role::Bad)),
    });
    let block = pane(app, Line::from(title), focused(app, 2));
    let inner = block.inner(area);
    frame.render_widget(block, area);
    let cols = page.len();
    let mut columns = vec![Constraint::Length(LIMIT_NAME_WIDTH)];
    columns.extend((0..cols).map(|_| Constraint::Ratio(1, cols as u32)));
    // One row per line, all with the header's columns: solved once, not per row (the layout
    // solver is most of a frame's time).
    let limits = margin_rows(&o.margins);
    let rows: Vec<Rect> = (0..=limits.len() as u16)
        .take_while(|&r| r < inner.height)
        .map(|r| Rect::new(inner.x, inner.y + r, inner.width, 1))
        .collect();
    let Some(&first) = rows.first() else {
        return;
    };
    let header = Layout::horizontal(columns).spacing(1).split(first);
    frame.render_widget(
        Paragraph::new("constraint (eq.)").style(style(app, Role::Title)),
        header[0],
    );
    for (col, k) in page.clone().enumerate() {
        frame.render_widget(
            Paragraph::new(format!("J{}", k + 1))
                .centered()
                .style(style(app, Role::Title)),
            header[col + 1],
        );
    }
    for (c, row) in limits.iter().zip(rows.iter().skip(1)) {
        let cells: Vec<Rect> = header.iter().map(|c| Rect { y: row.y, ..*c }).collect();
        frame.render_widget(
            Paragraph::new(format!("{} {}", c.key(), c.equation())),
            cells[0],
        );
        for (col, k) in page.clone().enumerate() {
            if let Some(m) = o
                .margins
                .iter()
                .find(|m| m.constraint == *c && m.joint == k)
            {
                margin_cell(frame, app, m, cells[col + 1]);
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
    // The text at the right, the bar in what is left but a space.
    let label_width = text_width.min(area.width);
    let label = Rect {
        x: area.right() - label_width,
        width: label_width,
        ..area
    };
    let bar = Rect {
        width: area.width.saturating_sub(label_width + 1),
        ..area
    };
    let gauge = Paragraph::new(gauge(m.margin.clamp(0.0, 1.0), bar.width)).style(style(app, role));
    frame.render_widget(gauge, bar);
    let label_role = if m.margin < 0.0 {
        Role::Bad
    } else {
        Role::Plain
    };
    frame.render_widget(Paragraph::new(text).style(style(app, label_role)), label);
}
