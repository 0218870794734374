//! Catalog file <-> SI.

use super::{H_PER_MH, RAD_S_PER_KRPM, RAD_S_PER_RPM, W_PER_KW};
use crate::scenario::checker::Checker;
use crate::scenario::file::{CatalogFile, CatalogHeader, MotorFile};
use crate::scenario::ranges::{self as r, Plausible};
use crate::scenario::types::{Catalog, Motor};

pub(crate) fn catalog_from_file(f: &CatalogFile, hash: String, c: &mut Checker) -> Catalog {
    c.non_empty("catalog.name", &f.catalog.name);
    c.require(!f.motors.is_empty(), "motors", "at least one motor", "none");
    let motors = f
        .motors
        .iter()
        .enumerate()
        .map(|(i, m)| motor(m, &format!("motors[{i}]"), c))
        .collect();
    c.unique("motors", ".id", f.motors.iter().map(|m| &m.id), "motor id");
    c.unique(
        "motors",
        ".index",
        f.motors.iter().map(|m| m.index),
        "motor index",
    );
    Catalog {
        name: f.catalog.name.clone(),
        source: f.catalog.source.clone(),
        hash,
        motors,
    }
}

fn motor(f: &MotorFile, key: &str, c: &mut Checker) -> Motor {
    let k = |name: &str| format!("{key}.{name}");
    catalog_id(c, &k("id"), &f.id, "");
    c.require(f.index >= 1, &k("index"), "a 1-based index", f.index);
    let poles_ok = c.require(
        f.poles >= 2 && f.poles.is_multiple_of(2),
        &k("poles"),
        "an even number of poles >= 2",
        f.poles,
    );
    if poles_ok {
        c.plausible(&k("poles"), f64::from(f.poles), &r::POLES);
    }
    let size = [0, 1, 2].map(|i| {
        let key = format!("{key}.size_m[{i}]");
        let x = c.positive(&key, f.size_m[i], "m");
        c.plausible(&key, x, &r::MOTOR_SIZE)
    });
    let (inductance_q, inductance_d) = inductances(f, key, c);
    let mut positive = |name: &str, x: f64, range: &Plausible| {
        let x = c.positive(&k(name), x, range.unit);
        c.plausible(&k(name), x, range)
    };
    let rated_torque = positive("rated_torque_nm", f.rated_torque_nm, &r::MOTOR_TORQUE);
    let rated_speed = positive("rated_speed_rpm", f.rated_speed_rpm, &r::MOTOR_SPEED);
    let rated_power = positive("rated_power_kw", f.rated_power_kw, &r::MOTOR_POWER);
    let bus_voltage = positive("bus_voltage_v", f.bus_voltage_v, &r::BUS_VOLTAGE);
    let rated_current = positive("rated_current_a", f.rated_current_a, &r::MOTOR_CURRENT);
    let rotor_inertia = positive(
        "rotor_inertia_kg_m2",
        f.rotor_inertia_kg_m2,
        &r::ROTOR_INERTIA,
    );
    let shaft_diameter = positive("d_m_m", f.d_m_m, &r::SHAFT_DIAMETER);
    let mass = positive("mass_kg", f.mass_kg, &r::MOTOR_MASS);
    let flux_linkage = positive("flux_linkage_wb", f.flux_linkage_wb, &r::FLUX_LINKAGE);
    let resistance = positive("resistance_ohm", f.resistance_ohm, &r::RESISTANCE);
    let back_emf = positive("back_emf_v_per_krpm", f.back_emf_v_per_krpm, &r::BACK_EMF);
    Motor {
        id: f.id.clone(),
        index: f.index,
        brand: f.brand.clone(),
        model: f.model.clone(),
        rated_torque,
        max_torque: at_least_rated(
            c,
            &k("max_torque_nm"),
            f.max_torque_nm,
            rated_torque,
            &r::MOTOR_TORQUE,
        ),
        rated_speed: rated_speed * RAD_S_PER_RPM,
        max_speed: at_least_rated(
            c,
            &k("max_speed_rpm"),
            f.max_speed_rpm,
            rated_speed,
            &r::MOTOR_SPEED,
        ) * RAD_S_PER_RPM,
        rated_power: rated_power * W_PER_KW,
        bus_voltage,
        rated_current,
        max_current: at_least_rated(
            c,
            &k("max_current_a"),
            f.max_current_a,
            rated_current,
            &r::MOTOR_CURRENT,
        ),
        rotor_inertia,
        size,
        shaft_diameter,
        mass,
        inductance_q,
        inductance_d,
        flux_linkage,
        resistance,
        pole_pairs: f.poles / 2,
        back_emf_constant: back_emf / RAD_S_PER_KRPM,
    }
}

