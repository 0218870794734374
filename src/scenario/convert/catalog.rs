//! Catalog file <-> SI.

use super::{H_PER_MH, RAD_S_PER_KRPM, RAD_S_PER_RPM, W_PER_KW};
use crate::scenario::checker::Checker;
use crate::scenario::file::{CatalogFile, CatalogHeader, MotorFile};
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
    let id_ok = !f.id.is_empty()
        && f.id
            .chars()
            .all(|ch| ch.is_ascii_lowercase() || ch.is_ascii_digit() || ch == '-');
    c.require(
        id_ok,
        &k("id"),
        "an id of [a-z0-9-] characters",
        format!("\"{}\"", f.id),
    );
    c.require(f.index >= 1, &k("index"), "a 1-based index", f.index);
    c.require(
        f.poles >= 2 && f.poles.is_multiple_of(2),
        &k("poles"),
        "an even number of poles >= 2",
        f.poles,
    );
    let size = [0, 1, 2].map(|i| c.positive(&format!("{key}.size_m[{i}]"), f.size_m[i], "m"));
    let (inductance_q, inductance_d) = inductances(f, key, c);
    Motor {
        id: f.id.clone(),
        index: f.index,
        brand: f.brand.clone(),
        model: f.model.clone(),
        rated_torque: c.positive(&k("rated_torque_nm"), f.rated_torque_nm, "N m"),
        max_torque: at_least_rated(
            c,
            &k("max_torque_nm"),
            f.max_torque_nm,
            f.rated_torque_nm,
            "N m",
        ),
        rated_speed: c.positive(&k("rated_speed_rpm"), f.rated_speed_rpm, "rpm") * RAD_S_PER_RPM,
        max_speed: at_least_rated(
            c,
            &k("max_speed_rpm"),
            f.max_speed_rpm,
            f.rated_speed_rpm,
            "rpm",
        ) * RAD_S_PER_RPM,
        rated_power: c.positive(&k("rated_power_kw"), f.rated_power_kw, "kW") * W_PER_KW,
        bus_voltage: c.positive(&k("bus_voltage_v"), f.bus_voltage_v, "V"),
        rated_current: c.positive(&k("rated_current_a"), f.rated_current_a, "A"),
        max_current: at_least_rated(
            c,
            &k("max_current_a"),
            f.max_current_a,
            f.rated_current_a,
            "A",
        ),
        rotor_inertia: c.positive(&k("rotor_inertia_kg_m2"), f.rotor_inertia_kg_m2, "kg m^2"),
        size,
        shaft_diameter: c.positive(&k("d_m_m"), f.d_m_m, "m"),
        mass: c.positive(&k("mass_kg"), f.mass_kg, "kg"),
        inductance_q,
        inductance_d,
        flux_linkage: c.positive(&k("flux_linkage_wb"), f.flux_linkage_wb, "Wb"),
        resistance: c.positive(&k("resistance_ohm"), f.resistance_ohm, "ohm"),
        pole_pairs: f.poles / 2,
        back_emf_constant: c.positive(&k("back_emf_v_per_krpm"), f.back_emf_v_per_krpm, "V/krpm")
            / RAD_S_PER_KRPM,
    }
}

/// A maximum rating must be positive and at least the continuous one.
fn at_least_rated(c: &mut Checker, key: &str, max: f64, rated: f64, unit: &str) -> f64 {
    c.require(
        max.is_finite() && max >= rated && max > 0.0,
        key,
        format!(">= the rated value {rated} {unit}"),
        max,
    );
    max
}

/// Either `inductance_qd_mh` (L_q = L_d) or both `inductance_q_mh` and `inductance_d_mh`; in H.
fn inductances(f: &MotorFile, key: &str, c: &mut Checker) -> (f64, f64) {
    let mut h = |name: &str, mh: f64| c.positive(&format!("{key}.{name}"), mh, "mH") * H_PER_MH;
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
