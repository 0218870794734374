//! The paper's optimization problem (80) as a generic [`crate::moo::Problem`]: the engine sees
//! numbers only, this adapter knows they are motors and gains.

use crate::design::constraints::{limit_margin_count, Constraint, MARGIN_FLOOR};
use crate::design::decision::{gain_bounds, Design, Genes, GAIN_FAMILIES};
use crate::design::evaluate::{Evaluator, Outcome};
use crate::moo::{Evaluation, Problem, Variable};
use crate::sim::Mode;

/// Objective names and units, in the order of (80): f_1, f_2, f_3.
pub const OBJECTIVES: [(&str, &str); 3] = [
    ("energy", "W^2 s"),
    ("tracking", "rad^2 s"),
    ("weight", "kg"),
];

/// Mixed-integer design problem: n_a motor indexes and 6 n_a gains (Section IV.B).
pub struct DesignProblem<'a> {
    pub evaluator: Evaluator<'a>,
    variables: Vec<Variable>,
    mode: Mode,
    pub genes: Genes,
}

impl<'a> DesignProblem<'a> {
    pub fn new(mut evaluator: Evaluator<'a>, mode: Mode) -> Self {
        let s = evaluator.scenario;
        evaluator.budgeted = true;
        let n = evaluator.n_joints();
        let genes = Genes::new(s, evaluator.catalog);
        let mut variables: Vec<Variable> = (0..n)
            .map(|k| {
                let last = (genes.motor_choices(k).len() - 1) as f64;
                Variable::integer(&format!("motor_{}", k + 1), 0.0, last)
            })
            .collect();
        for (family, name) in GAIN_FAMILIES.iter().enumerate() {
            let b = gain_bounds(s, family);
            for k in 0..n {
                let v = Variable::real(&format!("{name}_{}", k + 1), b.lo, b.hi);
                variables.push(if s.gains.log_scale { v.log() } else { v });
            }
        }
        DesignProblem {
            evaluator,
            variables,
            mode,
            genes,
        }
    }

    /// Decision vector to design.
    pub fn design(&self, x: &[f64]) -> Design {
        self.genes.design(x)
    }

    /// Number of margins per design: every constraint on every joint, the joint limits,
    /// plus completion.
    fn constraint_count(&self) -> usize {
        let s = self.evaluator.scenario;
        self.evaluator.n_joints() * Constraint::ALL.len() + limit_margin_count(s) + 1
    }
}

/// The engine's constraint vector of an outcome: its margins, then the completion margin.
pub fn constraint_vector(o: &Outcome) -> Vec<f64> {
    o.margins
        .iter()
        .map(|m| m.margin)
        .chain(std::iter::once(o.completion))
        .collect()
}

impl Problem for DesignProblem<'_> {
    fn variables(&self) -> &[Variable] {
        &self.variables
    }

    fn n_objectives(&self) -> usize {
        3
    }

    fn n_constraints(&self) -> usize {
        self.constraint_count()
    }

    /// The scenario and catalog files and the integrator: a run resumed after either file
    /// changed (or under the other integrator) would mix two problems in one population.
    fn identity(&self) -> String {
        let e = &self.evaluator;
        format!(
            "scenario {} catalog {} integrator {:?}",
            e.scenario.hash, e.catalog.hash, self.mode
        )
    }

    fn evaluate(&self, x: &[f64]) -> Evaluation {
        match self.evaluator.evaluate(&self.design(x), self.mode, None) {
            Ok(o) => Evaluation {
                objectives: o.objectives.as_array().map(sortable).to_vec(),
                constraints: constraint_vector(&o),
            },
            // A design the model refuses (e.g. a motor body it cannot mount) is as bad as it gets.
            Err(_) => Evaluation {
                objectives: vec![f64::MAX; 3],
                constraints: vec![MARGIN_FLOOR; self.constraint_count()],
            },
        }
    }
}

/// The engine sorts and crowds objectives: a run that did not finish (infinite f_1, f_2) gets a
/// huge finite value instead. Such a design is infeasible, so it is ranked by its violation.
fn sortable(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        NOT_FINISHED
    }
}

/// The objective value the engine sees for a run that did not finish.
const NOT_FINISHED: f64 = 1e30;

/// Overrides of the scenario's optimizer settings (command line, explorer).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Overrides {
    pub seed: Option<u64>,
    pub threads: Option<usize>,
    pub population: Option<usize>,
    pub generations: Option<usize>,
}

/// The engine settings of a scenario (Table 2 by default), with overrides applied.
pub fn engine_config(s: &crate::scenario::Scenario, o: Overrides) -> crate::moo::Config {
    let opt = &s.optimizer;
    crate::moo::Config {
        population: o.population.unwrap_or(opt.population),
        generations: o.generations.unwrap_or(opt.generations),
        crossover_probability: opt.crossover_probability,
        eta_c: opt.crossover_eta,
        mutation_probability: opt.mutation_probability,
        eta_m: opt.mutation_eta,
        seed: o.seed.unwrap_or(opt.seed),
        threads: o
            .threads
            .map_or(0, |t| t.min(crate::design::preflight::thread_cap())),
        hv_bounds: opt.hypervolume_bounds.map(|b| crate::moo::Bounds {
            ideal: b.iter().map(|[lo, _]| *lo).collect(),
            nadir: b.iter().map(|[_, hi]| *hi).collect(),
        }),
    }
}
