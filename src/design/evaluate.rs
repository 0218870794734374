//! Evaluating one design: mount its motors (69)-(72), build the closed loop (46)-(49),
//! simulate the task and turn the run into objectives (76)-(78) and margins (57)-(65).

use crate::design::cases::{self, CaseOutcome, CaseView};
use crate::design::constraints::{margins, total_violation, Margin};
use crate::design::decision::Design;
use crate::model::pmsm::Pmsm;
use crate::model::powertrain::Powertrain;
use crate::model::{motor_inertial, solve_ik, ActuatedModel, ModelError};
use crate::scenario::{Catalog, EnergyObjective, Inertial, Motor, Robot, Scenario};
use crate::sim::closed_loop::{ClosedLoop, Drive, Mechanics, Scale};
use crate::sim::metrics::{Energy, Metrics};
use crate::sim::motion::Motion;
use crate::sim::trace::Trace;
use crate::sim::{run, EarlyStop, Mode, RunEnd, RunSettings};

/// Steps of an unbudgeted fast run (`simulate`, `report`, the explorer's design view): ten
/// times the 10^5 steps of the slowest design that rings for the whole task. At 5-20 us a step
/// (idle to busy machine) this bounds one run to some 5-20 s of wall time; a run that needs
/// more ends as [`RunEnd::StepLimit`], "did not finish", with its objectives not available.
const UNBUDGETED_STEPS: usize = 1_000_000;

/// Inverse kinematics must land this close to P1 and P2, m.
const IK_TOLERANCE: f64 = 1e-9;

/// Errors that stop a design from being evaluated at all (as opposed to being infeasible).
#[derive(Debug, thiserror::Error)]
pub enum DesignError {
    // The model errors are part of the message and deliberately not `#[source]`: a chain
    // printer would repeat them.
    #[error("inverse kinematics of {point}: {error}")]
    Ik {
        point: &'static str,
        error: ModelError,
    },
    #[error("joint {joint}: {error}")]
    Model { joint: usize, error: ModelError },
    #[error("the mechanism model: {0}")]
    Mechanism(ModelError),
    /// The plant of `[plant]` (payload mismatch) cannot be modelled.
    #[error("the plant with the payload mismatch: {0}")]
    Plant(ModelError),
    #[error("design has {got} motors but the scenario has {expected} actuated joints")]
    Arity { expected: usize, got: usize },
    #[error("design names catalog position {index}, but the catalog has {len} motors")]
    UnknownMotor { index: usize, len: usize },
}

/// The three objectives of (80).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Objectives {
    /// f_1, W^2 s, eq. (76)
    pub energy: f64,
    /// f_2, rad^2 s, eq. (77)
    pub tracking: f64,
    /// f_3, kg, eq. (78)
    pub weight: f64,
}

impl Objectives {
    pub fn as_array(&self) -> [f64; 3] {
        [self.energy, self.tracking, self.weight]
    }
}

/// What evaluating a design found.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    pub objectives: Objectives,
    pub margins: Vec<Margin>,
    /// 0 when the run reached t_f; a large negative number when it diverged or a step budget
    /// stopped it, scaled by how early, so that among such designs the longer-lived ones rank
    /// better.
    pub completion: f64,
    pub end: RunEnd,
    pub metrics: Metrics,
    pub steps: usize,
    /// Per load case, in the scenario's order (`crate::design::cases`); empty in the outcome
    /// of one case itself. `objectives` are their weighted sums, each margin the worst of
    /// that margin over them, and `metrics` and `end` those of the governing case.
    pub cases: Vec<CaseOutcome>,
    /// Per margin, the case (index into `cases`) it is the worst in.
    pub margin_cases: Vec<usize>,
    /// The case with the smallest worst margin, whose `metrics` these are.
    pub governing: usize,
    /// Duty-weighted energy flows per cycle, J.
    pub energy_j: Energy,
}

