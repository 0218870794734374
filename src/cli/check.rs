//! `servopt check`: validate a scenario and its catalog, run the commands' pre-flight on them
//! (`crate::design::preflight`), summarise them, lint the catalog.
//!
//! Exit status 0 when both files are valid and a run would start (warnings allowed), 1 on any
//! error; errors go to stderr, once each, as `file:line:col: key: expected ..., found ...`.

use std::collections::BTreeMap;
use std::fmt::Write;
use std::process::ExitCode;

use crate::design::constraints::coordinate_limits;
use crate::design::preflight::{bytes, preflight, Estimate, Request};
use crate::scenario::lint::{self, Warning};
use crate::scenario::{
    Actuator, Catalog, Issue, JointKind, JointLimits, Loaded, Scenario, DEFAULT_SCENARIO_FILE,
};
use crate::util::Num;

use super::{preflight_error, ScenarioArgs};

#[derive(Debug, Clone, Default, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
}

pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    let checked = args.scenario.load_checked()?;
    let cleared = preflight(&checked, &Request::default()).map_err(preflight_error)?;
    let loaded = &checked.loaded;
    let warnings = lint::lint_catalog(&loaded.catalog, &loaded.scenario.electrical);
    print!("{}", summary(loaded));
    println!("          from {}", checked.catalog_origin);
    print!("{}", sizes(&cleared.estimate));
    print!("{}", range_report(&checked.warnings));
    print!("{}", lint_report(&warnings));
    println!(
        "ok: scenario and catalog are valid and pass the pre-flight ({} warnings)",
        warnings.len() + checked.warnings.len()
    );
    Ok(ExitCode::SUCCESS)
}

/// What a run of this scenario costs, as the pre-flight estimated it.
fn sizes(e: &Estimate) -> String {
    format!(
        "pre-flight  P1 and P2 reached, plant built, every motor mounts on every actuator\n\
         search      {} x {} generations = {} evaluations, about {} of the {} available ({})\n\
         time series {} samples, about {}\n",
        e.population,
        e.generations,
        e.evaluations,
        bytes(e.search_bytes),
        bytes(u128::from(e.memory)),
        e.memory_source,
        e.trace_samples,
        bytes(e.trace_bytes),
    )
}

/// Values outside their usual band ([`crate::scenario::ranges`]), located.
fn range_report(warnings: &[Issue]) -> String {
    let mut out = format!(
        "
ranges: {} warnings
",
        warnings.len()
    );
    for w in warnings {
        let _ = writeln!(out, "warning: {w}");
    }
    out
}

/// What was loaded, in the order a reader checks it.
pub fn summary(loaded: &Loaded) -> String {
    let Loaded {
        scenario: s,
        catalog,
    } = loaded;
    let mut out = String::new();
    let file = s.source.as_ref().map_or_else(
        || DEFAULT_SCENARIO_FILE.to_string(),
        |p| p.display().to_string(),
    );
    let _ = writeln!(out, "scenario  {} ({file})", s.name);
    let _ = writeln!(out, "          {}", s.description);
    let _ = writeln!(out, "hash      sha256 {}", s.hash);
    out.push_str(&links(s));
    let revolute: Vec<&str> = revolute_joints(s).collect();
    let _ = writeln!(
        out,
        "revolute joints (n = {}): {}",
        revolute.len(),
        revolute.join(", ")
    );
    let actuated = &s.robot.coupling.actuated;
    let _ = writeln!(
        out,
        "actuated coordinates (n_a = {}): {}",
        actuated.len(),
        actuated.join(", ")
    );
    out.push_str(&actuators(s, catalog));
    let _ = writeln!(
        out,
        "catalog   {}: {} motors (sha256 {})",
        catalog.name,
        catalog.motors.len(),
        catalog.hash
    );
    out
}

fn revolute_joints(s: &Scenario) -> impl Iterator<Item = &str> {
    s.robot
        .links
        .iter()
        .filter(|l| l.joint.kind == JointKind::Revolute)
        .map(|l| l.joint.name.as_str())
}

