//! The torque-speed plane, as vendor sizing tools draw it: the operating trajectory
//! (|T_m| against |omega_m| at the motor shaft) over the motor's envelope: the rated torque up
//! to the rated speed, the peak torque until the bus's voltage limit bends it down from its
//! corner, and the maximum speed; then the RMS point against the continuous rating.
//!
//! Speeds are drawn as magnitudes in rpm: the envelope is the motoring one (the limits of
//! (58), (59) and (63) hold for either sign, and braking needs less voltage, so the motoring
//! corner is the one that binds).
//!
//! With a catalog reducer, `o` moves the plane to the reducer's output: |tau_a| against
//! |qdot_a| over the reducer's rated output torque (up to its rated input speed over n_r),
//! its peak torque (64) and its maximum input speed over n_r (65).

use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::canvas::{Canvas, Context, Points};
use ratatui::widgets::{Block, Paragraph};
use ratatui::Frame;

use super::design::limit_of;
use super::plot::{axes, decimate, polyline, TextGrid};
use super::{style, tick};
use crate::design::{Constraint as Limit, Outcome};
use crate::model::pmsm::Pmsm;
use crate::scenario::{CatalogReducer, Motor};
use crate::tui::app::App;
use crate::tui::event::Simulation;
use crate::tui::layout;
use crate::tui::theme::Role;

const RPM: f64 = 60.0 / (2.0 * std::f64::consts::PI);
/// Points of the voltage-limit curve, from the peak torque down to none.
const CURVE_POINTS: usize = 48;
/// Headroom above the largest speed and torque drawn.
const HEADROOM: f64 = 1.08;

/// One design's run (or one load case of it) on one joint.
pub struct Operating<'a> {
    /// Tells designs (or cases) apart when several share the plane.
    pub tag: char,
    /// Its curve's colour: `Role::Series(series)`.
    pub series: u8,
    pub sim: &'a Simulation,
    pub motor: &'a Motor,
    /// What the info line calls it when several share the plane: a case's name; empty for a
    /// design, which its tag names.
    pub name: String,
    /// n_r of the joint's reducer as the design has it (a chosen reducer's, else the fixed).
    pub ratio: f64,
    /// The joint's catalog reducer, when the design chooses one: its ratings bound the
    /// output side.
    pub reducer: Option<&'a CatalogReducer>,
}

/// Which shaft the plane shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    Motor,
    Output,
}

impl Side {
    /// The names of the rated torque, the peak torque and the maximum speed.
    fn names(self) -> [&'static str; 3] {
        match self {
            Side::Motor => ["T_N", "T_max", "ω_max"],
            Side::Output => ["T_R", "T_peak", "ω_max/n"],
        }
    }
}

/// The motor's envelope in rpm and N m, with the limits exactly as the margins use them.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    /// T_M,N and omega_M,N: the continuous rating (57).
    pub rated_torque: f64,
    pub rated_speed: f64,
    /// T_M,max (59) and omega_M,max (58).
    pub peak_torque: f64,
    pub max_speed: f64,
    /// V_max (63), V.
    pub max_voltage: f64,
    /// The speed at which the voltage limit starts to cut the peak torque.
    pub corner_speed: Option<f64>,
    /// The speed at which the voltage limit leaves no torque.
    pub no_load_speed: Option<f64>,
    /// The peak envelope: (speed, torque) from zero speed to the maximum speed.
    pub peak: Vec<(f64, f64)>,
}

