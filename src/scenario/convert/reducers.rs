//! Reducer catalog file -> SI, with validation and lints, and an actuator's reducer: fixed
//! (the scenario's table, as the paper has it) or chosen from the catalog by id or glob.

use super::RAD_S_PER_RPM;
use crate::scenario::checker::Checker;
use crate::scenario::file::{ReducerCatalogFile, ReducerEntryFile, ReducerFile};
use crate::scenario::ranges::{self as r, Plausible};
use crate::scenario::types::{CatalogReducer, Reducer, ReducerCatalog};

/// rad per arcmin.
const RAD_PER_ARCMIN: f64 = std::f64::consts::PI / (180.0 * 60.0);

/// Allowed factor between a reducer's torque density (rated output torque per kg) and the
/// catalog median. Strain-wave component sets and cycloidal RV gears of robot axes lie
/// within about 2x of each other (some 50-200 N m/kg rated); 3x flags a misprinted torque or
/// mass (a unit slip, a housing weighed without its bearing) without flagging a series.
const TORQUE_DENSITY_FACTOR: f64 = 3.0;

pub(crate) fn reducer_catalog_from_file(
    f: &ReducerCatalogFile,
    reference: &str,
    hash: String,
    c: &mut Checker,
) -> ReducerCatalog {
    c.non_empty("catalog.name", &f.catalog.name);
    c.require(
        !f.reducers.is_empty(),
        "reducers",
        "at least one reducer",
        "none",
    );
    let reducers: Vec<CatalogReducer> = f
        .reducers
        .iter()
        .enumerate()
        .map(|(i, e)| entry(e, &format!("reducers[{i}]"), c))
        .collect();
    c.unique(
        "reducers",
        ".id",
        f.reducers.iter().map(|e| &e.id),
        "reducer id",
    );
    torque_density_lint(&reducers, c);
    ReducerCatalog {
        reference: reference.to_string(),
        name: f.catalog.name.clone(),
        source: f.catalog.source.clone(),
        hash,
        reducers,
    }
}

fn entry(f: &ReducerEntryFile, key: &str, c: &mut Checker) -> CatalogReducer {
    let k = |name: &str| format!("{key}.{name}");
    super::catalog::catalog_id(c, &k("id"), &f.id, ".");
    let mut positive = |name: &str, x: f64, range: &Plausible| {
        let x = c.positive(&k(name), x, range.unit);
        checked(c, &k(name), x, range)
    };
    let ratio = positive("ratio", f.ratio, &r::RATIO);
    let rated_torque = positive(
        "rated_output_torque_nm",
        f.rated_output_torque_nm,
        &r::REDUCER_TORQUE,
    );
    let rated_speed = positive(
        "rated_input_speed_rpm",
        f.rated_input_speed_rpm,
        &r::REDUCER_SPEED,
    );
    let mass = positive("mass_kg", f.mass_kg, &r::REDUCER_MASS);
    let efficiency = efficiency_of(c, &k("efficiency"), f.efficiency);
    let backdrive = f.backdrive_efficiency.map_or(efficiency, |e| {
        efficiency_of(c, &k("backdrive_efficiency"), e)
    });
    let inertia = c.non_negative(&k("input_inertia_kg_m2"), f.input_inertia_kg_m2, "kg m^2");
    let stiffness = f
        .torsional_stiffness_nm_per_rad
        .map(|x| c.positive(&k("torsional_stiffness_nm_per_rad"), x, "N m/rad"));
    let lost_motion = f
        .lost_motion_arcmin
        .map(|x| c.non_negative(&k("lost_motion_arcmin"), x, "arcmin") * RAD_PER_ARCMIN);
    CatalogReducer {
        id: f.id.clone(),
        brand: f.brand.clone(),
        model: f.model.clone(),
        ratio,
        efficiency,
        backdrive_efficiency: backdrive,
        input_inertia: checked(c, &k("input_inertia_kg_m2"), inertia, &r::REDUCER_INERTIA),
        rated_output_torque: rated_torque,
        peak_output_torque: at_least(
            c,
            &k("peak_output_torque_nm"),
            f.peak_output_torque_nm,
            rated_torque,
            &r::REDUCER_TORQUE,
        ),
        rated_input_speed: rated_speed * RAD_S_PER_RPM,
        max_input_speed: at_least(
            c,
            &k("max_input_speed_rpm"),
            f.max_input_speed_rpm,
            rated_speed,
            &r::REDUCER_SPEED,
        ) * RAD_S_PER_RPM,
        mass,
        torsional_stiffness: stiffness,
        lost_motion,
    }
}