impl Outcome {
    pub fn violation(&self) -> f64 {
        total_violation(&self.margins) + (-self.completion).max(0.0)
    }
    pub fn feasible(&self) -> bool {
        self.violation() == 0.0
    }
    /// The smallest margin, or the completion penalty when the run did not complete.
    pub fn worst_margin(&self) -> f64 {
        let worst = self
            .margins
            .iter()
            .map(|m| m.margin)
            .fold(f64::INFINITY, f64::min);
        if self.completion < 0.0 {
            worst.min(self.completion)
        } else {
            worst
        }
    }
}

/// A scenario and catalog prepared for many evaluations: IK of P1 and P2 done once.
pub struct Evaluator<'a> {
    pub scenario: &'a Scenario,
    pub catalog: &'a Catalog,
    pub start: Vec<f64>,
    pub goal: Vec<f64>,
    /// IK residuals at P1 and P2, m.
    pub ik_residuals: [f64; 2],
    /// Whether fast-mode runs keep the search's step budgets; otherwise every design runs to
    /// the end. The search sets it: there a design that rings for the whole task is not worth
    /// its 10^4 steps (`simulation.max_steps`), nor one already known to be infeasible its
    /// thousandth (`simulation.max_steps_infeasible`), while a user re-simulating one design
    /// wants its real margins.
    pub budgeted: bool,
    /// The load cases, each with its motion and plant.
    cases: Vec<PreparedCase>,
}

/// One load case ready to run: its scenario view, the IK of its task, its plant robot.
struct PreparedCase {
    view: CaseView,
    start: Vec<f64>,
    goal: Vec<f64>,
    ik_residuals: [f64; 2],
    /// The robot as the plant has it, when it differs from the controller's (payload mismatch).
    plant: Option<Robot>,
}

impl PreparedCase {
    fn new(view: CaseView, bare: &mut ActuatedModel) -> Result<Self, DesignError> {
        let scenario = &view.scenario;
        let t = &scenario.task;
        let p1 = solve_ik(bare, t.p1, &t.ik_seed_p1, IK_TOLERANCE)
            .map_err(|error| DesignError::Ik { point: "P1", error })?;
        let p2 = solve_ik(bare, t.p2, &t.ik_seed_p2, IK_TOLERANCE)
            .map_err(|error| DesignError::Ik { point: "P2", error })?;
        let plant = plant_robot(scenario);
        if let Some(robot) = &plant {
            // a scale the model cannot take must fail here, not in every evaluation
            ActuatedModel::new(robot, &[]).map_err(DesignError::Plant)?;
        }
        Ok(PreparedCase {
            ik_residuals: [p1.residual, p2.residual],
            start: p1.qa,
            goal: p2.qa,
            plant,
            view,
        })
    }
}

impl<'a> Evaluator<'a> {
    pub fn new(scenario: &'a Scenario, catalog: &'a Catalog) -> Result<Self, DesignError> {
        let mut bare = ActuatedModel::new(&scenario.robot, &[]).map_err(DesignError::Mechanism)?;
        let cases = cases::views(scenario)
            .into_iter()
            .map(|view| PreparedCase::new(view, &mut bare))
            .collect::<Result<Vec<_>, _>>()?;
        let first = &cases[0];
        Ok(Evaluator {
            scenario,
            catalog,
            ik_residuals: first.ik_residuals,
            start: first.start.clone(),
            goal: first.goal.clone(),
            budgeted: false,
            cases,
        })
    }

    /// The load cases' names and normalised weights, in order.
    pub fn cases(&self) -> impl Iterator<Item = (&str, f64)> {
        self.cases
            .iter()
            .map(|c| (c.view.name.as_str(), c.view.weight))
    }

    pub fn n_joints(&self) -> usize {
        self.scenario.actuators.len()
    }

    /// Evaluates a design with the given integrator over every load case; `trace` records
    /// the first case's time series if given.
    pub fn evaluate(
        &self,
        design: &Design,
        mode: Mode,
        trace: Option<&mut Trace>,
    ) -> Result<Outcome, DesignError> {
        match trace {
            Some(tr) => self.evaluate_traced(design, mode, std::slice::from_mut(tr)),
            None => self.evaluate_traced(design, mode, &mut []),
        }
    }

