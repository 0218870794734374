//! Mounted motor bodies and eqs. (69)-(72), against direct sums over point masses.

mod dynamics_common;

use dynamics_common::{inertial, motor, nachi_robot, Rng};
use nalgebra::{Matrix3, Vector3};
use servopt::model::{combine_inertials, motor_inertial, ActuatedModel, ModelError};
use servopt::scenario::{Inertial, MotorBody, Mount};

fn mount(link: usize, position: [f64; 3], axis: [f64; 3]) -> Mount {
    Mount {
        link,
        position,
        axis,
    }
}

type Points = Vec<(f64, Vector3<f64>)>;

/// Mass, centre and inertia about the centre of a cloud of point masses, by definition.
fn cloud_inertial(points: &Points) -> Inertial {
    let mass: f64 = points.iter().map(|p| p.0).sum();
    let com: Vector3<f64> = points.iter().map(|p| p.1 * p.0).sum::<Vector3<f64>>() / mass;
    let inertia: Matrix3<f64> = points
        .iter()
        .map(|(m, x)| {
            let d = x - com;
            (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * *m
        })
        .sum();
    inertial(
        mass,
        [com.x, com.y, com.z],
        std::array::from_fn(|i| std::array::from_fn(|j| inertia[(i, j)])),
    )
}

fn random_cloud(rng: &mut Rng, n: usize, centre: [f64; 3], spread: f64) -> Points {
    (0..n)
        .map(|_| {
            let x = Vector3::from(centre) + Vector3::from_fn(|_, _| rng.uniform(-spread, spread));
            (rng.uniform(0.1, 5.0), x)
        })
        .collect()
}

fn close(a: &Inertial, b: &Inertial, tol: f64) -> bool {
    let scale = 1.0
        + b.inertia
            .iter()
            .flatten()
            .fold(0.0f64, |m, x| m.max(x.abs()));
    (a.mass - b.mass).abs() < tol * b.mass
        && a.com.iter().zip(&b.com).all(|(x, y)| (x - y).abs() < tol)
        && a.inertia
            .iter()
            .flatten()
            .zip(b.inertia.iter().flatten())
            .all(|(x, y)| (x - y).abs() < tol * scale)
}

/// A uniform n^3 grid of point masses filling a box with edges `edges` (columns: length,
/// base, height directions times their sizes). The grid's inertia is exactly (1 - 1/n^2)
/// times the solid box's, for every entry.
fn box_grid(mass: f64, centre: Vector3<f64>, edges: [Vector3<f64>; 3], n: usize) -> Points {
    let cell = |i: usize| (i as f64 + 0.5) / n as f64 - 0.5;
    let mut points = Vec::with_capacity(n * n * n);
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let x = centre + edges[0] * cell(i) + edges[1] * cell(j) + edges[2] * cell(k);
                points.push((mass / (n * n * n) as f64, x));
            }
        }
    }
    points
}

#[test]
fn box_motor_matches_point_grid() {
    let (mass, size) = (12.0, [0.30, 0.14, 0.18]);
    let m = motor(mass, size);
    let a = Vector3::new(1.0, 1.0, 0.5).normalize();
    // The documented convention: height along z made perpendicular to the axis.
    let height = (Vector3::z() - a * a.z).normalize();
    let base = height.cross(&a);
    let centre = Vector3::new(0.2, -0.1, 0.4);
    let mount = mount(2, [centre.x, centre.y, centre.z], [a.x, a.y, a.z]);
    let (link, body) = motor_inertial(&m, &mount, MotorBody::Box).unwrap();
    assert_eq!(link, 2);
    let n = 24;
    let edges = [a * size[0], base * size[1], height * size[2]];
    let mut grid = cloud_inertial(&box_grid(mass, centre, edges, n));
    let correction = 1.0 - 1.0 / (n * n) as f64;
    grid.inertia = grid.inertia.map(|row| row.map(|x| x / correction));
    assert!(close(&body, &grid, 1e-12), "{body:?}\n{grid:?}");
}

#[test]
fn cylinder_motor_has_axial_and_transverse_moments() {
    let (mass, size) = (8.0, [0.25, 0.12, 0.16]);
    let a = Vector3::new(0.0, 0.6, 0.8);
    let mount = mount(1, [0.0; 3], [a.x, a.y, a.z]);
    let (_, body) = motor_inertial(&motor(mass, size), &mount, MotorBody::Cylinder).unwrap();
    let i = Matrix3::from_fn(|r, c| body.inertia[r][c]);
    let radius = (0.12 + 0.16) / 4.0;
    let axial = mass * radius * radius / 2.0;
    let transverse = mass * (3.0 * radius * radius + 0.25 * 0.25) / 12.0;
    let across = Vector3::new(1.0, 0.0, 0.0);
    assert!((i * a - a * axial).norm() < 1e-14);
    assert!((i * across - across * transverse).norm() < 1e-14);
}

#[test]
fn combined_inertial_equals_direct_sum_over_points() {
    let mut rng = Rng::new(41);
    for _ in 0..20 {
        let link = random_cloud(&mut rng, 30, [0.3, 0.0, 0.1], 0.4);
        let motor_a = random_cloud(&mut rng, 10, [0.25, 0.2, 0.7], 0.1);
        let motor_b = random_cloud(&mut rng, 10, [0.25, -0.2, 0.7], 0.1);
        let parts = [
            cloud_inertial(&link),
            cloud_inertial(&motor_a),
            cloud_inertial(&motor_b),
        ];
        let union: Points = [link, motor_a, motor_b].concat();
        assert!(close(
            &combine_inertials(&parts),
            &cloud_inertial(&union),
            1e-12
        ));
    }
}

