//! The design file: what the explorer exports, `optimize` writes per front member and
//! `simulate --design` reads. Motors by catalog id; gains per family, one value per joint.
//!
//! ```toml
//! [design]
//! motors = ["abb-bsm100n-1250", "abb-bsm100c-5250", "abb-bsm100c-4250"]
//! scenario = "nachi-major-axes"        # optional provenance
//! scenario_hash = "..."                # SHA-256 of the scenario file's bytes
//! catalog_hash = "..."                 # SHA-256 of the catalog file's bytes
//! seed = 1
//! generation = 1300
//! [gains]
//! kp_q_v_per_a   = [0.0008, 0.0053, 0.107]
//! kp_d_v_per_a   = [3.88, 3.24, 2.13]
//! ki_q_v_per_a_s = [9.4203, 9.5654, 8.1114]
//! ki_d_v_per_a_s = [4.5610, 2.8316, 7.6887]
//! k1_per_s2      = [760.09, 810.376, 809.77]
//! k2_per_s       = [785.81, 998.33, 850.88]
//! [objectives]                         # optional: what the writer measured
//! energy_w2_s = 5.6e6
//! ...
//! [[margins]]                          # optional
//! constraint = "max_current"
//! joint = 1
//! ...
//! ```
//!
//! A front file (`front.toml`: a `[[designs]]` array of such tables, each with an `id`) is
//! read member by member: [`load_member`].

use crate::design::constraints::Margin;
use crate::design::decision::{gain, Design, GAIN_FAMILIES};
use crate::design::evaluate::Outcome;
use crate::model::control::JointGains;
use crate::scenario::locate::{Pending, Source};
use crate::scenario::{read_text, Catalog, Issue, Scenario, ScenarioError};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// File keys of the gain families, in the order of [`GAIN_FAMILIES`].
pub const GAIN_KEYS: [&str; 6] = [
    "kp_q_v_per_a",
    "kp_d_v_per_a",
    "ki_q_v_per_a_s",
    "ki_d_v_per_a_s",
    "k1_per_s2",
    "k2_per_s",
];

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignFile {
    /// The design's id in the run that found it (`e<N>`, see `design::front::id_label`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id: Option<String>,
    pub design: Header,
    pub gains: Gains,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub objectives: Option<ObjectivesRecord>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub margins: Vec<MarginRecord>,
    /// Per load case, only when the scenario has `[[cases]]`: a record of the outcome (the
    /// file's margins are the worst over the cases, each naming its case).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cases: Vec<CaseRecord>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    pub motors: Vec<String>,
    /// Reducer-catalog ids, one per joint, `""` for a joint with the scenario's fixed reducer;
    /// absent when every reducer is fixed.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub reducers: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario_hash: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub catalog_hash: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub generation: Option<usize>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gains {
    pub kp_q_v_per_a: Vec<f64>,
    pub kp_d_v_per_a: Vec<f64>,
    pub ki_q_v_per_a_s: Vec<f64>,
    pub ki_d_v_per_a_s: Vec<f64>,
    pub k1_per_s2: Vec<f64>,
    pub k2_per_s: Vec<f64>,
}