fn links(s: &Scenario) -> String {
    let links = &s.robot.links;
    let total: f64 = links.iter().map(|l| l.inertial.mass).sum();
    let mut out = format!("links     {}, {:.3} kg in total\n", links.len(), Num(total));
    let wl = links
        .iter()
        .map(|l| l.name.len())
        .max()
        .unwrap_or(0)
        .max(10);
    let wj = links
        .iter()
        .map(|l| l.joint.name.len())
        .max()
        .unwrap_or(0)
        .max(12);
    let _ = writeln!(
        out,
        "  {:<wl$} {:<wl$} {:<wj$} {:<9} {:>10}",
        "link", "parent", "joint", "type", "mass [kg]"
    );
    for l in links {
        let parent = l
            .parent
            .and_then(|p| links.get(p))
            .map_or("world", |p| p.name.as_str());
        let kind = match l.joint.kind {
            JointKind::Fixed => "fixed",
            JointKind::Revolute => "revolute",
        };
        let _ = writeln!(
            out,
            "  {:<wl$} {:<wl$} {:<wj$} {:<9} {:>10.4}",
            l.name,
            parent,
            l.joint.name,
            kind,
            Num(l.inertial.mass)
        );
    }
    out
}

fn actuators(s: &Scenario, catalog: &Catalog) -> String {
    let mut out = String::from("actuators\n");
    for a in &s.actuators {
        let coordinate = s
            .robot
            .coupling
            .actuated
            .get(a.coordinate)
            .map_or("?", String::as_str);
        let mount = s
            .robot
            .links
            .get(a.mount.link)
            .map_or("?", |l| l.name.as_str());
        let r = &a.reducer;
        if !a.reducer_choices.is_empty() {
            let ratios: Vec<String> = s
                .reducer_catalog
                .iter()
                .flat_map(|c| a.reducer_choices.iter().map(|&i| &c.reducers[i]))
                .map(|r| format!("{}", Num(r.ratio)))
                .collect();
            let _ = writeln!(
                out,
                "  {:<4} {:<8} reducer chosen from {} (ratios {}) motor on {mount}",
                a.name,
                coordinate,
                a.reducer_choices.len(),
                ratios.join(" ")
            );
            continue;
        }
        let _ = writeln!(
            out,
            "  {:<4} {:<8} ratio {:<6} efficiency {:<5} motor on {mount}",
            a.name,
            coordinate,
            Num(r.ratio),
            Num(r.efficiency)
        );
        out.push_str(&motor_list(a, catalog));
    }
    out.push_str(&joint_limits(s));
    out
}

/// The motors an actuator's gene spans: every one, or its list by id.
fn motor_list(a: &Actuator, catalog: &Catalog) -> String {
    let all = a.allowed_motors.is_empty() || a.allowed_motors.len() == catalog.motors.len();
    if all {
        return format!(
            "       motors: all {} of the catalog\n",
            catalog.motors.len()
        );
    }
    let ids: Vec<&str> = a
        .allowed_motors
        .iter()
        .filter_map(|&i| catalog.motors.get(i))
        .map(|m| m.id.as_str())
        .collect();
    format!("       motors ({}): {}\n", ids.len(), ids.join(", "))
}

/// The limits of the joint each coordinate drives, as the margins check them (in q_a).
fn joint_limits(s: &Scenario) -> String {
    let rows: Vec<(usize, JointLimits)> = (0..s.actuators.len())
        .filter_map(|k| coordinate_limits(s, k).map(|l| (k, l)))
        .collect();
    if rows.is_empty() {
        return "joint limits: none\n".into();
    }
    let cell = |v: Option<f64>| v.map_or_else(|| "none".to_string(), |v| format!("{:.4}", Num(v)));
    let mut out = format!(
        "joint limits (checked on the run as joint_position, joint_speed, joint_effort)\n  {:<4} {:>12} {:>12} {:>16} {:>12}\n",
        "", "lower [rad]", "upper [rad]", "velocity [rad/s]", "effort [N m]"
    );
    for (k, l) in rows {
        let _ = writeln!(
            out,
            "  {:<4} {:>12} {:>12} {:>16} {:>12}",
            s.actuators[k].name,
            cell(l.lower),
            cell(l.upper),
            cell(l.velocity),
            cell(l.effort)
        );
    }
    out
}

/// A count per kind, then one line per warning.
pub fn lint_report(warnings: &[Warning]) -> String {
    let mut counts = BTreeMap::new();
    for w in warnings {
        *counts.entry(w.kind).or_insert(0usize) += 1;
    }
    let parts: Vec<String> = counts
        .iter()
        .map(|(kind, n)| format!("{n} {}", kind.label()))
        .collect();
    let mut out = format!(
        "\nlint: {} warnings ({})\n",
        warnings.len(),
        parts.join(", ")
    );
    for w in warnings {
        let _ = writeln!(out, "warning: {w}");
    }
    out
}