    /// [`Evaluator::evaluate`] with time series of the first `traces.len()` cases.
    /// In search mode (budgeted, fast) the cases stop at the first infeasible one.
    pub fn evaluate_traced(
        &self,
        design: &Design,
        mode: Mode,
        traces: &mut [Trace],
    ) -> Result<Outcome, DesignError> {
        let motors = self.motors(design)?;
        let mut outcomes = Vec::with_capacity(self.cases.len());
        for (i, case) in self.cases.iter().enumerate() {
            let o = self.evaluate_case(case, design, &motors, mode, traces.get_mut(i))?;
            let stop = self.budgeted && mode == Mode::Fast && !o.feasible();
            outcomes.push(o);
            if stop {
                break;
            }
        }
        let views: Vec<&CaseView> = self.cases.iter().map(|c| &c.view).collect();
        Ok(cases::aggregate(
            &views,
            outcomes,
            design.weight(self.catalog),
        ))
    }

    /// One load case: the closed loop of its plant and motion, and its margins.
    fn evaluate_case(
        &self,
        case: &PreparedCase,
        design: &Design,
        motors: &[&'a Motor],
        mode: Mode,
        trace: Option<&mut Trace>,
    ) -> Result<Outcome, DesignError> {
        let s = &case.view.scenario;
        let mut cl = self.closed_loop(case, design, motors)?;
        let settings = self.run_settings(s, mode, motors);
        let travel: Vec<f64> = case
            .start
            .iter()
            .zip(&case.goal)
            .map(|(a, b)| (b - a).abs())
            .collect();
        let margins_of = |m: &Metrics| margins(&m.joints, motors, s, &travel);
        let infeasible = |m: &Metrics| margins_of(m).iter().any(|m| m.margin < 0.0);
        let early = (self.budgeted && mode == Mode::Fast).then_some(EarlyStop {
            after: s.simulation.max_steps_infeasible,
            infeasible: &infeasible,
        });
        let r = run(&mut cl, &settings, trace, early);
        let margins = margins_of(&r.metrics);
        let completion = completion_margin(&r.end, s.task.final_time);
        let energy = match s.optimizer.energy_objective {
            EnergyObjective::Paper => r.metrics.energy,
            EnergyObjective::Joules => r.metrics.energy_j.drawn,
        };
        let objectives = Objectives {
            energy: over_the_task(&r.end, energy),
            tracking: over_the_task(&r.end, r.metrics.tracking),
            weight: design.weight(self.catalog),
        };
        Ok(Outcome {
            objectives,
            margin_cases: vec![0; margins.len()],
            margins,
            completion,
            end: r.end,
            energy_j: r.metrics.energy_j,
            metrics: r.metrics,
            steps: r.steps,
            cases: Vec::new(),
            governing: 0,
        })
    }

    fn motors(&self, design: &Design) -> Result<Vec<&'a Motor>, DesignError> {
        if design.motors.len() != self.n_joints() || design.gains.len() != self.n_joints() {
            return Err(DesignError::Arity {
                expected: self.n_joints(),
                got: design.motors.len(),
            });
        }
        let len = self.catalog.motors.len();
        design
            .motors
            .iter()
            .map(|&i| {
                self.catalog
                    .motors
                    .get(i)
                    .ok_or(DesignError::UnknownMotor { index: i, len })
            })
            .collect()
    }

    /// The mounted-motor bodies of (69)-(72), one per actuator.
    fn motor_bodies(&self, motors: &[&Motor]) -> Result<Vec<(usize, Inertial)>, DesignError> {
        let s = self.scenario;
        s.actuators
            .iter()
            .zip(motors)
            .enumerate()
            .map(|(k, (a, m))| {
                motor_inertial(m, &a.mount, s.motor_body)
                    .map_err(|error| DesignError::Model { joint: k, error })
            })
            .collect()
    }

