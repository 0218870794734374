//! Plausible ranges of the physical values of a scenario and a catalog, in the files' units.
//!
//! A value can be finite, positive and still absurd: a friction of 10^15 N m s/rad or a flux
//! linkage of 4.3 10^9 Wb passes every structural rule, then makes the closed loop so stiff that
//! one simulation runs for minutes to its step budget and reports meaningless numbers. Each range
//! below brackets what any machine in servopt's domain can have (industrial-robot axes driven by
//! AC servomotors of some 50 W to 100 kW), with at least a decade to spare past the largest real
//! one; outside it `check` refuses the value. The narrower `usual` band is what real hardware
//! shows; outside it `check` warns (a unit slip, a misplaced decimal point) but accepts it.
//!
//! Lengths, angles and masses are bounded where a larger value would only express a different
//! machine; values whose size governs the stiffness of the equations (friction, inductance,
//! flux linkage, resistance, tolerances) are bounded where the integrator would stop being
//! practical, which the comments give.

/// A closed range `[lo, hi]` (an error outside) and a `usual` band inside it (a warning outside).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plausible {
    pub lo: f64,
    pub hi: f64,
    pub usual: (f64, f64),
    /// The file's unit, as in the key's suffix ("kg", "N m s/rad"); empty for pure numbers.
    pub unit: &'static str,
    /// What the value is, for the message ("a robot link's mass").
    pub what: &'static str,
}

const fn range(
    lo: f64,
    hi: f64,
    usual: (f64, f64),
    unit: &'static str,
    what: &'static str,
) -> Plausible {
    Plausible {
        lo,
        hi,
        usual,
        unit,
        what,
    }
}

// --- robot ---

/// The heaviest link of the largest industrial robots (payloads of 2.3 t) is a few tonnes.
pub const LINK_MASS: Plausible = range(1e-6, 1e4, (1e-3, 5e3), "kg", "a robot link's mass");
/// A principal moment of 10^4 kg at 3 m is 10^5 kg m^2; the shipped links stay below 350.
pub const LINK_INERTIA: Plausible =
    range(0.0, 1e5, (0.0, 1e4), "kg m^2", "a link's moment of inertia");
/// Positions within a robot (joint origins, centres of mass, mounts, P1 and P2): the reach of
/// the largest arms is under 5 m.
pub const LENGTH: Plausible = range(
    -100.0,
    100.0,
    (-20.0, 20.0),
    "m",
    "a position in a robot cell",
);
/// Joint frame angles, coupling offsets, IK seeds: anything beyond a few turns is a slip
/// (degrees given as radians).
pub const ANGLE: Plausible = range(-100.0, 100.0, (-7.0, 7.0), "rad", "an angle");
/// Entries of Psi (eqs. 7-10): linkage ratios are of order 1.
pub const COUPLING: Plausible = range(-1e3, 1e3, (-10.0, 10.0), "", "a coupling coefficient");
/// Gravity components: 9.81 on Earth; 100 m/s^2 is past any test rig.
pub const GRAVITY: Plausible = range(-100.0, 100.0, (-20.0, 20.0), "m/s^2", "gravity");

// --- powertrain ---

/// Robot reducers run 30-200:1 (harmonic, cycloidal); belts and speed-up stages go below 1.
pub const RATIO: Plausible = range(1e-2, 1e4, (1.0, 500.0), "", "a reducer ratio");
/// Worm gears (~0.3) are the least efficient reducers a robot axis would use.
pub const EFFICIENCY: Plausible = range(0.01, 1.0, (0.3, 1.0), "", "a reducer efficiency");
/// Reflected reducer inertia at the motor side: of the order of a rotor's, 10^-5..10^-2.
pub const REDUCER_INERTIA: Plausible = range(
    0.0,
    10.0,
    (0.0, 0.1),
    "kg m^2",
    "a reducer's inertia at the motor side",
);
/// Viscous friction at the motor side: 0.1 N m s/rad is already 30 N m of drag at 3000 rpm,
/// more than the rated torque of most servomotors; 10 would stall any of them.
pub const VISCOUS_FRICTION: Plausible = range(
    0.0,
    10.0,
    (0.0, 0.1),
    "N m s/rad",
    "a viscous friction at the motor side",
);
/// Momentary output torque of robot reducers: up to ~10^4 N m (RV-1000 class ~ 2.5e4).
pub const REDUCER_TORQUE: Plausible = range(
    1e-3,
    1e6,
    (1.0, 1e5),
    "N m",
    "a reducer's output torque limit",
);
/// Input speeds of reducers: servomotors turn below 10^4 rpm.
pub const REDUCER_SPEED: Plausible = range(
    1.0,
    1e5,
    (100.0, 2e4),
    "rpm",
    "a reducer's input speed limit",
);
/// A robot reducer's mass: strain-wave component sets of small axes weigh 0.1 kg, the
/// largest cycloidal gears of heavy-payload robots some 100 kg.
pub const REDUCER_MASS: Plausible = range(1e-3, 1e4, (0.05, 500.0), "kg", "a reducer's mass");

