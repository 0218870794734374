//! A run's results on disk: `front.toml` (every non-dominated design in the design-file
//! format), `front.csv` (one row per design) and `history.csv` (one row per generation).

use crate::design::cases;
use crate::design::decision::{Design, Genes, GAIN_FAMILIES};
use crate::design::evaluate::{Evaluator, Outcome};
use crate::design::file::{DesignFile, Provenance};
use crate::moo::GenerationReport;
use crate::sim::Mode;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// Metadata of a run, at the top of `front.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunInfo {
    pub scenario: String,
    pub scenario_hash: String,
    pub seed: u64,
    pub population: usize,
    pub generations: usize,
    pub evaluations: usize,
    pub wall_time_s: f64,
    pub hypervolume: f64,
    /// True when no design was feasible: `designs` are then the least-infeasible ones.
    pub no_feasible: bool,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrontFile {
    pub run: RunInfo,
    pub designs: Vec<DesignFile>,
}

/// How a design's evaluation number (`moo::Design::id`) is written and shown: `e<N>`. The
/// evaluation counter was chosen over a hash of the decision vector because it is short,
/// tells the designer how late in the run a design appeared, and is unique within a run even
/// if the same vector were evaluated twice.
pub fn id_label(id: u64) -> String {
    format!("e{id}")
}

/// The evaluation number in an `e<N>` label.
pub fn parse_id(label: &str) -> Option<u64> {
    label.strip_prefix('e')?.parse().ok()
}

/// One front member, re-simulated so that its file carries the full margins.
#[derive(Debug, Clone)]
pub struct Member {
    pub id: u64,
    pub design: Design,
    pub outcome: Outcome,
}

/// Front members already re-simulated, by evaluation number: the run files are written at
/// every checkpoint, and most of a front outlives many checkpoints.
pub type MemberCache = HashMap<u64, Member>;

/// Re-evaluates the designs of a report's front that `cache` does not hold yet, in parallel
/// (cheap next to a run; it also guards the files against any drift between what the engine
/// stored and what the model says). The cache keeps just the current front afterwards.
pub fn members(ev: &Evaluator, report: &GenerationReport, cache: &mut MemberCache) -> Vec<Member> {
    let genes = Genes::new(ev.scenario, ev.catalog);
    let fresh: Vec<Member> = report
        .front
        .par_iter()
        .filter(|d| !cache.contains_key(&d.id))
        .filter_map(|d| {
            let design = genes.design(&d.x);
            ev.evaluate(&design, Mode::Fast, None)
                .ok()
                .map(|outcome| Member {
                    id: d.id,
                    design,
                    outcome,
                })
        })
        .collect();
    cache.extend(fresh.into_iter().map(|m| (m.id, m)));
    let front: Vec<Member> = report
        .front
        .iter()
        .filter_map(|d| cache.get(&d.id).cloned())
        .collect();
    cache.retain(|id, _| report.front.iter().any(|d| d.id == *id));
    front
}

pub fn front_file(ev: &Evaluator, run: RunInfo, members: &[Member]) -> FrontFile {
    let prov = Provenance {
        seed: Some(run.seed),
        generation: Some(run.generations),
    };
    let designs = members
        .iter()
        .map(|m| {
            let mut file =
                DesignFile::new(&m.design, ev.scenario, ev.catalog, Some(&m.outcome), &prov);
            file.id = Some(id_label(m.id));
            file
        })
        .collect();
    FrontFile { run, designs }
}

/// `front.csv`: the id, motor ids, the gains, f1, f2, f3 and the worst margin; with load
/// cases, the case it is worst in (`worst_case`).
pub fn front_csv(ev: &Evaluator, members: &[Member]) -> Result<String, csv::Error> {
    let n = ev.n_joints();
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["id".to_string()];
    header.extend((1..=n).map(|k| format!("motor_{k}")));
    // reducer columns only when the scenario chooses reducers: fixed-reducer fronts keep
    // their columns
    let reducers = ev.scenario.reducer_catalog.as_ref().filter(|_| {
        ev.scenario
            .actuators
            .iter()
            .any(|a| !a.reducer_choices.is_empty())
    });
    if reducers.is_some() {
        header.extend((1..=n).map(|k| format!("reducer_{k}")));
    }
    for f in GAIN_FAMILIES {
        header.extend((1..=n).map(|k| format!("{f}_{k}")));
    }
    header.extend(
        [
            "f1_energy_w2_s",
            "f2_tracking_rad2_s",
            "f3_weight_kg",
            "worst_margin",
            "feasible",
        ]
        .map(String::from),
    );
    // the case of the smallest margin, only with [[cases]]: one-case fronts keep their columns
    let with_cases = !ev.scenario.cases.is_empty();
    if with_cases {
        header.push("worst_case".to_string());
    }
    w.write_record(&header)?;
    for m in members {
        let mut row = vec![id_label(m.id)];
        row.extend(
            m.design
                .motors
                .iter()
                .map(|&i| ev.catalog.motors[i].id.clone()),
        );
        if let Some(cat) = reducers {
            row.extend((0..n).map(|k| {
                m.design
                    .reducer(k)
                    .map_or_else(String::new, |i| cat.reducers[i].id.clone())
            }));
        }
        row.extend(m.design.to_vector()[n..].iter().map(|v| v.to_string()));
        let o = &m.outcome;
        row.extend(
            [
                o.objectives.energy,
                o.objectives.tracking,
                o.objectives.weight,
                o.worst_margin(),
            ]
            .map(|v| v.to_string()),
        );
        row.push(o.feasible().to_string());
        if with_cases {
            row.push(cases::worst_case(o).unwrap_or_default().to_string());
        }
        w.write_record(&row)?;
    }
    let bytes = w.into_inner().map_err(|e| e.into_error())?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// One row of `history.csv`: the engine's record of a generation.
pub use crate::moo::Progress as HistoryRow;

pub fn history_csv(rows: &[HistoryRow]) -> Result<String, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r)?;
    }
    let bytes = w.into_inner().map_err(|e| e.into_error())?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}
