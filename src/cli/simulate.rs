//! `servopt simulate`: one design through the task: objectives, a margins table, and
//! optionally JSON and a CSV of the time series.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::bail;
use clap::ValueEnum;
use serde_json::json;

use super::ScenarioArgs;
use crate::design::file::load_member;
use crate::design::{Design, Evaluator, Outcome};
use crate::scenario::{Catalog, EnergyObjective};
use crate::sim::metrics::Energy;
use crate::sim::trace::Trace;
use crate::sim::{Mode, RunEnd};
use crate::util::{check_new_output, same_file, write_atomic, Num};

#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Design file (motor ids and the 18 gains), or a front.toml with --member.
    #[arg(long, value_name = "FILE")]
    pub design: PathBuf,
    /// The member of a front file to simulate: its id (e.g. e4821) or 1-based position
    /// (3 or #3).
    #[arg(long, value_name = "ID")]
    pub member: Option<String>,
    /// Refuse a design whose recorded scenario or catalog hash differs from the files in
    /// use, or is not recorded (a warning otherwise).
    #[arg(long)]
    pub strict: bool,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
    /// Write the time series to this CSV file; with several load cases, one file per case,
    /// FILE's stem followed by the case's name (out.csv: out.nominal.csv, out.max-payload.csv).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Replace the --csv file if it exists.
    #[arg(long)]
    pub force: bool,
    #[arg(long, value_enum, default_value_t)]
    pub integrator: Integrator,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ValueEnum)]
pub enum Integrator {
    /// The search's integrator, at `simulation.rtol`.
    #[default]
    Fast,
    /// The tight-tolerance reference, at `simulation.reference_rtol`.
    Reference,
}

pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    let loaded = args.scenario.preflight(&Default::default())?;
    let (scenario, catalog) = (&loaded.scenario, &loaded.catalog);
    let loaded_design = load_member(&args.design, args.member.as_deref(), scenario, catalog)?;
    for warning in loaded_design.vet(args.strict)? {
        eprintln!("{warning}");
    }
    let design = loaded_design.design;
    let evaluator = Evaluator::new(scenario, catalog)?;
    let case_names: Vec<&str> = evaluator.cases().map(|(name, _)| name).collect();
    let csv_paths = args
        .csv
        .as_ref()
        .map_or_else(Vec::new, |csv| case_csv_paths(csv, &case_names));
    for csv in &csv_paths {
        refuse_input_as_output(csv, args)?;
        check_new_output(csv, args.force)?;
    }
    let mode = match args.integrator {
        Integrator::Fast => Mode::Fast,
        Integrator::Reference => Mode::Reference,
    };
    let mut traces: Vec<Trace> = csv_paths
        .iter()
        .map(|_| Trace::new(evaluator.n_joints(), scenario.simulation.output_interval))
        .collect();
    // A ringing design under the reference integrator can take seconds: show that it works.
    let spinner = indicatif::ProgressBar::new_spinner().with_message("simulating");
    spinner.enable_steady_tick(std::time::Duration::from_millis(120));
    let outcome = evaluator.evaluate_traced(&design, mode, &mut traces);
    spinner.finish_and_clear();
    let outcome = outcome?;
    for (path, trace) in csv_paths.iter().zip(&traces) {
        write_atomic(path, trace_csv(trace)?.as_bytes())?;
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json_report(
                &design,
                catalog,
                &outcome,
                &evaluator,
                scenario.optimizer.energy_objective
            ))?
        );
    } else {
        print!(
            "{}",
            text_report(
                &design,
                catalog,
                &outcome,
                &evaluator,
                scenario.optimizer.energy_objective
            )
        );
    }
    Ok(if outcome.feasible() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(INFEASIBLE)
    })
}

/// Even `--force` does not write the time series over a file this run reads.
fn refuse_input_as_output(csv: &Path, args: &Args) -> anyhow::Result<()> {
    let inputs = [
        Some(&args.design),
        args.scenario.scenario.as_ref(),
        args.scenario.catalog.as_ref(),
    ];
    match inputs.into_iter().flatten().find(|p| same_file(csv, p)) {
        Some(input) => bail!(
            "--csv {} is an input of this run ({}); choose another file",
            csv.display(),
            input.display()
        ),
        None => Ok(()),
    }
}

