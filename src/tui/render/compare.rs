//! The compare view: designs side by side, one column each (numbered 1, 2, ... as their curves
//! are tagged), as a sheet (objectives, worst margin per constraint, motors, gains) or as
//! their signals overlaid on one joint, in the design view's plots and time window.

use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Cell, Row, Table};
use ratatui::Frame;

use super::design::{
    chooses_reducers, chosen_reducer, limit_of, pane_tabs, rated_current_name, ratio_of,
    signal_grid, signals_title, GAINS, THIN_MARGIN,
};
use super::front::AXES;
use super::joint_page;
use super::plot::{Curve, Limit as PlotLimit, TimePlot};
use super::{num, pane, signed, status, style, tick, torque_speed};
use crate::design::decision::gain;
use crate::design::Constraint as Limit;
use crate::tui::app::{App, SimState};
use crate::tui::compare::{
    sheet_constraints, sheet_joints, sheet_len, CompareEntry, COMPARE_PANES,
};
use crate::tui::signals::Content;
use crate::tui::theme::Role;

/// Width of the sheet's row names.
const NAME_WIDTH: u16 = 24;

pub fn draw(frame: &mut Frame, app: &App, area: Rect) {
    let [status_area, tabs, body] = Layout::vertical([
        Constraint::Length(crate::tui::layout::STATUS_HEIGHT),
        Constraint::Length(1),
        Constraint::Fill(1),
    ])
    .areas(area);
    status::draw(frame, app, status_area);
    let Some(compare) = &app.compare else {
        return;
    };
    pane_tabs(frame, app, &COMPARE_PANES, compare.focus, tabs);
    match compare.focus {
        0 => sheet(frame, app, &compare.entries, compare.scroll, body),
        _ => overlay(frame, app, &compare.entries, body),
    }
}

/// The entries' columns: a header of tag, id and why each is here, then the rows.
pub fn sheet(frame: &mut Frame, app: &App, entries: &[CompareEntry], scroll: usize, area: Rect) {
    let n = app.n_joints();
    let joints = sheet_joints(n, app.joint);
    let title = format!(
        " Compare{} · Tab: signals overlaid · Esc: front ",
        joint_page::note(&joints, n)
    );
    let block = pane(app, title, true);
    let inner = block.inner(area);
    frame.render_widget(block, area);
    let constraints = sheet_constraints(entries);
    // Each design's column; motor ids shortened to their distinguishing tail when it is
    // narrower than one.
    let column = inner.width.saturating_sub(NAME_WIDTH) / entries.len().max(1) as u16;
    let rows = sheet_rows(app, entries, &constraints, joints.clone(), column);
    debug_assert_eq!(
        rows.len(),
        sheet_len(joints.len(), constraints.len(), chooses_reducers(app))
    );
    let visible = usize::from(inner.height.saturating_sub(1));
    let first = scroll.min(rows.len().saturating_sub(visible));
    let mut widths = vec![Constraint::Length(NAME_WIDTH)];
    widths.extend(entries.iter().map(|_| Constraint::Fill(1)));
    let mut header = vec![Cell::from("")];
    header.extend(entries.iter().enumerate().map(|(i, e)| {
        Cell::from(Line::from(vec![
            Span::styled(format!("{} ", i + 1), style(app, Role::Series(i as u8))),
            Span::styled(format!("{} {}", e.id, e.label), style(app, Role::Title)),
        ]))
    }));
    let table = Table::new(rows.into_iter().skip(first), widths)
        .header(Row::new(header))
        .column_spacing(1);
    frame.render_widget(table, inner);
}

fn section(app: &App, name: &str) -> Row<'static> {
    Row::new(vec![Cell::from(Span::styled(
        name.to_string(),
        style(app, Role::Title),
    ))])
}

/// A row of numbers, the best of them emphasised (`lower` is better, or higher).
fn best_row(
    app: &App,
    name: String,
    values: &[Option<f64>],
    text: fn(f64) -> String,
    lower: bool,
) -> Row<'static> {
    let best = values
        .iter()
        .flatten()
        .copied()
        .fold(None, |b: Option<f64>, v| match b {
            Some(b) if (lower && b <= v) || (!lower && b >= v) => Some(b),
            _ => Some(v),
        });
    let mut cells = vec![Cell::from(name)];
    cells.extend(values.iter().map(|v| match v {
        Some(v) if values.len() > 1 && Some(*v) == best => Cell::from(Span::styled(
            format!("{} ◀", text(*v)),
            style(app, Role::Good),
        )),
        Some(v) => Cell::from(text(*v)),
        None => Cell::from(Span::styled("...", style(app, Role::Dim))),
    }));
    Row::new(cells)
}

