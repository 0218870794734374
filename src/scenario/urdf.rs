//! URDF import: a tree of revolute, continuous and fixed joints becomes a [`Robot`] whose
//! actuated coordinates are the movable joints in the file's order.
//!
//! Files as robot descriptions ship them load unchanged: visual and collision blocks (and their
//! `package://` meshes, never opened), `<transmission>`, `<gazebo>`, `<dynamics>` and
//! `<calibration>` carry nothing the rigid-body model uses and are ignored, as is the axis of a
//! fixed joint, which moves nothing.

use std::collections::HashMap;
use std::path::Path;

use std::path::PathBuf;

use thiserror::Error;

use super::frames::{mat3, rpy_matrix, to_rows};
use super::types::{Coupling, Inertial, Joint, JointKind, Link, Robot, Tcp};

/// Why a URDF file could not become a [`Robot`]: the file, joint or link that failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum UrdfError {
    #[error("URDF {file}: {message}")]
    Parse { file: PathBuf, message: String },
    #[error(
        "URDF joint '{joint}' is {kind}; only revolute, continuous and fixed joints are supported"
    )]
    JointKind { joint: String, kind: String },
    #[error(
        "URDF joint '{joint}' mimics joint '{leader}'; mimic joints are not supported: every \
         movable joint of a URDF becomes a coordinate of its own"
    )]
    Mimic { joint: String, leader: String },
    #[error("URDF joint '{joint}' refers to link '{link}', which is not defined")]
    UnknownLink { joint: String, link: String },
    #[error("URDF link '{link}' is defined twice")]
    DuplicateLink { link: String },
    #[error("URDF link '{link}' has two parents, through joints '{first}' and '{second}'")]
    TwoParents {
        link: String,
        first: String,
        second: String,
    },
    #[error("URDF links {links:?} have no parent; a robot has exactly one root")]
    Roots { links: Vec<String> },
    #[error("URDF link '{link}' lies on a closed kinematic loop, which a tree cannot represent")]
    Loop { link: String },
    #[error(
        "URDF link '{link}' is moved by joint '{joint}' but has no <inertial> (or an all-zero one)"
    )]
    MissingInertial { link: String, joint: String },
    #[error("joint '{joint}' has axis {axis:?} of length {norm}, expected a unit vector")]
    Axis {
        joint: String,
        axis: [f64; 3],
        norm: f64,
    },
}

/// The limits a URDF `<limit>` gives one movable joint, SI: rad, rad/s, N m. `None` where the
/// file sets none: the position of a continuous joint, or of a revolute one whose range is
/// empty, and a velocity or effort that is 0 or infinite. URDF 1.0 reads an absent value as 0
/// (URDF 1.2 as infinite), and an empty range or a zero speed or torque is no limit a moving
/// joint could have.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimits {
    pub joint: String,
    pub position: Option<[f64; 2]>,
    pub velocity: Option<f64>,
    pub effort: Option<f64>,
}

/// A converted URDF: the robot and the limits of its movable joints, in the coupling's order.
#[derive(Debug, Clone)]
pub struct UrdfRobot {
    pub robot: Robot,
    pub limits: Vec<JointLimits>,
}

/// Reads and converts a URDF file; see [`robot_from_urdf_str`].
pub fn robot_from_urdf_file(path: &Path) -> Result<Robot, UrdfError> {
    urdf_from_file(path).map(|u| u.robot)
}

/// Reads and converts a URDF file, keeping its joint limits; see [`robot_from_urdf_str`].
pub fn urdf_from_file(path: &Path) -> Result<UrdfRobot, UrdfError> {
    let text = std::fs::read_to_string(path).map_err(|e| UrdfError::Parse {
        file: path.to_path_buf(),
        message: e.to_string(),
    })?;
    urdf_from_str(&text, path)
}

/// Converts URDF text (`file` names it in errors). Links are reordered parents-first; the
/// coupling maps the movable joints in file order onto that tree order (the identity when the
/// file lists joints parents-first, as usual). The TCP is the origin of the last link reached.
/// Gravity is -9.81 m/s^2 along z, URDF's convention (a scenario's default is -9.80665).
///
/// Refused: prismatic, floating, planar and spherical joints; mimic joints, whose coordinate
/// follows another's; a link with two parents or on a closed loop; more than one root; a
/// moving link without `<inertial>`. Frame-only links on fixed joints (a `tool0`, say) may omit
/// `<inertial>`: they carry no mass either way.
pub fn robot_from_urdf_str(text: &str, file: &Path) -> Result<Robot, UrdfError> {
    urdf_from_str(text, file).map(|u| u.robot)
}

