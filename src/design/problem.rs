//! The paper's optimization problem (80) as a generic [`crate::moo::Problem`]: the engine sees
//! numbers only, this adapter knows they are motors and gains.

use crate::design::cases;
use crate::design::constraints::{
    limit_margin_count, rated_margin_count, Constraint, MARGIN_FLOOR,
};
use crate::design::decision::{gain_bounds, Design, Genes, GAIN_FAMILIES};
use crate::design::evaluate::{Evaluator, Outcome};
use crate::moo::{Evaluation, Problem, Variable};
use crate::scenario::types::{Motor, MotorEncoding};
use crate::scenario::Scenario;
use crate::sim::Mode;

/// Objective names and units, in the order of (80): f_1, f_2, f_3. f_3 is the drive-train
/// weight: motors plus chosen catalog reducers (motors only when the reducers are fixed).
pub const OBJECTIVES: [(&str, &str); 3] = [
    ("energy", "W^2 s"),
    ("tracking", "rad^2 s"),
    ("drive-train weight", "kg"),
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
        let motors = &evaluator.catalog.motors;
        let mut variables: Vec<Variable> = (0..n)
            .map(|k| {
                motor_gene(
                    &format!("motor_{}", k + 1),
                    genes.motor_choices(k),
                    motors,
                    s,
                )
            })
            .collect();
        for (k, choices) in genes.reducer_genes() {
            variables.push(reducer_gene(
                &format!("reducer_{}", k + 1),
                choices.len(),
                s,
            ));
        }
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
        self.evaluator.n_joints() * Constraint::ALL.len()
            + limit_margin_count(s)
            + rated_margin_count(s)
            + 1
    }
}

/// The decision variable of one joint's motor, in the scenario's `optimizer.motor_encoding`:
/// an index into `choices`, the catalog positions the joint may use.
fn motor_gene(name: &str, choices: &[usize], motors: &[Motor], s: &Scenario) -> Variable {
    let count = choices.len();
    match s.optimizer.motor_encoding {
        MotorEncoding::Integer => Variable::integer(name, 0.0, (count - 1) as f64),
        MotorEncoding::Categorical => Variable::categorical(name, count),
        MotorEncoding::CategoricalByTorque => {
            Variable::categorical(name, count).ordered_by(by_rated_torque(choices, motors))
        }
    }
}

/// A joint's reducer gene: an index into its `reducer_choices`, integer under the "integer"
/// motor encoding and an unordered categorical choice otherwise.
fn reducer_gene(name: &str, count: usize, s: &Scenario) -> Variable {
    match s.optimizer.motor_encoding {
        MotorEncoding::Integer => Variable::integer(name, 0.0, (count - 1) as f64),
        MotorEncoding::Categorical | MotorEncoding::CategoricalByTorque => {
            Variable::categorical(name, count)
        }
    }
}

/// Indexes into `choices` from the lowest rated torque to the highest (ties by position, so
/// the order is fixed by the catalog alone).
fn by_rated_torque(choices: &[usize], motors: &[Motor]) -> Vec<usize> {
    let torque = |i: usize| motors[choices[i]].rated_torque;
    let mut order: Vec<usize> = (0..choices.len()).collect();
    order.sort_by(|&a, &b| torque(a).total_cmp(&torque(b)));
    order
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
        let reducers = match &e.scenario.reducer_catalog {
            Some(r) => format!(" reducers {}", r.hash),
            None => String::new(),
        };
        format!(
            "scenario {} catalog {} integrator {:?}{reducers}",
            e.scenario.hash, e.catalog.hash, self.mode
        )
    }

    fn evaluate(&self, x: &[f64]) -> Evaluation {
        match self.evaluator.evaluate(&self.design(x), self.mode, None) {
            Ok(o) => Evaluation {
                objectives: o.objectives.as_array().map(sortable).to_vec(),
                constraints: constraint_vector(&o),
                // the explorer's front table names this case ([`case_label`])
                label: case_label(&o),
            },
            // A design the model refuses (e.g. a motor body it cannot mount) is as bad as it gets.
            Err(_) => Evaluation::new(
                vec![f64::MAX; 3],
                vec![MARGIN_FLOOR; self.constraint_count()],
            ),
        }
    }
}

/// The label of an outcome's evaluation: the position of its worst load case
/// ([`cases::worst_case_index`]) in the scenario's `[[cases]]`, 0 without cases. In the search
/// the cases stop at the first infeasible one, so an infeasible design's label names the worst
/// of the cases it ran.
pub fn case_label(o: &Outcome) -> u32 {
    cases::worst_case_index(o).map_or(0, |c| c as u32)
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
