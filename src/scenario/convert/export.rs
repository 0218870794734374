//! SI scenario -> file types, the inverse of `import` (for export and round trips).

use std::f64::consts::SQRT_2;

use super::{RAD_S_PER_RPM, WORLD};
use crate::scenario::file::*;
use crate::scenario::types::*;

/// SI -> file types, the inverse of `scenario_from_file` (used for export and round trips).
pub fn scenario_to_file(s: &Scenario) -> ScenarioFile {
    let link_name = |i: usize| {
        s.robot
            .links
            .get(i)
            .map_or_else(String::new, |l| l.name.clone())
    };
    ScenarioFile {
        scenario: Header {
            name: s.name.clone(),
            description: s.description.clone(),
            catalog: s.catalog.clone(),
            reducer_catalog: s.reducer_catalog.as_ref().map(|c| c.reference.clone()),
            efficiency_model: Some(match s.efficiency_model {
                EfficiencyModel::Paper => EfficiencyModelFile::Paper,
                EfficiencyModel::PowerFlow => EfficiencyModelFile::PowerFlow,
            }),
        },
        robot: robot_to_file(&s.robot),
        motor_body: MotorBodyFile {
            model: match s.motor_body {
                MotorBody::Box => MotorBodyModel::Box,
                MotorBody::Cylinder => MotorBodyModel::Cylinder,
            },
        },
        actuators: s
            .actuators
            .iter()
            .map(|a| actuator_to_file(a, s, &link_name))
            .collect(),
        task: super::task::task_to_file(&s.task, &link_name),
        electrical: ElectricalFile {
            catalog_current: current_convention(s.electrical.current_to_amplitude),
            max_voltage_per_bus: s.electrical.max_voltage_per_bus,
            continuous_voltage_per_bus: s.electrical.continuous_voltage_per_bus,
        },
        gains: gains_to_file(&s.gains),
        optimizer: OptimizerFile {
            population: s.optimizer.population,
            generations: s.optimizer.generations,
            crossover_probability: s.optimizer.crossover_probability,
            crossover_eta: s.optimizer.crossover_eta,
            mutation_probability: s.optimizer.mutation_probability,
            mutation_eta: s.optimizer.mutation_eta,
            seed: s.optimizer.seed,
            hypervolume_bounds: s.optimizer.hypervolume_bounds.map(|[f1, f2, f3]| {
                HypervolumeBoundsFile {
                    energy_w2_s: f1,
                    tracking_rad2_s: f2,
                    weight_kg: f3,
                }
            }),
            energy_objective: super::cases::energy_objective_to_file(s.optimizer.energy_objective),
            motor_encoding: Some(s.optimizer.motor_encoding),
        },
        simulation: SimulationFile {
            rtol: s.simulation.rtol,
            reference_rtol: s.simulation.reference_rtol,
            divergence_factor: s.simulation.divergence_factor,
            max_steps: s.simulation.max_steps,
            max_steps_infeasible: Some(s.simulation.max_steps_infeasible),
            output_interval_s: s.simulation.output_interval,
            initial_state: Some(match s.simulation.initial_state {
                InitialState::Holding => InitialStateFile::Holding,
                InitialState::Unpowered => InitialStateFile::Unpowered,
            }),
            // written only when chosen: files of the default method stay as they were
            method: (s.simulation.method != Default::default()).then_some(s.simulation.method),
        },
        plant: PlantFile {
            payload_link: s.plant.payload_link.map(link_name),
            payload_scale: s.plant.payload_scale,
            friction_scale: s.plant.friction_scale,
        },
        tasks: super::cases::tasks_to_file(s, |t| super::task::task_to_file(t, &link_name)),
        cases: super::cases::cases_to_file(s),
        actuator_defaults: None,
    }
}

/// `current_to_amplitude` back to the convention it came from (the nearer of sqrt(2) and 1).
fn current_convention(factor: f64) -> CurrentConvention {
    if (factor - SQRT_2).abs() < (factor - 1.0).abs() {
        CurrentConvention::Rms
    } else {
        CurrentConvention::Peak
    }
}

