//! The report's Markdown text.

use super::figures::Figure;
use super::front::{vector, Picks, Run};
use super::{Chosen, Detail};
use crate::design::file::DesignFile;
use crate::design::Outcome;
use crate::scenario::{Catalog, Scenario, Segment, Task};
use crate::sim::RunEnd;

pub struct Parts<'a> {
    pub scenario: &'a Scenario,
    pub catalog: &'a Catalog,
    pub run: &'a Run,
    pub picks: &'a Picks,
    pub detail: &'a Detail,
    pub front_figures: &'a [Figure],
    pub detail_figures: &'a [Figure],
    /// The second load case on: its name and figures.
    pub case_figures: &'a [(String, &'a [Figure])],
}

pub fn report(p: &Parts) -> String {
    let mut s = format!("# servopt report: {}\n\n", p.run.front.run.scenario);
    s += &run_section(p);
    s += &front_section(p);
    s += &detail_section(p);
    s
}

fn run_section(p: &Parts) -> String {
    let r = &p.run.front.run;
    let mut s = String::from("## Run\n\n| item | value |\n|---|---|\n");
    let rows = [
        ("scenario", r.scenario.clone()),
        ("scenario hash", format!("`{}`", r.scenario_hash)),
        ("seed", r.seed.to_string()),
        ("population", r.population.to_string()),
        ("generations", r.generations.to_string()),
        ("evaluations", r.evaluations.to_string()),
        ("wall time", format!("{:.1} s", r.wall_time_s)),
        ("final hypervolume", format!("{:.6}", r.hypervolume)),
        ("front size", p.run.front.designs.len().to_string()),
        ("feasible designs found", (!r.no_feasible).to_string()),
    ];
    for (k, v) in rows {
        s += &format!("| {k} | {v} |\n");
    }
    for (k, v) in task_rows(p.scenario) {
        s += &format!("| {k} | {v} |\n");
    }
    if r.scenario_hash != p.scenario.hash {
        s += &format!(
            "\n**Warning:** the run's scenario hash differs from the scenario reported on \
             (`{}`); the designs were re-simulated under the latter.\n",
            p.scenario.hash
        );
    }
    s + "\n"
}

/// The task, or each load case's task with the case's weight: what the designs were sized for.
fn task_rows(scenario: &Scenario) -> Vec<(String, String)> {
    if scenario.cases.is_empty() {
        return vec![("task".into(), task_summary(&scenario.task))];
    }
    scenario
        .cases
        .iter()
        .zip(crate::design::cases::weights(scenario))
        .map(|(c, weight)| {
            (
                format!("case {}", c.name),
                format!("weight {}; {}", num(weight), task_summary(&c.task)),
            )
        })
        .collect()
}

/// A task in one line: its segments by kind and its length, moves timed by their limits
/// included once the scenario's tasks are timed (`design::cases::time_tasks`).
pub fn task_summary(task: &Task) -> String {
    let count = |kind: fn(&Segment) -> bool| task.segments.iter().filter(|s| kind(s)).count();
    let moves = count(|s| matches!(s, Segment::Move(_)));
    let dwells = count(|s| matches!(s, Segment::Dwell(_)));
    let events = count(|s| matches!(s, Segment::Payload { .. }));
    let plural = |n: usize, what: &str| format!("{n} {what}{}", if n == 1 { "" } else { "s" });
    let total = task.duration();
    format!(
        "{}, {}, {}; a {} s cycle run {} ({} s)",
        plural(moves, "move"),
        plural(dwells, "dwell"),
        plural(events, "payload event"),
        num(total / task.repeat.max(1) as f64),
        match task.repeat {
            1 => "once".to_string(),
            n => format!("{n} times"),
        },
        num(total)
    )
}

fn front_section(p: &Parts) -> String {
    let mut s = String::from("## Pareto front\n\n");
    s += "f1 is the energy objective (76), the integral of |P_M|^2 with P_M = W_E + W_M \
          (W^2 s), f2 the tracking error (rad^2 s), f3 the motors' \
          weight (kg). S1 is the feasible member with the least energy, S2 the one with the \
          least tracking error, and the knee the feasible member whose objective vector, \
          min-max normalized over the feasible members, lies closest (Euclidean) to the \
          ideal point.\n\n";
    if p.run.front.run.no_feasible {
        s += "**No feasible design was found**: the front holds the least-infeasible designs, \
              and S1, S2 and the knee are picked among all of them.\n\n";
    }
    s += &format!("{}\n", range_table(p.run));
    s += "| design | member | motors | f1 energy (W^2 s) | f2 tracking (rad^2 s) | f3 drive-train weight (kg) | smallest margin |\n|---|---|---|---|---|---|---|\n";
    for (name, k) in [
        ("S1", p.picks.s1),
        ("S2", p.picks.s2),
        ("knee", p.picks.knee),
    ] {
        s += &member_row(name, k, &p.run.front.designs[k]);
    }
    s += "\n";
    s += &figure_list(p.front_figures);
    s
}