impl Envelope {
    pub fn new(motor: &Motor, o: &Outcome, joint: usize) -> Option<Self> {
        let pmsm = Pmsm::from_motor(motor);
        let peak_torque = limit_of(o, Limit::MaxTorque, joint)?;
        let max_speed = limit_of(o, Limit::MaxSpeed, joint)?;
        let max_voltage = limit_of(o, Limit::MaxVoltage, joint)?;
        let speed_at = |torque: f64| {
            pmsm.voltage_limited_speed(pmsm.iq_for_torque(torque), max_voltage)
                .map(|we| we / pmsm.pole_pairs * RPM)
                .filter(|w| w.is_finite())
        };
        let corner_speed = speed_at(peak_torque);
        let no_load_speed = speed_at(0.0);
        // The voltage limit from the peak torque down to none, as (speed, torque).
        let curve: Vec<(f64, f64)> = (0..=CURVE_POINTS)
            .filter_map(|k| {
                let torque = peak_torque * (1.0 - k as f64 / CURVE_POINTS as f64);
                speed_at(torque).map(|w| (w, torque))
            })
            .collect();
        let mut peak = Vec::new();
        if corner_speed.is_some_and(|c| c >= max_speed) {
            peak.extend([(0.0, peak_torque), (max_speed, peak_torque)]);
        } else {
            // From the torque the bus allows at standstill (the peak torque when it has a
            // corner), then down the voltage limit.
            peak.extend(curve.first().map(|&(_, t)| (0.0, t)));
            peak.extend(
                curve
                    .windows(2)
                    .flat_map(|w| clip_at(w[0], w[1], max_speed)),
            );
        }
        if let Some(&(w, t)) = peak.last() {
            if w >= max_speed && t > 0.0 {
                peak.push((max_speed, 0.0));
            }
        }
        peak.dedup();
        Some(Envelope {
            rated_torque: limit_of(o, Limit::ContinuousTorque, joint)?,
            rated_speed: motor.rated_speed * RPM,
            peak_torque,
            max_speed,
            max_voltage,
            corner_speed,
            no_load_speed,
            peak,
        })
    }
}

impl Envelope {
    /// The reducer's ratings at its output, in rpm and N m: the rated box, and the peak
    /// torque (64) up to the maximum input speed (65) over n_r, as the margins use them.
    fn output(reducer: &CatalogReducer, o: &Outcome, joint: usize, ratio: f64) -> Option<Self> {
        let peak_torque = limit_of(o, Limit::ReducerTorque, joint)?;
        let max_speed = limit_of(o, Limit::ReducerSpeed, joint)? / ratio;
        Some(Envelope {
            rated_torque: reducer.rated_output_torque,
            rated_speed: reducer.rated_input_speed / ratio * RPM,
            peak_torque,
            max_speed,
            max_voltage: f64::NAN,
            corner_speed: None,
            no_load_speed: None,
            peak: vec![
                (0.0, peak_torque),
                (max_speed, peak_torque),
                (max_speed, 0.0),
            ],
        })
    }
}

/// The segment a-b up to speed `max` (a is at or below it).
fn clip_at(a: (f64, f64), b: (f64, f64), max: f64) -> Vec<(f64, f64)> {
    if a.0 > max {
        Vec::new()
    } else if b.0 <= max {
        vec![a, b]
    } else {
        let f = (max - a.0) / (b.0 - a.0);
        vec![a, (max, a.1 + f * (b.1 - a.1))]
    }
}

/// |omega_m| in rpm and |T_m| over the time window, and the RMS point: T_rms of (57) at the
/// RMS speed of the run.
struct Trajectory {
    points: Vec<(f64, f64)>,
    rms: (f64, f64),
}

/// At the output the RMS torque is the trace's (no margin measures it there), at the motor
/// the continuous-torque margin's value.
fn trajectory(app: &App, d: &Operating, joint: usize, side: Side) -> Option<Trajectory> {
    let sim = d.sim;
    let j = sim.trace.joints.get(joint)?;
    let ratio = match side {
        Side::Motor => d.ratio,
        Side::Output => 1.0,
    };
    let speed: Vec<f64> = j.qd.iter().map(|w| (ratio * w).abs() * RPM).collect();
    let torque: Vec<f64> = match side {
        Side::Motor => j.tm.iter().map(|t| t.abs()).collect(),
        Side::Output => j.tau.iter().map(|t| t.abs()).collect(),
    };
    let (t0, t1) = app.signals.window(app.loaded.scenario.task.duration());
    let t = &sim.trace.t;
    let (a, b) = (
        t.partition_point(|&v| v < t0),
        t.partition_point(|&v| v <= t1),
    );
    let n = speed.len().min(torque.len()).min(t.len());
    let (a, b) = (a.min(n), b.min(n));
    let points = decimate(&speed[a..b], &torque[a..b], 400)
        .into_iter()
        .collect::<Vec<_>>();
    let rms = |v: &[f64]| (v.iter().map(|w| w * w).sum::<f64>() / n.max(1) as f64).sqrt();
    let rms_speed = rms(&speed[..n]);
    let rms_torque = match side {
        Side::Motor => limit_value(&sim.outcome, Limit::ContinuousTorque, joint)?,
        Side::Output => rms(&torque[..n]),
    };
    Some(Trajectory {
        points,
        rms: (rms_speed, rms_torque),
    })
}

