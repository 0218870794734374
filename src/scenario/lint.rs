//! Plausibility lints of a motor catalog: warnings, not errors.
//!
//! A catalog transcribed from print can be internally inconsistent without being invalid.
//! These lints compare each motor with physics and with its peers, so a slip in the source
//! (docs/model.md section 7) is visible before it steers the optimizer. They are generic: no
//! motor is singled out by index.

use std::fmt;

use super::types::{Catalog, ElectricalLimits, Motor};

/// Allowed relative gap between the torque constant implied by the flux linkage and the one
/// implied by the ratings. Datasheet ratings are rounded and partly thermal, so this is loose.
const TORQUE_CONSTANT_TOLERANCE: f64 = 0.25;
/// Allowed relative gap between printed K_e and lambda_af n_P sqrt(3): both describe the same
/// magnet flux, and the ABB motors agree to within 1 % (docs/model.md section 2).
const BACK_EMF_TOLERANCE: f64 = 0.05;
/// Plausible rated acceleration T_N / J_m of industrial servomotors, rad/s^2. Real motors of
/// 1-100 N m sit between about 1e3 (high-inertia) and 1e5 (low-inertia); the band allows a
/// decade of margin on each side, so only values no rotor could have are flagged.
const RATED_ACCELERATION_BAND: (f64, f64) = (1e2, 1e6);
/// Allowed factor between a motor's bulk density (mass / box volume) and the catalog median.
/// Servomotors of one construction differ little; a factor of 1.5 suggests a misprinted size or mass.
const DENSITY_FACTOR: f64 = 1.5;
/// Allowed relative gap between P_N and T_N omega_N, which should be the same quantity.
const RATED_POWER_TOLERANCE: f64 = 0.25;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum LintKind {
    /// Eq. (22) torque constant 1.5 n_P lambda_af against T_N / I_N.
    TorqueConstant,
    /// K_e against lambda_af.
    BackEmf,
    /// Rotor inertia against rated torque.
    RotorInertia,
    /// Mass per box volume against the catalog median.
    Density,
    /// P_N against T_N omega_N.
    RatedPower,
}

impl LintKind {
    pub fn label(self) -> &'static str {
        match self {
            LintKind::TorqueConstant => "torque constant",
            LintKind::BackEmf => "back-EMF constant",
            LintKind::RotorInertia => "rotor inertia",
            LintKind::Density => "density",
            LintKind::RatedPower => "rated power",
        }
    }
}

/// One lint finding about one motor.
#[derive(Debug, Clone, PartialEq)]
pub struct Warning {
    /// The paper's motor index.
    pub index: usize,
    pub id: String,
    pub kind: LintKind,
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "motor {} ({}): {}: {}",
            self.index,
            self.id,
            self.kind.label(),
            self.message
        )
    }
}

/// All lints of all motors, motor by motor. `electrical` supplies the current convention.
pub fn lint_catalog(catalog: &Catalog, electrical: &ElectricalLimits) -> Vec<Warning> {
    let median = median_density(&catalog.motors);
    let mut out = Vec::new();
    for m in &catalog.motors {
        let findings = [
            torque_constant(m, electrical.current_to_amplitude),
            back_emf(m),
            rotor_inertia(m),
            median.and_then(|d| density(m, d)),
            rated_power(m),
        ];
        let warn = |(kind, message)| Warning {
            index: m.index,
            id: m.id.clone(),
            kind,
            message,
        };
        out.extend(findings.into_iter().flatten().map(warn));
    }
    out
}

/// Signed relative deviation of `found` from `reference`, as "+12 %".
fn percent(found: f64, reference: f64) -> String {
    format!("{:+.0} %", 100.0 * (found / reference - 1.0))
}

/// True when the relative gap exceeds `tolerance` (or cannot be computed).
fn outside(found: f64, reference: f64, tolerance: f64) -> bool {
    let gap = (found / reference - 1.0).abs();
    gap.is_nan() || gap > tolerance
}

