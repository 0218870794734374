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
use crate::scenario::Catalog;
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
    /// Write the time series to this CSV file.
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
    if let Some(csv) = &args.csv {
        refuse_input_as_output(csv, args)?;
        check_new_output(csv, args.force)?;
    }
    let loaded_design = load_member(&args.design, args.member.as_deref(), scenario, catalog)?;
    for warning in loaded_design.vet(args.strict)? {
        eprintln!("{warning}");
    }
    let design = loaded_design.design;
    let evaluator = Evaluator::new(scenario, catalog)?;
    let mode = match args.integrator {
        Integrator::Fast => Mode::Fast,
        Integrator::Reference => Mode::Reference,
    };
    let mut trace = args
        .csv
        .as_ref()
        .map(|_| Trace::new(evaluator.n_joints(), scenario.simulation.output_interval));
    // A ringing design under the reference integrator can take seconds: show that it works.
    let spinner = indicatif::ProgressBar::new_spinner().with_message("simulating");
    spinner.enable_steady_tick(std::time::Duration::from_millis(120));
    let outcome = evaluator.evaluate(&design, mode, trace.as_mut());
    spinner.finish_and_clear();
    let outcome = outcome?;
    if let (Some(path), Some(trace)) = (&args.csv, &trace) {
        write_atomic(path, trace_csv(trace)?.as_bytes())?;
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json_report(&design, catalog, &outcome, &evaluator))?
        );
    } else {
        print!("{}", text_report(&design, catalog, &outcome, &evaluator));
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

fn text_report(design: &Design, catalog: &Catalog, o: &Outcome, ev: &Evaluator) -> String {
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
    s += &format!(
        "f1 energy   {:.6e} W^2 s\nf2 tracking {:.6e} rad^2 s\nf3 weight   {:.3} kg (drive train: motors and catalog reducers)\n",
        ob.energy,
        ob.tracking,
        Num(ob.weight)
    );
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
    for m in &o.margins {
        let flag = if m.margin < 0.0 { "  <- violated" } else { "" };
        s += &format!(
            "{:<20} {:>5} {:>5} {:>14} {:>14} {:>10.4}{flag}\n",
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

fn end_text(end: &RunEnd) -> String {
    match end {
        RunEnd::Completed => "completed".to_string(),
        RunEnd::Diverged { t } => format!("diverged at t = {:.4} s", Num(*t)),
        RunEnd::StepLimit { t } => format!("did not finish: out of steps at t = {:.4} s", Num(*t)),
    }
}

fn json_report(
    design: &Design,
    catalog: &Catalog,
    o: &Outcome,
    ev: &Evaluator,
) -> serde_json::Value {
    let reducers: Vec<serde_json::Value> = reducer_rows(design, ev)
        .into_iter()
        .map(|(id, ratio)| json!({"id": id, "ratio": ratio}))
        .collect();
    let margins: Vec<serde_json::Value> = o
        .margins
        .iter()
        .map(|m| json!({"constraint": m.constraint.key(), "equation": m.constraint.equation(), "joint": m.joint + 1, "value": m.value, "limit": m.limit, "unit": m.constraint.unit(), "margin": m.margin}))
        .collect();
    let ids: Vec<&str> = design
        .motors
        .iter()
        .map(|&m| catalog.motors[m].id.as_str())
        .collect();
    json!({
        "motors": ids,
        "objectives": {"energy_w2_s": o.objectives.energy, "tracking_rad2_s": o.objectives.tracking, "weight_kg": o.objectives.weight},
        "feasible": o.feasible(),
        "violation": o.violation(),
        "run": {"end": end_text(&o.end), "steps": o.steps},
        "margins": margins,
        "reducers": reducers,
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
