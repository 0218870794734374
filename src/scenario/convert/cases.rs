//! `[tasks.<name>]`, `[[cases]]` and `optimizer.energy_objective`: file -> SI and back.
//!
//! A named task has the form of `[task]` and is converted by the same function; its errors
//! are reported at `tasks.<name>.<key>`. A case overrides `[plant]`'s scales key by key.

use std::collections::BTreeMap;

use super::import::scale;
use super::task_from_file;
use crate::scenario::checker::Checker;
use crate::scenario::file::{CaseFile, EnergyObjectiveFile, TaskFile};
use crate::scenario::ranges as r;
use crate::scenario::types::{Case, EnergyObjective, PlantMismatch, Robot, Scenario, Task};

/// The named tasks, in name order (the order of the file's `BTreeMap`), each converted as
/// `[task]` is and reported at `tasks.<name>.<key>`.
pub(crate) fn tasks_from_file(
    f: &BTreeMap<String, TaskFile>,
    robot: &Robot,
    c: &mut Checker,
) -> Vec<(String, Task)> {
    f.iter()
        .map(|(name, file)| {
            let key = format!("tasks.{}", quoted_if_needed(name));
            (name.clone(), task_from_file(file, &key, robot, c))
        })
        .collect()
}

/// A table name as a key path writes it (`tasks.pick`, `tasks."pick up"`).
fn quoted_if_needed(name: &str) -> String {
    let bare = !name.is_empty()
        && name
            .chars()
            .all(|ch| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-');
    if bare {
        name.to_string()
    } else {
        format!("{name:?}")
    }
}

/// The cases of `[[cases]]`, with the tasks and `[plant]` of `s` already converted.
pub(crate) fn cases_from_file(f: &[CaseFile], s: &Scenario, c: &mut Checker) -> Vec<Case> {
    let cases = f
        .iter()
        .enumerate()
        .map(|(i, case)| case_from_file(case, &format!("cases[{i}]"), s, c))
        .collect();
    c.unique(
        "cases",
        ".name",
        f.iter().map(|case| &case.name),
        "case name",
    );
    cases
}

fn case_from_file(f: &CaseFile, key: &str, s: &Scenario, c: &mut Checker) -> Case {
    let k = |name: &str| format!("{key}.{name}");
    c.non_empty(&k("name"), &f.name);
    let weight = c.positive(&k("weight"), f.weight, "(a duty weight)");
    let task = match &f.task {
        None => s.task.clone(),
        Some(name) => match s.tasks.iter().find(|(n, _)| n == name) {
            Some((_, t)) => t.clone(),
            None => {
                let known: Vec<&str> = s.tasks.iter().map(|(n, _)| n.as_str()).collect();
                c.fail(
                    &k("task"),
                    format!("the name of a [tasks.<name>] table (one of {known:?})"),
                    format!("\"{name}\""),
                );
                s.task.clone()
            }
        },
    };
    let payload_scale = f.payload_scale.map(|x| scale(c, &k("payload_scale"), x));
    if payload_scale.is_some_and(|x| x != 1.0) {
        c.require(
            s.plant.payload_link.is_some(),
            &k("payload_scale"),
            "plant.payload_link to name the link that carries the payload",
            "no plant.payload_link",
        );
    }
    let bus = f.bus_voltage_scale.map(|x| {
        let x = c.positive(&k("bus_voltage_scale"), x, "(a fraction of the rated bus)");
        c.plausible(&k("bus_voltage_scale"), x, &r::PLANT_SCALE)
    });
    Case {
        name: f.name.clone(),
        weight,
        task_name: f.task.clone(),
        task,
        plant: PlantMismatch {
            payload_link: s.plant.payload_link,
            payload_scale: payload_scale.unwrap_or(s.plant.payload_scale),
            friction_scale: f.friction_scale.map_or(s.plant.friction_scale, |x| {
                scale(c, &k("friction_scale"), x)
            }),
        },
        bus_voltage_scale: bus.unwrap_or(1.0),
    }
}

pub(crate) fn energy_objective(f: Option<EnergyObjectiveFile>) -> EnergyObjective {
    match f {
        None | Some(EnergyObjectiveFile::Paper) => EnergyObjective::Paper,
        Some(EnergyObjectiveFile::Joules) => EnergyObjective::Joules,
    }
}

/// Absent when "paper", so that a scenario without the key exports without it.
pub(crate) fn energy_objective_to_file(e: EnergyObjective) -> Option<EnergyObjectiveFile> {
    match e {
        EnergyObjective::Paper => None,
        EnergyObjective::Joules => Some(EnergyObjectiveFile::Joules),
    }
}

pub(crate) fn tasks_to_file(
    s: &Scenario,
    task_to_file: impl Fn(&Task) -> TaskFile,
) -> BTreeMap<String, TaskFile> {
    s.tasks
        .iter()
        .map(|(name, t)| (name.clone(), task_to_file(t)))
        .collect()
}

/// Every key written out, so that the exported file reads without `[plant]` at hand.
pub(crate) fn cases_to_file(s: &Scenario) -> Vec<CaseFile> {
    s.cases
        .iter()
        .map(|case| CaseFile {
            name: case.name.clone(),
            weight: case.weight,
            task: case.task_name.clone(),
            payload_scale: Some(case.plant.payload_scale),
            friction_scale: Some(case.plant.friction_scale),
            bus_voltage_scale: Some(case.bus_voltage_scale),
        })
        .collect()
}