/// eta in (0, 1], and plausible.
fn efficiency_of(c: &mut Checker, key: &str, x: f64) -> f64 {
    let x = c.between(key, x, 0.0, 1.0, true);
    checked(c, key, x, &r::EFFICIENCY)
}

/// A maximum rating: at least the rated one, and plausible.
fn at_least(c: &mut Checker, key: &str, max: f64, rated: f64, range: &Plausible) -> f64 {
    c.require(
        max.is_finite() && max >= rated && max > 0.0,
        key,
        format!(">= the rated value {rated} {}", range.unit),
        max,
    );
    c.plausible(key, max, range)
}

fn checked(c: &mut Checker, key: &str, x: f64, range: &Plausible) -> f64 {
    if !c.failed(key) {
        c.finite(key, x);
    }
    c.plausible(key, x, range)
}

/// Rated output torque per kg against the catalog median: a warning at `mass_kg`.
fn torque_density_lint(reducers: &[CatalogReducer], c: &mut Checker) {
    let density = |r: &CatalogReducer| r.rated_output_torque / r.mass;
    let mut all: Vec<f64> = reducers
        .iter()
        .map(density)
        .filter(|d| d.is_finite())
        .collect();
    if all.len() < 3 {
        return; // too few peers to have a norm
    }
    all.sort_by(f64::total_cmp);
    let median = all[all.len() / 2];
    for (i, red) in reducers.iter().enumerate() {
        let factor = density(red) / median;
        if factor.is_finite()
            && !(1.0 / TORQUE_DENSITY_FACTOR..=TORQUE_DENSITY_FACTOR).contains(&factor)
        {
            let message = format!(
                "torque density: {} N m rated in {} kg is {:.0} N m/kg, {factor:.2} x the catalog median {median:.0} N m/kg (outside 1/{TORQUE_DENSITY_FACTOR}..{TORQUE_DENSITY_FACTOR} x: torque or mass misprinted?)",
                red.rated_output_torque,
                red.mass,
                density(red)
            );
            c.warn(&format!("reducers[{i}].mass_kg"), message);
        }
    }
}

/// Whether `id` matches `pattern`, where `*` is any run of characters and `?` any one.
pub fn glob_matches(pattern: &str, id: &str) -> bool {
    let (p, s): (Vec<char>, Vec<char>) = (pattern.chars().collect(), id.chars().collect());
    // classic two-pointer match with backtracking to the last star
    let (mut i, mut j, mut star, mut mark) = (0, 0, None, 0);
    while j < s.len() {
        if i < p.len() && (p[i] == '?' || p[i] == s[j]) {
            i += 1;
            j += 1;
        } else if i < p.len() && p[i] == '*' {
            star = Some(i);
            mark = j;
            i += 1;
        } else if let Some(st) = star {
            i = st + 1;
            mark += 1;
            j = mark;
        } else {
            return false;
        }
    }
    p[i..].iter().all(|&ch| ch == '*')
}