impl Gains {
    fn families(&self) -> [&Vec<f64>; 6] {
        [
            &self.kp_q_v_per_a,
            &self.kp_d_v_per_a,
            &self.ki_q_v_per_a_s,
            &self.ki_d_v_per_a_s,
            &self.k1_per_s2,
            &self.k2_per_s,
        ]
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectivesRecord {
    pub energy_w2_s: f64,
    pub tracking_rad2_s: f64,
    pub weight_kg: f64,
    pub feasible: bool,
    pub worst_margin: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarginRecord {
    pub constraint: String,
    /// 1-based, as printed in tables.
    pub joint: usize,
    pub value: f64,
    pub limit: f64,
    pub margin: f64,
    /// The load case this margin is the worst in; only when the scenario has `[[cases]]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub case: Option<String>,
}

/// One load case of a design's outcome, as a design file records it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseRecord {
    pub name: String,
    /// Normalised duty weight.
    pub weight: f64,
    pub energy_w2_s: f64,
    pub tracking_rad2_s: f64,
    pub feasible: bool,
    pub worst_margin: f64,
}

/// Where a design came from, for the header.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Provenance {
    pub seed: Option<u64>,
    pub generation: Option<usize>,
}

impl DesignFile {
    /// A file for `design`, with the outcome's objectives and margins when known.
    pub fn new(
        design: &Design,
        scenario: &Scenario,
        catalog: &Catalog,
        outcome: Option<&Outcome>,
        prov: &Provenance,
    ) -> Self {
        let family = |f: usize| {
            design
                .gains
                .iter()
                .map(|g| gain(g, f))
                .collect::<Vec<f64>>()
        };
        let mut file = DesignFile {
            id: None,
            design: Header {
                motors: design
                    .motors
                    .iter()
                    .map(|&m| catalog.motors[m].id.clone())
                    .collect(),
                reducers: reducer_ids(design, scenario),
                scenario: Some(scenario.name.clone()),
                scenario_hash: Some(scenario.hash.clone()),
                catalog_hash: Some(catalog.hash.clone()),
                seed: prov.seed,
                generation: prov.generation,
            },
            gains: Gains {
                kp_q_v_per_a: family(0),
                kp_d_v_per_a: family(1),
                ki_q_v_per_a_s: family(2),
                ki_d_v_per_a_s: family(3),
                k1_per_s2: family(4),
                k2_per_s: family(5),
            },
            objectives: outcome.map(|o| ObjectivesRecord {
                energy_w2_s: o.objectives.energy,
                tracking_rad2_s: o.objectives.tracking,
                weight_kg: o.objectives.weight,
                feasible: o.feasible(),
                worst_margin: o.worst_margin(),
            }),
            margins: outcome
                .map(|o| o.margins.iter().map(margin_record).collect())
                .unwrap_or_default(),
            cases: Vec::new(),
        };
        if let (false, Some(o)) = (scenario.cases.is_empty(), outcome) {
            record_cases(&mut file, o);
        }
        file
    }

    pub fn to_toml(&self) -> String {
        // Serializing plain structs of strings, numbers and arrays cannot fail.
        toml::to_string(self).unwrap_or_default()
    }
}

/// The design's reducer ids per joint (`""` where fixed), or none when all are fixed.
fn reducer_ids(design: &Design, scenario: &Scenario) -> Vec<String> {
    let Some(cat) = &scenario.reducer_catalog else {
        return Vec::new();
    };
    if design.reducers.iter().all(Option::is_none) {
        return Vec::new();
    }
    (0..scenario.actuators.len())
        .map(|k| {
            design
                .reducer(k)
                .and_then(|i| cat.reducers.get(i))
                .map_or_else(String::new, |r| r.id.clone())
        })
        .collect()
}

fn margin_record(m: &Margin) -> MarginRecord {
    MarginRecord {
        constraint: m.constraint.key().to_string(),
        joint: m.joint + 1,
        value: m.value,
        limit: m.limit,
        margin: m.margin,
        case: None,
    }
}

/// The cases of a scenario with `[[cases]]`: each margin names the case it is worst in, and
/// each case gets its record.
fn record_cases(file: &mut DesignFile, o: &Outcome) {
    for (m, &c) in file.margins.iter_mut().zip(&o.margin_cases) {
        m.case = o.cases.get(c).map(|k| k.name.clone());
    }
    file.cases = o
        .cases
        .iter()
        .map(|k| CaseRecord {
            name: k.name.clone(),
            weight: k.weight,
            energy_w2_s: k.outcome.objectives.energy,
            tracking_rad2_s: k.outcome.objectives.tracking,
            feasible: k.outcome.feasible(),
            worst_margin: k.outcome.worst_margin(),
        })
        .collect();
}

/// Parses and checks a design file against a scenario and catalog. Every error names the
/// file, key, line and column.
pub fn parse_design(
    text: &str,
    file: &str,
    scenario: &Scenario,
    catalog: &Catalog,
) -> Result<(Design, DesignFile), ScenarioError> {
    let src = Source { file, text };
    let parsed: DesignFile =
        toml::from_str(text).map_err(|e| ScenarioError::Invalid(vec![src.parse_issue(&e)]))?;
    let design = check_design(&parsed, src, "", scenario, catalog)?;
    Ok((design, parsed))
}

/// A design read for simulation: from a design file or one member of a front file.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedDesign {
    pub design: Design,
    pub file: DesignFile,
    /// Its index in the front file's `designs`; `None` for a design file.
    pub member: Option<usize>,
    /// Where the recorded scenario or catalog hash differs from the files in use, or is
    /// not recorded, located in the file.
    pub provenance: Vec<Stale>,
}