fn range_table(run: &Run) -> String {
    let vs: Vec<[f64; 3]> = run
        .front
        .designs
        .iter()
        .filter_map(|d| d.objectives.as_ref())
        .filter(|o| o.feasible || run.front.run.no_feasible)
        .map(vector)
        .collect();
    let mut s = String::from("| objective | min | max |\n|---|---|---|\n");
    for (k, name) in [
        "f1 energy (W^2 s)",
        "f2 tracking (rad^2 s)",
        "f3 drive-train weight (kg)",
    ]
    .iter()
    .enumerate()
    {
        let lo = vs.iter().map(|v| v[k]).fold(f64::INFINITY, f64::min);
        let hi = vs.iter().map(|v| v[k]).fold(f64::NEG_INFINITY, f64::max);
        s += &format!("| {name} | {} | {} |\n", num(lo), num(hi));
    }
    s
}

fn member_row(name: &str, k: usize, d: &DesignFile) -> String {
    let motors = d.design.motors.join(", ");
    match &d.objectives {
        Some(o) => format!(
            "| {name} | {} | {motors} | {} | {} | {} | {} |\n",
            k + 1,
            num(o.energy_w2_s),
            num(o.tracking_rad2_s),
            num(o.weight_kg),
            worst(d.margins.iter().map(|m| m.margin))
        ),
        None => format!("| {name} | {} | {motors} | - | - | - | - |\n", k + 1),
    }
}

fn detail_section(p: &Parts) -> String {
    let d = p.detail;
    let what = match &d.chosen {
        Chosen::Knee(k) => format!("the knee of the front (member {})", k + 1),
        Chosen::Member(k) => format!("member {} of the front", k + 1),
        Chosen::File(path) => format!("the design file `{}`", path.display()),
    };
    let mut s = format!("## Chosen design\n\nThe design reported in detail is {what}.\n\n");
    s += &motor_table(p);
    s += &gain_table(&d.file);
    s += &outcome_text(&d.outcome);
    s += "### Time series\n\n";
    s += &figure_list(p.detail_figures);
    s += "### Margins\n\nA margin is (limit - value) / limit; negative means violated.\n\n";
    s += &margins_table(&d.outcome);
    if d.outcome.cases.len() > 1 {
        s += &cases_section(p);
    }
    s
}

/// Several load cases: one row each, and the time series of the second case on (the figures
/// above are the first case's).
fn cases_section(p: &Parts) -> String {
    let o = &p.detail.outcome;
    let mut s = format!(
        "### Load cases\n\nf1 and f2 above are the duty-weighted sums over the cases, each \
         margin the worst over them (case named in the last column). The time series above \
         are those of case `{}`.\n\n",
        o.cases[0].name
    );
    s += "| case | weight | f1 | f2 | drawn (J) | regenerated (J) | copper (J) | friction (J) | worst margin |\n|---|---|---|---|---|---|---|---|---|\n";
    for c in &o.cases {
        let (x, e) = (&c.outcome, &c.outcome.energy_j);
        s += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            c.name,
            num(c.weight),
            num(x.objectives.energy),
            num(x.objectives.tracking),
            num(e.drawn),
            num(e.regenerated),
            num(e.copper_loss),
            num(e.friction_loss),
            worst(x.margins.iter().map(|m| m.margin))
        );
    }
    s += "\n";
    for (name, figs) in p.case_figures {
        s += &format!("#### Case {name}\n\n");
        s += &figure_list(figs);
    }
    s
}

/// One row per joint: the motor, and where the scenario chooses reducers, the reducer (the
/// chosen catalog entry, or the fixed ratio).
fn motor_table(p: &Parts) -> String {
    let reducers = p
        .scenario
        .actuators
        .iter()
        .any(|a| !a.reducer_choices.is_empty());
    let mut s = String::from("| joint | motor id | paper index | brand and model | mass (kg) |");
    s += if reducers {
        " reducer | ratio | reducer mass (kg) |\n|---|---|---|---|---|---|---|---|\n"
    } else {
        "\n|---|---|---|---|---|\n"
    };
    let design = &p.detail.design;
    for (k, &m) in design.motors.iter().enumerate() {
        let motor = &p.catalog.motors[m];
        s += &format!(
            "| {} | {} | {} | {} {} | {:.3} |",
            k + 1,
            motor.id,
            motor.index,
            motor.brand,
            motor.model,
            motor.mass
        );
        if reducers {
            s += &reducer_cells(p, k);
        }
        s += "\n";
    }
    s + "\n"
}

