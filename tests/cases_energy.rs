//! Energy in joules: the quadratures balance, and agree with the RMS quadratures.
//!
//! Balance: drawn - regenerated = copper + friction + reducer losses + the change of stored
//! energy (mechanical: kinetic and potential; magnetic: 0.75 (L_q i_q^2 + L_d i_d^2)). The
//! runs here have no gravity and a quintic move that ends at rest well before t_f, with
//! gravity-free holding currents of zero, so the stored energy is zero at both ends (checked
//! on the final state) and the balance is between the five integrals alone. The integrals
//! are taken by the reference integrator (Dormand-Prince at `simulation.reference_rtol`);
//! the tolerance, 1e-6 of the energy drawn (some 4e-4 J here), covers what may still be
//! stored at t_f (< 1e-4 J, see `assert_at_rest`) and the integration error of the bus
//! integrand, which has kinks (max(P, 0)). Measured: 2e-5 J of 435 J. The fast integrator
//! does not control these quadratures' error, and its own error-controlled quadratures are
//! about 1 % off the reference on this run (copper loss from the RMS current: 14.14 J fast,
//! 14.007 J reference); its imbalance is checked at 2 % of the energy drawn (measured 1 %).

mod design_common;

use servopt::design::{Evaluator, Outcome};
use servopt::scenario::{self, Catalog, Profile, Scenario, Segment};
use servopt::sim::trace::Trace;
use servopt::sim::Mode;

fn gravity_free(efficiency: f64) -> (Scenario, Catalog) {
    let l = scenario::load_default().expect("loads");
    let mut s = l.scenario;
    s.robot.gravity = [0.0; 3];
    // the paper's move as a 4 s quintic, then holding P2 to t_f
    let total = s.task.duration();
    let Some(Segment::Move(m)) = s.task.segments.first_mut() else {
        panic!("the paper's task is one move")
    };
    m.profile = Profile::Quintic;
    m.duration = Some(4.0);
    s.task.segments.push(Segment::Dwell(total - 4.0));
    for a in &mut s.actuators {
        a.reducer.efficiency = efficiency;
    }
    (s, l.catalog)
}

fn run(s: &Scenario, c: &Catalog, mode: Mode) -> (Outcome, Trace) {
    let ev = Evaluator::new(s, c).expect("prepares");
    let mut trace = Trace::new(ev.n_joints(), s.simulation.output_interval);
    let o = ev
        .evaluate(&design_common::tuned(1.5, 3.0), mode, Some(&mut trace))
        .expect("evaluates");
    (o, trace)
}

/// The arm is at rest with no current at t_f, so nothing is stored there.
fn assert_at_rest(t: &Trace) {
    for j in &t.joints {
        let last = j.qd.len() - 1;
        // 1e-3 rad/s through ~100 kg m^2 (arm and reflected rotors) stores < 1e-4 J
        assert!(j.qd[last].abs() < 1e-3, "qdot {}", j.qd[last]);
        assert!(j.iq[last].hypot(j.id[last]) < 1e-2, "i {}", j.iq[last]);
    }
}

fn imbalance(o: &Outcome) -> f64 {
    let e = &o.energy_j;
    (e.drawn - e.regenerated) - (e.copper_loss + e.friction_loss + e.reducer_loss)
}

#[test]
fn energy_balances_with_lossless_reducers() {
    let (s, c) = gravity_free(1.0);
    let (o, trace) = run(&s, &c, Mode::Reference);
    assert!(o.end == servopt::sim::RunEnd::Completed);
    assert_at_rest(&trace);
    let e = &o.energy_j;
    assert!(e.drawn > 0.0 && e.regenerated > 0.0, "{e:?}");
    assert_eq!(e.reducer_loss, 0.0, "eta = 1 loses nothing");
    let (fast, _) = run(&s, &c, Mode::Fast);
    let f = &fast.energy_j;
    assert!(
        imbalance(&fast).abs() < 2e-2 * f.drawn,
        "fast: {f:?}: {}",
        imbalance(&fast)
    );
    assert!(
        (f.drawn - e.drawn).abs() < 1e-2 * e.drawn,
        "fast {f:?} vs reference {e:?}"
    );
    assert!(
        imbalance(&o).abs() < 1e-6 * e.drawn,
        "{e:?}: {}",
        imbalance(&o)
    );
}

