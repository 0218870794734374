//! Inverse kinematics of the Nachi arm against the reference configurations of the brief.

mod dynamics_common;

use dynamics_common::{nachi_robot, P1, P2, SEED_P1, SEED_P2};
use nalgebra::Matrix3;
use servopt::model::spatial::{rpy_matrix, to_rows};
use servopt::model::{solve_ik, solve_pose_ik, ActuatedModel, ModelError};
use servopt::scenario::urdf::robot_from_urdf_file;
use servopt::scenario::{Segment, Waypoint};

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
    // the P1/P2 form is a one-move cycle from P1 to P2, each with its seed
    let pose = |tcp: [f64; 3], seed: [f64; 3]| Waypoint::Pose {
        tcp,
        rpy: None,
        seed: Some(seed.to_vec()),
    };
    assert_eq!(shipped.task.start, pose(P1, SEED_P1));
    let [Segment::Move(one)] = shipped.task.segments.as_slice() else {
        panic!("expected one move, got {:?}", shipped.task.segments);
    };
    assert_eq!(one.to, pose(P2, SEED_P2));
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

// --- orientation: the TCP's rotation, its angular Jacobian, pose IK on a six-axis arm ---

const UR10: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/scenarios/robots/ur10/ur10.urdf"
);

fn ur10() -> ActuatedModel {
    let mut robot = robot_from_urdf_file(std::path::Path::new(UR10)).unwrap();
    // a tool on the flange, offset so that position and orientation are not one point's
    robot.tcp.link = robot.links.iter().position(|l| l.name == "tool0").unwrap();
    robot.tcp.offset = [0.0, 0.1, 0.05];
    ActuatedModel::new(&robot, &[]).unwrap()
}

fn mat(r: [[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| r[i][j])
}

/// Roll-pitch-yaw of R = Rz(y) Ry(p) Rx(r), away from pitch = +-90 deg.
fn rpy_of(r: [[f64; 3]; 3]) -> [f64; 3] {
    [
        r[2][1].atan2(r[2][2]),
        (-r[2][0]).asin(),
        r[1][0].atan2(r[0][0]),
    ]
}

#[test]
fn angular_jacobian_matches_finite_differences_of_the_rotation() {
    let mut model = ur10();
    let mut rng = dynamics_common::Rng::new(7);
    let h = 1e-6;
    for _ in 0..10 {
        let qa = rng.vector(6, -3.0, 3.0);
        let mut jac = vec![0.0; 18];
        model.tcp_angular_jacobian(&qa, &mut jac);
        let r0 = mat(model.tcp_rotation(&qa));
        for j in 0..6 {
            let (mut plus, mut minus) = (qa.clone(), qa.clone());
            plus[j] += h;
            minus[j] -= h;
            // dR/dq_j R^T = [w_j]x: central differences of R, then the skew part
            let dr = (mat(model.tcp_rotation(&plus)) - mat(model.tcp_rotation(&minus))) / (2.0 * h);
            let w = dr * r0.transpose();
            let fd = [w[(2, 1)], w[(0, 2)], w[(1, 0)]];
            for k in 0..3 {
                assert!(
                    (fd[k] - jac[k * 6 + j]).abs() < 1e-8,
                    "column {j} row {k}: {} vs {}",
                    fd[k],
                    jac[k * 6 + j]
                );
            }
        }
        // every joint turns the tool; a proper rotation
        assert!((0..6).all(|j| (0..3).any(|k| jac[k * 6 + j] != 0.0)));
        assert!((r0.determinant() - 1.0).abs() < 1e-12);
        assert!((r0 * r0.transpose() - Matrix3::identity()).norm() < 1e-12);
    }
}

#[test]
fn pose_ik_round_trips_on_a_six_axis_arm() {
    let mut model = ur10();
    let mut rng = dynamics_common::Rng::new(11);
    let mut solved = 0;
    for _ in 0..20 {
        let q = rng.vector(6, -2.5, 2.5);
        let r = model.tcp_rotation(&q);
        if r[2][0].abs() > 0.99 {
            continue; // rpy is singular at pitch +-90 deg
        }
        let p = model.tcp_position(&q);
        let rpy = rpy_of(r);
        let rotation = rpy_matrix(rpy);
        // the seed: the configuration nudged by up to 0.1 rad per joint
        let seed: Vec<f64> = q.iter().map(|x| x + rng.uniform(-0.1, 0.1)).collect();
        let sol = solve_pose_ik(&mut model, p, Some(to_rows(&rotation)), &seed, 1e-10)
            .unwrap_or_else(|e| panic!("q = {q:?}: {e}"));
        let (p2, r2) = (model.tcp_position(&sol.qa), model.tcp_rotation(&sol.qa));
        for k in 0..3 {
            assert!((p2[k] - p[k]).abs() < 1e-9, "position {p2:?} vs {p:?}");
        }
        assert!((mat(r2) - mat(r)).norm() < 1e-9, "orientation");
        // from a seed that close, the same branch: the configuration itself
        let back: f64 = sol
            .qa
            .iter()
            .zip(&q)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(back < 1e-6, "q = {q:?}, IK gave {:?}", sol.qa);
        solved += 1;
    }
    assert!(solved >= 15, "only {solved} poses tried");
}

#[test]
fn pose_ik_without_orientation_is_the_position_ik() {
    let mut model = ActuatedModel::new(&nachi_robot(), &[]).unwrap();
    let a = solve_ik(&mut model, P2, &SEED_P2, 1e-10).unwrap();
    let b = solve_pose_ik(&mut model, P2, None, &SEED_P2, 1e-10).unwrap();
    assert_eq!(a, b);
}

#[test]
fn position_ik_round_trips_from_nearby_seeds() {
    let mut model = ActuatedModel::new(&nachi_robot(), &[]).unwrap();
    let mut rng = dynamics_common::Rng::new(5);
    for _ in 0..20 {
        // configurations around the paper's elbow-up branch
        let q = vec![
            rng.uniform(-2.0, 2.0),
            rng.uniform(1.2, 1.9),
            rng.uniform(2.0, 3.2),
        ];
        let p = model.tcp_position(&q);
        let seed: Vec<f64> = q.iter().map(|x| x + rng.uniform(-0.05, 0.05)).collect();
        let sol = solve_ik(&mut model, p, &seed, 1e-11).unwrap();
        let back: f64 = sol
            .qa
            .iter()
            .zip(&q)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(back < 1e-8, "q = {q:?}, IK gave {:?}", sol.qa);
    }
}

#[test]
fn an_unreachable_orientation_is_refused() {
    let mut model = ur10();
    let q = [0.3, -1.2, 1.4, -1.0, 1.2, 0.4];
    let p = model.tcp_position(&q);
    // the same point, but the tool pointing back through the arm's own base far away: reachable
    // orientation at an unreachable point is refused with the residual
    let far = [p[0] + 5.0, p[1], p[2]];
    let r = model.tcp_rotation(&q);
    match solve_pose_ik(&mut model, far, Some(r), &q, 1e-9) {
        Err(ModelError::IkNotConverged { residual, .. }) => assert!(residual > 1.0),
        other => panic!("expected IkNotConverged, got {other:?}"),
    }
}
