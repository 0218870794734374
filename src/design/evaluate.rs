//! Evaluating one design: mount its motors (69)-(72), build the closed loop (46)-(49),
//! simulate the task and turn the run into objectives (76)-(78) and margins (57)-(65).

use crate::design::cases::{self, CaseOutcome, CaseView};
use crate::design::constraints::{margins, total_violation, Margin};
use crate::design::decision::Design;
use crate::model::pmsm::Pmsm;
use crate::model::powertrain::{PowerFlow, Powertrain};
use crate::model::{
    motor_inertial, solve_pose_ik, spatial::rpy_matrix, spatial::to_rows, ActuatedModel, ModelError,
};
use crate::scenario::{
    Catalog, EfficiencyModel, EnergyObjective, Inertial, Motor, Reducer, Robot, Scenario, Waypoint,
};
use crate::sim::closed_loop::{ClosedLoop, Drive, Mechanics, Scale};
use crate::sim::metrics::{Energy, Metrics};
use crate::sim::motion::{Cycle, CycleError};
use crate::sim::trace::Trace;
use crate::sim::{run, EarlyStop, Mode, RunEnd, RunSettings};

/// Steps of an unbudgeted fast run (`simulate`, `report`, the explorer's design view): ten
/// times the 10^5 steps of the slowest design that rings for the whole task. At 5-20 us a step
/// (idle to busy machine) this bounds one run to some 5-20 s of wall time; a run that needs
/// more ends as [`RunEnd::StepLimit`], "did not finish", with its objectives not available.
const UNBUDGETED_STEPS: usize = 1_000_000;

/// The power-flow reducer switches direction over this fraction of the motor's rated power
/// (`PowerFlow::band`): 0.1-0.4 W on the paper's motors, against joint powers of hundreds of W.
/// Measured on a moderate design of the paper's case (tests/gear_powerflow.rs): f1 moves by
/// 2 % from a band of 1e-2 to one of 1e-6 (the reference integrator), by 0.03 % from 1e-4,
/// and the fast integrator takes 69 steps at 1e-2 and 70 at 1e-4: the narrow band costs it
/// nothing, as the Jacobian carries the switch's derivatives.
pub const FLOW_BAND: f64 = 1e-4;

/// Inverse kinematics must land this close to every waypoint, m (and rad for an orientation).
const IK_TOLERANCE: f64 = 1e-9;

/// Errors that stop a design from being evaluated at all (as opposed to being infeasible).
#[derive(Debug, thiserror::Error)]
pub enum DesignError {
    // The model errors are part of the message and deliberately not `#[source]`: a chain
    // printer would repeat them.
    /// A waypoint cannot be reached, or a move cannot meet its duration within its limits.
    #[error("the task's cycle: {0}")]
    Cycle(CycleError),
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
    /// A reducer that is not among the joint's `reducers` choices (or any on a fixed joint).
    #[error("joint {joint}: design names reducer-catalog position {index}, which is not one of the joint's reducer choices")]
    UnknownReducer { joint: usize, index: usize },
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

/// A scenario and catalog prepared for many evaluations: every load case's cycle resolved
/// (inverse kinematics of every waypoint, every time) once.
pub struct Evaluator<'a> {
    pub scenario: &'a Scenario,
    pub catalog: &'a Catalog,
    /// Whether fast-mode runs keep the search's step budgets; otherwise every design runs to
    /// the end. The search sets it: there a design that rings for the whole task is not worth
    /// its 10^4 steps (`simulation.max_steps`), nor one already known to be infeasible its
    /// thousandth (`simulation.max_steps_infeasible`), while a user re-simulating one design
    /// wants its real margins.
    pub budgeted: bool,
    /// The power-flow switching band as a fraction of the motor's rated power ([`FLOW_BAND`]).
    pub flow_band: f64,
    /// The load cases, each with its cycle and plant.
    cases: Vec<PreparedCase>,
}

/// One load case ready to run: its scenario view, its task in joint space, its plant robot.
struct PreparedCase {
    view: CaseView,
    cycle: Cycle,
    /// The robot as the plant has it, when it differs from the controller's (payload mismatch).
    plant: Option<Robot>,
}