/// A recorded hash that does not vouch for the file in use.
#[derive(Debug, Clone, PartialEq)]
pub struct Stale {
    pub issue: Issue,
    /// Not recorded at all (hand-written and older files), rather than different.
    pub missing: bool,
}

impl LoadedDesign {
    /// The provenance warnings to print. Under `strict` a differing hash, or one that is
    /// not recorded, is an error instead: the design may not mean what it meant.
    pub fn vet(&self, strict: bool) -> Result<Vec<String>, ScenarioError> {
        if strict && !self.provenance.is_empty() {
            let issues = self.provenance.iter().map(|s| s.issue.clone()).collect();
            return Err(ScenarioError::Invalid(issues));
        }
        Ok(self
            .provenance
            .iter()
            .filter(|s| !s.missing)
            .map(|s| format!("warning: {}", s.issue))
            .collect())
    }
}

/// Parses a design file, or a front file's member chosen by `member` (its `id`, or its
/// 1-based position as `3` or `#3`), and checks it and its provenance against the scenario
/// and catalog. A front of one design needs no `member`; a front of several lists its ids.
pub fn parse_member(
    text: &str,
    file: &str,
    member: Option<&str>,
    scenario: &Scenario,
    catalog: &Catalog,
) -> Result<LoadedDesign, ScenarioError> {
    let src = Source { file, text };
    let located = |key: &str, message: String| {
        ScenarioError::Invalid(src.issues(vec![Pending {
            key: key.to_string(),
            message,
        }]))
    };
    let is_front = toml::from_str::<toml::Table>(text).is_ok_and(|t| t.contains_key("designs"));
    let (parsed, index) = if is_front {
        let front: Members =
            toml::from_str(text).map_err(|e| ScenarioError::Invalid(vec![src.parse_issue(&e)]))?;
        let k = pick(&front.designs, member).map_err(|m| located("designs", m))?;
        (front.designs[k].clone(), Some(k))
    } else {
        if member.is_some() {
            return Err(located(
                "design",
                "expected a front file (a [[designs]] array) with --member, found a single \
                 design; drop --member"
                    .into(),
            ));
        }
        let parsed: DesignFile =
            toml::from_str(text).map_err(|e| ScenarioError::Invalid(vec![src.parse_issue(&e)]))?;
        (parsed, None)
    };
    let prefix = index.map_or(String::new(), |k| format!("designs[{k}]."));
    let design = check_design(&parsed, src, &prefix, scenario, catalog)?;
    let provenance = stale(&parsed.design, src, &prefix, scenario, catalog);
    Ok(LoadedDesign {
        design,
        file: parsed,
        member: index,
        provenance,
    })
}

/// Reads a design file, or a front file's member: [`parse_member`].
pub fn load_member(
    path: &Path,
    member: Option<&str>,
    scenario: &Scenario,
    catalog: &Catalog,
) -> Result<LoadedDesign, ScenarioError> {
    let text = read_text(path)?;
    parse_member(
        &text,
        &path.display().to_string(),
        member,
        scenario,
        catalog,
    )
}

/// The designs of a front file; its `[run]` table is not needed here.
#[derive(Deserialize)]
struct Members {
    designs: Vec<DesignFile>,
}