// --- task, search, simulation ---

/// Task durations: a point-to-point motion of a robot takes a fraction of a second to minutes.
/// Below 1 ms no axis moves; past 10^4 s (~3 h) one simulation costs minutes of wall time.
pub const TASK_TIME: Plausible = range(1e-3, 1e4, (1e-2, 1e3), "s", "a task time");
/// Time-series sampling: the current loops of servo drives run at 8-32 kHz, so 10 us already
/// resolves them; finer sampling only multiplies the file (see `crate::scenario` limits).
pub const OUTPUT_INTERVAL: Plausible = range(1e-5, 1e4, (1e-4, 1.0), "s", "a sample interval");
/// Upper bound of a controller gain: past 10^9 (V/A, V/(A s), 1/s, 1/s^2) the loops' time
/// constants fall below a nanosecond.
pub const GAIN: Plausible = range(0.0, 1e9, (0.0, 1e6), "", "a controller gain bound");
/// SBX and polynomial-mutation indices: Deb's usual choices are 5-100.
pub const DISTRIBUTION_INDEX: Plausible = range(0.0, 1e3, (0.0, 200.0), "", "a distribution index");
/// Relative tolerances: below 10^-13 no double-precision integrator can deliver, above 10^-2
/// results are not worth the name.
pub const RTOL: Plausible = range(1e-13, 0.5, (1e-12, 1e-2), "", "a relative tolerance");
/// A run is called diverged past this multiple of a motor's limits.
pub const DIVERGENCE_FACTOR: Plausible = range(1.0, 1e6, (1.0, 1e4), "", "a divergence factor");
/// A step budget of 10^7 steps already costs about a minute for one run.
pub const STEP_BUDGET: Plausible = range(100.0, 1e7, (100.0, 1e6), "steps", "a step budget");
/// Plant mismatch factors for robustness studies: a payload or friction 10 times the nominal
/// is already a different machine.
pub const PLANT_SCALE: Plausible = range(0.0, 100.0, (0.0, 10.0), "", "a plant mismatch factor");

// --- catalog motors (AC servomotors of ~50 W to ~100 kW) ---

pub const MOTOR_TORQUE: Plausible = range(1e-3, 1e4, (0.1, 2e3), "N m", "a servomotor torque");
pub const MOTOR_SPEED: Plausible = range(1.0, 1e5, (100.0, 2e4), "rpm", "a servomotor speed");
pub const MOTOR_POWER: Plausible =
    range(1e-4, 1e3, (1e-2, 200.0), "kW", "a servomotor's rated power");
