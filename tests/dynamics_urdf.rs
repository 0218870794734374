//! URDF import and the `servopt robot` handler.

mod dynamics_common;

use std::f64::consts::FRAC_PI_2;
use std::io::Write;
use std::path::Path;

use clap::Parser;
use dynamics_common::{
    diag, inertial, link, motor, nachi_robot, rel_diff, solve_spd, Rng, P1, SEED_P1,
};
use servopt::cli::robot::{scenario_report, urdf_report, RobotArgs};
use servopt::model::{solve_ik, ActuatedModel};
use servopt::scenario::urdf::{
    robot_from_urdf_file, robot_from_urdf_str, urdf_from_str, JointLimits, UrdfError,
};
use servopt::scenario::{
    Actuator, Catalog, Coupling, JointKind, Motor, MotorBody, Mount, Reducer, Robot, Tcp,
};

const ARM: &str = r#"<?xml version="1.0"?>
<robot name="arm">
  <link name="base_link">
    <inertial><mass value="50"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
  <link name="link1">
    <inertial>
      <origin xyz="0.01 0.02 0.15" rpy="0.4 0 0"/>
      <mass value="8"/>
      <inertia ixx="0.2" ixy="0" ixz="0" iyy="0.5" iyz="0" izz="0.3"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.3 0 0.01"/>
      <mass value="5"/>
      <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.2" iyz="0" izz="0.21"/>
    </inertial>
  </link>
  <link name="link3">
    <inertial>
      <origin xyz="0.1 0.01 0" rpy="0 0 0.7"/>
      <mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/>
    </inertial>
  </link>
  <link name="tool0"/>
  <joint name="j1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="2"/>
  </joint>
  <joint name="j2" type="continuous">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0.05 0.3" rpy="0 0.3 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="j3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0.6 0 0"/>
    <axis xyz="0 0 2"/>
    <limit lower="-3" upper="3" effort="100" velocity="2"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="link3"/><child link="tool0"/>
    <origin xyz="0.2 0 0"/>
    <axis xyz="0 0 0"/>
  </joint>
</robot>
"#;

/// The same arm, written by hand. The inertial frames of links 1 and 3 are rolled by 0.4 rad and
/// yawed by 0.7 rad: their tensors in the link frames are R D R^T with the rotations spelt out.
fn rotated(d: [f64; 3], r: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| r[i][k] * d[k] * r[j][k]).sum()))
}
fn arm_by_hand() -> Robot {
    use JointKind::{Fixed, Revolute};
    let (s1, c1) = 0.4f64.sin_cos();
    let (s3, c3) = 0.7f64.sin_cos();
    let link1_inertia = rotated(
        [0.2, 0.5, 0.3],
        [[1.0, 0.0, 0.0], [0.0, c1, -s1], [0.0, s1, c1]],
    );
    let link3_inertia = rotated(
        [0.01, 0.03, 0.03],
        [[c3, -s3, 0.0], [s3, c3, 0.0], [0.0, 0.0, 1.0]],
    );
    let mut link2 = link(
        "link2",
        Some(1),
        "j2",
        Revolute,
        [0.0, 0.05, 0.3],
        [0.0, 1.0, 0.0],
        inertial(
            5.0,
            [0.3, 0.0, 0.01],
            [[0.02, 0.001, 0.0], [0.001, 0.2, 0.0], [0.0, 0.0, 0.21]],
        ),
    );
    link2.joint.origin_rpy = [0.0, 0.3, 0.0];
    Robot {
        gravity: [0.0, 0.0, -9.81],
        links: vec![
            link(
                "base_link",
                None,
                "w",
                Fixed,
                [0.0; 3],
                [0.0, 0.0, 1.0],
                inertial(50.0, [0.0; 3], diag(1.0, 1.0, 1.0)),
            ),
            link(
                "link1",
                Some(0),
                "j1",
                Revolute,
                [0.0, 0.0, 0.3],
                [0.0, 0.0, 1.0],
                inertial(8.0, [0.01, 0.02, 0.15], link1_inertia),
            ),
            link2,
            link(
                "link3",
                Some(2),
                "j3",
                Revolute,
                [0.6, 0.0, 0.0],
                [0.0, 0.0, 1.0],
                inertial(2.0, [0.1, 0.01, 0.0], link3_inertia),
            ),
            link(
                "tool0",
                Some(3),
                "tool_joint",
                Fixed,
                [0.2, 0.0, 0.0],
                [0.0, 0.0, 1.0],
                inertial(0.0, [0.0; 3], diag(0.0, 0.0, 0.0)),
            ),
        ],
        coupling: Coupling {
            actuated: vec!["j1".into(), "j2".into(), "j3".into()],
            psi: vec![
                vec![1.0, 0.0, 0.0],
                vec![0.0, 1.0, 0.0],
                vec![0.0, 0.0, 1.0],
            ],
            offset: vec![0.0; 3],
        },
        tcp: Tcp {
            link: 4,
            offset: [0.0; 3],
        },
        loop_closures: vec![],
    }
}

