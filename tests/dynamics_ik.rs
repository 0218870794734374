//! Inverse kinematics of the Nachi arm against the reference configurations of the brief.

mod dynamics_common;

use dynamics_common::{nachi_robot, P1, P2, SEED_P1, SEED_P2};
use servopt::model::{solve_ik, ActuatedModel, ModelError};

fn degrees(q: &[f64]) -> Vec<f64> {
    q.iter().map(|x| x.to_degrees()).collect()
}

fn check(target: [f64; 3], seed: [f64; 3], expected_deg: [f64; 3]) {
    let mut model = ActuatedModel::new(&nachi_robot(), &[]).unwrap();
    let sol = solve_ik(&mut model, target, &seed, 1e-10).unwrap();
    let got = degrees(&sol.qa);
    println!(
        "IK({target:?}) = {got:?} deg, residual {:e} m, {} iterations",
        sol.residual, sol.iterations
    );
    assert!(sol.residual <= 1e-10);
    for (g, e) in got.iter().zip(expected_deg) {
        assert!(
            (g - e).abs() < 0.01,
            "IK({target:?}) = {got:?} deg, expected {expected_deg:?}"
        );
    }
    let tcp = model.tcp_position(&sol.qa);
    for (p, t) in tcp.iter().zip(target) {
        assert!((p - t).abs() < 1e-9);
    }
}

#[test]
fn ik_p1_matches_reference() {
    check(P1, SEED_P1, [-90.0, 92.68, 125.62]);
}

#[test]
fn ik_p2_matches_reference() {
    check(P2, SEED_P2, [0.0, 97.36, 193.17]);
}

#[test]
fn ik_unreachable_target_reports_residual() {
    let mut model = ActuatedModel::new(&nachi_robot(), &[]).unwrap();
    match solve_ik(&mut model, [10.0, 0.0, 1.0], &SEED_P2, 1e-9) {
        Err(ModelError::IkNotConverged { residual, .. }) => {
            // The arm reaches at most about 3 m from the shoulder.
            assert!(residual > 6.0 && residual < 8.0, "residual {residual}");
        }
        other => panic!("expected IkNotConverged, got {other:?}"),
    }
}

#[test]
fn ik_rejects_bad_seed_and_tolerance() {
    let mut model = ActuatedModel::new(&nachi_robot(), &[]).unwrap();
    assert!(matches!(
        solve_ik(&mut model, P1, &[0.0, 1.0], 1e-9),
        Err(ModelError::Length {
            expected: 3,
            got: 2,
            ..
        })
    ));
    assert!(matches!(
        solve_ik(&mut model, P1, &SEED_P1, 0.0),
        Err(ModelError::IkTolerance { .. })
    ));
}

#[test]
fn fixture_agrees_with_the_shipped_scenario() {
    let shipped = servopt::scenario::load_default().unwrap().scenario;
    assert_eq!(shipped.task.p1, P1);
    assert_eq!(shipped.task.p2, P2);
    assert_eq!(shipped.task.ik_seed_p1, SEED_P1);
    assert_eq!(shipped.task.ik_seed_p2, SEED_P2);
    let mut fixture = ActuatedModel::new(&nachi_robot(), &[]).unwrap();
    let mut scenario = ActuatedModel::new(&shipped.robot, &[]).unwrap();
    let mut rng = dynamics_common::Rng::new(61);
    for _ in 0..20 {
        let qa = rng.vector(3, -3.0, 3.0);
        let dqa = rng.vector(3, -1.0, 1.0);
        let (mut m1, mut h1, mut m2, mut h2) = ([0.0; 9], [0.0; 3], [0.0; 9], [0.0; 3]);
        fixture.mass_and_bias(&qa, &dqa, &mut m1, &mut h1);
        scenario.mass_and_bias(&qa, &dqa, &mut m2, &mut h2);
        assert_eq!((m1, h1), (m2, h2));
        assert_eq!(fixture.tcp_position(&qa), scenario.tcp_position(&qa));
    }
}
