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

use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

use crate::design::file::{load_design, parse_design, DesignFile};
use crate::design::{Design, Evaluator, Outcome};
use crate::model::ActuatedModel;
use crate::scenario::{Catalog, Scenario};
use crate::sim::trace::Trace;
use crate::sim::Mode;
use crate::util::write_atomic;

pub use front::{picks, Picks, Run};

/// Where the reported design came from.
pub enum Chosen {
    /// A front member, by index.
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
}

/// Writes `out/report.md` and its figures; returns the report's path.
pub fn write_report(
    scenario: &Scenario,
    catalog: &Catalog,
    front_dir: &Path,
    design: Option<&Path>,
    out: &Path,
) -> Result<PathBuf> {
    let run = front::load(front_dir)?;
    let picks = picks(&run.front)?;
    let detail = simulate(scenario, catalog, &run, &picks, design)?;
    let mut figs = figures::front_figures(&run, &picks)?;
    let front_count = figs.len();
    figs.extend(figures::trace_figures(&detail.trace, &detail.tcp)?);
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    for f in &figs {
        let path = out.join(&f.file);
        write_atomic(&path, f.svg.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    let text = markdown::report(&markdown::Parts {
        scenario,
        catalog,
        run: &run,
        picks: &picks,
        detail: &detail,
        front_figures: &figs[..front_count],
        detail_figures: &figs[front_count..],
    });
    let path = out.join("report.md");
    write_atomic(&path, text.as_bytes()).with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
}

/// Loads the reported design and simulates it with a trace.
fn simulate(
    scenario: &Scenario,
    catalog: &Catalog,
    run: &Run,
    picks: &Picks,
    design: Option<&Path>,
) -> Result<Detail> {
    let (chosen, (design, file)) = match design {
        Some(path) => (
            Chosen::File(path.to_path_buf()),
            load_design(path, scenario, catalog)?,
        ),
        None => {
            let member = &run.front.designs[picks.knee];
            let text = member.to_toml();
            let name = format!("{} (design {})", front::FRONT, picks.knee + 1);
            (
                Chosen::Member(picks.knee),
                parse_design(&text, &name, scenario, catalog)?,
            )
        }
    };
    let ev = Evaluator::new(scenario, catalog)?;
    let mut trace = Trace::new(ev.n_joints(), scenario.simulation.output_interval);
    let outcome = ev.evaluate(&design, Mode::Fast, Some(&mut trace))?;
    let tcp = tcp_path(scenario, &trace)?;
    Ok(Detail {
        chosen,
        file,
        design,
        outcome,
        trace,
        tcp,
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
