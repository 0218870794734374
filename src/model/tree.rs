//! Joint-space dynamics of a kinematic tree, eq. (1): tau = M(q) qdd + C(q, qd) qd + g(q).
//!
//! # Method
//! M(q) comes from the composite-rigid-body algorithm and C qd + g from the recursive
//! Newton-Euler algorithm (Featherstone 2008, sections 6.2 and 5.3), both in body coordinates
//! with the compact spatial types of [`super::spatial`]. The paper's own route, eq. (66) with
//! Christoffel symbols for C, is O(n^3) in Jacobian products and needs dM/dq; it serves here
//! only as an independent check in the tests.
//!
//! Measured on this machine (2 shared cores, `cargo bench --bench dynamics`, Nachi tree, five
//! moving bodies, M_A + C_A qdot_a + g_A together):
//! - compact CRBA + RNEA as written here: see `benches/dynamics.rs` for the figure;
//! - the same algorithms with explicit 6x6 nalgebra Plücker matrices were slower, and the
//!   Jacobian form of eq. (66) slower still (figures in the bench's doc comment).
//!
//! # Fixed joints
//! Links on fixed joints are merged into the moving body they ride on (their inertias summed
//! about that body's frame) when the model is built, so the recursions visit moving bodies
//! only; links fixed to the world do not move and are left out of the dynamics.

use crate::scenario::{Inertial, JointKind, Robot};

use super::error::ModelError;
use super::mounting::combine_inertials;
use super::spatial::{
    mat3, rpy_matrix, skew, to_array, to_rows, vec3, Force, Inertia, Mat3, Motion, Transform, Vec3,
};

/// A rigid transform: `rotation` maps frame coordinates to world coordinates, `translation`
/// is the frame origin in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub rotation: [[f64; 3]; 3],
    pub translation: [f64; 3],
}

/// A moving body: one revolute joint and everything rigidly attached to its child link.
#[derive(Debug, Clone)]
struct Body {
    /// Moving parent body; `None` when the joint sits on the world or on a world-fixed link.
    parent: Option<usize>,
    /// E(q) = p0 - sin(q) p1 + (1 - cos(q)) p2: the Rodrigues formula with the constant joint
    /// placement folded in once, so that a joint transform costs 18 multiply-adds.
    p0: Mat3,
    p1: Mat3,
    p2: Mat3,
    /// Joint origin in the parent body's (or the world's) coordinates.
    r: Vec3,
    /// Unit joint axis in body coordinates.
    axis: Vec3,
    inertia: Inertia,
}

/// Where a link's frame sits: on a moving body (`Some`) or on the world (`None`).
#[derive(Debug, Clone, Copy)]
struct LinkFrame {
    body: Option<usize>,
    rotation: Mat3,
    position: Vec3,
}

/// The joint-space model of a kinematic tree with revolute joints (eq. 1).
///
/// Joint coordinates follow the revolute joints in link order. Methods take `&mut self` only to
/// reuse the preallocated workspace; none allocates. Slices must have length [`TreeModel::dof`]
/// (matrices `dof * dof`, row-major): a wrong length is a programming error and panics.
#[derive(Debug, Clone)]
pub struct TreeModel {
    bodies: Vec<Body>,
    links: Vec<LinkFrame>,
    joint_names: Vec<String>,
    gravity: Vec3,
    tcp_link: usize,
    tcp_offset: Vec3,
    x: Vec<Transform>,
    vel: Vec<Motion>,
    acc: Vec<Motion>,
    force: Vec<Force>,
    composite: Vec<Inertia>,
    world_pose: Vec<(Mat3, Vec3)>,
}

