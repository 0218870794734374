//! Exact hypervolume (minimization): the measure of the objective-space region that at least
//! one point dominates and that dominates the reference point.
//!
//! Two objectives: one sweep, O(n log n). Three: a sweep along f3 keeping the dominated area
//! of the (f1, f2) projection as a staircase, O(n^2). More: slicing along the last objective
//! (HSO, While et al. 2006), exact but exponential in the number of objectives.
//!
//! **Normalization** ([`normalized_hypervolume`]). Objectives with different units cannot
//! be compared raw, so each is mapped to `(f - ideal) / (nadir - ideal)` and the volume is
//! taken against the reference point [`REFERENCE`] = 1.1 in every normalized objective, the
//! usual choice that lets the extremes of the front contribute. The bounds are the caller's
//! when given (fixed bounds make values comparable across generations and runs); otherwise
//! the points' own ideal and nadir, and an objective on which they all agree is only shifted
//! (divisor 1). Non-finite points are ignored.

use super::config::Bounds;
use super::error::MooError;
use super::ranking::dominance;
use super::staircase::Staircase;
use std::cmp::Ordering;

/// Reference point coordinate of the normalized hypervolume, in every objective.
pub const REFERENCE: f64 = 1.1;

/// Exact hypervolume of `points` with respect to `reference`. Points that do not dominate
/// the reference strictly in every objective, and non-finite points, contribute nothing.
pub fn hypervolume<P: AsRef<[f64]>>(points: &[P], reference: &[f64]) -> Result<f64, MooError> {
    check_dimensions(points, reference.len())?;
    let inside = points
        .iter()
        .map(AsRef::as_ref)
        .filter(|p| inside_box(p, reference))
        .map(<[f64]>::to_vec)
        .collect();
    Ok(volume(inside, reference))
}

fn inside_box(p: &[f64], reference: &[f64]) -> bool {
    p.iter().zip(reference).all(|(f, r)| f.is_finite() && f < r)
}

/// Hypervolume of `points` after normalization by `bounds` (or the points' own ideal and
/// nadir when `None`), against [`REFERENCE`] in every objective; see the module docs.
pub fn normalized_hypervolume<P: AsRef<[f64]>>(
    points: &[P],
    bounds: Option<&Bounds>,
) -> Result<f64, MooError> {
    let Some(first) = points.first() else {
        return Ok(0.0);
    };
    let m = first.as_ref().len();
    check_dimensions(points, m)?;
    if let Some(b) = bounds {
        check_dimensions(&[&b.ideal, &b.nadir], m)?;
    }
    Ok(normalized_volume(points, bounds, m))
}

/// [`normalized_hypervolume`] for points and bounds already known to have `m` objectives.
pub(crate) fn normalized_volume<P: AsRef<[f64]>>(
    points: &[P],
    bounds: Option<&Bounds>,
    m: usize,
) -> f64 {
    let own;
    let bounds = match bounds {
        Some(b) => b,
        None => {
            own = front_bounds(points, m);
            &own
        }
    };
    let reference = vec![REFERENCE; m];
    let inside = points
        .iter()
        .map(|p| normalize(p.as_ref(), bounds))
        .filter(|p| inside_box(p, &reference))
        .collect();
    volume(inside, &reference)
}

/// The ideal (component-wise minimum) and nadir (maximum) of the finite points.
pub fn front_bounds<P: AsRef<[f64]>>(points: &[P], m: usize) -> Bounds {
    let mut ideal = vec![f64::INFINITY; m];
    let mut nadir = vec![f64::NEG_INFINITY; m];
    for p in points.iter().map(AsRef::as_ref) {
        if p.len() != m || !p.iter().all(|f| f.is_finite()) {
            continue;
        }
        for k in 0..m {
            ideal[k] = ideal[k].min(p[k]);
            nadir[k] = nadir[k].max(p[k]);
        }
    }
    Bounds { ideal, nadir }
}

fn normalize(p: &[f64], b: &Bounds) -> Vec<f64> {
    p.iter()
        .zip(b.ideal.iter().zip(&b.nadir))
        .map(|(f, (lo, hi))| {
            let span = hi - lo;
            (f - lo) / if span > 0.0 { span } else { 1.0 }
        })
        .collect()
}