/// Where `--csv FILE` writes each case's time series: FILE itself for one case; otherwise
/// FILE's stem, the case's name (characters other than letters, digits, `-` and `_` as `_`)
/// and FILE's extension.
fn case_csv_paths(csv: &Path, cases: &[&str]) -> Vec<PathBuf> {
    if cases.len() == 1 {
        return vec![csv.to_path_buf()];
    }
    let stem = csv
        .file_stem()
        .map_or_else(Default::default, |s| s.to_os_string());
    let ext = csv.extension().map(|e| e.to_string_lossy().into_owned());
    cases
        .iter()
        .map(|name| {
            let safe = crate::util::file_safe(name);
            let mut file = stem.clone();
            file.push(format!(".{safe}"));
            if let Some(ext) = &ext {
                file.push(format!(".{ext}"));
            }
            csv.with_file_name(file)
        })
        .collect()
}

/// Exit status of a run that completed but found the design infeasible.
const INFEASIBLE: u8 = 3;

/// Per joint: the reducer's catalog id (`None` when fixed) and ratio.
fn reducer_rows(design: &Design, ev: &Evaluator) -> Vec<(Option<String>, f64)> {
    let ratios = ev.reducers(design).unwrap_or_default();
    let cat = ev.scenario.reducer_catalog.as_ref();
    ratios
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let id = design
                .reducer(k)
                .and_then(|i| cat.and_then(|c| c.reducers.get(i)))
                .map(|r| r.id.clone());
            (id, r.ratio)
        })
        .collect()
}

fn text_report(
    design: &Design,
    catalog: &Catalog,
    o: &Outcome,
    ev: &Evaluator,
    f1: EnergyObjective,
) -> String {
    let mut s = String::new();
    let reducers = reducer_rows(design, ev);
    for (k, &m) in design.motors.iter().enumerate() {
        let motor = &catalog.motors[m];
        s += &format!(
            "joint {}: #{} {} ({} {}), {:.3} kg\n",
            k + 1,
            motor.index,
            motor.id,
            motor.brand,
            motor.model,
            Num(motor.mass)
        );
        if let Some((Some(id), ratio)) = reducers.get(k) {
            s += &format!("         reducer {id}, ratio {:.4}\n", Num(*ratio));
        }
    }
    let ob = &o.objectives;
    let f1_unit = match f1 {
        EnergyObjective::Paper => "W^2 s",
        EnergyObjective::Joules => "J (drawn)",
    };
    s += &format!(
        "f1 energy   {:.6e} {f1_unit}\nf2 tracking {:.6e} rad^2 s\nf3 weight   {:.3} kg (drive train: motors and catalog reducers)\n",
        ob.energy,
        ob.tracking,
        Num(ob.weight)
    );
    s += &energy_text(&o.energy_j);
    if o.cases.len() > 1 {
        s += &cases_text(o);
    }
    s += &format!(
        "run: {} ({} steps); {}\n\n",
        end_text(&o.end),
        o.steps,
        if o.feasible() {
            "feasible"
        } else {
            "INFEASIBLE"
        }
    );
    s += &format!(
        "{:<20} {:>5} {:>5} {:>14} {:>14} {:>10}\n",
        "constraint", "eq.", "joint", "value", "limit", "margin"
    );
    for (i, m) in o.margins.iter().enumerate() {
        let flag = if m.margin < 0.0 { "  <- violated" } else { "" };
        // with several cases, each margin is its worst case's, named after it
        let case = match o.cases.get(o.margin_cases[i]) {
            Some(c) if o.cases.len() > 1 => format!("  [{}]", c.name),
            _ => String::new(),
        };
        s += &format!(
            "{:<20} {:>5} {:>5} {:>14} {:>14} {:>10.4}{flag}{case}\n",
            m.constraint.key(),
            m.constraint.equation(),
            m.joint + 1,
            format!("{:.4} {}", Num(m.value), m.constraint.unit()),
            format!("{:.4}", Num(m.limit)),
            Num(m.margin)
        );
    }
    s
}

fn energy_text(e: &Energy) -> String {
    format!(
        "energy      drawn {:.4} J, regenerated {:.4} J; losses: copper {:.4} J, friction {:.4} J, reducer {:.4} J\n",
        Num(e.drawn),
        Num(e.regenerated),
        Num(e.copper_loss),
        Num(e.friction_loss),
        Num(e.reducer_loss)
    )
}

/// One line per load case: its weight, objectives and verdict.
fn cases_text(o: &Outcome) -> String {
    let mut s = format!(
        "\n{:<20} {:>7} {:>13} {:>13} {:>12} {:>10}\n",
        "case", "weight", "f1", "f2", "drawn J", "worst"
    );
    for c in &o.cases {
        let x = &c.outcome;
        s += &format!(
            "{:<20} {:>7.4} {:>13.6e} {:>13.6e} {:>12.4} {:>10.4}{}\n",
            c.name,
            Num(c.weight),
            x.objectives.energy,
            x.objectives.tracking,
            Num(x.energy_j.drawn),
            Num(x.worst_margin()),
            if x.feasible() { "" } else { "  INFEASIBLE" }
        );
    }
    s
}