/// Catalog positions (ascending, each once) that `patterns` name; every pattern must match
/// something, reported at `key[i]`.
pub(crate) fn choices(
    patterns: &[String],
    catalog: Option<&ReducerCatalog>,
    key: &str,
    c: &mut Checker,
) -> Vec<usize> {
    if patterns.is_empty() {
        return Vec::new();
    }
    let Some(cat) = catalog else {
        c.fail(
            key,
            "a scenario.reducer_catalog to choose from",
            "no reducer catalog",
        );
        return Vec::new();
    };
    let mut out = Vec::new();
    for (i, p) in patterns.iter().enumerate() {
        let found: Vec<usize> = (0..cat.reducers.len())
            .filter(|&k| glob_matches(p, &cat.reducers[k].id))
            .collect();
        c.require(
            !found.is_empty(),
            &format!("{key}[{i}]"),
            format!("an id or glob of reducer catalog \"{}\"", cat.name),
            format!("\"{p}\", which matches none"),
        );
        out.extend(found);
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// The fixed reducer of an actuator's `reducer` table, or, with `choices`, its friction
/// coefficients and the first choice's ratings (a placeholder: the design picks the real one,
/// [`chosen`]).
pub(crate) fn actuator_reducer(
    f: &ReducerFile,
    key: &str,
    choices: &[usize],
    catalog: Option<&ReducerCatalog>,
    c: &mut Checker,
) -> Reducer {
    let k = |name: &str| format!("{key}.{name}");
    let friction = |name: &str, x: f64, c: &mut Checker| {
        let x = c.non_negative(&k(name), x, "N m s/rad");
        checked(c, &k(name), x, &r::VISCOUS_FRICTION)
    };
    // the catalog never supplies frictions: they come from the entry or [actuator_defaults]
    let given = |name: &str, v: Option<f64>, c: &mut Checker| {
        let x = super::robot::given(v, &k(name), 0.0, c);
        friction(name, x, c)
    };
    let viscous = given(
        "viscous_friction_nm_s_per_rad",
        f.viscous_friction_nm_s_per_rad,
        c,
    );
    let motor_viscous = given(
        "motor_viscous_friction_nm_s_per_rad",
        f.motor_viscous_friction_nm_s_per_rad,
        c,
    );
    let supplied = [
        ("ratio", f.ratio),
        ("efficiency", f.efficiency),
        ("inertia_kg_m2", f.inertia_kg_m2),
        ("max_output_torque_nm", f.max_output_torque_nm),
        ("max_input_speed_rpm", f.max_input_speed_rpm),
    ];
    if let (Some(&first), Some(cat)) = (choices.first(), catalog) {
        for (name, v) in supplied {
            if let Some(v) = v {
                c.fail(
                    &k(name),
                    "no value: with `reducers` the reducer catalog supplies it",
                    v,
                );
            }
        }
        return chosen(&cat.reducers[first], viscous, motor_viscous);
    }
    let mut need = |name: &str, v: Option<f64>| {
        if v.is_none() {
            c.fail(
                &k(name),
                "a value here or in [actuator_defaults] for a fixed reducer (or list `reducers`)",
                "none",
            );
        }
        v.unwrap_or(f64::NAN)
    };
    let [ratio, eff, inertia, torque, speed] = supplied.map(|(n, v)| need(n, v));
    let ratio = checked_if(c, &k("ratio"), ratio, |c, x| {
        let x = c.positive(&k("ratio"), x, "(motor turns per output turn)");
        checked(c, &k("ratio"), x, &r::RATIO)
    });
    let efficiency = checked_if(c, &k("efficiency"), eff, |c, x| {
        efficiency_of(c, &k("efficiency"), x)
    });
    let inertia = checked_if(c, &k("inertia_kg_m2"), inertia, |c, x| {
        let x = c.non_negative(&k("inertia_kg_m2"), x, "kg m^2");
        checked(c, &k("inertia_kg_m2"), x, &r::REDUCER_INERTIA)
    });
    let torque = checked_if(c, &k("max_output_torque_nm"), torque, |c, x| {
        let x = c.positive(&k("max_output_torque_nm"), x, "N m");
        checked(c, &k("max_output_torque_nm"), x, &r::REDUCER_TORQUE)
    });
    let speed = checked_if(c, &k("max_input_speed_rpm"), speed, |c, x| {
        let x = c.positive(&k("max_input_speed_rpm"), x, "rpm");
        checked(c, &k("max_input_speed_rpm"), x, &r::REDUCER_SPEED)
    });
    Reducer {
        ratio,
        efficiency,
        inertia,
        viscous_friction: viscous,
        motor_viscous_friction: motor_viscous,
        max_output_torque: torque,
        max_input_speed: speed * RAD_S_PER_RPM,
        rated_output_torque: None,
    }
}

/// Runs `check` unless the key already failed (a missing value).
fn checked_if(
    c: &mut Checker,
    key: &str,
    x: f64,
    check: impl FnOnce(&mut Checker, f64) -> f64,
) -> f64 {
    if c.failed(key) {
        x
    } else {
        check(c, x)
    }
}

/// The powertrain reducer of catalog entry `r` with the scenario's friction coefficients:
/// (64) checks the peak (momentary) output torque, (65) the maximum input speed, and the
/// rated output torque bounds the cycle's RMS output torque.
pub fn chosen(r: &CatalogReducer, viscous: f64, motor_viscous: f64) -> Reducer {
    Reducer {
        ratio: r.ratio,
        efficiency: r.efficiency,
        inertia: r.input_inertia,
        viscous_friction: viscous,
        motor_viscous_friction: motor_viscous,
        max_output_torque: r.peak_output_torque,
        max_input_speed: r.max_input_speed,
        rated_output_torque: Some(r.rated_output_torque),
    }
}

#[cfg(test)]
mod tests {
    use super::glob_matches;

    #[test]
    fn globs() {
        assert!(glob_matches("rv-*", "rv-80e-121"));
        assert!(glob_matches("*-121", "rv-80e-121"));
        assert!(glob_matches("rv-??e-*", "rv-80e-121"));
        assert!(!glob_matches("rv-?e-*", "rv-80e-121"));
        assert!(glob_matches("exact", "exact"));
        assert!(!glob_matches("exact", "exactly"));
        assert!(glob_matches("*", ""));
        assert!(glob_matches("a*b*c", "axxbyyc"));
        assert!(!glob_matches("a*b*c", "axxbyy"));
    }
}
