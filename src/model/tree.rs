//! Joint-space dynamics of a kinematic tree, eq. (1): tau = M(q) qdd + C(q, qd) qd + g(q).
//!
//! # Method
//! M(q) comes from the composite-rigid-body algorithm and C qd + g from the recursive
//! Newton-Euler algorithm (Featherstone 2008, sections 6.2 and 5.3), run in world coordinates
//! with the compact spatial types of [`super::spatial`]: once each body's inertia is expressed
//! about the world origin, composite inertias and body forces add up the tree with no
//! transforms, and both algorithms share that one pass.
//!
//! Measured before choosing (min of 30 x 1e5 calls, Nachi tree, five moving bodies, on this
//! shared 2-core machine): M + C qd + g in world coordinates 347 ns; the same algorithms in body
//! coordinates (Featherstone's default, a Plücker transform per joint) 420 ns as two calls, or
//! about 365 ns with one kinematic pass (less the 55 ns of five `sin_cos`). World coordinates
//! won narrowly and need no transforms in the CRBA, hence the choice. The paper's Jacobian form
//! of eq. (66) took 365 ns for M alone against 215 ns for the CRBA, before any Christoffel
//! symbols for C. 6x6 Plücker matrices were not tried: each product costs 216 multiplies
//! against the 20-odd of the compact form.
//!
//! # Fixed joints
//! Links on fixed joints are merged into the moving body they ride on (their inertias summed
//! about that body's frame) when the model is built, so the recursions visit moving bodies
//! only; links fixed to the world do not move and are left out of the dynamics.

use crate::scenario::{Inertial, JointKind, Robot};

use super::error::ModelError;
use super::mounting::combine_inertials;
use super::spatial::{
    mat3, rpy_matrix, skew, to_array, to_rows, vec3, Force, Inertia, Mat3, Motion, Vec3,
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
    /// Rotation of the body in its parent, p0 + sin(q) p1 + (1 - cos(q)) p2: the Rodrigues
    /// formula with the constant joint placement folded in once, 18 multiply-adds per joint.
    p0: Mat3,
    p1: Mat3,
    p2: Mat3,
    /// Joint origin in the parent body's (or the world's) coordinates.
    r: Vec3,
    /// Unit joint axis in body coordinates.
    axis: Vec3,
    /// About the body origin, in body coordinates.
    inertia: Inertia,
}

/// A body's state at the current q, in world coordinates.
#[derive(Debug, Clone, Copy, Default)]
struct State {
    rotation: Mat3,
    origin: Vec3,
    /// Motion subspace S_i = (z_i, o_i x z_i) of the joint, about the world origin.
    s: Motion,
    /// Body inertia about the world origin.
    inertia: Inertia,
    composite: Inertia,
    vel: Motion,
    acc: Motion,
    force: Force,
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
    state: Vec<State>,
}