/// Servo drives run from 24 V to 800 V buses; medium-voltage drives reach a few kV.
pub const BUS_VOLTAGE: Plausible = range(1.0, 1e4, (12.0, 1e3), "V", "a bus voltage");
pub const MOTOR_CURRENT: Plausible = range(1e-3, 1e4, (0.1, 1e3), "A", "a servomotor current");
/// Rotor inertias of servomotors span 10^-6 (100 W) to 10^-1 kg m^2 (large 100 kW machines).
pub const ROTOR_INERTIA: Plausible = range(1e-9, 10.0, (1e-7, 1.0), "kg m^2", "a rotor inertia");
/// Frameless kits are thinner than housed motors (stacks of 18-19 mm in the shipped cobot
/// catalog), so the usual range starts at 1 cm.
pub const MOTOR_SIZE: Plausible = range(1e-3, 5.0, (0.01, 2.0), "m", "a servomotor dimension");
pub const SHAFT_DIAMETER: Plausible = range(1e-4, 1.0, (3e-3, 0.2), "m", "a shaft diameter");
pub const MOTOR_MASS: Plausible = range(1e-3, 1e4, (0.1, 1e3), "kg", "a servomotor's mass");
/// Phase inductances of servomotors: 0.05-500 mH; below 1 uH the current loop's time constant
/// L/R falls under a microsecond.
pub const INDUCTANCE: Plausible = range(1e-3, 1e4, (0.05, 500.0), "mH", "a phase inductance");
/// Magnet flux linkage lambda_af: 10^-3 (small motors) to ~1 Wb (large torque motors).
pub const FLUX_LINKAGE: Plausible = range(1e-4, 10.0, (1e-3, 2.0), "Wb", "a flux linkage");
pub const RESISTANCE: Plausible = range(1e-4, 1e3, (1e-3, 100.0), "ohm", "a phase resistance");
pub const BACK_EMF: Plausible = range(1e-2, 1e4, (1.0, 2e3), "V/krpm", "a back-EMF constant");
/// Pole counts of servomotors: 4 to ~50; torque motors reach a few hundred.
pub const POLES: Plausible = range(2.0, 256.0, (2.0, 64.0), "", "a number of poles");

/// A number as a reader wants it: plain for ordinary sizes, scientific past them.
pub fn num(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-3..1e6).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

impl Plausible {
    /// Whether `x` lies in the range; NaN does not.
    pub fn contains(&self, x: f64) -> bool {
        x >= self.lo && x <= self.hi
    }

    pub fn usual_contains(&self, x: f64) -> bool {
        x >= self.usual.0 && x <= self.usual.1
    }

    fn unit_suffix(&self) -> String {
        if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        }
    }

    /// "a value in [1e-4, 10] Wb (a flux linkage)".
    pub fn expected(&self) -> String {
        format!(
            "a value in [{}, {}]{} ({})",
            num(self.lo),
            num(self.hi),
            self.unit_suffix(),
            self.what
        )
    }

    /// The warning for a value outside the usual band.
    pub fn unusual(&self, x: f64) -> String {
        format!(
            "{}{} is outside the usual {}..{}{} of {}: check the value and its unit",
            num(x),
            self.unit_suffix(),
            num(self.usual.0),
            num(self.usual.1),
            self.unit_suffix(),
            self.what
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prints_large_and_small_numbers_in_scientific_notation() {
        assert_eq!(num(1e308), "1e308");
        assert_eq!(num(2.5e-7), "2.5e-7");
        assert_eq!(num(8.0), "8");
        assert_eq!(num(-0.25), "-0.25");
    }

    #[test]
    fn usual_bands_lie_inside_their_ranges() {
        let all = [
            LINK_MASS,
            LINK_INERTIA,
            LENGTH,
            ANGLE,
            COUPLING,
            GRAVITY,
            RATIO,
            EFFICIENCY,
            REDUCER_INERTIA,
            VISCOUS_FRICTION,
            REDUCER_TORQUE,
            REDUCER_SPEED,
            REDUCER_MASS,
            TASK_TIME,
            OUTPUT_INTERVAL,
            GAIN,
            DISTRIBUTION_INDEX,
            RTOL,
            DIVERGENCE_FACTOR,
            STEP_BUDGET,
            PLANT_SCALE,
            MOTOR_TORQUE,
            MOTOR_SPEED,
            MOTOR_POWER,
            BUS_VOLTAGE,
            MOTOR_CURRENT,
            ROTOR_INERTIA,
            MOTOR_SIZE,
            SHAFT_DIAMETER,
            MOTOR_MASS,
            INDUCTANCE,
            FLUX_LINKAGE,
            RESISTANCE,
            BACK_EMF,
            POLES,
        ];
        for r in all {
            assert!(
                r.lo <= r.usual.0 && r.usual.0 < r.usual.1 && r.usual.1 <= r.hi,
                "{r:?}"
            );
        }
    }
}