fn check_dimensions<P: AsRef<[f64]>>(points: &[P], m: usize) -> Result<(), MooError> {
    match points.iter().find(|p| p.as_ref().len() != m) {
        Some(p) => Err(MooError::Dimension {
            expected: m,
            found: p.as_ref().len(),
        }),
        None => Ok(()),
    }
}

/// Volume dominated by `points`, all strictly inside the reference box.
fn volume(points: Vec<Vec<f64>>, r: &[f64]) -> f64 {
    if points.is_empty() {
        return 0.0;
    }
    match r.len() {
        0 => 0.0,
        1 => r[0] - points.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min),
        2 => area_2d(points.iter().map(|p| (p[0], p[1])).collect(), (r[0], r[1])),
        3 => volume_3d(points, r),
        _ => volume_by_slicing(points, r),
    }
}

/// Sweep along f1: each point adds the strip between its f2 and the best f2 seen so far.
fn area_2d(mut points: Vec<(f64, f64)>, r: (f64, f64)) -> f64 {
    points.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut best_y = r.1;
    let mut area = 0.0;
    for (x, y) in points {
        if y < best_y {
            area += (r.0 - x) * (best_y - y);
            best_y = y;
        }
    }
    area
}

/// Sweep along f3; between consecutive f3 levels the dominated slice is the area of the
/// (f1, f2) staircase of all points seen so far.
fn volume_3d(mut points: Vec<Vec<f64>>, r: &[f64]) -> f64 {
    points.sort_by(|a, b| a[2].total_cmp(&b[2]));
    let mut stair = Staircase::default();
    let mut vol = 0.0;
    for (i, p) in points.iter().enumerate() {
        stair.insert((p[0], p[1]));
        let top = points.get(i + 1).map_or(r[2], |q| q[2]);
        if top > p[2] {
            vol += staircase_area(stair.steps(), (r[0], r[1])) * (top - p[2]);
        }
    }
    vol
}

fn staircase_area(stair: &[(f64, f64)], r: (f64, f64)) -> f64 {
    stair
        .iter()
        .enumerate()
        .map(|(i, s)| (stair.get(i + 1).map_or(r.0, |q| q.0) - s.0) * (r.1 - s.1))
        .sum()
}

/// HSO: slabs between consecutive values of the last objective, each the (m-1)-dimensional
/// volume of the non-dominated projection of the points below it times its thickness.
fn volume_by_slicing(mut points: Vec<Vec<f64>>, r: &[f64]) -> f64 {
    let m = r.len();
    points.sort_by(|a, b| a[m - 1].total_cmp(&b[m - 1]));
    let mut vol = 0.0;
    for i in 0..points.len() {
        let top = points.get(i + 1).map_or(r[m - 1], |q| q[m - 1]);
        if top <= points[i][m - 1] {
            continue;
        }
        let projected: Vec<Vec<f64>> = points[..=i].iter().map(|p| p[..m - 1].to_vec()).collect();
        vol += volume(non_dominated(projected), &r[..m - 1]) * (top - points[i][m - 1]);
    }
    vol
}

/// The points no other point dominates (one copy of duplicates kept).
fn non_dominated(mut points: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    points.sort_by(|a, b| {
        a.iter()
            .zip(b)
            .map(|(x, y)| x.total_cmp(y))
            .find(|o| o.is_ne())
            .unwrap_or(Ordering::Equal)
    });
    points.dedup();
    let mut kept: Vec<Vec<f64>> = Vec::with_capacity(points.len());
    // Lexicographic order: a point can only be dominated by one before it.
    for p in points {
        if !kept.iter().any(|q| dominance(q, &p) == Ordering::Less) {
            kept.push(p);
        }
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slicing_agrees_with_the_3d_sweep() {
        let pts: Vec<Vec<f64>> = (0..40)
            .map(|i| {
                let a = i as f64 * 0.37;
                vec![a.sin().abs(), a.cos().abs(), (a * 1.3).sin().abs() * 0.9]
            })
            .collect();
        let r = [1.0, 1.0, 1.0];
        let sweep = volume_3d(pts.clone(), &r);
        let sliced = volume_by_slicing(pts, &r);
        assert!(sweep > 0.1);
        assert!((sweep - sliced).abs() < 1e-12, "{sweep} vs {sliced}");
    }
}