impl PreparedCase {
    fn new(view: CaseView) -> Result<Self, DesignError> {
        let scenario = &view.scenario;
        let cycle = resolve_cycle(scenario)?;
        let plant = plant_robot(scenario);
        if let Some(robot) = &plant {
            // a scale the model cannot take must fail here, not in every evaluation
            ActuatedModel::new(robot, &[]).map_err(DesignError::Plant)?;
        }
        Ok(PreparedCase { view, cycle, plant })
    }
}

impl<'a> Evaluator<'a> {
    pub fn new(scenario: &'a Scenario, catalog: &'a Catalog) -> Result<Self, DesignError> {
        let cases = cases::views(scenario)
            .into_iter()
            .map(PreparedCase::new)
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Evaluator {
            scenario,
            catalog,
            budgeted: false,
            flow_band: FLOW_BAND,
            cases,
        })
    }

    /// The load cases' names and normalised weights, in order.
    pub fn cases(&self) -> impl Iterator<Item = (&str, f64)> {
        self.cases
            .iter()
            .map(|c| (c.view.name.as_str(), c.view.weight))
    }

    /// The first load case's task in joint space (the scenario's `[task]` when it has no
    /// `[[cases]]`).
    pub fn cycle(&self) -> &Cycle {
        &self.cases[0].cycle
    }

    /// The longest simulated time of any load case, s.
    pub fn longest_duration(&self) -> f64 {
        self.cases
            .iter()
            .map(|c| c.cycle.duration)
            .fold(0.0, f64::max)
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
        let reducers = self.reducers(design)?;
        let mut outcomes = Vec::with_capacity(self.cases.len());
        for (i, case) in self.cases.iter().enumerate() {
            let o =
                self.evaluate_case(case, design, &motors, &reducers, mode, traces.get_mut(i))?;
            let stop = self.budgeted && mode == Mode::Fast && !o.feasible();
            outcomes.push(o);
            if stop {
                break;
            }
        }
        let views: Vec<&CaseView> = self.cases.iter().map(|c| &c.view).collect();
        let weight = design.weight(self.catalog, self.scenario.reducer_catalog.as_ref());
        Ok(cases::aggregate(&views, outcomes, weight))
    }

    /// One load case: the closed loop of its plant and motion, and its margins.
    fn evaluate_case(
        &self,
        case: &PreparedCase,
        design: &Design,
        motors: &[&'a Motor],
        reducers: &[Reducer],
        mode: Mode,
        trace: Option<&mut Trace>,
    ) -> Result<Outcome, DesignError> {
        let s = &case.view.scenario;
        let mut cl = self.closed_loop(case, design, motors, reducers)?;
        let settings = self.run_settings(s, &case.cycle, mode, motors);
        let margins_of = |m: &Metrics| margins(&m.joints, motors, reducers, s);
        let infeasible = |m: &Metrics| margins_of(m).iter().any(|m| m.margin < 0.0);
        let early = (self.budgeted && mode == Mode::Fast).then_some(EarlyStop {
            after: s.simulation.max_steps_infeasible,
            infeasible: &infeasible,
        });
        let r = run(&mut cl, &settings, trace, early);
        let margins = margins_of(&r.metrics);
        let completion = completion_margin(&r.end, case.cycle.duration);
        let energy = match s.optimizer.energy_objective {
            EnergyObjective::Paper => r.metrics.energy,
            EnergyObjective::Joules => r.metrics.energy_j.drawn,
        };
        let objectives = Objectives {
            energy: over_the_task(&r.end, energy),
            tracking: over_the_task(&r.end, r.metrics.tracking),
            weight: design.weight(self.catalog, self.scenario.reducer_catalog.as_ref()),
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
        let reducers_ok = design.reducers.is_empty() || design.reducers.len() == self.n_joints();
        if design.motors.len() != self.n_joints()
            || design.gains.len() != self.n_joints()
            || !reducers_ok
        {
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

    /// Each joint's reducer: the scenario's fixed one, or the chosen catalog reducer with the
    /// scenario's friction coefficients.
    pub fn reducers(&self, design: &Design) -> Result<Vec<Reducer>, DesignError> {
        let s = self.scenario;
        s.actuators
            .iter()
            .enumerate()
            .map(|(k, a)| match design.reducer(k) {
                None => Ok(a.reducer),
                Some(i) => {
                    let cat = s.reducer_catalog.as_ref();
                    let entry = cat
                        .filter(|_| a.reducer_choices.contains(&i))
                        .and_then(|c| c.reducers.get(i))
                        .ok_or(DesignError::UnknownReducer { joint: k, index: i })?;
                    Ok(crate::scenario::convert::chosen_reducer(
                        entry,
                        a.reducer.viscous_friction,
                        a.reducer.motor_viscous_friction,
                    ))
                }
            })
            .collect()
    }

    /// The mounted-motor bodies of (69)-(72), one per actuator, then the chosen catalog
    /// reducers' masses. A reducer's housing is flanged to its motor on the link that carries
    /// the motor (its output drives the joint): it rides on `mount.link` at the motor's mount
    /// point, as a point mass, since reducer catalogs give no dimensions to spread it over.
    fn motor_bodies(
        &self,
        motors: &[&Motor],
        design: &Design,
    ) -> Result<Vec<(usize, Inertial)>, DesignError> {
        let s = self.scenario;
        let mut bodies = s
            .actuators
            .iter()
            .zip(motors)
            .enumerate()
            .map(|(k, (a, m))| {
                motor_inertial(m, &a.mount, s.motor_body)
                    .map_err(|error| DesignError::Model { joint: k, error })
            })
            .collect::<Result<Vec<_>, _>>()?;
        if let Some(cat) = &s.reducer_catalog {
            for (k, a) in s.actuators.iter().enumerate() {
                if let Some(r) = design.reducer(k).and_then(|i| cat.reducers.get(i)) {
                    let body = Inertial {
                        mass: r.mass,
                        com: a.mount.position,
                        inertia: [[0.0; 3]; 3],
                    };
                    bodies.push((a.mount.link, body));
                }
            }
        }
        Ok(bodies)
    }

    fn closed_loop(
        &self,
        case: &PreparedCase,
        design: &Design,
        motors: &[&Motor],
        reducers: &[Reducer],
    ) -> Result<ClosedLoop<ActuatedModel>, DesignError> {
        let s = &case.view.scenario;
        let bodies = self.motor_bodies(motors, design)?;
        let model =
            |robot: &Robot| ActuatedModel::new(robot, &bodies).map_err(DesignError::Mechanism);
        // The controller's model is the scenario's robot; the plant differs only by mismatch.
        let (plant, nominal) = match &case.plant {
            Some(robot) => (model(robot)?, Some(model(&s.robot)?)),
            None => (model(&s.robot)?, None),
        };
        let drives: Vec<Drive> = (0..self.n_joints())
            .map(|k| {
                let (r, m) = (&reducers[k], motors[k]);
                Drive {
                    motor: Pmsm::from_motor(m),
                    gains: design.gains[k],
                    plant: Powertrain {
                        power_flow: self.power_flow(design, k, r, m),
                        ..Powertrain::new(r, m, s.plant.friction_scale)
                    },
                    nominal: Powertrain {
                        power_flow: self.power_flow(design, k, r, m),
                        ..Powertrain::new(r, m, 1.0)
                    },
                }
            })
            .collect();
        let scales: Vec<Scale> = motors
            .iter()
            .zip(reducers)
            .map(|(m, r)| Scale {
                current: s.electrical.current_to_amplitude * m.max_current,
                speed: m.max_speed / r.ratio,
                voltage: s.electrical.max_voltage_per_bus * m.bus_voltage,
                torque: m.max_torque,
                duration: case.cycle.duration,
            })
            .collect();
        let payloads = payload_models(s, &case.cycle, &bodies)?;
        Ok(
            ClosedLoop::new(plant, nominal, drives, case.cycle.clone(), &scales)
                .with_payload_models(payloads)
                .with_load_torque_rms(reducers.iter().any(|r| r.rated_output_torque.is_some())),
        )
    }

    /// The plant reducer's power-flow model when the scenario asks for it: the catalog's
    /// back-driving efficiency (the forward one when it gives none, or for a fixed reducer).
    fn power_flow(&self, design: &Design, k: usize, r: &Reducer, m: &Motor) -> Option<PowerFlow> {
        let s = self.scenario;
        if s.efficiency_model != EfficiencyModel::PowerFlow {
            return None;
        }
        let backdrive = design
            .reducer(k)
            .and_then(|i| s.reducer_catalog.as_ref()?.reducers.get(i))
            .map_or(r.efficiency, |c| c.backdrive_efficiency);
        Some(PowerFlow {
            ratio: r.ratio,
            efficiency: r.efficiency,
            backdrive_efficiency: backdrive,
            band: self.flow_band * m.rated_power,
        })
    }

    fn run_settings(
        &self,
        s: &Scenario,
        cycle: &Cycle,
        mode: Mode,
        motors: &[&Motor],
    ) -> RunSettings {
        let f = s.simulation.divergence_factor;
        RunSettings {
            mode,
            rtol: match mode {
                Mode::Fast => s.simulation.rtol,
                Mode::Reference => s.simulation.reference_rtol,
            },
            final_time: cycle.duration,
            // the cycle's own settling windows apply; this is their first start
            settling_time: cycle.windows.first().map_or(0.0, |w| w.start),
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
            method: s.simulation.method,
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

/// Plant and controller models for each payload state of the cycle after the first.
#[allow(clippy::type_complexity)]
fn payload_models(
    s: &Scenario,
    cycle: &Cycle,
    bodies: &[(usize, Inertial)],
) -> Result<Vec<Option<(ActuatedModel, Option<ActuatedModel>)>>, DesignError> {
    let model = |robot: &Robot| ActuatedModel::new(robot, bodies).map_err(DesignError::Mechanism);
    let mut out = vec![None];
    for state in cycle.payloads.iter().skip(1) {
        let mut nominal = s.robot.clone();
        for (link, inertial) in state {
            nominal.links[*link].inertial = *inertial;
        }
        let plant = scaled_payload(s, &nominal);
        out.push(Some(match plant {
            Some(robot) => (model(&robot)?, Some(model(&nominal)?)),
            None => (model(&nominal)?, None),
        }));
    }
    Ok(out)
}

/// The robot as the plant has it, when the scenario's payload mismatch makes it differ.
fn plant_robot(s: &Scenario) -> Option<Robot> {
    scaled_payload(s, &s.robot)
}

/// `robot` with the `[plant]` payload scale applied, when it makes a difference.
fn scaled_payload(s: &Scenario, robot: &Robot) -> Option<Robot> {
    let link = s.plant.payload_link?;
    let scale = s.plant.payload_scale;
    if scale == 1.0 {
        return None;
    }
    let mut robot = robot.clone();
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

/// The task in joint space: every waypoint solved from its seed (or the previous waypoint),
/// every move timed.
pub fn resolve_cycle(scenario: &Scenario) -> Result<Cycle, DesignError> {
    let mut bare = ActuatedModel::new(&scenario.robot, &[]).map_err(DesignError::Mechanism)?;
    let solve = |w: &Waypoint, previous: &[f64]| match w {
        Waypoint::Joints(q) => Ok(q.clone()),
        Waypoint::Pose { tcp, rpy, seed } => {
            let seed = seed.as_deref().unwrap_or(previous);
            let rotation = rpy.map(|r| to_rows(&rpy_matrix(r)));
            solve_pose_ik(&mut bare, *tcp, rotation, seed, IK_TOLERANCE)
                .map(|sol| sol.qa)
                .map_err(|e| e.to_string())
        }
    };
    Cycle::resolve(&scenario.task, solve).map_err(DesignError::Cycle)
}