/// The reducer of joint `k`: the chosen catalog entry's id, ratio and mass, or the fixed one's
/// ratio.
fn reducer_cells(p: &Parts, k: usize) -> String {
    let chosen = p.detail.design.reducer(k).and_then(|i| {
        let catalog = p.scenario.reducer_catalog.as_ref()?;
        catalog.reducers.get(i)
    });
    match (chosen, p.scenario.actuators.get(k)) {
        (Some(r), _) => format!(
            " {} {} {} | {} | {:.2} |",
            r.id, r.brand, r.model, r.ratio, r.mass
        ),
        (None, Some(a)) => format!(" fixed | {} | - |", a.reducer.ratio),
        (None, None) => " - | - | - |".into(),
    }
}

fn gain_table(f: &DesignFile) -> String {
    let g = &f.gains;
    let rows: [(&str, &Vec<f64>); 6] = [
        ("K_P,q (V/A)", &g.kp_q_v_per_a),
        ("K_P,d (V/A)", &g.kp_d_v_per_a),
        ("K_I,q (V/(A s))", &g.ki_q_v_per_a_s),
        ("K_I,d (V/(A s))", &g.ki_d_v_per_a_s),
        ("K_1 (1/s^2)", &g.k1_per_s2),
        ("K_2 (1/s)", &g.k2_per_s),
    ];
    let mut s = String::from("| gain | joint 1 | joint 2 | joint 3 |\n|---|---|---|---|\n");
    for (name, v) in rows {
        let cells: Vec<String> = v.iter().map(|x| num(*x)).collect();
        s += &format!("| {name} | {} |\n", cells.join(" | "));
    }
    s + "\n"
}

fn outcome_text(o: &Outcome) -> String {
    let end = match o.end {
        RunEnd::Completed => "completed".to_string(),
        RunEnd::Diverged { t } => format!("diverged at t = {t:.4} s"),
        RunEnd::StepLimit { t } => format!("did not finish: out of steps at t = {t:.4} s"),
    };
    format!(
        "Re-simulated (fast integrator): f1 = {} W^2 s, f2 = {} rad^2 s, f3 = {} kg; the run \
         {end} in {} steps; the design is **{}** (smallest constraint margin {}).\n\n",
        num(o.objectives.energy),
        num(o.objectives.tracking),
        num(o.objectives.weight),
        o.steps,
        if o.feasible() {
            "feasible"
        } else {
            "infeasible"
        },
        worst(o.margins.iter().map(|m| m.margin))
    ) + &format!(
        "Energy per cycle: {} J drawn from the DC bus, {} J returned to it; losses: copper {} J, \
         friction {} J, reducer {} J (docs/load-cases.md).\n\n",
        num(o.energy_j.drawn),
        num(o.energy_j.regenerated),
        num(o.energy_j.copper_loss),
        num(o.energy_j.friction_loss),
        num(o.energy_j.reducer_loss)
    )
}

/// The smallest margin of a table, "-" when it is empty.
fn worst(margins: impl Iterator<Item = f64>) -> String {
    let w = margins.fold(f64::INFINITY, f64::min);
    if w.is_finite() {
        format!("{w:.4}")
    } else {
        "-".into()
    }
}

pub fn margins_table(o: &Outcome) -> String {
    let several = o.cases.len() > 1;
    let mut s = String::from(if several {
        "| constraint | eq. | joint | value | limit | margin | case |\n|---|---|---|---|---|---|---|\n"
    } else {
        "| constraint | eq. | joint | value | limit | margin |\n|---|---|---|---|---|---|\n"
    });
    for (i, m) in o.margins.iter().enumerate() {
        let flag = if m.margin < 0.0 { " (violated)" } else { "" };
        let case = match o.cases.get(o.margin_cases[i]) {
            Some(c) if several => format!(" {} |", c.name),
            _ => String::new(),
        };
        s += &format!(
            "| {} | {} | {} | {} {} | {} {} | {:.4}{flag} |{case}\n",
            m.constraint.key(),
            m.constraint.equation(),
            m.joint + 1,
            num(m.value),
            m.constraint.unit(),
            num(m.limit),
            m.constraint.unit(),
            m.margin
        );
    }
    s + "\n"
}

fn figure_list(figs: &[Figure]) -> String {
    figs.iter()
        .map(|f| format!("![{}]({})\n\n*{}*\n\n", f.caption, f.file, f.caption))
        .collect()
}

/// Four significant digits, scientific outside [1e-3, 1e5).
pub fn num(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.3e}")
    } else {
        let digits = if a >= 1.0 {
            (3 - a.log10().floor() as i32).max(0) as usize
        } else {
            4
        };
        format!("{v:.digits$}")
    }
}