/// [`robot_from_urdf_str`], keeping the joint limits.
pub fn urdf_from_str(text: &str, file: &Path) -> Result<UrdfRobot, UrdfError> {
    let urdf = urdf_rs::read_from_string(text).map_err(|e| UrdfError::Parse {
        file: file.to_path_buf(),
        message: e.to_string(),
    })?;
    let index = link_index(&urdf)?;
    let parent_joint = parent_joints(&urdf, &index)?;
    let root = single_root(&urdf, &parent_joint)?;
    let order = parents_first(&urdf, &index, root)?;
    let mut position = vec![0; urdf.links.len()];
    for (k, &l) in order.iter().enumerate() {
        position[l] = k;
    }
    let mut links = Vec::with_capacity(order.len());
    for &l in &order {
        let joint = parent_joint[l].map(|j| &urdf.joints[j]);
        links.push(convert_link(&urdf.links[l], joint, &index, &position)?);
    }
    let tree_joints: Vec<usize> = order.iter().filter_map(|&l| parent_joint[l]).collect();
    let coupling = coupling(&urdf, &tree_joints);
    // The movable joints in file order: the coupling's coordinates.
    let limits = urdf
        .joints
        .iter()
        .filter(|j| j.joint_type != urdf_rs::JointType::Fixed)
        .map(joint_limits)
        .collect();
    let robot = Robot {
        gravity: [0.0, 0.0, -9.81],
        tcp: Tcp {
            link: links.len() - 1,
            offset: [0.0; 3],
        },
        links,
        coupling,
        loop_closures: Vec::new(),
    };
    Ok(UrdfRobot { robot, limits })
}

impl JointLimits {
    /// The limits as the scenario's joint carries them.
    pub fn si(&self) -> super::types::JointLimits {
        super::types::JointLimits {
            lower: self.position.map(|p| p[0]),
            upper: self.position.map(|p| p[1]),
            velocity: self.velocity,
            effort: self.effort,
        }
    }
}

fn joint_limits(joint: &urdf_rs::Joint) -> JointLimits {
    let l = &joint.limit;
    let given = |x: f64| (x.is_finite() && x > 0.0).then_some(x);
    let bounded = joint.joint_type == urdf_rs::JointType::Revolute
        && l.lower.is_finite()
        && l.upper.is_finite()
        && l.lower < l.upper;
    JointLimits {
        joint: joint.name.clone(),
        position: bounded.then_some([l.lower, l.upper]),
        velocity: given(l.velocity),
        effort: given(l.effort),
    }
}

fn link_index(urdf: &urdf_rs::Robot) -> Result<HashMap<&str, usize>, UrdfError> {
    let mut index = HashMap::new();
    for (i, link) in urdf.links.iter().enumerate() {
        if index.insert(link.name.as_str(), i).is_some() {
            return Err(UrdfError::DuplicateLink {
                link: link.name.clone(),
            });
        }
    }
    Ok(index)
}

fn find(index: &HashMap<&str, usize>, joint: &str, link: &str) -> Result<usize, UrdfError> {
    index
        .get(link)
        .copied()
        .ok_or_else(|| UrdfError::UnknownLink {
            joint: joint.to_string(),
            link: link.to_string(),
        })
}

/// For each link, the joint that makes it a child; refuses unsupported joint types.
fn parent_joints(
    urdf: &urdf_rs::Robot,
    index: &HashMap<&str, usize>,
) -> Result<Vec<Option<usize>>, UrdfError> {
    let mut parent = vec![None; urdf.links.len()];
    for (j, joint) in urdf.joints.iter().enumerate() {
        use urdf_rs::JointType::*;
        if !matches!(joint.joint_type, Revolute | Continuous | Fixed) {
            return Err(UrdfError::JointKind {
                joint: joint.name.clone(),
                kind: format!("{:?}", joint.joint_type).to_lowercase(),
            });
        }
        if let Some(mimic) = &joint.mimic {
            return Err(UrdfError::Mimic {
                joint: joint.name.clone(),
                leader: mimic.joint.clone(),
            });
        }
        find(index, &joint.name, &joint.parent.link)?;
        let child = find(index, &joint.name, &joint.child.link)?;
        if let Some(first) = parent[child].replace(j) {
            return Err(UrdfError::TwoParents {
                link: joint.child.link.clone(),
                first: urdf.joints[first].name.clone(),
                second: joint.name.clone(),
            });
        }
    }
    Ok(parent)
}

fn single_root(urdf: &urdf_rs::Robot, parent: &[Option<usize>]) -> Result<usize, UrdfError> {
    let roots: Vec<usize> = (0..urdf.links.len())
        .filter(|&l| parent[l].is_none())
        .collect();
    match roots[..] {
        [root] => Ok(root),
        // Every link has a parent: following parents must cycle.
        [] if !urdf.links.is_empty() => Err(UrdfError::Loop {
            link: urdf.links[0].name.clone(),
        }),
        _ => Err(UrdfError::Roots {
            links: roots.iter().map(|&l| urdf.links[l].name.clone()).collect(),
        }),
    }
}