/// The value (not the limit) a margin measured.
fn limit_value(o: &Outcome, c: Limit, joint: usize) -> Option<f64> {
    o.margins
        .iter()
        .find(|m| m.constraint == c && m.joint == joint)
        .map(|m| m.value)
}

/// The plane for `designs` on `joint`, one line per design (or case: `each` names which)
/// below it. At the reducer's output when `o` asked for it and every design has a catalog
/// reducer on the joint.
pub fn draw(
    frame: &mut Frame,
    app: &App,
    designs: &[Operating],
    joint: usize,
    each: &str,
    area: Rect,
) {
    let has_reducers = !designs.is_empty() && designs.iter().all(|d| d.reducer.is_some());
    let side = if app.signals.output && has_reducers {
        Side::Output
    } else {
        Side::Motor
    };
    let parts: Vec<(&Operating, Envelope, Trajectory)> = designs
        .iter()
        .filter_map(|d| {
            let env = match (side, d.reducer) {
                (Side::Output, Some(r)) => Envelope::output(r, &d.sim.outcome, joint, d.ratio)?,
                _ => Envelope::new(d.motor, &d.sim.outcome, joint)?,
            };
            Some((d, env, trajectory(app, d, joint, side)?))
        })
        .collect();
    let rows = (parts.len() as u16).min(area.height / 3);
    let [plot_area, info] = layout::rows(area, area.height - rows);
    let x_max = parts
        .iter()
        .flat_map(|(_, e, t)| {
            let top = t.points.iter().map(|p| p.0).fold(0.0, f64::max);
            [e.max_speed, e.rated_speed, top]
        })
        .fold(1.0, f64::max)
        * HEADROOM;
    let y_max = parts
        .iter()
        .flat_map(|(_, e, t)| {
            let top = t.points.iter().map(|p| p.1).fold(0.0, f64::max);
            [e.peak_torque, top]
        })
        .fold(1.0, f64::max)
        * HEADROOM;
    let speed_axis = match side {
        Side::Motor => " |ω_m| [rpm] ",
        Side::Output => " |q̇_a| at the reducer output [rpm] ",
    };
    let many = parts.len() > 1;
    let block = Block::bordered()
        .border_style(style(app, Role::Focus))
        .title(legend(app, many.then_some(each), side, has_reducers))
        .title_bottom(Line::from(speed_axis).right_aligned());
    let inner = block.inner(plot_area);
    frame.render_widget(block, plot_area);
    let l = layout::plot(inner);
    if l.canvas.width < 2 || l.canvas.height < 2 {
        return;
    }
    axes(frame, app, &l, (0.0, x_max), (0.0, y_max), tick);
    let text = TextGrid::new(app.marker, l.canvas, (0.0, x_max), (0.0, y_max));
    // Cases of one design share its envelope (unless a case changes the bus): drawn once,
    // and tagged only when they differ.
    let mut envelopes: Vec<&Envelope> = Vec::new();
    for (_, env, _) in &parts {
        if !envelopes.contains(&env) {
            envelopes.push(env);
        }
    }
    let tagged = envelopes.len() > 1;
    let canvas = Canvas::default()
        .marker(app.marker)
        .x_bounds([0.0, x_max])
        .y_bounds([0.0, y_max])
        .paint(|ctx| {
            for (k, (d, env, traj)) in parts.iter().enumerate() {
                let first = parts[..k].iter().all(|(_, e, _)| e != env);
                if first {
                    draw_envelope(ctx, app, env, &text, tagged.then_some(d.tag), side);
                }
                polyline(ctx, &traj.points, app.theme.color(Role::Series(d.series)));
            }
            for (d, _, traj) in &parts {
                let mark = if many {
                    format!("R{}", d.tag)
                } else {
                    "R".into()
                };
                let (w, t) = traj.rms;
                if w <= x_max && t <= y_max {
                    let (x, y) = (text.col_x(text.col_of(w)), text.row_y(t));
                    ctx.print(x, y, Span::styled(mark, style(app, Role::Selected)));
                }
            }
        });
    frame.render_widget(canvas, l.canvas);
    let lines: Vec<Line> = parts
        .iter()
        .map(|(d, env, traj)| info_line(app, d, env, traj, many, side))
        .collect();
    frame.render_widget(Paragraph::new(lines), info);
}