fn parse(text: &str) -> Result<Robot, UrdfError> {
    robot_from_urdf_str(text, Path::new("test.urdf"))
}

fn dynamics(robot: &Robot, q: &[f64], qd: &[f64]) -> (Vec<f64>, Vec<f64>, [f64; 3]) {
    let mut model = ActuatedModel::new(robot, &[]).unwrap();
    let n = q.len();
    let (mut m, mut h) = (vec![0.0; n * n], vec![0.0; n]);
    model.mass_and_bias(q, qd, &mut m, &mut h);
    let tcp = model.tcp_position(q);
    (m, h, tcp)
}

/// `a` and `b` agree on M, h and the TCP position, to round-off, at `samples` random states
/// of the three-joint arm drawn from `seed`.
fn assert_same_dynamics(a: &Robot, b: &Robot, seed: u64, samples: usize) {
    let mut rng = Rng::new(seed);
    for _ in 0..samples {
        let q = rng.vector(3, -3.0, 3.0);
        let qd = rng.vector(3, -2.0, 2.0);
        let (m1, h1, p1) = dynamics(a, &q, &qd);
        let (m2, h2, p2) = dynamics(b, &q, &qd);
        assert!(rel_diff(&m1, &m2) < 1e-14, "{m1:?}\n{m2:?}");
        assert!(rel_diff(&h1, &h2) < 1e-14);
        assert!(rel_diff(&p1, &p2) < 1e-14);
    }
}

#[test]
fn urdf_arm_matches_the_hand_built_tree() {
    let imported = parse(ARM).unwrap();
    assert_eq!(imported.coupling.actuated, ["j1", "j2", "j3"]);
    assert_eq!(imported.links.len(), 5);
    let by_hand = arm_by_hand();
    assert_same_dynamics(&imported, &by_hand, 51, 20);
}

/// ARM as robot descriptions ship it: mounted on a `world` link by a fixed joint with a zero
/// axis, with visual and collision blocks naming `package://` meshes (never opened), joint
/// dynamics and calibration, transmissions and gazebo tags, at the top level and on a link.
fn arm_in_the_wild() -> String {
    let visual = r#"<visual><origin xyz="0 0 0.1"/><geometry><mesh filename="package://arm_description/meshes/visual/link1.dae" scale="0.001 0.001 0.001"/></geometry><material name="grey"><color rgba="0.5 0.5 0.5 1"/></material></visual>
    <collision><geometry><mesh filename="package://arm_description/meshes/collision/link1.stl"/></geometry></collision>
    <collision><origin xyz="0 0 0.2"/><geometry><cylinder radius="0.05" length="0.3"/></geometry></collision>
    <inertial>"#;
    let link1 = ARM.find("<link name=\"link1\">").unwrap();
    let first_inertial = link1 + ARM[link1..].find("<inertial>").unwrap();
    let mut text = [
        &ARM[..first_inertial],
        visual,
        &ARM[first_inertial + "<inertial>".len()..],
    ]
    .concat();
    text = text.replace(
        r#"<axis xyz="0 1 0"/>"#,
        r#"<axis xyz="0 1 0"/><dynamics damping="0.5" friction="1.0"/><calibration rising="0.0"/>"#,
    );
    let extras = r#"
  <link name="world"/>
  <joint name="world_mount" type="fixed">
    <parent link="world"/><child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 0"/>
  </joint>
  <transmission name="j1_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="j1"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="j1_motor"><mechanicalReduction>100</mechanicalReduction></actuator>
  </transmission>
  <gazebo><plugin filename="libgazebo_ros_control.so" name="ros_control"/></gazebo>
  <gazebo reference="link2"><selfCollide>true</selfCollide><material>Gazebo/Grey</material></gazebo>
</robot>"#;
    text.replace("</robot>", extras)
}