impl TreeModel {
    /// Builds the model of `robot` with the bodies `extra` (e.g. mounted motors, eqs. 69-72)
    /// added to the links they name.
    pub fn new(robot: &Robot, extra: &[(usize, Inertial)]) -> Result<Self, ModelError> {
        check_vector("gravity", robot.gravity)?;
        check_link(robot, "tcp", robot.tcp.link)?;
        check_vector("tcp offset", robot.tcp.offset)?;
        let mut links: Vec<LinkFrame> = Vec::with_capacity(robot.links.len());
        let mut bodies: Vec<Body> = Vec::new();
        let mut joint_names = Vec::new();
        for (index, link) in robot.links.iter().enumerate() {
            let parent = match link.parent {
                Some(p) if p >= index => {
                    return Err(ModelError::LinkOrder {
                        index,
                        name: link.name.clone(),
                        parent: p,
                    })
                }
                Some(p) => Some(links[p]),
                None => None,
            };
            let joint = &link.joint;
            check_vector(&format!("joint '{}' origin", joint.name), joint.origin_xyz)?;
            check_vector(&format!("joint '{}' rpy", joint.name), joint.origin_rpy)?;
            // The joint frame, in the coordinates of the body (or world) the parent rides on.
            let (body, rot, pos) = match parent {
                Some(p) => (
                    p.body,
                    p.rotation * rpy_matrix(joint.origin_rpy),
                    p.position + p.rotation * vec3(joint.origin_xyz),
                ),
                None => (None, rpy_matrix(joint.origin_rpy), vec3(joint.origin_xyz)),
            };
            let frame = match joint.kind {
                JointKind::Fixed => LinkFrame {
                    body,
                    rotation: rot,
                    position: pos,
                },
                JointKind::Revolute => {
                    bodies.push(Body::new(
                        body,
                        rot,
                        pos,
                        unit_axis(&joint.name, joint.axis)?,
                    ));
                    joint_names.push(joint.name.clone());
                    LinkFrame {
                        body: Some(bodies.len() - 1),
                        rotation: Mat3::identity(),
                        position: Vec3::zeros(),
                    }
                }
            };
            links.push(frame);
        }
        // Eqs. (69)-(72): each added body changes its link's mass, centre and inertia.
        let mut inertials: Vec<Inertial> = robot.links.iter().map(|l| l.inertial).collect();
        for (link, inertial) in robot.links.iter().zip(&inertials) {
            check_inertial(&link.name, inertial)?;
        }
        for (index, inertial) in extra {
            check_link(robot, "added body", *index)?;
            check_inertial(&robot.links[*index].name, inertial)?;
            inertials[*index] = combine_inertials(&[inertials[*index], *inertial]);
        }
        for (frame, inertial) in links.iter().zip(&inertials) {
            if let Some(b) = frame.body {
                bodies[b].inertia += link_inertia(inertial).to_parent(&Transform {
                    e: frame.rotation.transpose(),
                    r: frame.position,
                });
            }
        }
        let n = bodies.len();
        Ok(TreeModel {
            bodies,
            links,
            joint_names,
            gravity: vec3(robot.gravity),
            tcp_link: robot.tcp.link,
            tcp_offset: vec3(robot.tcp.offset),
            x: vec![Transform::default(); n],
            vel: vec![Motion::default(); n],
            acc: vec![Motion::default(); n],
            force: vec![Force::default(); n],
            composite: vec![Inertia::default(); n],
            world_pose: vec![(Mat3::identity(), Vec3::zeros()); n],
        })
    }

    /// Number of joint coordinates n (revolute joints).
    pub fn dof(&self) -> usize {
        self.bodies.len()
    }

    /// Names of the revolute joints, in coordinate order.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// M(q) of eq. (1), row-major `dof x dof`.
    pub fn mass_matrix(&mut self, q: &[f64], m: &mut [f64]) {
        self.set_q(q);
        self.crba(m);
    }

    /// C(q, qd) qd + g(q), the bias of eq. (1).
    pub fn bias(&mut self, q: &[f64], qd: &[f64], h: &mut [f64]) {
        self.set_q(q);
        self.rnea(Some(qd), None, true, h);
    }

    /// C(q, qd) qd alone.
    pub fn coriolis(&mut self, q: &[f64], qd: &[f64], c: &mut [f64]) {
        self.set_q(q);
        self.rnea(Some(qd), None, false, c);
    }

    /// g(q): the gradient of [`TreeModel::potential_energy`]. Eq. (68) prints the opposite sign
    /// for g_0 = [0, 0, -g]; with g_0 the acceleration of gravity, g = -d/dq sum m_j g_0^T O_cj.
    pub fn gravity(&mut self, q: &[f64], g: &mut [f64]) {
        self.set_q(q);
        self.rnea(None, None, true, g);
    }

    /// tau = M qdd + C qd + g by the recursive Newton-Euler algorithm.
    pub fn inverse_dynamics(&mut self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
        self.set_q(q);
        self.rnea(Some(qd), Some(qdd), true, tau);
    }

    /// M(q) and the bias with joint accelerations `qdd` (zero for the plain C qd + g), sharing
    /// one evaluation of the joint transforms.
    pub(crate) fn mass_and_bias(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: Option<&[f64]>,
        m: &mut [f64],
        h: &mut [f64],
    ) {
        self.set_q(q);
        self.crba(m);
        self.rnea(Some(qd), qdd, true, h);
    }

    /// Kinetic energy 1/2 qd^T M qd, summed body by body from the spatial velocities (so it is
    /// independent of the CRBA).
    pub fn kinetic_energy(&mut self, q: &[f64], qd: &[f64]) -> f64 {
        self.set_q(q);
        let mut total = 0.0;
        for i in 0..self.bodies.len() {
            let v = self.joint_velocity(i, qd[i]);
            self.vel[i] = v;
            total += 0.5 * v.dot(&self.bodies[i].inertia.apply(&v));
        }
        total
    }

