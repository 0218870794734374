//! Mounted motor bodies and how they change a link's inertial parameters (eqs. 69-72).

use crate::scenario::{Inertial, Motor, MotorBody, Mount};

use super::error::ModelError;
use super::spatial::{mat3, steiner, to_array, to_rows, vec3, Mat3, Vec3};

/// The body of `motor` riding at `mount`, as `(link, inertial)` in that link's frame.
///
/// A box has its length along the mount axis, its height along the link's z axis made
/// perpendicular to the mount axis (the link's x axis when the mount axis is along z) and its
/// base across both. A cylinder has the catalog length and a diameter equal to the mean of base
/// and height, so its orientation about the axis does not matter.
pub fn motor_inertial(
    motor: &Motor,
    mount: &Mount,
    body: MotorBody,
) -> Result<(usize, Inertial), ModelError> {
    let fail = |reason| {
        Err(ModelError::Motor {
            motor: motor.id.clone(),
            reason,
            mass: motor.mass,
            size: motor.size,
        })
    };
    if !motor.mass.is_finite() || motor.mass < 0.0 {
        return fail("mass must be finite and non-negative");
    }
    if motor.size.iter().any(|s| !s.is_finite() || *s <= 0.0) {
        return fail("size must be finite and positive");
    }
    if mount.position.iter().any(|x| !x.is_finite()) {
        return fail("mount position is not finite");
    }
    let axis = vec3(mount.axis);
    let norm = axis.norm();
    if !norm.is_finite() || (norm - 1.0).abs() > 1e-6 {
        return Err(ModelError::MountAxis {
            motor: motor.id.clone(),
            axis: mount.axis,
            norm,
        });
    }
    let axis = axis / norm;
    let [length, base, height] = motor.size;
    let m = motor.mass;
    let inertia = match body {
        MotorBody::Box => {
            let frame = box_frame(&axis);
            let principal = Mat3::from_diagonal(&Vec3::new(
                base * base + height * height,
                length * length + height * height,
                length * length + base * base,
            )) * (m / 12.0);
            frame * principal * frame.transpose()
        }
        MotorBody::Cylinder => {
            let r = 0.25 * (base + height);
            let axial = 0.5 * m * r * r;
            let transverse = m * (3.0 * r * r + length * length) / 12.0;
            Mat3::identity() * transverse + axis * axis.transpose() * (axial - transverse)
        }
    };
    Ok((
        mount.link,
        Inertial {
            mass: m,
            com: mount.position,
            inertia: to_rows(&inertia),
        },
    ))
}

/// Columns: length (the mount axis), base, height directions of a box motor.
fn box_frame(axis: &Vec3) -> Mat3 {
    let reference = if axis.z.abs() < 1.0 - 1e-9 {
        Vec3::z()
    } else {
        Vec3::x()
    };
    let height = (reference - axis * axis.dot(&reference)).normalize();
    let base = height.cross(axis);
    Mat3::from_columns(&[*axis, base, height])
}

/// One body equivalent to `parts` (all in the same link frame): total mass (69), combined
/// centre of mass (70) and inertia about it by Steiner's theorem (71) with r_ij of (72).
/// A massless total keeps the summed rotational inertias and a zero centre.
pub fn combine_inertials(parts: &[Inertial]) -> Inertial {
    let mass: f64 = parts.iter().map(|p| p.mass).sum();
    let moment: Vec3 = parts.iter().map(|p| vec3(p.com) * p.mass).sum();
    let com = if mass > 0.0 {
        moment / mass
    } else {
        Vec3::zeros()
    };
    let inertia: Mat3 = parts
        .iter()
        .map(|p| mat3(p.inertia) + steiner(p.mass, &(vec3(p.com) - com)))
        .sum();
    Inertial {
        mass,
        com: to_array(&com),
        inertia: to_rows(&inertia),
    }
}