/// The index of the member named `member` (an id, else a 1-based position), or the only one.
fn pick(designs: &[DesignFile], member: Option<&str>) -> Result<usize, String> {
    let names = || {
        designs
            .iter()
            .enumerate()
            .map(|(k, d)| d.id.clone().unwrap_or_else(|| format!("#{}", k + 1)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    match member {
        _ if designs.is_empty() => Err("expected at least one design, found none".into()),
        None if designs.len() == 1 => Ok(0),
        None => Err(format!(
            "this front holds {} designs: choose one with --member ID; its members are {}",
            designs.len(),
            names()
        )),
        Some(m) => designs
            .iter()
            .position(|d| d.id.as_deref() == Some(m))
            .or_else(|| {
                m.trim_start_matches('#')
                    .parse::<usize>()
                    .ok()
                    .filter(|n| (1..=designs.len()).contains(n))
                    .map(|n| n - 1)
            })
            .ok_or_else(|| {
                format!(
                    "expected a member id or position, found '{m}'; the members are {}",
                    names()
                )
            }),
    }
}

/// Whether joint `k` may use catalog motor `pos` (`Actuator::allowed_motors`; empty: any).
fn allowed(scenario: &Scenario, k: usize, pos: usize) -> bool {
    scenario
        .actuators
        .get(k)
        .is_none_or(|a| a.allowed_motors.is_empty() || a.allowed_motors.binary_search(&pos).is_ok())
}

/// Joint `k`'s allowed motor ids, for a message (the first few).
fn allowed_ids(scenario: &Scenario, catalog: &Catalog, k: usize) -> String {
    let list = &scenario.actuators[k].allowed_motors;
    let ids: Vec<&str> = list
        .iter()
        .take(8)
        .map(|&i| catalog.motors[i].id.as_str())
        .collect();
    let more = list.len().saturating_sub(ids.len());
    match more {
        0 => ids.join(", "),
        _ => format!("{}, and {more} more", ids.join(", ")),
    }
}

/// The design a file describes, checked against the scenario and catalog. `prefix` places
/// the file's keys in the text (`designs[3].` for a front member).
fn check_design(
    parsed: &DesignFile,
    src: Source<'_>,
    prefix: &str,
    scenario: &Scenario,
    catalog: &Catalog,
) -> Result<Design, ScenarioError> {
    let n = scenario.actuators.len();
    let mut pending = Vec::new();
    let mut fail = |key: String, message: String| {
        pending.push(Pending {
            key: format!("{prefix}{key}"),
            message,
        })
    };
    if parsed.design.motors.len() != n {
        fail(
            "design.motors".into(),
            format!(
                "expected {n} motor ids (one per actuated joint), found {}",
                parsed.design.motors.len()
            ),
        );
    }
    let mut motors = Vec::new();
    for (k, id) in parsed.design.motors.iter().enumerate() {
        match catalog.by_id(id) {
            Some((pos, _)) if !allowed(scenario, k, pos) => fail(
                format!("design.motors[{k}]"),
                format!(
                    "expected one of the motors actuator {} allows ({}), found '{id}'",
                    scenario.actuators[k].name,
                    allowed_ids(scenario, catalog, k)
                ),
            ),
            Some((pos, _)) => motors.push(pos),
            None => fail(
                format!("design.motors[{k}]"),
                format!(
                    "expected a motor id of catalog '{}', found unknown id '{id}'",
                    catalog.name
                ),
            ),
        }
    }
    let reducers = check_reducers(&parsed.design.reducers, scenario, &mut fail);
    for (f, values) in parsed.gains.families().iter().enumerate() {
        let key = GAIN_KEYS[f];
        if values.len() != n {
            fail(
                format!("gains.{key}"),
                format!("expected {n} gains (one per joint), found {}", values.len()),
            );
        }
        for (k, v) in values.iter().enumerate() {
            if !(v.is_finite() && *v > 0.0) {
                fail(
                    format!("gains.{key}[{k}]"),
                    format!("expected a positive gain (eq. 79), found {v}"),
                );
            }
        }
    }
    if !pending.is_empty() {
        return Err(ScenarioError::Invalid(src.issues(pending)));
    }
    let g = parsed.gains.families();
    let gains = (0..n)
        .map(|k| JointGains {
            kp_q: g[0][k],
            kp_d: g[1][k],
            ki_q: g[2][k],
            ki_d: g[3][k],
            k1: g[4][k],
            k2: g[5][k],
        })
        .collect();
    Ok(Design {
        motors,
        gains,
        reducers,
    })
}

/// `design.reducers`: one id per joint, of the joint's choices, `""` on a fixed joint. Absent
/// is allowed only when no joint chooses its reducer.
fn check_reducers(
    ids: &[String],
    scenario: &Scenario,
    fail: &mut impl FnMut(String, String),
) -> Vec<Option<usize>> {
    let n = scenario.actuators.len();
    let choosing = scenario
        .actuators
        .iter()
        .any(|a| !a.reducer_choices.is_empty());
    if ids.is_empty() {
        if choosing {
            fail(
                "design.reducers".into(),
                format!("expected {n} reducer ids (\"\" for a fixed reducer): this scenario chooses reducers, found none"),
            );
        }
        return Vec::new();
    }
    if ids.len() != n {
        fail(
            "design.reducers".into(),
            format!(
                "expected {n} reducer ids (one per joint, \"\" for a fixed reducer), found {}",
                ids.len()
            ),
        );
        return Vec::new();
    }
    let cat = scenario.reducer_catalog.as_ref();
    ids.iter()
        .zip(&scenario.actuators)
        .enumerate()
        .map(|(k, (id, a))| {
            let key = format!("design.reducers[{k}]");
            let choices = &a.reducer_choices;
            if id.is_empty() {
                if !choices.is_empty() {
                    fail(key, "expected a reducer id: this joint chooses its reducer, found \"\"".into());
                }
                return None;
            }
            let pos = cat.and_then(|c| c.reducers.iter().position(|r| r.id == *id));
            match pos {
                Some(p) if choices.contains(&p) => Some(p),
                Some(_) if choices.is_empty() => {
                    fail(key, format!("expected \"\" (this joint's reducer is fixed), found '{id}'"));
                    None
                }
                Some(_) => {
                    fail(key, format!("expected one of this joint's reducer choices, found '{id}', which is not among them"));
                    None
                }
                None => {
                    let name = cat.map_or("(none)", |c| c.name.as_str());
                    fail(key, format!("expected a reducer id of reducer catalog '{name}', found unknown id '{id}'"));
                    None
                }
            }
        })
        .collect()
}

/// The recorded hashes that do not match the scenario and catalog in use, located.
fn stale(
    header: &Header,
    src: Source<'_>,
    prefix: &str,
    scenario: &Scenario,
    catalog: &Catalog,
) -> Vec<Stale> {
    let checks = [
        ("scenario", &header.scenario_hash, &scenario.hash),
        ("catalog", &header.catalog_hash, &catalog.hash),
    ];
    let (pending, missing): (Vec<Pending>, Vec<bool>) = checks
        .iter()
        .filter(|(_, recorded, in_use)| recorded.as_deref() != Some(in_use.as_str()))
        .map(|(what, recorded, in_use)| {
            let message = match recorded {
                Some(r) => format!(
                    "expected the {what} this design was made for (sha256 {}...), found \
                     another in use (sha256 {}...): its objectives and margins may differ",
                    short(r),
                    short(in_use)
                ),
                None => {
                    format!("not recorded: the {what} this design was made for cannot be checked")
                }
            };
            let key = format!("{prefix}design.{what}_hash");
            (Pending { key, message }, recorded.is_none())
        })
        .unzip();
    src.issues(pending)
        .into_iter()
        .zip(missing)
        .map(|(issue, missing)| Stale { issue, missing })
        .collect()
}

fn short(hash: &str) -> &str {
    hash.get(..12).unwrap_or(hash)
}

/// Reads a design file from disk.
pub fn load_design(
    path: &Path,
    scenario: &Scenario,
    catalog: &Catalog,
) -> Result<(Design, DesignFile), ScenarioError> {
    parse_design(
        &read_text(path)?,
        &path.display().to_string(),
        scenario,
        catalog,
    )
}

/// Unused families guard: the file keys and the decision-vector families must line up.
const _: () = assert!(GAIN_KEYS.len() == GAIN_FAMILIES.len());