/// The sheet's rows: per-joint rows for the joints of `joints` only.
fn sheet_rows(
    app: &App,
    entries: &[CompareEntry],
    constraints: &[Limit],
    joints: std::ops::Range<usize>,
    column: u16,
) -> Vec<Row<'static>> {
    let mut rows = vec![section(app, "objectives (optimizer)")];
    for (k, (name, unit)) in AXES.iter().enumerate() {
        let values: Vec<Option<f64>> = entries.iter().map(|e| Some(e.objectives[k])).collect();
        rows.push(best_row(
            app,
            format!("{name} [{unit}]"),
            &values,
            num,
            true,
        ));
    }
    let mut verdict = vec![Cell::from("re-simulated")];
    verdict.extend(entries.iter().map(|e| match &e.sim {
        SimState::Done(s) => {
            let worst = e
                .margins
                .iter()
                .map(|m| m.margin)
                .fold(f64::INFINITY, f64::min);
            let (text, role) = if s.outcome.feasible() {
                ("feasible", Role::Good)
            } else {
                ("infeasible", Role::Bad)
            };
            Cell::from(Span::styled(
                format!("{text}, worst {}", signed(worst)),
                style(app, role),
            ))
        }
        SimState::Running { .. } => {
            Cell::from(Span::styled("simulating...", style(app, Role::Warn)))
        }
        SimState::Failed(err) => Cell::from(Span::styled(err.clone(), style(app, Role::Bad))),
    }));
    rows.push(Row::new(verdict));
    rows.push(section(app, "worst margin over joints (eq.)"));
    for &c in constraints {
        let mut cells = vec![Cell::from(format!("{} {}", c.key(), c.equation()))];
        cells.extend(entries.iter().map(|e| match e.worst(c) {
            Some((m, joint)) => {
                let role = if m < 0.0 {
                    Role::Bad
                } else if m < THIN_MARGIN {
                    Role::Warn
                } else {
                    Role::Plain
                };
                Cell::from(Span::styled(
                    format!("{} J{}", signed(m), joint + 1),
                    style(app, role),
                ))
            }
            None => Cell::from(Span::styled("...", style(app, Role::Dim))),
        }));
        rows.push(Row::new(cells));
    }
    rows.push(section(app, "motors"));
    let catalog = &app.loaded.catalog.motors;
    for k in joints.clone() {
        let mut cells = vec![Cell::from(format!("J{}", k + 1))];
        cells.extend(entries.iter().map(|e| {
            let motor = e.design.motors.get(k).and_then(|&m| catalog.get(m));
            Cell::from(motor.map_or_else(
                || "?".into(),
                |m| match m.id.chars().count() < usize::from(column) {
                    true => m.id.clone(),
                    false => super::front::short_id(catalog, &m.id).to_string(),
                },
            ))
        }));
        rows.push(Row::new(cells));
    }
    if chooses_reducers(app) {
        rows.push(section(app, "reducers"));
        for k in joints.clone() {
            let mut cells = vec![Cell::from(format!("J{}", k + 1))];
            cells.extend(entries.iter().map(|e| {
                let ratio = tick(ratio_of(app, &e.design, k));
                Cell::from(match chosen_reducer(app, &e.design, k) {
                    Some(r) => format!("{} n {ratio}", r.id),
                    None => format!("fixed n {ratio}"),
                })
            }));
            rows.push(Row::new(cells));
        }
    }
    rows.push(section(app, "gains"));
    for (f, (name, unit)) in GAINS.iter().enumerate() {
        for k in joints.clone() {
            let mut cells = vec![Cell::from(format!("{name} J{} {unit}", k + 1))];
            cells.extend(entries.iter().map(|e| {
                Cell::from(
                    e.design
                        .gains
                        .get(k)
                        .map_or_else(String::new, |g| num(gain(g, f))),
                )
            }));
            rows.push(Row::new(cells));
        }
    }
    rows
}

