//! Validation rules, each recording "expected ..., found ..." against a key path.
//!
//! Conversion keeps going after a failed rule so that one run reports every problem; the
//! collected [`Pending`] issues are located in the source text afterwards (`locate`).

use std::fmt::{Debug, Display};

use nalgebra::Matrix3;

use super::locate::Pending;
use super::ranges::{num, Plausible};

/// Relative asymmetry tolerated in an inertia tensor (the paper prints symmetric tensors).
const SYMMETRY_TOLERANCE: f64 = 1e-9;
/// Relative slack on positive semi-definiteness and the triangle inequalities: the paper's
/// tensors (82)-(89) are rounded to four decimals.
const INERTIA_TOLERANCE: f64 = 1e-6;

#[derive(Debug, Default)]
pub(crate) struct Checker {
    pending: Vec<Pending>,
    /// Values that pass but lie outside the usual band of their [`Plausible`] range.
    warnings: Vec<Pending>,
}

impl Checker {
    #[cfg(test)]
    pub fn into_pending(self) -> Vec<Pending> {
        self.pending
    }

    /// Whether a rule already failed at `key`.
    pub fn failed(&self, key: &str) -> bool {
        self.pending.iter().any(|p| p.key == key)
    }

    /// Errors and warnings.
    pub fn into_parts(self) -> (Vec<Pending>, Vec<Pending>) {
        (self.pending, self.warnings)
    }

    /// A finite value inside `range`: an error outside it, a warning outside its usual band.
    /// A key that already failed a rule is not reported twice.
    pub fn plausible(&mut self, key: &str, x: f64, range: &Plausible) -> f64 {
        if self.failed(key) {
            return x;
        }
        if !range.contains(x) {
            self.fail(key, range.expected(), num(x));
        } else if !range.usual_contains(x) {
            self.warnings.push(Pending {
                key: key.to_string(),
                message: range.unusual(x),
            });
        }
        x
    }

    /// [`Checker::plausible`] for each component, at `key[i]`.
    pub fn plausible3(&mut self, key: &str, v: [f64; 3], range: &Plausible) -> [f64; 3] {
        for (i, x) in v.iter().enumerate() {
            self.plausible(&format!("{key}[{i}]"), *x, range);
        }
        v
    }

    #[cfg(test)]
    pub fn is_clean(&self) -> bool {
        self.pending.is_empty()
    }

    /// Record a failed rule.
    pub fn fail(&mut self, key: &str, expected: impl Display, found: impl Display) {
        let message = format!("expected {expected}, found {found}");
        self.pending.push(Pending {
            key: key.to_string(),
            message,
        });
    }

    /// Record a failure unless `ok`; returns `ok`.
    pub fn require(
        &mut self,
        ok: bool,
        key: &str,
        expected: impl Display,
        found: impl Display,
    ) -> bool {
        if !ok {
            self.fail(key, expected, found);
        }
        ok
    }

    pub fn finite(&mut self, key: &str, x: f64) -> f64 {
        self.require(x.is_finite(), key, "a finite number", num(x));
        x
    }

    pub fn finite3(&mut self, key: &str, v: [f64; 3]) -> [f64; 3] {
        for (i, x) in v.iter().enumerate() {
            self.finite(&format!("{key}[{i}]"), *x);
        }
        v
    }

    /// x > 0 and finite; `unit` is appended to the expectation ("> 0 kg").
    pub fn positive(&mut self, key: &str, x: f64, unit: &str) -> f64 {
        self.require(
            x.is_finite() && x > 0.0,
            key,
            format!("> 0{}", spaced(unit)),
            num(x),
        );
        x
    }

    pub fn non_negative(&mut self, key: &str, x: f64, unit: &str) -> f64 {
        self.require(
            x.is_finite() && x >= 0.0,
            key,
            format!(">= 0{}", spaced(unit)),
            num(x),
        );
        x
    }

    /// lo < x < hi (open) or lo < x <= hi (`closed_hi`), in a unitless range.
    pub fn between(&mut self, key: &str, x: f64, lo: f64, hi: f64, closed_hi: bool) -> f64 {
        let ok = x > lo && if closed_hi { x <= hi } else { x < hi };
        let bracket = if closed_hi { "]" } else { ")" };
        self.require(ok, key, format!("a value in ({lo}, {hi}{bracket}"), num(x));
        x
    }

    /// A probability in [0, 1].
    pub fn probability(&mut self, key: &str, x: f64) -> f64 {
        self.require(
            (0.0..=1.0).contains(&x),
            key,
            "a probability in [0, 1]",
            num(x),
        );
        x
    }

    pub fn non_empty(&mut self, key: &str, s: &str) {
        self.require(!s.trim().is_empty(), key, "a non-empty name", "\"\"");
    }

    /// A non-zero finite direction, returned normalised to unit length.
    pub fn unit_axis(&mut self, key: &str, v: [f64; 3]) -> [f64; 3] {
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if !self.require(
            norm.is_finite() && norm > 1e-12,
            key,
            "a non-zero finite axis",
            format!("{v:?}"),
        ) {
            return v;
        }
        v.map(|x| x / norm)
    }

