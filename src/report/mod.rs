//! `servopt report`: a Markdown report of a run with SVG figures.
//!
//! The report shows the front (three pairwise projections and a 3-D view, S1 = min energy,
//! S2 = min tracking and the knee marked), the run's metadata, and for one design (the one
//! given, else the knee) its time series, the counterparts of the paper's Figs. 12-19, and
//! its margins table. The knee is the feasible member whose min-max-normalized objective
//! vector lies closest (Euclidean) to the ideal point (0, 0, 0).

pub mod figures;
pub mod front;
pub mod markdown;
pub mod plot;

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

use crate::design::file::{load_member, DesignFile};
use crate::design::{Design, Evaluator, Outcome};
use crate::model::ActuatedModel;
use crate::scenario::{Catalog, Scenario};
use crate::sim::trace::Trace;
use crate::sim::Mode;
use crate::util::{check_new_output, write_atomic};

pub use front::{picks, Picks, Run};

/// Where the reported design came from.
pub enum Chosen {
    /// The knee of the front, by index.
    Knee(usize),
    /// A front member picked by `--member`, by index.
    Member(usize),
    /// A design file given on the command line.
    File(PathBuf),
}

/// The design in detail: its file, its re-simulated outcome and trace.
pub struct Detail {
    pub chosen: Chosen,
    pub file: DesignFile,
    pub design: Design,
    pub outcome: Outcome,
    pub trace: Trace,
    pub tcp: Vec<[f64; 3]>,
    /// With several load cases, the time series of the second case on (`trace` and `tcp`
    /// are the first case's).
    pub other_cases: Vec<CaseDetail>,
}

/// One further load case's time series.
pub struct CaseDetail {
    pub name: String,
    pub trace: Trace,
    pub tcp: Vec<[f64; 3]>,
}

/// What `servopt report` was asked for.
pub struct Request<'a> {
    /// The run directory, holding front.toml and history.csv.
    pub front: &'a Path,
    /// A design file (or a front file) to report in detail instead of the knee.
    pub design: Option<&'a Path>,
    /// The member of `design`, or of the run's front when `design` is `None`.
    pub member: Option<&'a str>,
    pub out: &'a Path,
    /// Refuse a design whose provenance does not match the files in use.
    pub strict: bool,
    /// Replace existing files in `out`.
    pub force: bool,
}

/// Writes `out/report.md` and its figures; returns the report's path. No file is written
/// when any would replace an existing one without `force`.
pub fn write_report(scenario: &Scenario, catalog: &Catalog, req: &Request) -> Result<PathBuf> {
    let report = req.out.join("report.md");
    // The one file every report writes: refuse before the simulation, not after.
    check_new_output(&report, req.force)?;
    let run = front::load(req.front)?;
    let picks = picks(&run.front)?;
    let detail = simulate(scenario, catalog, req, &picks)?;
    let mut figs = figures::front_figures(&run, &picks)?;
    let front_count = figs.len();
    figs.extend(figures::trace_figures(&detail.trace, &detail.tcp)?);
    let detail_count = figs.len() - front_count;
    let mut case_figures = Vec::new();
    for c in &detail.other_cases {
        let own = figures::case_figures(&c.name, figures::trace_figures(&c.trace, &c.tcp)?);
        case_figures.push((c.name.clone(), figs.len()..figs.len() + own.len()));
        figs.extend(own);
    }
    let case_figures: Vec<(String, &[figures::Figure])> = case_figures
        .into_iter()
        .map(|(name, range)| (name, &figs[range]))
        .collect();
    let text = markdown::report(&markdown::Parts {
        scenario,
        catalog,
        run: &run,
        picks: &picks,
        detail: &detail,
        front_figures: &figs[..front_count],
        detail_figures: &figs[front_count..front_count + detail_count],
        case_figures: &case_figures,
    });
    let mut files: Vec<(PathBuf, &str)> = figs
        .iter()
        .map(|f| (req.out.join(&f.file), f.svg.as_str()))
        .collect();
    files.push((report.clone(), &text));
    refuse_existing(files.iter().map(|(p, _)| p.as_path()), req.force)?;
    std::fs::create_dir_all(req.out).with_context(|| format!("creating {}", req.out.display()))?;
    for (path, contents) in &files {
        write_atomic(path, contents.as_bytes())?;
    }
    Ok(report)
}

/// Fails, naming them, if any of `paths` exists and `force` is not given.
fn refuse_existing<'a>(paths: impl Iterator<Item = &'a Path>, force: bool) -> Result<()> {
    let existing: Vec<String> = paths
        .filter_map(|p| check_new_output(p, force).err())
        .map(|e| e.path.display().to_string())
        .collect();
    match existing.as_slice() {
        [] => Ok(()),
        [one] => bail!("{one} already exists; pass --force to replace it"),
        many => bail!(
            "{} files of the report already exist ({}); pass --force to replace them",
            many.len(),
            many.join(", ")
        ),
    }
}

/// Loads the reported design, vets its provenance and simulates it with a trace.
fn simulate(
    scenario: &Scenario,
    catalog: &Catalog,
    req: &Request,
    picks: &Picks,
) -> Result<Detail> {
    let front_path = req.front.join(front::FRONT);
    let knee = (picks.knee + 1).to_string();
    let (path, member) = match (req.design, req.member) {
        (Some(path), member) => (path, member),
        (None, Some(member)) => (front_path.as_path(), Some(member)),
        (None, None) => (front_path.as_path(), Some(knee.as_str())),
    };
    let loaded = load_member(path, member, scenario, catalog)?;
    for warning in loaded.vet(req.strict)? {
        eprintln!("{warning}");
    }
    let chosen = match (req.design, loaded.member) {
        (Some(path), _) => Chosen::File(path.to_path_buf()),
        (None, Some(k)) if req.member.is_some() => Chosen::Member(k),
        _ => Chosen::Knee(picks.knee),
    };
    let ev = Evaluator::new(scenario, catalog)?;
    let names: Vec<String> = ev.cases().map(|(name, _)| name.to_string()).collect();
    let mut traces: Vec<Trace> = names
        .iter()
        .map(|_| Trace::new(ev.n_joints(), scenario.simulation.output_interval))
        .collect();
    let outcome = ev.evaluate_traced(&loaded.design, Mode::Fast, &mut traces)?;
    let mut traces = traces.into_iter();
    let trace = traces.next().unwrap_or_default();
    let tcp = tcp_path(scenario, &trace)?;
    let other_cases = names
        .into_iter()
        .skip(1)
        .zip(traces)
        .map(|(name, trace)| {
            let tcp = tcp_path(scenario, &trace)?;
            Ok(CaseDetail { name, trace, tcp })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Detail {
        chosen,
        file: loaded.file,
        design: loaded.design,
        outcome,
        trace,
        tcp,
        other_cases,
    })
}

fn tcp_path(scenario: &Scenario, trace: &Trace) -> Result<Vec<[f64; 3]>> {
    let mut model = ActuatedModel::new(&scenario.robot, &[])?;
    let mut qa = vec![0.0; trace.joints.len()];
    Ok((0..trace.t.len())
        .map(|i| {
            for (q, j) in qa.iter_mut().zip(&trace.joints) {
                *q = j.q[i];
            }
            model.tcp_position(&qa)
        })
        .collect())
}
