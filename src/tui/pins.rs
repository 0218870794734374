//! Pinned designs: kept with their evaluation whatever later generations do, saved with the
//! run as `pins.toml`, listed by `B` and compared side by side.
//!
//! ```toml
//! [[pins]]
//! id = "e4213"
//! generation = 57                  # the last front that held it when pinned
//! motors = ["abb-bsm100n-4150", "abb-bsm100n-4150", "abb-bsm100n-4150"]
//! x = [12.0, 12.0, 12.0, 5.0, ...] # the decision vector: motor indexes, then the gains
//! objectives = [5.6e6, 4.53, 116.9] # f1 W^2 s, f2 rad^2 s, f3 kg
//! constraints = [0.31, ...]        # the optimizer's constraint vector (margins, completion)
//! violation = 0.0
//! ```

use serde::{Deserialize, Serialize};

use crate::design::constraints::Constraint;
use crate::design::decision::Genes;
use crate::design::front::{id_label, parse_id};
use crate::design::Design;
use crate::model::control::JointGains;
use crate::scenario::Loaded;

use super::front::{worst_margin, Entry};

/// A pinned design with everything the pins list and the compare view show.
#[derive(Debug, Clone, PartialEq)]
pub struct Pin {
    /// `e<N>`, the design's id.
    pub id: String,
    pub design: Design,
    /// f1, f2, f3 in the explorer's units (W²s, rad²s, kg).
    pub objectives: [f64; 3],
    /// The worst margin over the joints of each constraint, in [`Constraint::ALL`] order.
    pub margins: Vec<(Constraint, f64)>,
    /// Catalog ids, one per joint.
    pub motors: Vec<String>,
    pub gains: Vec<JointGains>,
    /// The generation of the data.
    pub generation: usize,
    /// The front entry it was pinned from, for drawing and re-selecting it.
    pub entry: Entry,
}

impl Pin {
    pub fn new(entry: &Entry, generation: usize, loaded: &Loaded) -> Self {
        let n = loaded.scenario.actuators.len();
        let design = Genes::new(&loaded.scenario, &loaded.catalog).design(&entry.x);
        let motors = design
            .motors
            .iter()
            .map(|&m| {
                loaded
                    .catalog
                    .motors
                    .get(m)
                    .map_or_else(|| format!("#{m}"), |m| m.id.clone())
            })
            .collect();
        Pin {
            id: id_label(entry.id),
            gains: design.gains.clone(),
            design,
            objectives: entry.objectives,
            margins: per_constraint(&entry.constraints, n),
            motors,
            generation,
            entry: entry.clone(),
        }
    }

    pub fn number(&self) -> u64 {
        self.entry.id
    }
}

/// The worst margin of each constraint over the joints, from a constraint vector laid out
/// joint by joint (`design::constraints::margins`), completion last.
fn per_constraint(constraints: &[f64], joints: usize) -> Vec<(Constraint, f64)> {
    let per_joint = Constraint::ALL.len();
    Constraint::ALL
        .iter()
        .enumerate()
        .map(|(c, &constraint)| {
            let worst = (0..joints)
                .filter_map(|k| constraints.get(k * per_joint + c).copied())
                .fold(f64::INFINITY, f64::min);
            (constraint, worst)
        })
        .collect()
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PinsFile {
    #[serde(default)]
    pins: Vec<PinRecord>,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PinRecord {
    id: String,
    generation: usize,
    motors: Vec<String>,
    x: Vec<f64>,
    objectives: [f64; 3],
    constraints: Vec<f64>,
    violation: f64,
    /// The worst load case's position (`Entry::label`); absent in files written before it.
    #[serde(default, skip_serializing_if = "is_zero")]
    label: u32,
}

fn is_zero(v: &u32) -> bool {
    *v == 0
}

/// `pins.toml` for `pins`.
pub fn to_toml(pins: &[Pin]) -> String {
    let file = PinsFile {
        pins: pins
            .iter()
            .map(|p| PinRecord {
                id: p.id.clone(),
                generation: p.generation,
                motors: p.motors.clone(),
                x: p.entry.x.clone(),
                objectives: p.objectives,
                constraints: p.entry.constraints.clone(),
                violation: p.entry.violation,
                label: p.entry.label,
            })
            .collect(),
    };
    // Plain strings, numbers and arrays: serializing cannot fail.
    toml::to_string(&file).unwrap_or_default()
}

/// The pins of a `pins.toml`; `what` names the file in errors.
pub fn from_toml(text: &str, what: &str, loaded: &Loaded) -> Result<Vec<Pin>, String> {
    let file: PinsFile = toml::from_str(text).map_err(|e| format!("{what}: {e}"))?;
    let n = loaded.scenario.actuators.len();
    file.pins
        .into_iter()
        .enumerate()
        .map(|(k, r)| {
            let bad = |why: &str| format!("{what}: pins[{k}] ({}): {why}", r.id);
            let id = parse_id(&r.id).ok_or_else(|| bad("id must read e<N>"))?;
            if r.x.len() != 7 * n {
                return Err(bad(&format!("x needs {} values for {n} joints", 7 * n)));
            }
            let motors = &loaded.catalog.motors;
            for (j, &m) in r.x[..n].iter().enumerate() {
                let recorded = r.motors.get(j).map(String::as_str);
                let ok = m.fract() == 0.0
                    && m >= 0.0
                    && motors.get(m as usize).map(|m| m.id.as_str()) == recorded;
                if !ok {
                    return Err(bad(&format!(
                        "motor {} of joint {} is not in the catalog at index {m}",
                        recorded.unwrap_or("?"),
                        j + 1
                    )));
                }
            }
            let entry = Entry {
                id,
                objectives: r.objectives,
                feasible: r.violation == 0.0,
                violation: r.violation,
                worst_margin: worst_margin(&r.constraints),
                constraints: r.constraints,
                x: r.x,
                label: r.label,
            };
            Ok(Pin::new(&entry, r.generation, loaded))
        })
        .collect()
}