/// The model's torque is (3/2) n_P lambda_af i_q (eq. 22, i_d = 0) with |i_dq| an amplitude;
/// the ratings imply T_N / (c I_N), with c the catalog-to-amplitude factor.
fn torque_constant(m: &Motor, current_to_amplitude: f64) -> Option<(LintKind, String)> {
    let from_flux = 1.5 * f64::from(m.pole_pairs) * m.flux_linkage;
    let from_ratings = m.rated_torque / (current_to_amplitude * m.rated_current);
    outside(from_ratings, from_flux, TORQUE_CONSTANT_TOLERANCE).then(|| {
        let message = format!(
            "T_N/({current_to_amplitude:.3} I_N) = {from_ratings:.3} N m/A, but 1.5 n_P lambda_af = {from_flux:.3} N m/A ({}, beyond ±{:.0} %)",
            percent(from_ratings, from_flux),
            100.0 * TORQUE_CONSTANT_TOLERANCE
        );
        (LintKind::TorqueConstant, message)
    })
}

/// Line-line peak back-EMF per mechanical rad/s is sqrt(3) n_P lambda_af.
fn back_emf(m: &Motor) -> Option<(LintKind, String)> {
    let from_flux = 3f64.sqrt() * f64::from(m.pole_pairs) * m.flux_linkage;
    outside(m.back_emf_constant, from_flux, BACK_EMF_TOLERANCE).then(|| {
        let per_krpm = 1000.0 * std::f64::consts::TAU / 60.0;
        let message = format!(
            "K_e = {:.1} V/krpm printed, but lambda_af n_P sqrt(3) = {:.1} V/krpm ({}, beyond ±{:.0} %)",
            m.back_emf_constant * per_krpm,
            from_flux * per_krpm,
            percent(m.back_emf_constant, from_flux),
            100.0 * BACK_EMF_TOLERANCE
        );
        (LintKind::BackEmf, message)
    })
}

fn rotor_inertia(m: &Motor) -> Option<(LintKind, String)> {
    let acceleration = m.rated_torque / m.rotor_inertia;
    let (lo, hi) = RATED_ACCELERATION_BAND;
    (!(lo..=hi).contains(&acceleration)).then(|| {
        let message = format!(
            "J_m = {:.3e} kg m^2 gives T_N/J_m = {acceleration:.2e} rad/s^2, outside the {lo:.0e}..{hi:.0e} rad/s^2 of real servomotors (a unit slip?)",
            m.rotor_inertia
        );
        (LintKind::RotorInertia, message)
    })
}

fn bulk_density(m: &Motor) -> f64 {
    m.mass / m.size.iter().product::<f64>()
}

fn median_density(motors: &[Motor]) -> Option<f64> {
    let mut d: Vec<f64> = motors.iter().map(bulk_density).collect();
    d.sort_by(f64::total_cmp);
    let n = d.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(d[n / 2]),
        _ => Some(0.5 * (d[n / 2 - 1] + d[n / 2])),
    }
}

fn density(m: &Motor, median: f64) -> Option<(LintKind, String)> {
    let rho = bulk_density(m);
    let factor = rho / median;
    (!(1.0 / DENSITY_FACTOR..=DENSITY_FACTOR).contains(&factor)).then(|| {
        let [l, b, h] = m.size;
        let message = format!(
            "{} kg in {l} x {b} x {h} m is {rho:.0} kg/m^3, {factor:.2} x the catalog median {median:.0} kg/m^3 (outside 1/{DENSITY_FACTOR}..{DENSITY_FACTOR} x: size or mass misprinted?)",
            m.mass
        );
        (LintKind::Density, message)
    })
}

fn rated_power(m: &Motor) -> Option<(LintKind, String)> {
    let mechanical = m.rated_torque * m.rated_speed;
    outside(m.rated_power, mechanical, RATED_POWER_TOLERANCE).then(|| {
        let message = format!(
            "P_N = {:.2} kW printed, but T_N omega_N = {:.2} kW ({}, beyond ±{:.0} %)",
            m.rated_power / 1e3,
            mechanical / 1e3,
            percent(m.rated_power, mechanical),
            100.0 * RATED_POWER_TOLERANCE
        );
        (LintKind::RatedPower, message)
    })
}