/// With the paper's efficiency (eq. 2: the load torque is divided by eta whichever way the
/// power flows) the books still balance, but the reducer's "loss" over a rest-to-rest move
/// without gravity is (1/eta - 1) times the net work on the arm, which is zero: what the
/// reducer takes while the motor drives it, it gives back while the arm drives the motor.
/// A real reducer loses in both directions; this is the discrepancy the power-flow
/// efficiency model is meant to remove.
#[test]
fn the_paper_efficiency_balances_but_returns_its_losses_when_back_driven() {
    let (s, c) = gravity_free(0.8);
    let (o, trace) = run(&s, &c, Mode::Reference);
    assert_at_rest(&trace);
    let e = &o.energy_j;
    assert!(
        imbalance(&o).abs() < 1e-6 * e.drawn,
        "{e:?}: {}",
        imbalance(&o)
    );
    // the motion's kinetic energy peaks at a few J; a lossy reducer at 80 % would take a
    // sizeable share of it in each direction, the paper's takes ~nothing over the move
    let (lossless, _) = run(&gravity_free(1.0).0, &c, Mode::Reference);
    let extra_drawn = e.drawn - lossless.energy_j.drawn;
    assert!(
        extra_drawn > 0.0,
        "driving through eta < 1 costs more while motoring"
    );
    assert!(
        e.reducer_loss.abs() < 1e-3 * extra_drawn.max(1e-12) + 1e-6 * e.drawn,
        "net reducer loss {} vs extra drawn {extra_drawn}",
        e.reducer_loss
    );
}

/// Copper loss is 1.5 R int |i_dq|^2 dt, which the RMS-current quadrature of (52) also
/// integrates (under step-size control): the two must agree.
#[test]
fn copper_loss_agrees_with_the_rms_current() {
    let l = scenario::load_default().expect("loads");
    let (s, c) = (&l.scenario, &l.catalog);
    let design = design_common::tuned(1.5, 3.0);
    for mode in [Mode::Fast, Mode::Reference] {
        let o = Evaluator::new(s, c)
            .expect("prepares")
            .evaluate(&design, mode, None)
            .expect("evaluates");
        let from_rms: f64 = o
            .metrics
            .joints
            .iter()
            .zip(&design.motors)
            .map(|(j, &m)| 1.5 * c.motors[m].resistance * j.rms_current.powi(2) * s.task.duration())
            .sum();
        let copper = o.energy_j.copper_loss;
        let tol = if mode == Mode::Fast { 1e-2 } else { 1e-6 };
        assert!(
            (copper - from_rms).abs() < tol * from_rms,
            "{mode:?}: {copper} vs {from_rms}"
        );
    }
}

/// With the power-flow reducer the books balance too, and every loss is a loss: the reducer
/// loss (n_r T_in - tau_a) qdot_a is never negative at any instant (its integrand, see
/// `servopt::model::powertrain::PowerFlow::factor`), so over a rest-to-rest move without
/// gravity it is positive where the paper's nets out to ~0.
#[test]
fn power_flow_balances_and_every_loss_is_positive() {
    let (mut s, c) = gravity_free(0.8);
    s.efficiency_model = scenario::EfficiencyModel::PowerFlow;
    let (o, trace) = run(&s, &c, Mode::Reference);
    assert!(o.end == servopt::sim::RunEnd::Completed);
    assert_at_rest(&trace);
    let e = &o.energy_j;
    eprintln!("power-flow {e:?}: imbalance {}", imbalance(&o));
    assert!(
        imbalance(&o).abs() < 1e-6 * e.drawn,
        "{e:?}: {}",
        imbalance(&o)
    );
    for (what, loss) in [
        ("copper", e.copper_loss),
        ("friction", e.friction_loss),
        ("reducer", e.reducer_loss),
    ] {
        assert!(loss > 0.0, "{what} loss {loss} J");
    }
    // the arm's kinetic energy (a few J) passes the reducer twice at 80 % each way
    let (paper, _) = run(&gravity_free(0.8).0, &c, Mode::Reference);
    assert!(
        e.reducer_loss > 1e3 * paper.energy_j.reducer_loss.abs(),
        "power-flow {} J vs paper {} J",
        e.reducer_loss,
        paper.energy_j.reducer_loss
    );
    // the fast integrator's quadratures ride without error control: within 2 % of the drawn
    let (fast, _) = run(&s, &c, Mode::Fast);
    assert!(
        imbalance(&fast).abs() < 2e-2 * fast.energy_j.drawn,
        "fast: {:?}: {}",
        fast.energy_j,
        imbalance(&fast)
    );
}