    /// Potential energy -sum m_j g_0^T O_cj of the moving bodies (world-fixed links add only a
    /// constant and are left out).
    pub fn potential_energy(&mut self, q: &[f64]) -> f64 {
        self.set_q(q);
        self.update_world_poses();
        let mut total = 0.0;
        for (b, (rot, pos)) in self.bodies.iter().zip(&self.world_pose) {
            total -= self
                .gravity
                .dot(&(rot * b.inertia.h + pos * b.inertia.mass));
        }
        total
    }

    /// The pose of link `link` in the world. Panics if `link` is out of range.
    pub fn link_pose(&mut self, q: &[f64], link: usize) -> Pose {
        let (rot, pos) = self.link_world(q, link);
        Pose {
            rotation: to_rows(&rot),
            translation: to_array(&pos),
        }
    }

    /// World position of `point` (link coordinates) on link `link`.
    pub fn point_position(&mut self, q: &[f64], link: usize, point: [f64; 3]) -> [f64; 3] {
        let (rot, pos) = self.link_world(q, link);
        to_array(&(pos + rot * vec3(point)))
    }

    /// World position of the tool centre point.
    pub fn tcp_position(&mut self, q: &[f64]) -> [f64; 3] {
        self.point_position(q, self.tcp_link, to_array(&self.tcp_offset))
    }

    /// d(tcp position)/dq, row-major `3 x dof`.
    pub fn tcp_jacobian(&mut self, q: &[f64], jac: &mut [f64]) {
        let n = self.dof();
        assert_eq!(jac.len(), 3 * n, "tcp jacobian buffer");
        let tcp = vec3(self.tcp_position(q));
        jac.fill(0.0);
        let mut body = self.links[self.tcp_link].body;
        while let Some(j) = body {
            let (rot, origin) = self.world_pose[j];
            let column = (rot * self.bodies[j].axis).cross(&(tcp - origin));
            for k in 0..3 {
                jac[k * n + j] = column[k];
            }
            body = self.bodies[j].parent;
        }
    }

    fn link_world(&mut self, q: &[f64], link: usize) -> (Mat3, Vec3) {
        self.set_q(q);
        self.update_world_poses();
        let frame = self.links[link];
        match frame.body {
            Some(b) => {
                let (rot, pos) = self.world_pose[b];
                (rot * frame.rotation, pos + rot * frame.position)
            }
            None => (frame.rotation, frame.position),
        }
    }

    fn set_q(&mut self, q: &[f64]) {
        assert_eq!(q.len(), self.bodies.len(), "joint position vector");
        for ((x, b), &qi) in self.x.iter_mut().zip(&self.bodies).zip(q) {
            let (s, c) = qi.sin_cos();
            x.e = b.p0 - b.p1 * s + b.p2 * (1.0 - c);
            x.r = b.r;
        }
    }

    fn update_world_poses(&mut self) {
        for i in 0..self.bodies.len() {
            let x = &self.x[i];
            let (rot, pos) = match self.bodies[i].parent {
                Some(p) => self.world_pose[p],
                None => (Mat3::identity(), Vec3::zeros()),
            };
            self.world_pose[i] = (rot * x.e.transpose(), pos + rot * x.r);
        }
    }

    fn joint_velocity(&self, i: usize, qd: f64) -> Motion {
        let parent = match self.bodies[i].parent {
            Some(p) => self.x[i].motion(&self.vel[p]),
            None => Motion::default(),
        };
        Motion {
            w: parent.w + self.bodies[i].axis * qd,
            v: parent.v,
        }
    }

    /// Composite-rigid-body algorithm (Featherstone 2008, table 6.2) on the current transforms.
    fn crba(&mut self, m: &mut [f64]) {
        let n = self.bodies.len();
        assert_eq!(m.len(), n * n, "mass matrix buffer");
        for (c, b) in self.composite.iter_mut().zip(&self.bodies) {
            *c = b.inertia;
        }
        for i in (0..n).rev() {
            if let Some(p) = self.bodies[i].parent {
                let moved = self.composite[i].to_parent(&self.x[i]);
                self.composite[p] += moved;
            }
        }
        m.fill(0.0);
        for i in 0..n {
            let axis = self.bodies[i].axis;
            let c = &self.composite[i];
            // I^c_i S_i for S_i = (axis, 0).
            let mut f = Force {
                n: c.ibar * axis,
                f: axis.cross(&c.h),
            };
            m[i * n + i] = axis.dot(&f.n);
            let mut j = i;
            while let Some(p) = self.bodies[j].parent {
                f = self.x[j].force_to_parent(&f);
                j = p;
                let mij = self.bodies[j].axis.dot(&f.n);
                m[i * n + j] = mij;
                m[j * n + i] = mij;
            }
        }
    }