/// A maximum rating must be positive, at least the continuous one and plausible.
fn at_least_rated(c: &mut Checker, key: &str, max: f64, rated: f64, range: &Plausible) -> f64 {
    c.require(
        max.is_finite() && max >= rated && max > 0.0,
        key,
        format!(">= the rated value {rated} {}", range.unit),
        max,
    );
    c.plausible(key, max, range)
}

/// Either `inductance_qd_mh` (L_q = L_d) or both `inductance_q_mh` and `inductance_d_mh`; in H.
fn inductances(f: &MotorFile, key: &str, c: &mut Checker) -> (f64, f64) {
    let mut h = |name: &str, mh: f64| {
        let key = format!("{key}.{name}");
        let mh = c.positive(&key, mh, "mH");
        c.plausible(&key, mh, &r::INDUCTANCE) * H_PER_MH
    };
    match (f.inductance_qd_mh, f.inductance_q_mh, f.inductance_d_mh) {
        (Some(qd), None, None) => {
            let l = h("inductance_qd_mh", qd);
            (l, l)
        }
        (None, Some(q), Some(d)) => (h("inductance_q_mh", q), h("inductance_d_mh", d)),
        _ => {
            let expected = "either inductance_qd_mh or both inductance_q_mh and inductance_d_mh";
            c.fail(
                &format!("{key}.inductance_qd_mh"),
                expected,
                "another combination",
            );
            (0.0, 0.0)
        }
    }
}

/// SI -> file types for a catalog, the inverse of `catalog_from_file`.
pub fn catalog_to_file(c: &Catalog) -> CatalogFile {
    CatalogFile {
        catalog: CatalogHeader {
            name: c.name.clone(),
            source: c.source.clone(),
        },
        motors: c.motors.iter().map(motor_to_file).collect(),
    }
}

fn motor_to_file(m: &Motor) -> MotorFile {
    let mh = |h: f64| h / H_PER_MH;
    let same = m.inductance_q == m.inductance_d;
    MotorFile {
        id: m.id.clone(),
        index: m.index,
        brand: m.brand.clone(),
        model: m.model.clone(),
        rated_torque_nm: m.rated_torque,
        max_torque_nm: m.max_torque,
        rated_speed_rpm: m.rated_speed / RAD_S_PER_RPM,
        max_speed_rpm: m.max_speed / RAD_S_PER_RPM,
        rated_power_kw: m.rated_power / W_PER_KW,
        bus_voltage_v: m.bus_voltage,
        rated_current_a: m.rated_current,
        max_current_a: m.max_current,
        rotor_inertia_kg_m2: m.rotor_inertia,
        size_m: m.size,
        d_m_m: m.shaft_diameter,
        mass_kg: m.mass,
        inductance_qd_mh: same.then(|| mh(m.inductance_q)),
        inductance_q_mh: (!same).then(|| mh(m.inductance_q)),
        inductance_d_mh: (!same).then(|| mh(m.inductance_d)),
        flux_linkage_wb: m.flux_linkage,
        resistance_ohm: m.resistance,
        poles: m.pole_pairs * 2,
        back_emf_v_per_krpm: m.back_emf_constant * RAD_S_PER_KRPM,
    }
}

/// A catalog entry's id: lowercase letters, digits, `-`, and the characters of `extra`.
pub(super) fn catalog_id(c: &mut Checker, key: &str, id: &str, extra: &str) {
    let ok = !id.is_empty()
        && id.chars().all(|ch| {
            ch.is_ascii_lowercase() || ch.is_ascii_digit() || ch == '-' || extra.contains(ch)
        });
    c.require(
        ok,
        key,
        format!("an id of [a-z0-9{extra}-] characters"),
        format!("\"{id}\""),
    );
}