    fn closed_loop(
        &self,
        case: &PreparedCase,
        design: &Design,
        motors: &[&Motor],
    ) -> Result<ClosedLoop<ActuatedModel>, DesignError> {
        let s = &case.view.scenario;
        let bodies = self.motor_bodies(motors)?;
        let model =
            |robot: &Robot| ActuatedModel::new(robot, &bodies).map_err(DesignError::Mechanism);
        // The controller's model is the scenario's robot; the plant differs only by mismatch.
        let (plant, nominal) = match &case.plant {
            Some(robot) => (model(robot)?, Some(model(&s.robot)?)),
            None => (model(&s.robot)?, None),
        };
        let drives: Vec<Drive> = (0..self.n_joints())
            .map(|k| {
                let (a, m) = (&s.actuators[k], motors[k]);
                Drive {
                    motor: Pmsm::from_motor(m),
                    gains: design.gains[k],
                    plant: Powertrain::new(a, m, s.plant.friction_scale),
                    nominal: Powertrain::new(a, m, 1.0),
                }
            })
            .collect();
        let motion = Motion {
            start: case.start.clone(),
            goal: case.goal.clone(),
            kind: s.task.reference,
        };
        let scales: Vec<Scale> = motors
            .iter()
            .zip(&s.actuators)
            .map(|(m, a)| Scale {
                current: s.electrical.current_to_amplitude * m.max_current,
                speed: m.max_speed / a.reducer.ratio,
                voltage: s.electrical.max_voltage_per_bus * m.bus_voltage,
                torque: m.max_torque,
                duration: s.task.final_time,
            })
            .collect();
        Ok(ClosedLoop::new(plant, nominal, drives, motion, &scales))
    }

    fn run_settings(&self, s: &Scenario, mode: Mode, motors: &[&Motor]) -> RunSettings {
        let f = s.simulation.divergence_factor;
        RunSettings {
            mode,
            rtol: match mode {
                Mode::Fast => s.simulation.rtol,
                Mode::Reference => s.simulation.reference_rtol,
            },
            final_time: s.task.final_time,
            settling_time: s.task.settling_time,
            current_limit: motors
                .iter()
                .map(|m| f * s.electrical.current_to_amplitude * m.max_current)
                .collect(),
            speed_limit: motors.iter().map(|m| f * m.max_speed).collect(),
            max_steps: if self.budgeted {
                s.simulation.max_steps
            } else {
                UNBUDGETED_STEPS
            },
            initial_state: s.simulation.initial_state,
        }
    }
}

impl Mechanics for ActuatedModel {
    fn mass_and_bias(&mut self, qa: &[f64], dqa: &[f64], m_a: &mut [f64], h_a: &mut [f64]) {
        ActuatedModel::mass_and_bias(self, qa, dqa, m_a, h_a)
    }

    fn cyclic_coordinates(&self) -> Vec<usize> {
        ActuatedModel::cyclic_coordinates(self)
    }
}

/// The robot as the plant has it, when the scenario's payload mismatch makes it differ.
fn plant_robot(s: &Scenario) -> Option<Robot> {
    let link = s.plant.payload_link?;
    let scale = s.plant.payload_scale;
    if scale == 1.0 {
        return None;
    }
    let mut robot = s.robot.clone();
    let inertial = &mut robot.links[link].inertial;
    inertial.mass *= scale;
    inertial
        .inertia
        .iter_mut()
        .flatten()
        .for_each(|v| *v *= scale);
    Some(robot)
}

fn completion_margin(end: &RunEnd, final_time: f64) -> f64 {
    const PENALTY: f64 = 1e3;
    match *end {
        RunEnd::Completed => 0.0,
        RunEnd::Diverged { t } | RunEnd::StepLimit { t } => {
            -PENALTY * (1.0 + (final_time - t).max(0.0) / final_time)
        }
    }
}

/// f_1 and f_2 integrate over [0, t_f] (76)-(77). A run that stopped before t_f (diverged,
/// or out of steps) did not compute them: they are infinite, never the partial integral, and
/// never the 0 of a run that diverged at t = 0.
fn over_the_task(end: &RunEnd, integral: f64) -> f64 {
    match end {
        RunEnd::Completed if integral.is_finite() => integral,
        _ => f64::INFINITY,
    }
}