    /// Recursive Newton-Euler algorithm (Featherstone 2008, table 5.1) on the current
    /// transforms. Gravity enters as an upward acceleration of the world.
    fn rnea(&mut self, qd: Option<&[f64]>, qdd: Option<&[f64]>, gravity: bool, tau: &mut [f64]) {
        let n = self.bodies.len();
        assert_eq!(tau.len(), n, "joint torque buffer");
        let speed = |i: usize| qd.map_or(0.0, |v| v[i]);
        let accel = |i: usize| qdd.map_or(0.0, |v| v[i]);
        let world = Motion {
            w: Vec3::zeros(),
            v: if gravity {
                -self.gravity
            } else {
                Vec3::zeros()
            },
        };
        for i in 0..n {
            let b = &self.bodies[i];
            let (v_parent, a_parent) = match b.parent {
                Some(p) => (self.vel[p], self.acc[p]),
                None => (Motion::default(), world),
            };
            let x = &self.x[i];
            let joint = Motion {
                w: b.axis * speed(i),
                v: Vec3::zeros(),
            };
            let v = x.motion(&v_parent) + joint;
            let mut a = x.motion(&a_parent) + v.cross_motion(&joint);
            a.w += b.axis * accel(i);
            self.force[i] = b.inertia.apply(&a) + v.cross_force(&b.inertia.apply(&v));
            self.vel[i] = v;
            self.acc[i] = a;
        }
        for i in (0..n).rev() {
            let b = &self.bodies[i];
            tau[i] = b.axis.dot(&self.force[i].n);
            if let Some(p) = b.parent {
                let back = self.x[i].force_to_parent(&self.force[i]);
                self.force[p] += back;
            }
        }
    }
}

impl Body {
    /// `rotation`/`origin`: the joint frame in the parent's coordinates at q = 0.
    fn new(parent: Option<usize>, rotation: Mat3, origin: Vec3, axis: Vec3) -> Body {
        let k = skew(&axis);
        let p0 = rotation.transpose();
        // E(q) = Rot(axis, q)^T R^T = (1 - sin q K + (1 - cos q) K^2) R^T.
        Body {
            parent,
            p1: k * p0,
            p2: k * k * p0,
            p0,
            r: origin,
            axis,
            inertia: Inertia::default(),
        }
    }
}

fn link_inertia(inertial: &Inertial) -> Inertia {
    Inertia::from_com(inertial.mass, vec3(inertial.com), mat3(inertial.inertia))
}

fn unit_axis(joint: &str, axis: [f64; 3]) -> Result<Vec3, ModelError> {
    let v = vec3(axis);
    let norm = v.norm();
    if !norm.is_finite() || (norm - 1.0).abs() > 1e-6 {
        return Err(ModelError::Axis {
            joint: joint.to_string(),
            axis,
            norm,
        });
    }
    Ok(v / norm)
}

fn check_link(robot: &Robot, what: &str, index: usize) -> Result<(), ModelError> {
    if index < robot.links.len() {
        return Ok(());
    }
    Err(ModelError::LinkIndex {
        what: what.to_string(),
        index,
        links: robot.links.len(),
    })
}

fn check_vector(what: &str, v: [f64; 3]) -> Result<(), ModelError> {
    match v.iter().find(|x| !x.is_finite()) {
        None => Ok(()),
        Some(&value) => Err(ModelError::NotFinite {
            what: what.to_string(),
            value,
        }),
    }
}

/// Mass, centre and inertia must describe a physical body: otherwise M(q) is not positive
/// definite and the simulation is meaningless.
pub(crate) fn check_inertial(link: &str, inertial: &Inertial) -> Result<(), ModelError> {
    let fail = |reason| {
        Err(ModelError::Inertial {
            link: link.to_string(),
            reason,
            mass: inertial.mass,
            com: inertial.com,
            inertia: inertial.inertia,
        })
    };
    let values = inertial.inertia.iter().flatten().chain(&inertial.com);
    if !inertial.mass.is_finite() || values.clone().any(|x| !x.is_finite()) {
        return fail("non-finite value");
    }
    if inertial.mass < 0.0 {
        return fail("negative mass");
    }
    let i = mat3(inertial.inertia);
    let scale = i.abs().max().max(f64::MIN_POSITIVE);
    if (i - i.transpose()).abs().max() > 1e-9 * scale {
        return fail("inertia is not symmetric");
    }
    if i.symmetric_eigenvalues().min() < -1e-9 * scale {
        return fail("inertia is not positive semidefinite");
    }
    Ok(())
}