/// The entries' signals on the selected joint, one curve per design, tagged with its column
/// number; or their torque-speed trajectories on one plane.
pub fn overlay(frame: &mut Frame, app: &App, entries: &[CompareEntry], area: Rect) {
    let done: Vec<(usize, &CompareEntry, &crate::tui::event::Simulation)> = entries
        .iter()
        .enumerate()
        .filter_map(|(i, e)| match &e.sim {
            SimState::Done(s) => Some((i, e, s.as_ref())),
            _ => None,
        })
        .collect();
    let waiting = entries.len() - done.len();
    let mut title = signals_title(app, area.width);
    if waiting > 0 {
        title.push_str(&format!("· {waiting} still simulating "));
    }
    let block = pane(app, title, true);
    let inner = block.inner(area);
    frame.render_widget(block, area);
    let joint = app.joint;
    match app.signals.content {
        Content::TorqueSpeed => {
            let catalog = &app.loaded.catalog.motors;
            let operating: Vec<torque_speed::Operating> = done
                .iter()
                .filter_map(|&(i, e, sim)| {
                    let motor = e.design.motors.get(joint).and_then(|&m| catalog.get(m))?;
                    Some(torque_speed::Operating {
                        tag: char::from_digit(i as u32 + 1, 10)?,
                        series: i as u8,
                        sim,
                        motor,
                        name: String::new(),
                        ratio: ratio_of(app, &e.design, joint),
                        reducer: chosen_reducer(app, &e.design, joint),
                    })
                })
                .collect();
            torque_speed::draw(frame, app, &operating, joint, "design", inner);
        }
        Content::Time => {
            // |v_dq|, which (63) bounds: phase voltages of several designs would be a blur.
            let amplitude: Vec<Vec<f64>> = done
                .iter()
                .map(|(_, _, s)| match s.trace.joints.get(joint) {
                    Some(j) => j.vq.iter().zip(&j.vd).map(|(q, d)| q.hypot(*d)).collect(),
                    None => Vec::new(),
                })
                .collect();
            let plots = overlay_plots(app, &done, &amplitude, joint);
            signal_grid(frame, app, &plots, true, inner);
        }
    }
}

fn overlay_plots<'a>(
    app: &App,
    done: &[(usize, &CompareEntry, &'a crate::tui::event::Simulation)],
    amplitude: &'a [Vec<f64>],
    joint: usize,
) -> [TimePlot<'a>; 4] {
    let curves = |pick: &dyn Fn(usize, &'a crate::tui::event::Simulation) -> Option<&'a [f64]>| {
        done.iter()
            .enumerate()
            .filter_map(|(n, &(i, e, s))| {
                Some(Curve {
                    tag: char::from_digit(i as u32 + 1, 10)?,
                    name: e.id.clone(),
                    x: &s.trace.t,
                    y: pick(n, s)?,
                    role: Role::Series(i as u8),
                })
            })
            .collect::<Vec<_>>()
    };
    let j = |s: &'a crate::tui::event::Simulation| s.trace.joints.get(joint);
    let t_e = app.loaded.scenario.task.last_settling_start();
    let limits = |c: Limit, name: String, both: bool, from: f64| {
        merged_limits(done, c, &name, both, from, joint)
    };
    let mut current = limits(Limit::MaxCurrent, "I_max".into(), true, 0.0);
    current.extend(limits(
        Limit::ContinuousCurrent,
        rated_current_name(app),
        true,
        0.0,
    ));
    [
        TimePlot {
            unit: "e, rad",
            curves: curves(&|_, s| j(s).map(|j| j.e.as_slice())),
            limits: limits(Limit::Settling, "band".into(), true, t_e),
        },
        TimePlot {
            unit: "i_q, A",
            curves: curves(&|_, s| j(s).map(|j| j.iq.as_slice())),
            limits: current,
        },
        TimePlot {
            unit: "|v_dq|, V",
            curves: curves(&|n, _| amplitude.get(n).map(Vec::as_slice)),
            limits: limits(Limit::MaxVoltage, "V_max".into(), false, 0.0),
        },
        TimePlot {
            unit: "T_m, N m",
            curves: curves(&|_, s| j(s).map(|j| j.tm.as_slice())),
            limits: limits(Limit::MaxTorque, "T_max".into(), true, 0.0),
        },
    ]
}

/// One line per distinct limit value among the designs, named after the designs it belongs
/// to when they differ (`I_max 1 3`).
fn merged_limits(
    done: &[(usize, &CompareEntry, &crate::tui::event::Simulation)],
    c: Limit,
    name: &str,
    both_signs: bool,
    from: f64,
    joint: usize,
) -> Vec<PlotLimit> {
    let mut groups: Vec<(f64, Vec<usize>)> = Vec::new();
    for &(i, _, s) in done {
        let Some(v) = limit_of(&s.outcome, c, joint) else {
            continue;
        };
        match groups
            .iter_mut()
            .find(|(g, _)| (g - v).abs() <= 1e-9 * v.abs())
        {
            Some((_, tags)) => tags.push(i + 1),
            None => groups.push((v, vec![i + 1])),
        }
    }
    let shared = groups.len() == 1;
    groups
        .into_iter()
        .map(|(value, tags)| {
            let tags: Vec<String> = tags.iter().map(usize::to_string).collect();
            PlotLimit {
                name: if shared {
                    name.to_string()
                } else {
                    format!("{name} {}", tags.join(" "))
                },
                value,
                both_signs,
                from,
            }
        })
        .collect()
}
