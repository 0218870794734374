//! Spatial (6-D) algebra in the compact form of Featherstone, *Rigid Body Dynamics Algorithms*
//! (2008), section 2.8 and table 2.5: motion and force vectors as pairs of 3-vectors, a
//! rigid-body inertia as mass, first moment and rotational inertia about the frame origin.
//! Nothing here forms a 6x6 matrix; the products below are what the 6x6 expressions reduce to.

use nalgebra::{Matrix3, Vector3};

pub use crate::scenario::frames::{mat3, rpy_matrix, to_rows};

pub type Vec3 = Vector3<f64>;
pub type Mat3 = Matrix3<f64>;

/// A spatial motion vector (angular velocity `w`, linear velocity `v` of the frame origin).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Motion {
    pub w: Vec3,
    pub v: Vec3,
}

/// A spatial force vector (moment `n` about the frame origin, force `f`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Force {
    pub n: Vec3,
    pub f: Vec3,
}

impl Motion {
    /// Motion-space cross product `self x m` (Featherstone eq. 2.31).
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            w: self.w.cross(&m.w),
            v: self.w.cross(&m.v) + self.v.cross(&m.w),
        }
    }

    /// Force-space cross product `self x* f` (Featherstone eq. 2.32).
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            n: self.w.cross(&f.n) + self.v.cross(&f.f),
            f: self.w.cross(&f.f),
        }
    }

    pub fn scaled(&self, k: f64) -> Motion {
        Motion {
            w: self.w * k,
            v: self.v * k,
        }
    }

    /// The power pairing `self . f`.
    pub fn dot(&self, f: &Force) -> f64 {
        self.w.dot(&f.n) + self.v.dot(&f.f)
    }
}

impl std::ops::Add for Motion {
    type Output = Motion;
    fn add(self, o: Motion) -> Motion {
        Motion {
            w: self.w + o.w,
            v: self.v + o.v,
        }
    }
}

impl std::ops::AddAssign for Force {
    fn add_assign(&mut self, o: Force) {
        self.n += o.n;
        self.f += o.f;
    }
}

impl std::ops::Add for Force {
    type Output = Force;
    fn add(mut self, o: Force) -> Force {
        self += o;
        self
    }
}

/// A rigid-body (or composite) spatial inertia about a frame's origin, in that frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    pub mass: f64,
    /// First moment of mass, `mass * com`.
    pub h: Vec3,
    /// Rotational inertia about the frame origin (not the centre of mass).
    pub ibar: Mat3,
}

impl Default for Inertia {
    fn default() -> Self {
        Inertia {
            mass: 0.0,
            h: Vec3::zeros(),
            ibar: Mat3::zeros(),
        }
    }
}

impl Inertia {
    /// From mass, centre of mass and inertia about the centre of mass (parallel-axis shift).
    pub fn from_com(mass: f64, com: Vec3, i_com: Mat3) -> Inertia {
        Inertia {
            mass,
            h: com * mass,
            ibar: i_com + steiner(mass, &com),
        }
    }

    /// Inertia about the centre of mass, undoing the shift of [`Inertia::from_com`].
    pub fn com_inertia(&self) -> (Vec3, Mat3) {
        if self.mass <= 0.0 {
            return (Vec3::zeros(), self.ibar);
        }
        let com = self.h / self.mass;
        (com, self.ibar - steiner(self.mass, &com))
    }

    /// `I m`: the momentum of a body moving with `m`.
    pub fn apply(&self, m: &Motion) -> Force {
        Force {
            n: self.ibar * m.w + self.h.cross(&m.v),
            f: m.v * self.mass - self.h.cross(&m.w),
        }
    }

    /// The same body in frame A, where this frame has orientation `rot` (its coordinates to
    /// A's) and origin `org` (in A): Featherstone's X^T I X without forming X.
    pub fn expressed_in(&self, rot: &Mat3, org: &Vec3) -> Inertia {
        let y = rot * self.h;
        let r = org;
        let ry = r * y.transpose();
        let shift = Mat3::identity() * (2.0 * y.dot(r) + self.mass * r.norm_squared())
            - ry
            - ry.transpose()
            - r * r.transpose() * self.mass;
        Inertia {
            mass: self.mass,
            h: y + r * self.mass,
            ibar: rot * self.ibar * rot.transpose() + shift,
        }
    }
}

impl std::ops::AddAssign for Inertia {
    fn add_assign(&mut self, o: Inertia) {
        self.mass += o.mass;
        self.h += o.h;
        self.ibar += o.ibar;
    }
}

/// The parallel-axis term `m S(c)^T S(c) = m (|c|^2 1 - c c^T)` of eq. (71).
pub fn steiner(mass: f64, c: &Vec3) -> Mat3 {
    let s = skew(c);
    s.tr_mul(&s) * mass
}

/// `S(w)` of Section III.C: `S(w) x = w x x`.
pub fn skew(w: &Vec3) -> Mat3 {
    Mat3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

/// Rotation by `angle` about the unit `axis` (Rodrigues).
pub fn axis_angle(axis: &Vec3, angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    let k = skew(axis);
    Mat3::identity() + k * s + k * k * (1.0 - c)
}

pub fn vec3(a: [f64; 3]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

pub fn to_array(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}