/// `many`: what the numbered curves are (designs or cases); `switch`: whether `o` can move
/// the plane to the other side.
fn legend(app: &App, many: Option<&str>, side: Side, switch: bool) -> Line<'static> {
    let torque = match side {
        Side::Motor => "|T_m|",
        Side::Output => "|τ_a|",
    };
    let trajectory = match many {
        Some(each) => format!("1 2 …: {torque} of each {each}"),
        None => format!("{torque} trajectory"),
    };
    let limits = match side {
        Side::Motor => ["T_N rated · ", "T_max peak, V: bus voltage limit "],
        Side::Output => ["T_R rated · ", "T_peak (64), ω_max/n (65) "],
    };
    let mut spans = vec![
        Span::raw(" "),
        Span::styled(trajectory, style(app, Role::Series(0))),
        Span::styled(" · R: RMS point · ", style(app, Role::Selected)),
        Span::styled(limits[0], style(app, Role::Warn)),
        Span::styled(limits[1], style(app, Role::Bad)),
        Span::styled("[N m] ", style(app, Role::Title)),
    ];
    if switch {
        let other = match side {
            Side::Motor => "o: reducer output ",
            Side::Output => "o: motor side ",
        };
        spans.push(Span::styled(other, style(app, Role::Dim)));
    }
    Line::from(spans)
}

/// The rated box, the peak envelope and the maximum speed, each named where it starts.
fn draw_envelope(
    ctx: &mut Context,
    app: &App,
    e: &Envelope,
    text: &TextGrid,
    tag: Option<char>,
    side: Side,
) {
    let suffix = tag.map(|t| t.to_string()).unwrap_or_default();
    let [rated_name, peak_name, max_name] = side.names();
    let rated = app.theme.color(Role::Warn);
    polyline(
        ctx,
        &[
            (0.0, e.rated_torque),
            (e.rated_speed, e.rated_torque),
            (e.rated_speed, 0.0),
        ],
        rated,
    );
    polyline(ctx, &e.peak, app.theme.color(Role::Bad));
    // The catalog's maximum speed, dotted up to the peak torque when the voltage limit
    // already ends the envelope below it.
    let reached = e.peak.iter().any(|p| p.0 >= e.max_speed);
    if !reached {
        let step = 2.0 * text.cell_height();
        let coords: Vec<(f64, f64)> = (0..)
            .map(|k| (e.max_speed, (f64::from(k) + 0.5) * step))
            .take_while(|p| p.1 <= e.peak_torque)
            .collect();
        ctx.draw(&Points {
            coords: &coords,
            color: app.theme.color(Role::Bad),
        });
    }
    let mut label = |col: u16, y: f64, name: String, role: Role| {
        let (x, y) = (text.col_x(col), text.row_y(y));
        ctx.print(x, y, Span::styled(name, style(app, role)));
    };
    label(
        1,
        e.rated_torque,
        format!("{rated_name}{suffix}"),
        Role::Warn,
    );
    label(1, e.peak_torque, format!("{peak_name}{suffix}"), Role::Bad);
    if let Some(corner) = e.corner_speed.filter(|&c| c < e.max_speed) {
        // Partway down the voltage-limit curve, just right of it.
        let on_curve = e
            .peak
            .iter()
            .find(|p| p.0 > corner && p.1 < 0.6 * e.peak_torque);
        if let Some(&(w, t)) = on_curve {
            label(text.col_of(w) + 1, t, format!("V{suffix}"), Role::Bad);
        }
    }
    // The torque left at the maximum speed, where its line rises from the axis.
    let name = format!("{max_name}{suffix}");
    let col = text
        .col_of(e.max_speed)
        .saturating_sub(name.chars().count() as u16 / 2);
    label(col, e.peak_torque + text.cell_height(), name, Role::Bad);
}