impl TreeModel {
    /// Builds the model of `robot` with the bodies `extra` (e.g. mounted motors, eqs. 69-72)
    /// added to the links they name.
    pub fn new(robot: &Robot, extra: &[(usize, Inertial)]) -> Result<Self, ModelError> {
        check_vector("gravity", robot.gravity)?;
        check_link(robot, "tcp", robot.tcp.link)?;
        check_vector("tcp offset", robot.tcp.offset)?;
        let Placement {
            links,
            mut bodies,
            joint_names,
        } = place_links(robot)?;
        for (frame, inertial) in links.iter().zip(link_inertials(robot, extra)?) {
            if let Some(b) = frame.body {
                let inertia =
                    Inertia::from_com(inertial.mass, vec3(inertial.com), mat3(inertial.inertia));
                bodies[b].inertia += inertia.expressed_in(&frame.rotation, &frame.position);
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
            state: vec![State::default(); n],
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

    /// Whether joint `j` turns the whole mechanism rigidly about an axis along gravity: a joint
    /// on the world that every moving body hangs from, its axis parallel to gravity (or no
    /// gravity at all). Such a turn changes neither the kinetic nor the potential energy, so
    /// M, the Coriolis terms and g do not depend on q_j: it is a cyclic coordinate.
    pub fn is_cyclic(&self, j: usize) -> bool {
        let root = |mut i: usize| {
            while let Some(p) = self.bodies[i].parent {
                i = p;
            }
            i
        };
        let b = &self.bodies[j];
        // with no moving parent the joint frame is the body's at q = 0, and turning about
        // the axis leaves it in place
        let axis = b.p0 * b.axis;
        let g = self.gravity.norm();
        b.parent.is_none()
            && (0..self.dof()).all(|i| root(i) == j)
            && axis.cross(&self.gravity).norm() <= 1e-12 * g
    }

    /// M(q) of eq. (1), row-major `dof x dof`.
    pub fn mass_matrix(&mut self, q: &[f64], m: &mut [f64]) {
        self.update(q, true);
        self.crba(m);
    }

    /// C(q, qd) qd + g(q), the bias of eq. (1).
    pub fn bias(&mut self, q: &[f64], qd: &[f64], h: &mut [f64]) {
        self.update(q, true);
        self.rnea(Some(qd), None, true, h);
    }

    /// C(q, qd) qd alone.
    pub fn coriolis(&mut self, q: &[f64], qd: &[f64], c: &mut [f64]) {
        self.update(q, true);
        self.rnea(Some(qd), None, false, c);
    }

    /// g(q): the gradient of [`TreeModel::potential_energy`]. Eq. (68) prints the opposite sign
    /// for g_0 = [0, 0, -g]; with g_0 the acceleration of gravity, g = -d/dq sum m_j g_0^T O_cj.
    pub fn gravity(&mut self, q: &[f64], g: &mut [f64]) {
        self.update(q, true);
        self.rnea(None, None, true, g);
    }

    /// tau = M qdd + C qd + g by the recursive Newton-Euler algorithm.
    pub fn inverse_dynamics(&mut self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
        self.update(q, true);
        self.rnea(Some(qd), Some(qdd), true, tau);
    }

    /// M(q) and the bias with joint accelerations `qdd` (`None` for the plain C qd + g), sharing
    /// one kinematic pass.
    pub(crate) fn mass_and_bias(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: Option<&[f64]>,
        m: &mut [f64],
        h: &mut [f64],
    ) {
        self.update(q, true);
        self.crba(m);
        self.rnea(Some(qd), qdd, true, h);
    }

    /// Kinetic energy 1/2 qd^T M qd, summed body by body from the spatial velocities (so it is
    /// independent of the CRBA).
    pub fn kinetic_energy(&mut self, q: &[f64], qd: &[f64]) -> f64 {
        assert_eq!(qd.len(), self.dof(), "joint velocity vector");
        self.update(q, true);
        let mut total = 0.0;
        for (i, &rate) in qd.iter().enumerate() {
            let v = self.parent_motion(i, |s| s.vel) + self.state[i].s.scaled(rate);
            self.state[i].vel = v;
            total += 0.5 * v.dot(&self.state[i].inertia.apply(&v));
        }
        total
    }

    /// Potential energy -sum m_j g_0^T O_cj of the moving bodies (world-fixed links add only a
    /// constant and are left out).
    pub fn potential_energy(&mut self, q: &[f64]) -> f64 {
        self.update(q, false);
        let moments = self.bodies.iter().zip(&self.state);
        moments
            .map(|(b, s)| {
                -self
                    .gravity
                    .dot(&(s.rotation * b.inertia.h + s.origin * b.inertia.mass))
            })
            .sum()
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

    /// d(tcp position)/dq, row-major `3 x dof`: column j is the velocity S_j gives the point.
    pub fn tcp_jacobian(&mut self, q: &[f64], jac: &mut [f64]) {
        let n = self.dof();
        assert_eq!(jac.len(), 3 * n, "tcp jacobian buffer");
        let tcp = vec3(self.tcp_position(q));
        jac.fill(0.0);
        let mut body = self.links[self.tcp_link].body;
        while let Some(j) = body {
            let s = self.state[j].s;
            let column = s.v + s.w.cross(&tcp);
            for k in 0..3 {
                jac[k * n + j] = column[k];
            }
            body = self.bodies[j].parent;
        }
    }

    /// World orientation of the tool centre point: the rotation of its link's frame (the
    /// offset only moves the point), row-major, mapping link to world coordinates.
    pub fn tcp_rotation(&mut self, q: &[f64]) -> [[f64; 3]; 3] {
        let (rot, _) = self.link_world(q, self.tcp_link);
        to_rows(&rot)
    }

    /// d(tcp angular velocity)/dqdot, row-major `3 x dof`: column j is joint j's world axis
    /// when the joint moves the TCP's link, else zero.
    pub fn tcp_angular_jacobian(&mut self, q: &[f64], jac: &mut [f64]) {
        let n = self.dof();
        assert_eq!(jac.len(), 3 * n, "tcp angular jacobian buffer");
        self.update(q, false);
        jac.fill(0.0);
        let mut body = self.links[self.tcp_link].body;
        while let Some(j) = body {
            let w = self.state[j].s.w;
            for k in 0..3 {
                jac[k * n + j] = w[k];
            }
            body = self.bodies[j].parent;
        }
    }

    fn link_world(&mut self, q: &[f64], link: usize) -> (Mat3, Vec3) {
        self.update(q, false);
        let frame = self.links[link];
        match frame.body {
            Some(b) => {
                let s = &self.state[b];
                (
                    s.rotation * frame.rotation,
                    s.origin + s.rotation * frame.position,
                )
            }
            None => (frame.rotation, frame.position),
        }
    }

    /// Body poses, joint subspaces and (if `inertias`) world-frame inertias at q.
    fn update(&mut self, q: &[f64], inertias: bool) {
        assert_eq!(q.len(), self.bodies.len(), "joint position vector");
        for (i, (b, &qi)) in self.bodies.iter().zip(q).enumerate() {
            let (rot, org) = match b.parent {
                Some(p) => (self.state[p].rotation, self.state[p].origin),
                None => (Mat3::identity(), Vec3::zeros()),
            };
            let (sin, cos) = qi.sin_cos();
            let state = &mut self.state[i];
            state.rotation = rot * (b.p0 + b.p1 * sin + b.p2 * (1.0 - cos));
            state.origin = org + rot * b.r;
            let z = state.rotation * b.axis;
            state.s = Motion {
                w: z,
                v: state.origin.cross(&z),
            };
            if inertias {
                state.inertia = b.inertia.expressed_in(&state.rotation, &state.origin);
            }
        }
    }

    fn parent_motion(&self, i: usize, pick: impl Fn(&State) -> Motion) -> Motion {
        self.bodies[i]
            .parent
            .map_or(Motion::default(), |p| pick(&self.state[p]))
    }

    /// Composite-rigid-body algorithm (Featherstone 2008, table 6.2). In world coordinates the
    /// composite inertias are plain sums and M_ij = S_j . (I^c_i S_i).
    fn crba(&mut self, m: &mut [f64]) {
        let n = self.bodies.len();
        assert_eq!(m.len(), n * n, "mass matrix buffer");
        for s in &mut self.state {
            s.composite = s.inertia;
        }
        for i in (0..n).rev() {
            if let Some(p) = self.bodies[i].parent {
                let c = self.state[i].composite;
                self.state[p].composite += c;
            }
        }
        m.fill(0.0);
        for i in 0..n {
            let f = self.state[i].composite.apply(&self.state[i].s);
            m[i * n + i] = self.state[i].s.dot(&f);
            let mut j = i;
            while let Some(p) = self.bodies[j].parent {
                j = p;
                let mij = self.state[j].s.dot(&f);
                m[i * n + j] = mij;
                m[j * n + i] = mij;
            }
        }
    }

    /// Recursive Newton-Euler algorithm (Featherstone 2008, table 5.1) in world coordinates,
    /// where S_i-dot = v_i x S_i. Gravity enters as an upward acceleration of the world.
    fn rnea(&mut self, qd: Option<&[f64]>, qdd: Option<&[f64]>, gravity: bool, tau: &mut [f64]) {
        let n = self.bodies.len();
        assert_eq!(tau.len(), n, "joint torque buffer");
        let rate = |v: Option<&[f64]>, i: usize| v.map_or(0.0, |v| v[i]);
        let world = Motion {
            w: Vec3::zeros(),
            v: if gravity {
                -self.gravity
            } else {
                Vec3::zeros()
            },
        };
        for i in 0..n {
            let (v_parent, a_parent) = match self.bodies[i].parent {
                Some(p) => (self.state[p].vel, self.state[p].acc),
                None => (Motion::default(), world),
            };
            let state = &mut self.state[i];
            let joint = state.s.scaled(rate(qd, i));
            let v = v_parent + joint;
            let a = match qdd {
                Some(qdd) => a_parent + state.s.scaled(qdd[i]),
                None => a_parent,
            } + v.cross_motion(&joint);
            state.force = state.inertia.apply(&a) + v.cross_force(&state.inertia.apply(&v));
            state.vel = v;
            state.acc = a;
        }
        for i in (0..n).rev() {
            tau[i] = self.state[i].s.dot(&self.state[i].force);
            if let Some(p) = self.bodies[i].parent {
                let f = self.state[i].force;
                self.state[p].force += f;
            }
        }
    }
}

/// The links placed on their moving bodies, with one body (and joint name) per revolute joint.
struct Placement {
    links: Vec<LinkFrame>,
    bodies: Vec<Body>,
    joint_names: Vec<String>,
}

/// Places every link on the moving body it rides on (or the world) and creates one body per
/// revolute joint.
fn place_links(robot: &Robot) -> Result<Placement, ModelError> {
    let mut links: Vec<LinkFrame> = Vec::with_capacity(robot.links.len());
    let mut bodies = Vec::new();
    let mut names = Vec::new();
    for (index, link) in robot.links.iter().enumerate() {
        let joint = &link.joint;
        check_vector(&format!("joint '{}' origin", joint.name), joint.origin_xyz)?;
        check_vector(&format!("joint '{}' rpy", joint.name), joint.origin_rpy)?;
        let local = rpy_matrix(joint.origin_rpy);
        let origin = vec3(joint.origin_xyz);
        // The joint frame, in the coordinates of the body (or world) the parent rides on.
        let (body, rotation, position) = match link.parent {
            Some(p) if p >= index => {
                return Err(ModelError::LinkOrder {
                    index,
                    name: link.name.clone(),
                    parent: p,
                })
            }
            Some(p) => {
                let parent = links[p];
                let pos = parent.position + parent.rotation * origin;
                (parent.body, parent.rotation * local, pos)
            }
            None => (None, local, origin),
        };
        let frame = match joint.kind {
            JointKind::Fixed => LinkFrame {
                body,
                rotation,
                position,
            },
            JointKind::Revolute => {
                let axis = unit_axis(&joint.name, joint.axis)?;
                bodies.push(Body::new(body, rotation, position, axis));
                names.push(joint.name.clone());
                LinkFrame {
                    body: Some(bodies.len() - 1),
                    rotation: Mat3::identity(),
                    position: Vec3::zeros(),
                }
            }
        };
        links.push(frame);
    }
    Ok(Placement {
        links,
        bodies,
        joint_names: names,
    })
}

/// Each link's inertial with the `extra` bodies on it folded in by eqs. (69)-(72).
fn link_inertials(robot: &Robot, extra: &[(usize, Inertial)]) -> Result<Vec<Inertial>, ModelError> {
    let mut inertials: Vec<Inertial> = robot.links.iter().map(|l| l.inertial).collect();
    for (link, inertial) in robot.links.iter().zip(&inertials) {
        check_inertial(&link.name, inertial)?;
    }
    for (index, inertial) in extra {
        check_link(robot, "added body", *index)?;
        check_inertial(&robot.links[*index].name, inertial)?;
        inertials[*index] = combine_inertials(&[inertials[*index], *inertial]);
    }
    Ok(inertials)
}

impl Body {
    /// `rotation`/`origin`: the joint frame in the parent's coordinates at q = 0.
    fn new(parent: Option<usize>, rotation: Mat3, origin: Vec3, axis: Vec3) -> Body {
        let k = skew(&axis);
        // R_t Rot(axis, q) = R_t (1 + sin q K + (1 - cos q) K^2).
        Body {
            parent,
            p0: rotation,
            p1: rotation * k,
            p2: rotation * k * k,
            r: origin,
            axis,
            inertia: Inertia::default(),
        }
    }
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
            inertial: Box::new(*inertial),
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