/// Depth-first from the root, children in joint order. A link not reached hangs on a cycle.
fn parents_first(
    urdf: &urdf_rs::Robot,
    index: &HashMap<&str, usize>,
    root: usize,
) -> Result<Vec<usize>, UrdfError> {
    let mut order = Vec::with_capacity(urdf.links.len());
    let mut stack = vec![root];
    while let Some(l) = stack.pop() {
        order.push(l);
        let name = urdf.links[l].name.as_str();
        let children = urdf.joints.iter().filter(|j| j.parent.link == name);
        let mut found: Vec<usize> = children.map(|j| index[j.child.link.as_str()]).collect();
        found.reverse();
        stack.extend(found);
    }
    match (0..urdf.links.len()).find(|l| !order.contains(l)) {
        Some(l) => Err(UrdfError::Loop {
            link: urdf.links[l].name.clone(),
        }),
        None => Ok(order),
    }
}

fn convert_link(
    link: &urdf_rs::Link,
    joint: Option<&urdf_rs::Joint>,
    index: &HashMap<&str, usize>,
    position: &[usize],
) -> Result<Link, UrdfError> {
    let inertial = convert_inertial(&link.inertial);
    let moving = joint.is_some_and(|j| j.joint_type != urdf_rs::JointType::Fixed);
    let massless = inertial.mass == 0.0 && inertial.inertia.iter().flatten().all(|x| *x == 0.0);
    if let (true, true, Some(j)) = (moving, massless, joint) {
        return Err(UrdfError::MissingInertial {
            link: link.name.clone(),
            joint: j.name.clone(),
        });
    }
    let joint = match joint {
        None => (
            None,
            Joint {
                name: format!("{}_world", link.name),
                kind: JointKind::Fixed,
                origin_xyz: [0.0; 3],
                origin_rpy: [0.0; 3],
                axis: [0.0, 0.0, 1.0],
                limits: None,
            },
        ),
        Some(j) => (
            Some(position[index[j.parent.link.as_str()]]),
            Joint {
                name: j.name.clone(),
                kind: if moving {
                    JointKind::Revolute
                } else {
                    JointKind::Fixed
                },
                origin_xyz: j.origin.xyz.0,
                origin_rpy: j.origin.rpy.0,
                // Never read for a fixed joint, whose file axis is often "0 0 0".
                axis: if moving {
                    unit(&j.name, j.axis.xyz.0)?
                } else {
                    [0.0, 0.0, 1.0]
                },
                limits: moving.then(|| joint_limits(j).si()),
            },
        ),
    };
    Ok(Link {
        name: link.name.clone(),
        parent: joint.0,
        joint: joint.1,
        inertial,
    })
}

fn unit(joint: &str, axis: [f64; 3]) -> Result<[f64; 3], UrdfError> {
    let norm = axis.iter().map(|x| x * x).sum::<f64>().sqrt();
    if !(norm.is_finite() && norm > 1e-12) {
        return Err(UrdfError::Axis {
            joint: joint.to_string(),
            axis,
            norm,
        });
    }
    Ok(axis.map(|x| x / norm))
}

/// URDF gives the inertia in a frame rotated by the inertial origin's rpy.
fn convert_inertial(inertial: &urdf_rs::Inertial) -> Inertial {
    let i = &inertial.inertia;
    let local = mat3([
        [i.ixx, i.ixy, i.ixz],
        [i.ixy, i.iyy, i.iyz],
        [i.ixz, i.iyz, i.izz],
    ]);
    let rot = rpy_matrix(inertial.origin.rpy.0);
    Inertial {
        mass: inertial.mass.value,
        com: inertial.origin.xyz.0,
        inertia: to_rows(&(rot * local * rot.transpose())),
    }
}

/// q_tree = Psi q_urdf: a permutation from the file's order of movable joints to the tree's.
/// `tree_joints`: the joint of every non-root link, parents first.
fn coupling(urdf: &urdf_rs::Robot, tree_joints: &[usize]) -> Coupling {
    let movable = |j: &usize| urdf.joints[*j].joint_type != urdf_rs::JointType::Fixed;
    let file: Vec<usize> = (0..urdf.joints.len()).filter(movable).collect();
    let tree: Vec<usize> = tree_joints.iter().copied().filter(movable).collect();
    let psi = tree
        .iter()
        .map(|t| {
            file.iter()
                .map(|f| if f == t { 1.0 } else { 0.0 })
                .collect()
        })
        .collect();
    Coupling {
        actuated: file.iter().map(|&j| urdf.joints[j].name.clone()).collect(),
        psi,
        offset: vec![0.0; tree.len()],
    }
}