fn robot_to_file(r: &Robot) -> RobotFile {
    let name = |i: usize| r.links.get(i).map_or_else(String::new, |l| l.name.clone());
    let revolute = r
        .links
        .iter()
        .filter(|l| l.joint.kind == JointKind::Revolute);
    let rows = revolute
        .zip(r.coupling.psi.iter().zip(&r.coupling.offset))
        .map(|(l, (psi, offset))| CouplingRowFile {
            joint: l.joint.name.clone(),
            psi: psi.clone(),
            offset_rad: *offset,
        })
        .collect();
    RobotFile {
        gravity_m_s2: Some(r.gravity),
        links: r
            .links
            .iter()
            .map(|l| link_to_file(l, l.parent.map_or_else(|| WORLD.to_string(), name)))
            .collect(),
        coupling: Some(CouplingFile {
            actuated: r.coupling.actuated.clone(),
            rows,
        }),
        tcp: TcpFile {
            link: name(r.tcp.link),
            offset_m: r.tcp.offset,
        },
        loop_closures: r
            .loop_closures
            .iter()
            .map(|l| LoopClosureFile {
                link_a: name(l.link_a),
                point_a_m: l.point_a,
                link_b: name(l.link_b),
                point_b_m: l.point_b,
            })
            .collect(),
        urdf: None,
    }
}

fn link_to_file(l: &Link, parent: String) -> LinkFile {
    LinkFile {
        name: l.name.clone(),
        parent,
        mass_kg: l.inertial.mass,
        com_m: l.inertial.com,
        inertia_kg_m2: l.inertial.inertia,
        joint: JointFile {
            name: l.joint.name.clone(),
            kind: match l.joint.kind {
                JointKind::Fixed => JointKindFile::Fixed,
                JointKind::Revolute => JointKindFile::Revolute,
            },
            origin_xyz_m: l.joint.origin_xyz,
            origin_rpy_rad: l.joint.origin_rpy,
            axis: Some(l.joint.axis),
            limits: l.joint.limits.map(|j| JointLimitsFile {
                lower_rad: j.lower,
                upper_rad: j.upper,
                velocity_rad_s: j.velocity,
                effort_nm: j.effort,
            }),
        },
    }
}

fn actuator_to_file(
    a: &Actuator,
    s: &Scenario,
    link_name: &dyn Fn(usize) -> String,
) -> ActuatorFile {
    let coupling = &s.robot.coupling;
    let r = &a.reducer;
    // with choices the catalog supplies all but the friction coefficients
    let fixed = a.reducer_choices.is_empty();
    let own = |x: f64| fixed.then_some(x);
    let reducers = match &s.reducer_catalog {
        Some(cat) => a
            .reducer_choices
            .iter()
            .filter_map(|&i| cat.reducers.get(i).map(|r| r.id.clone()))
            .collect(),
        None => Vec::new(),
    };
    ActuatorFile {
        name: a.name.clone(),
        coordinate: Some(
            coupling
                .actuated
                .get(a.coordinate)
                .cloned()
                .unwrap_or_default(),
        ),
        reducer: Some(ReducerFile {
            ratio: own(r.ratio),
            efficiency: own(r.efficiency),
            inertia_kg_m2: own(r.inertia),
            viscous_friction_nm_s_per_rad: Some(r.viscous_friction),
            motor_viscous_friction_nm_s_per_rad: Some(r.motor_viscous_friction),
            max_output_torque_nm: own(r.max_output_torque),
            max_input_speed_rpm: own(r.max_input_speed / RAD_S_PER_RPM),
        }),
        mount: Some(MountFile {
            link: Some(link_name(a.mount.link)),
            position_m: Some(a.mount.position),
            axis: Some(a.mount.axis),
        }),
        joint: None,
        allowed_motors: a.motor_filter.allowed.clone(),
        excluded_motors: (!a.motor_filter.excluded.is_empty())
            .then(|| a.motor_filter.excluded.clone()),
        reducers,
    }
}

fn gains_to_file(g: &GainBounds) -> GainsFile {
    let b = |x: Bounds| BoundsFile { lo: x.lo, hi: x.hi };
    GainsFile {
        log_scale: g.log_scale,
        kp_q_v_per_a: b(g.kp_q),
        kp_d_v_per_a: b(g.kp_d),
        ki_q_v_per_a_s: b(g.ki_q),
        ki_d_v_per_a_s: b(g.ki_d),
        k1_per_s2: b(g.k1),
        k2_per_s: b(g.k2),
    }
}