/// Inertia about the link origin, I_c + m S(c)^T S(c).
fn about_origin(i: &Inertial) -> Matrix3<f64> {
    let c = Vector3::from(i.com);
    Matrix3::from_fn(|r, s| i.inertia[r][s])
        + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * i.mass
}

#[test]
fn inertia_about_link_origin_is_invariant_to_grouping() {
    let mut rng = Rng::new(42);
    let parts: Vec<Inertial> = (0..3)
        .map(|k| cloud_inertial(&random_cloud(&mut rng, 8, [0.2 * k as f64, 0.1, -0.3], 0.2)))
        .collect();
    let all = combine_inertials(&parts);
    let left = combine_inertials(&[combine_inertials(&parts[..2]), parts[2]]);
    let right = combine_inertials(&[parts[0], combine_inertials(&parts[1..])]);
    let summed: Matrix3<f64> = parts.iter().map(about_origin).sum();
    for grouped in [left, right] {
        assert!(close(&grouped, &all, 1e-12));
        assert!((about_origin(&grouped) - summed).amax() < 1e-12 * summed.amax());
    }
    assert!((about_origin(&all) - summed).amax() < 1e-12 * summed.amax());
}

#[test]
fn moving_a_motor_shifts_centre_and_inertia_by_steiner() {
    let link = inertial(
        50.0,
        [0.1, 0.0, 0.2],
        [[2.0, 0.1, 0.0], [0.1, 3.0, 0.0], [0.0, 0.0, 1.5]],
    );
    let m = motor(10.0, [0.3, 0.15, 0.15]);
    let (p1, p2) = ([0.25, 0.0, 0.7], [0.25, 0.3, 0.5]);
    let body = |p| {
        motor_inertial(&m, &mount(1, p, [0.0, 1.0, 0.0]), MotorBody::Box)
            .unwrap()
            .1
    };
    let (at1, at2) = (
        combine_inertials(&[link, body(p1)]),
        combine_inertials(&[link, body(p2)]),
    );
    let total = 60.0;
    for k in 0..3 {
        let shift = at2.com[k] - at1.com[k];
        assert!((shift - 10.0 * (p2[k] - p1[k]) / total).abs() < 1e-14);
    }
    // About the link origin only the motor's own parallel-axis term changes.
    let point = |p: [f64; 3]| {
        let c = Vector3::from(p);
        (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * 10.0
    };
    let change = about_origin(&at2) - about_origin(&at1);
    assert!((change - (point(p2) - point(p1))).amax() < 1e-12);
}

#[test]
fn mounted_motor_adds_parallel_axis_inertia_about_the_waist() {
    let robot = nachi_robot();
    let m = motor(20.0, [0.3, 0.15, 0.15]);
    let (link, body) = motor_inertial(
        &m,
        &mount(1, [0.25, 0.1, 0.71], [0.0, 1.0, 0.0]),
        MotorBody::Cylinder,
    )
    .unwrap();
    let mut bare = ActuatedModel::new(&robot, &[]).unwrap();
    let mut mounted = ActuatedModel::new(&robot, &[(link, body)]).unwrap();
    let (mut m0, mut m1, mut h) = (vec![0.0; 9], vec![0.0; 9], vec![0.0; 3]);
    let qa = [0.7, 1.2, 2.0];
    bare.mass_and_bias(&qa, &[0.0; 3], &mut m0, &mut h);
    mounted.mass_and_bias(&qa, &[0.0; 3], &mut m1, &mut h);
    // The turret spins about z through the link origin: I_zz of the motor plus m (x^2 + y^2).
    let expected = body.inertia[2][2] + 20.0 * (0.25f64.powi(2) + 0.1f64.powi(2));
    assert!(
        (m1[0] - m0[0] - expected).abs() < 1e-9,
        "{} vs {expected}",
        m1[0] - m0[0]
    );
    // The turret's motion does not couple into the arm's: the rest is unchanged.
    for k in 1..9 {
        assert!((m1[k] - m0[k]).abs() < 1e-9, "entry {k}");
    }
}

#[test]
fn bad_motor_input_is_refused() {
    let ok = mount(1, [0.0; 3], [1.0, 0.0, 0.0]);
    assert!(matches!(
        motor_inertial(&motor(5.0, [0.3, 0.0, 0.1]), &ok, MotorBody::Box),
        Err(ModelError::Motor { .. })
    ));
    assert!(matches!(
        motor_inertial(&motor(-1.0, [0.3, 0.1, 0.1]), &ok, MotorBody::Box),
        Err(ModelError::Motor { .. })
    ));
    let skewed = mount(1, [0.0; 3], [1.0, 1.0, 0.0]);
    assert!(matches!(
        motor_inertial(&motor(5.0, [0.3, 0.1, 0.1]), &skewed, MotorBody::Cylinder),
        Err(ModelError::MountAxis { .. })
    ));
    let body = inertial(
        1.0,
        [0.0; 3],
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    );
    assert!(matches!(
        ActuatedModel::new(&nachi_robot(), &[(99, body)]),
        Err(ModelError::LinkIndex { index: 99, .. })
    ));
}