fn info_line(
    app: &App,
    d: &Operating,
    env: &Envelope,
    traj: &Trajectory,
    many: bool,
    side: Side,
) -> Line<'static> {
    if side == Side::Output {
        return output_info_line(app, d, env, traj, many);
    }
    let (w, t) = traj.rms;
    let (relation, role) = if t <= env.rated_torque {
        ("≤", Role::Good)
    } else {
        (">", Role::Bad)
    };
    let corner = match (env.corner_speed, env.no_load_speed) {
        (Some(c), Some(n)) => format!(
            "V_max {} V: corner {} rpm, no-load {} rpm",
            tick(env.max_voltage),
            tick(c),
            tick(n)
        ),
        _ => format!("V_max {} V cannot hold T_max", tick(env.max_voltage)),
    };
    Line::from(vec![
        Span::styled(who(d, many), style(app, Role::Title)),
        Span::styled(
            format!(
                "T_rms {} {relation} T_N {} N m (57) at ω_rms {} rpm",
                tick(t),
                tick(env.rated_torque),
                tick(w)
            ),
            style(app, role),
        ),
        Span::styled(
            format!(" · {corner} · {}", d.motor.id),
            style(app, Role::Dim),
        ),
    ])
}

/// The tag (and a case's name) that starts an info line when several share the plane.
fn who(d: &Operating, many: bool) -> String {
    match (many, d.name.is_empty()) {
        (false, _) => " ".into(),
        (true, true) => format!(" {} ", d.tag),
        (true, false) => format!(" {} {}: ", d.tag, d.name),
    }
}

/// The RMS output torque against the reducer's rated torque, then its peak and speed limits.
fn output_info_line(
    app: &App,
    d: &Operating,
    env: &Envelope,
    traj: &Trajectory,
    many: bool,
) -> Line<'static> {
    let (w, t) = traj.rms;
    let (relation, role) = if t <= env.rated_torque {
        ("≤", Role::Good)
    } else {
        (">", Role::Bad)
    };
    let id = d.reducer.map_or("", |r| r.id.as_str());
    Line::from(vec![
        Span::styled(who(d, many), style(app, Role::Title)),
        Span::styled(
            format!(
                "τ_rms {} {relation} T_R {} N m at q̇_rms {} rpm",
                tick(t),
                tick(env.rated_torque),
                tick(w)
            ),
            style(app, role),
        ),
        Span::styled(
            format!(
                " · T_peak {} N m (64) · ω_max/n {} rpm (65) · {id} n {}",
                tick(env.peak_torque),
                tick(env.max_speed),
                tick(d.ratio)
            ),
            style(app, Role::Dim),
        ),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_at_the_maximum_speed_interpolates() {
        assert_eq!(
            clip_at((1.0, 10.0), (3.0, 6.0), 2.0),
            vec![(1.0, 10.0), (2.0, 8.0)]
        );
        assert_eq!(
            clip_at((1.0, 10.0), (1.5, 6.0), 2.0),
            vec![(1.0, 10.0), (1.5, 6.0)]
        );
        assert!(clip_at((2.5, 10.0), (3.0, 6.0), 2.0).is_empty());
    }
}