    /// The values of a list's elements are unique; a repeat is reported at its own key,
    /// `{list}[{i}]{field}` (e.g. `robot.links[6].name`).
    pub fn unique<V: PartialEq + Debug>(
        &mut self,
        list: &str,
        field: &str,
        values: impl IntoIterator<Item = V>,
        what: &str,
    ) {
        let mut seen: Vec<V> = Vec::new();
        for (i, value) in values.into_iter().enumerate() {
            if seen.contains(&value) {
                self.fail(
                    &format!("{list}[{i}]{field}"),
                    format!("a unique {what}"),
                    format!("{value:?} a second time"),
                );
            }
            seen.push(value);
        }
    }

    /// Takes over the errors and warnings of `other`, a checker run on a table of the same
    /// form found at another key path: `rekey` turns its keys into this file's.
    pub fn absorb(&mut self, other: Checker, rekey: impl Fn(&str) -> String) {
        let moved = |v: Vec<Pending>| {
            v.into_iter().map(|p| Pending {
                key: rekey(&p.key),
                message: p.message,
            })
        };
        self.pending.extend(moved(other.pending));
        self.warnings.extend(moved(other.warnings));
    }

    /// An inertia tensor about the centre of mass: finite, symmetric, positive semi-definite,
    /// and with principal moments obeying the triangle inequality (I_a + I_b >= I_c), which
    /// every physical mass distribution does.
    pub fn inertia(&mut self, key: &str, m: [[f64; 3]; 3]) {
        let entries = (0..3).flat_map(|i| (0..3).map(move |j| (i, j)));
        let all_finite = entries.clone().all(|(i, j)| m[i][j].is_finite());
        if !self.require(
            all_finite,
            key,
            "a finite 3x3 tensor in kg m^2",
            format!("{m:?}"),
        ) {
            return;
        }
        let scale = entries
            .clone()
            .map(|(i, j)| m[i][j].abs())
            .fold(0.0, f64::max);
        for (i, j) in entries.filter(|(i, j)| i < j) {
            let gap = (m[i][j] - m[j][i]).abs();
            let expected = format!("a symmetric tensor (equal to [{j}][{i}] = {})", m[j][i]);
            self.require(
                gap <= SYMMETRY_TOLERANCE * scale,
                &format!("{key}[{i}][{j}]"),
                expected,
                m[i][j],
            );
        }
        let moments = principal_moments(m);
        let slack = INERTIA_TOLERANCE * moments.iter().map(|x| x.abs()).sum::<f64>();
        let found = format!("principal moments {moments:.6?} kg m^2");
        if self.require(
            moments[0] >= -slack,
            key,
            "a positive semi-definite tensor",
            &found,
        ) {
            let ok = moments[0] + moments[1] >= moments[2] - slack;
            self.require(
                ok,
                key,
                "principal moments with I1 + I2 >= I3 (triangle inequality)",
                &found,
            );
        }
    }
}

fn spaced(unit: &str) -> String {
    if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    }
}

/// Eigenvalues of the symmetric part, ascending.
fn principal_moments(m: [[f64; 3]; 3]) -> [f64; 3] {
    let a = Matrix3::from_fn(|i, j| 0.5 * (m[i][j] + m[j][i]));
    let mut ev: Vec<f64> = a.symmetric_eigenvalues().iter().copied().collect();
    ev.sort_by(f64::total_cmp);
    [ev[0], ev[1], ev[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn messages(c: Checker) -> Vec<String> {
        c.into_pending()
            .into_iter()
            .map(|p| format!("{}: {}", p.key, p.message))
            .collect()
    }

    #[test]
    fn accepts_the_papers_rounded_tensors() {
        let mut c = Checker::default();
        c.inertia(
            "i83",
            [
                [264.2562, 0.0006, -60.3371],
                [0.0006, 272.8590, 0.0018],
                [-60.3371, 0.0018, 85.7910],
            ],
        );
        c.inertia(
            "i87",
            [
                [23.0635, -44.4309, -0.3522],
                [-44.4309, 323.2139, -0.2103],
                [-0.3522, -0.2103, 334.9734],
            ],
        );
        assert!(c.is_clean(), "{:?}", messages(c));
    }

    #[test]
    fn refuses_a_rod_with_one_large_moment() {
        let mut c = Checker::default();
        c.inertia("i", [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 3.0]]);
        assert_eq!(messages(c).len(), 1);
    }

    #[test]
    fn refuses_asymmetry_and_negative_moments() {
        let mut c = Checker::default();
        c.inertia("i", [[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        c.inertia("j", [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        let m = messages(c);
        assert!(
            m[0].starts_with("i[0][1]: expected a symmetric tensor"),
            "{m:?}"
        );
        assert!(
            m.iter()
                .any(|s| s.starts_with("j: expected a positive semi-definite")),
            "{m:?}"
        );
    }

    #[test]
    fn normalises_axes() {
        let mut c = Checker::default();
        assert_eq!(c.unit_axis("a", [0.0, -2.0, 0.0]), [0.0, -1.0, 0.0]);
        c.unit_axis("b", [0.0; 3]);
        assert_eq!(messages(c).len(), 1);
    }
}