#[test]
fn urdf_in_the_wild_has_the_same_dynamics() {
    let wild = parse(&arm_in_the_wild()).unwrap();
    assert_eq!(wild.coupling.actuated, ["j1", "j2", "j3"]);
    assert_eq!(wild.links.len(), 6, "the world link joins the tree");
    let plain = parse(ARM).unwrap();
    assert_same_dynamics(&wild, &plain, 52, 10);
}

#[test]
fn urdf_zero_axis_is_refused_on_a_moving_joint_only() {
    let zero = ARM.replace(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 0 0"/>"#);
    match refused(&zero) {
        UrdfError::Axis { joint, norm, .. } => {
            assert_eq!(joint, "j2");
            assert_eq!(norm, 0.0);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn urdf_reports_joint_limits_in_file_order() {
    let limits = urdf_from_str(ARM, Path::new("test.urdf")).unwrap().limits;
    let revolute = |joint: &str| JointLimits {
        joint: joint.into(),
        position: Some([-3.0, 3.0]),
        velocity: Some(2.0),
        effort: Some(100.0),
    };
    // j2 is continuous without a <limit>: no position limit, and URDF 1.0's zeros mean none.
    let continuous = JointLimits {
        joint: "j2".into(),
        position: None,
        velocity: None,
        effort: None,
    };
    assert_eq!(limits, [revolute("j1"), continuous, revolute("j3")]);
    // URDF 1.0 reads absent bounds as 0: an empty range, no position limit.
    let unbounded = ARM.replacen(
        r#"<limit lower="-3" upper="3" effort="100" velocity="2"/>"#,
        r#"<limit effort="100" velocity="2"/>"#,
        1,
    );
    let limits = urdf_from_str(&unbounded, Path::new("test.urdf"))
        .unwrap()
        .limits;
    assert_eq!(
        limits[0],
        JointLimits {
            position: None,
            ..revolute("j1")
        }
    );
}

#[test]
fn urdf_joint_order_is_the_files_order() {
    // The same arm with j3 listed first: coordinates follow the file, not the tree.
    let j3_start = ARM.find("  <joint name=\"j3\"").unwrap();
    let j3_end = ARM[j3_start..].find("</joint>\n").unwrap() + j3_start + "</joint>\n".len();
    let j1_start = ARM.find("  <joint name=\"j1\"").unwrap();
    let reordered = [
        &ARM[..j1_start],
        &ARM[j3_start..j3_end],
        &ARM[j1_start..j3_start],
        &ARM[j3_end..],
    ]
    .concat();
    let robot = parse(&reordered).unwrap();
    assert_eq!(robot.coupling.actuated, ["j3", "j1", "j2"]);
    let (m_file, _, _) = dynamics(&robot, &[0.3, 0.1, -0.2], &[0.0; 3]);
    let (m_tree, _, _) = dynamics(&parse(ARM).unwrap(), &[0.1, -0.2, 0.3], &[0.0; 3]);
    let perm = [2, 0, 1];
    for r in 0..3 {
        for c in 0..3 {
            assert!((m_file[r * 3 + c] - m_tree[perm[r] * 3 + perm[c]]).abs() < 1e-14);
        }
    }
}

#[test]
fn urdf_single_link_gravity_is_weight_times_lever() {
    let text = r#"<robot name="p">
      <link name="world"/>
      <link name="bar"><inertial><origin xyz="0.4 0 0"/><mass value="3"/>
        <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
      <joint name="pitch" type="revolute"><parent link="world"/><child link="bar"/>
        <axis xyz="0 -1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    </robot>"#;
    let robot = parse(text).unwrap();
    let mut model = ActuatedModel::new(&robot, &[]).unwrap();
    let mut g = [0.0];
    // Horizontal bar, axis -y: lifting it (positive q) works against m g x_c.
    model.gravity(&[0.0], &mut g);
    assert!((g[0] - 3.0 * 9.81 * 0.4).abs() < 1e-12, "{g:?}");
    model.gravity(&[FRAC_PI_2], &mut g);
    assert!(g[0].abs() < 1e-12);
}

fn refused(text: &str) -> UrdfError {
    parse(text).expect_err("must be refused")
}

const LINK: &str = r#"<inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>"#;

fn two_joint_robot(second_type: &str, child_inertial: &str) -> String {
    format!(
        r#"<robot name="r">
        <link name="a">{LINK}</link><link name="b">{LINK}</link><link name="c">{child_inertial}</link>
        <joint name="ab" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
          <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        <joint name="bc" type="{second_type}"><parent link="b"/><child link="c"/><axis xyz="1 0 0"/>
          <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        </robot>"#
    )
}

#[test]
fn urdf_refuses_unsupported_joints() {
    for kind in ["prismatic", "floating", "planar"] {
        match refused(&two_joint_robot(kind, LINK)) {
            UrdfError::JointKind { joint, kind: k } => {
                assert_eq!(joint, "bc");
                assert_eq!(k, kind);
            }
            other => panic!("{kind}: {other:?}"),
        }
    }
}

#[test]
fn urdf_refuses_prismatic_and_mimic_joints_by_name() {
    let err = refused(&two_joint_robot("prismatic", LINK));
    assert_eq!(
        err.to_string(),
        "URDF joint 'bc' is prismatic; only revolute, continuous and fixed joints are supported"
    );
    let mimic = two_joint_robot("revolute", LINK).replace(
        r#"<axis xyz="1 0 0"/>"#,
        r#"<axis xyz="1 0 0"/><mimic joint="ab" multiplier="-1" offset="0.1"/>"#,
    );
    let err = refused(&mimic);
    assert_eq!(
        err,
        UrdfError::Mimic {
            joint: "bc".into(),
            leader: "ab".into()
        }
    );
    assert!(
        err.to_string()
            .starts_with("URDF joint 'bc' mimics joint 'ab'"),
        "{err}"
    );
}

#[test]
fn urdf_refuses_a_moving_link_without_inertial() {
    let err = refused(&two_joint_robot("revolute", ""));
    assert_eq!(
        err,
        UrdfError::MissingInertial {
            link: "c".into(),
            joint: "bc".into()
        }
    );
    assert!(err.to_string().contains("'c'"));
    // A frame-only link on a fixed joint is fine.
    assert!(parse(&two_joint_robot("fixed", "")).is_ok());
}

#[test]
fn urdf_refuses_two_parents_loops_and_two_roots() {
    let extra_joint = |parent: &str, child: &str| {
        two_joint_robot("revolute", LINK).replace(
            "</robot>",
            &format!(r#"<joint name="extra" type="revolute"><parent link="{parent}"/><child link="{child}"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#),
        )
    };
    assert_eq!(
        refused(&extra_joint("a", "c")),
        UrdfError::TwoParents {
            link: "c".into(),
            first: "bc".into(),
            second: "extra".into()
        }
    );
    assert!(matches!(
        refused(&extra_joint("c", "a")),
        UrdfError::Loop { .. }
    ));
    let two_roots = two_joint_robot("revolute", LINK).replace(
        "</robot>",
        &format!(r#"<link name="d">{LINK}</link></robot>"#),
    );
    assert_eq!(
        refused(&two_roots),
        UrdfError::Roots {
            links: vec!["a".into(), "d".into()]
        }
    );
}

#[test]
fn urdf_parse_errors_name_the_file() {
    match refused("<robot name=\"x\"><link name=\"a\"></robot>") {
        UrdfError::Parse { file, .. } => assert_eq!(file, Path::new("test.urdf")),
        other => panic!("{other:?}"),
    }
    let missing = Path::new("/nonexistent/arm.urdf");
    let err = robot_from_urdf_file(missing).unwrap_err();
    assert!(err.to_string().contains("/nonexistent/arm.urdf"), "{err}");
}

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: RobotArgs,
}

fn cli(line: &[&str]) -> RobotArgs {
    Cli::try_parse_from(std::iter::once("robot").chain(line.iter().copied()))
        .unwrap()
        .args
}

fn arm_file() -> tempfile::NamedTempFile {
    let mut file = tempfile::Builder::new().suffix(".urdf").tempfile().unwrap();
    file.write_all(ARM.as_bytes()).unwrap();
    file
}

#[test]
fn robot_command_prints_urdf_dynamics_as_json() {
    let file = arm_file();
    let path = file.path().to_str().unwrap();
    let args = cli(&[
        "--urdf",
        path,
        "--q",
        "-0.5,0.2,1",
        "--dq",
        "0.1,0,-0.3",
        "--ddq",
        "1,2,3",
        "--json",
    ]);
    let out: serde_json::Value =
        serde_json::from_str(&urdf_report(file.path(), &args).unwrap()).unwrap();
    let (q, qd, qdd) = ([-0.5, 0.2, 1.0], [0.1, 0.0, -0.3], [1.0, 2.0, 3.0]);
    let robot = arm_by_hand();
    let mut model = ActuatedModel::new(&robot, &[]).unwrap();
    let (mut m, mut g, mut tau) = (vec![0.0; 9], vec![0.0; 3], vec![0.0; 3]);
    model.mass_and_bias(&q, &qd, &mut m, &mut [0.0; 3]);
    model.gravity(&q, &mut g);
    model.inverse_dynamics(&q, &qd, &qdd, &mut tau);
    let numbers = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .flat_map(|x| x.as_array().cloned().unwrap_or(vec![x.clone()]))
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    assert_eq!(out.as_object().unwrap().len(), 4, "{out}");
    assert_eq!(
        out["joint_limits"][0],
        serde_json::json!({"joint": "j1", "lower_rad": -3.0, "upper_rad": 3.0,
            "velocity_rad_s": 2.0, "effort_nm": 100.0})
    );
    assert!(out["joint_limits"][1]["lower_rad"].is_null());
    assert!(rel_diff(&numbers(&out["mass_matrix"]), &m) < 1e-14);
    assert!(rel_diff(&numbers(&out["gravity"]), &g) < 1e-14);
    assert!(rel_diff(&numbers(&out["inverse_dynamics"]), &tau) < 1e-14);
    let table = urdf_report(file.path(), &cli(&["--urdf", path, "--q", "0,0,0"])).unwrap();
    assert!(
        table.contains("mass matrix [kg m^2]") && table.contains("inverse dynamics [N m]"),
        "{table}"
    );
    let limits = &table[table.find("joint limits").expect("a limits table")..];
    let rows: Vec<Vec<&str>> = limits
        .lines()
        .map(|l| l.split_whitespace().collect())
        .collect();
    assert_eq!(
        rows[1],
        ["j1", "-3.000000", "3.000000", "2.000000", "100.000000"]
    );
    assert_eq!(rows[2], ["j2", "none", "none", "none", "none"]);
    assert_eq!(rows.len(), 4, "{limits}");
}

#[test]
fn robot_command_names_the_file_of_a_refused_urdf() {
    let mut file = tempfile::Builder::new().suffix(".urdf").tempfile().unwrap();
    let mimic = two_joint_robot("revolute", LINK).replace(
        r#"<axis xyz="1 0 0"/>"#,
        r#"<axis xyz="1 0 0"/><mimic joint="ab"/>"#,
    );
    file.write_all(mimic.as_bytes()).unwrap();
    let path = file.path().to_str().unwrap().to_string();
    let args = cli(&["--urdf", &path, "--q", "0,0"]);
    let err = urdf_report(file.path(), &args).unwrap_err();
    let expected = format!("{path}: URDF joint 'bc' mimics joint 'ab';");
    assert!(format!("{err:#}").starts_with(&expected), "{err:#}");
    // A parse error names the file once, by itself.
    std::fs::write(file.path(), "<robot name=\"r\"><link name=\"a\"></robot>").unwrap();
    let err = urdf_report(file.path(), &args).unwrap_err();
    assert!(
        format!("{err:#}").starts_with(&format!("URDF {path}: ")),
        "{err:#}"
    );
}

#[test]
fn robot_command_rejects_wrong_value_counts() {
    let file = arm_file();
    let path = file.path().to_str().unwrap();
    let err = urdf_report(file.path(), &cli(&["--urdf", path, "--q", "0.1,0.2"])).unwrap_err();
    assert_eq!(
        err.to_string(),
        "--q: expected 3 comma-separated values, one per coordinate (j1, j2, j3), got 2"
    );
    let err = urdf_report(
        file.path(),
        &cli(&["--urdf", path, "--q", "0,0,0", "--ddq", "1"]),
    )
    .unwrap_err();
    assert!(err.to_string().starts_with("--ddq: expected 3"), "{err}");
    assert!(Cli::try_parse_from(["robot", "--urdf", path, "--q", "0,x,0"]).is_err());
}

fn nachi_actuators() -> Vec<Actuator> {
    let reducer = Reducer {
        ratio: 100.0,
        efficiency: 0.85,
        inertia: 2e-4,
        viscous_friction: 1e-3,
        motor_viscous_friction: 5e-4,
        max_output_torque: 7840.0,
        max_input_speed: 471.0,
        rated_output_torque: None,
    };
    let mount = |link, position, axis| Mount {
        link,
        position,
        axis,
    };
    [
        ("J1", mount(0, [-0.25, 0.0, 0.15], [0.0, 0.0, 1.0])),
        ("J2", mount(1, [0.25, 0.35, 0.71], [0.0, 1.0, 0.0])),
        ("J3", mount(1, [0.25, -0.35, 0.71], [0.0, 1.0, 0.0])),
    ]
    .into_iter()
    .enumerate()
    .map(|(k, (name, mount))| Actuator {
        name: name.into(),
        coordinate: k,
        reducer,
        mount,
        reducer_choices: Vec::new(),
        allowed_motors: Vec::new(),
        motor_filter: Default::default(),
    })
    .collect()
}

#[test]
fn robot_command_prints_actuated_dynamics_with_mounted_motors() {
    let robot = nachi_robot();
    let catalog = Catalog {
        name: "test".into(),
        source: "test".into(),
        hash: String::new(),
        motors: vec![
            Motor {
                id: "light".into(),
                ..motor(10.0, [0.3, 0.15, 0.15])
            },
            Motor {
                id: "heavy".into(),
                ..motor(30.0, [0.3, 0.15, 0.15])
            },
        ],
    };
    let mut model = ActuatedModel::new(&robot, &[]).unwrap();
    let ik = solve_ik(&mut model, P1, &SEED_P1, 1e-12).unwrap();
    let qa = ik
        .qa
        .iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(",");
    let run = |motors: &[&str]| -> serde_json::Value {
        let mut line = vec!["--qa", qa.as_str(), "--json"];
        let joined = motors.join(",");
        if !motors.is_empty() {
            line.extend(["--motors", joined.as_str()]);
        }
        let text = scenario_report(
            &robot,
            &nachi_actuators(),
            MotorBody::Box,
            &catalog,
            &cli(&line),
        )
        .unwrap();
        serde_json::from_str(&text).unwrap()
    };
    let bare = run(&[]);
    let tcp: Vec<f64> = bare["tcp_position"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(rel_diff(&tcp, &P1) < 1e-10, "{tcp:?}");
    let mounted = run(&["light", "heavy", "heavy"]);
    let m00 = |v: &serde_json::Value| v["mass_matrix"][0][0].as_f64().unwrap();
    // Motors 2 and 3 ride the turret 0.35 m off the waist axis along y and 0.25 m ahead.
    let added = 2.0 * 30.0 * (0.25f64.powi(2) + 0.35f64.powi(2));
    assert!(
        m00(&mounted) - m00(&bare) > added,
        "{} vs {}",
        m00(&mounted),
        m00(&bare)
    );
    let err = scenario_report(
        &robot,
        &nachi_actuators(),
        MotorBody::Box,
        &catalog,
        &cli(&["--qa", &qa, "--motors", "light,nope,heavy"]),
    )
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "--motors: no motor 'nope' in catalog 'test'"
    );
}

#[test]
fn rpy_follows_the_urdf_convention() {
    let (r, p, y): (f64, f64, f64) = (0.3, -0.7, 1.1);
    let rx = nalgebra::Matrix3::new(1.0, 0.0, 0.0, 0.0, r.cos(), -r.sin(), 0.0, r.sin(), r.cos());
    let ry = nalgebra::Matrix3::new(p.cos(), 0.0, p.sin(), 0.0, 1.0, 0.0, -p.sin(), 0.0, p.cos());
    let rz = nalgebra::Matrix3::new(y.cos(), -y.sin(), 0.0, y.sin(), y.cos(), 0.0, 0.0, 0.0, 1.0);
    let expected = rz * ry * rx;
    assert!((servopt::model::spatial::rpy_matrix([r, p, y]) - expected).amax() < 1e-15);
}

/// Runs the binary with `args`, which must succeed, and parses what it prints as JSON.
fn robot_json(args: &[&str]) -> serde_json::Value {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_servopt"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn robot_command_runs_on_the_shipped_scenario() {
    let mut model = ActuatedModel::new(&nachi_robot(), &[]).unwrap();
    let qa = solve_ik(&mut model, P1, &SEED_P1, 1e-12).unwrap().qa;
    let qa = qa
        .iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(",");
    let qa = format!("--qa={qa}");
    let run = |extra: &[&str]| robot_json(&[&["robot", "--json", &qa][..], extra].concat());
    let bare = run(&[]);
    let tcp: Vec<f64> = serde_json::from_value(bare["tcp_position"].clone()).unwrap();
    assert!(rel_diff(&tcp, &P1) < 1e-10, "{tcp:?}");
    // X* of the paper: motors 17, 28, 26; the last two ride the turret.
    let xstar = run(&[
        "--motors",
        "abb-bsm100n-1250,abb-bsm100c-5250,abb-bsm100c-4250",
    ]);
    let m00 = |v: &serde_json::Value| v["mass_matrix"][0][0].as_f64().unwrap();
    assert!(
        m00(&xstar) > m00(&bare) + 12.0,
        "{} vs {}",
        m00(&xstar),
        m00(&bare)
    );
    assert_eq!(xstar["gravity"], bare["gravity"]);
}

/// The UR10 shipped under scenarios/robots/ (see its README for the source and license).
const UR10: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/scenarios/robots/ur10/ur10.urdf"
);

fn ur10() -> ActuatedModel {
    ActuatedModel::new(&robot_from_urdf_file(Path::new(UR10)).unwrap(), &[]).unwrap()
}

#[test]
#[allow(clippy::approx_constant)] // 6.28318530718 is the file's limit, not 2 pi
fn shipped_ur10_loads_its_six_joints_masses_and_limits() {
    let imported = servopt::scenario::urdf::urdf_from_file(Path::new(UR10)).unwrap();
    let names = [
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    ];
    assert_eq!(imported.robot.coupling.actuated, names);
    let mass: f64 = imported.robot.links.iter().map(|l| l.inertial.mass).sum();
    assert!((mass - 32.7).abs() < 1e-12, "{mass}");
    let first = &imported.limits[0];
    assert_eq!(first.position, Some([-6.28318530718, 6.28318530718]));
    assert_eq!((first.velocity, first.effort), (Some(2.16), Some(330.0)));
    assert_eq!(imported.limits[2].effort, Some(150.0));
}

/// Stretched out (q = 0) the UR10's upper arm, forearm and wrist lie along the base x axis,
/// 0.612 m and 0.5723 m long, so the lift and elbow hold the links' weights times their levers.
#[test]
fn shipped_ur10_holds_its_stretched_arm_against_gravity() {
    let mut model = ur10();
    let mut g = [0.0; 6];
    model.gravity(&[0.0; 6], &mut g);
    let wrist = 1.96 + 1.96 + 0.202;
    let lift = 9.81 * (12.93 * 0.306 + 3.87 * (0.612 + 0.28615) + wrist * (0.612 + 0.5723));
    let elbow = 9.81 * (3.87 * 0.28615 + wrist * 0.5723);
    assert!((g[1].abs() - lift).abs() < 1e-10 * lift, "{g:?} vs {lift}");
    assert!(
        (g[2].abs() - elbow).abs() < 1e-10 * elbow,
        "{g:?} vs {elbow}"
    );
    assert!(g[0].abs() < 1e-12 && g[5].abs() < 1e-12, "{g:?}");
}

#[test]
fn shipped_ur10_gravity_is_the_gradient_of_its_potential() {
    let mut model = ur10();
    let mut rng = Rng::new(53);
    let h = 1e-6;
    for _ in 0..10 {
        let q = rng.vector(6, -3.0, 3.0);
        let mut g = vec![0.0; 6];
        model.gravity(&q, &mut g);
        let gradient: Vec<f64> = (0..6)
            .map(|k| {
                let mut step = q.clone();
                step[k] += h;
                let up = model.potential_energy(&step);
                step[k] -= 2.0 * h;
                (up - model.potential_energy(&step)) / (2.0 * h)
            })
            .collect();
        assert!(rel_diff(&gradient, &g) < 1e-8, "{gradient:?}\n{g:?}");
    }
}

#[test]
fn shipped_ur10_mass_matrix_is_spd_and_gives_its_kinetic_energy() {
    let mut model = ur10();
    let mut rng = Rng::new(54);
    for _ in 0..10 {
        let q = rng.vector(6, -3.0, 3.0);
        let qd = rng.vector(6, -2.0, 2.0);
        let (mut m, mut h) = (vec![0.0; 36], vec![0.0; 6]);
        model.mass_and_bias(&q, &qd, &mut m, &mut h);
        let transpose: Vec<f64> = (0..36).map(|k| m[(k % 6) * 6 + k / 6]).collect();
        assert!(rel_diff(&m, &transpose) < 1e-15, "{m:?}");
        assert!(
            solve_spd(&m, &[1.0; 6]).is_some(),
            "not positive definite: {m:?}"
        );
        let quadratic: f64 = 0.5 * (0..36).map(|k| qd[k / 6] * m[k] * qd[k % 6]).sum::<f64>();
        let kinetic = model.kinetic_energy(&q, &qd);
        assert!(
            (quadratic - kinetic).abs() < 1e-12 * kinetic,
            "{quadratic} vs {kinetic}"
        );
    }
}

#[test]
fn robot_command_runs_on_the_shipped_ur10() {
    let value = robot_json(&["robot", "--urdf", UR10, "--q", "0,0,0,0,0,0", "--json"]);
    assert_eq!(value["gravity"].as_array().unwrap().len(), 6);
    assert_eq!(value["joint_limits"][1]["joint"], "shoulder_lift_joint");
    assert_eq!(value["joint_limits"][1]["effort_nm"], 330.0);
}