fn end_text(end: &RunEnd) -> String {
    match end {
        RunEnd::Completed => "completed".to_string(),
        RunEnd::Diverged { t } => format!("diverged at t = {:.4} s", Num(*t)),
        RunEnd::StepLimit { t } => format!("did not finish: out of steps at t = {:.4} s", Num(*t)),
    }
}

fn margins_json(o: &Outcome, name_cases: bool) -> Vec<serde_json::Value> {
    o.margins
        .iter()
        .zip(&o.margin_cases)
        .map(|(m, &c)| {
            let mut v = json!({"constraint": m.constraint.key(), "equation": m.constraint.equation(), "joint": m.joint + 1, "value": m.value, "limit": m.limit, "unit": m.constraint.unit(), "margin": m.margin});
            if name_cases {
                v["case"] = json!(o.cases[c].name);
            }
            v
        })
        .collect()
}

/// f1's key names its unit: `energy_w2_s` (the paper's), or `energy_j` under
/// `optimizer.energy_objective = "joules"`.
fn objectives_json(o: &Outcome, f1: EnergyObjective) -> serde_json::Value {
    let key = match f1 {
        EnergyObjective::Paper => "energy_w2_s",
        EnergyObjective::Joules => "energy_j",
    };
    json!({key: o.objectives.energy, "tracking_rad2_s": o.objectives.tracking, "weight_kg": o.objectives.weight})
}

fn energy_json(e: &Energy) -> serde_json::Value {
    json!({"drawn": e.drawn, "regenerated": e.regenerated, "copper_loss": e.copper_loss, "friction_loss": e.friction_loss, "reducer_loss": e.reducer_loss})
}

fn json_report(
    design: &Design,
    catalog: &Catalog,
    o: &Outcome,
    ev: &Evaluator,
    f1: EnergyObjective,
) -> serde_json::Value {
    let reducers: Vec<serde_json::Value> = reducer_rows(design, ev)
        .into_iter()
        .map(|(id, ratio)| json!({"id": id, "ratio": ratio}))
        .collect();
    let margins = margins_json(o, true);
    let cases: Vec<serde_json::Value> = o
        .cases
        .iter()
        .map(|c| {
            let x = &c.outcome;
            json!({"name": c.name, "weight": c.weight, "objectives": objectives_json(x, f1), "feasible": x.feasible(), "run": {"end": end_text(&x.end), "steps": x.steps}, "margins": margins_json(x, false), "energy_j": energy_json(&x.energy_j)})
        })
        .collect();
    let ids: Vec<&str> = design
        .motors
        .iter()
        .map(|&m| catalog.motors[m].id.as_str())
        .collect();
    json!({
        "motors": ids,
        "objectives": objectives_json(o, f1),
        "feasible": o.feasible(),
        "violation": o.violation(),
        "run": {"end": end_text(&o.end), "steps": o.steps},
        "margins": margins,
        "reducers": reducers,
        "energy_j": energy_json(&o.energy_j),
        "cases": cases,
    })
}

/// t, then per joint: q_a, e, qdot_a, i_q, i_d, v_q, v_d, v_abc, i_abc, T_m, tau_a.
fn trace_csv(trace: &Trace) -> anyhow::Result<String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let cols = [
        "q_rad", "e_rad", "qd_rad_s", "iq_a", "id_a", "vq_v", "vd_v", "va_v", "vb_v", "vc_v",
        "ia_a", "ib_a", "ic_a", "tm_nm", "tau_nm",
    ];
    let mut header = vec!["t_s".to_string()];
    for k in 1..=trace.joints.len() {
        header.extend(cols.iter().map(|c| format!("j{k}_{c}")));
    }
    w.write_record(&header)?;
    for (i, t) in trace.t.iter().enumerate() {
        let mut row = vec![t.to_string()];
        for j in &trace.joints {
            let v = [
                j.q[i],
                j.e[i],
                j.qd[i],
                j.iq[i],
                j.id[i],
                j.vq[i],
                j.vd[i],
                j.v_abc[0][i],
                j.v_abc[1][i],
                j.v_abc[2][i],
                j.i_abc[0][i],
                j.i_abc[1][i],
                j.i_abc[2][i],
                j.tm[i],
                j.tau[i],
            ];
            row.extend(v.iter().map(|x| x.to_string()));
        }
        w.write_record(&row)?;
    }
    Ok(String::from_utf8(w.into_inner()?)?)
}
