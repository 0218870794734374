//! Exact hypervolume against hand-computed volumes and brute-force inclusion-exclusion.

use proptest::prelude::*;
use servopt::moo::{hypervolume, normalized_hypervolume, Bounds, MooError};

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + b.abs())
}

#[test]
fn single_point_is_its_box() {
    let hv = hypervolume(&[[0.5, 0.25]], &[1.0, 1.0]).expect("2-D");
    assert!(close(hv, 0.5 * 0.75));
    let hv = hypervolume(&[[0.5, 0.5, 0.5]], &[1.0, 2.0, 1.0]).expect("3-D");
    assert!(close(hv, 0.5 * 1.5 * 0.5));
}

#[test]
fn two_points_overlap_once() {
    // Boxes 0.8 x 0.2 and 0.2 x 0.8, overlapping in 0.2 x 0.2.
    let hv = hypervolume(&[[0.2, 0.8], [0.8, 0.2]], &[1.0, 1.0]).expect("2-D");
    assert!(close(hv, 0.16 + 0.16 - 0.04), "{hv}");
}

#[test]
fn unit_vectors_leave_the_unit_cube_out() {
    // Points e_i against reference 2: everything but [0, 1)^m is dominated.
    for m in 2..=5 {
        let points: Vec<Vec<f64>> = (0..m)
            .map(|i| (0..m).map(|k| if k == i { 1.0 } else { 0.0 }).collect())
            .collect();
        let hv = hypervolume(&points, &vec![2.0; m]).expect("m-D");
        assert!(close(hv, 2f64.powi(m as i32) - 1.0), "m = {m}: {hv}");
    }
}

#[test]
fn order_and_dominated_points_do_not_matter() {
    let points = vec![
        vec![0.1, 0.9, 0.5],
        vec![0.4, 0.4, 0.4],
        vec![0.9, 0.1, 0.2],
        vec![0.3, 0.6, 0.1],
    ];
    let r = [1.0, 1.0, 1.0];
    let hv = hypervolume(&points, &r).expect("3-D");
    let mut shuffled = points.clone();
    shuffled.reverse();
    shuffled.swap(0, 2);
    assert!(close(hypervolume(&shuffled, &r).expect("3-D"), hv));
    let mut padded = points.clone();
    padded.push(vec![0.5, 0.5, 0.5]); // dominated by [0.4, 0.4, 0.4]
    padded.push(vec![0.4, 0.4, 0.4]); // a duplicate
    padded.push(vec![0.5, 0.5, 1.5]); // beyond the reference
    assert!(close(hypervolume(&padded, &r).expect("3-D"), hv));
}

#[test]
fn points_outside_the_box_or_not_finite_count_nothing() {
    let hv = hypervolume(&[[1.0, 0.0], [f64::NAN, 0.0], [0.0, 2.0]], &[1.0, 1.0]).expect("2-D");
    assert_eq!(hv, 0.0);
    let empty: [[f64; 2]; 0] = [];
    assert_eq!(hypervolume(&empty, &[1.0, 1.0]).expect("2-D"), 0.0);
}

#[test]
fn mismatched_dimensions_are_an_error() {
    let err = hypervolume(&[vec![0.0, 0.0], vec![0.0]], &[1.0, 1.0]);
    assert!(matches!(
        err,
        Err(MooError::Dimension {
            expected: 2,
            found: 1
        })
    ));
    let bounds = Bounds {
        ideal: vec![0.0],
        nadir: vec![1.0],
    };
    assert!(normalized_hypervolume(&[[0.5, 0.5]], Some(&bounds)).is_err());
}

#[test]
fn normalization_uses_the_given_or_the_own_bounds() {
    let points = [[2.0, 30.0], [4.0, 10.0]];
    // Own bounds: the points map to (0, 1) and (1, 0); reference 1.1.
    let own = normalized_hypervolume(&points, None).expect("2-D");
    assert!(close(own, 1.1 * 1.1 - 1.0 * 1.0), "{own}");
    let bounds = Bounds {
        ideal: vec![0.0, 0.0],
        nadir: vec![4.0, 40.0],
    };
    // Fixed bounds: (0.5, 0.75) and (1.0, 0.25).
    let fixed = normalized_hypervolume(&points, Some(&bounds)).expect("2-D");
    assert!(close(fixed, 0.6 * 0.35 + 0.1 * 0.5), "{fixed}");
    // A single point is its own ideal and nadir: only shifted, so it sits at the origin.
    let single = normalized_hypervolume(&[[7.0, 7.0, 7.0]], None).expect("3-D");
    assert!(close(single, 1.1f64.powi(3)));
}

/// Volume of the union of boxes by inclusion-exclusion over all subsets.
fn brute_force(points: &[Vec<f64>], r: &[f64]) -> f64 {
    let n = points.len();
    (1u32..1 << n)
        .map(|mask| {
            let members: Vec<&Vec<f64>> = (0..n)
                .filter(|i| mask & (1 << i) != 0)
                .map(|i| &points[i])
                .collect();
            let corner =
                (0..r.len()).map(|k| members.iter().map(|p| p[k]).fold(f64::MIN, f64::max));
            let volume: f64 = corner.zip(r).map(|(c, rk)| (rk - c).max(0.0)).product();
            if members.len() % 2 == 1 {
                volume
            } else {
                -volume
            }
        })
        .sum()
}

fn point_set() -> impl Strategy<Value = (usize, Vec<Vec<f64>>)> {
    (2usize..=5).prop_flat_map(|m| {
        // A coarse grid makes ties and duplicates common.
        let coordinate = (0u8..=10).prop_map(|v| f64::from(v) / 10.0);
        (
            Just(m),
            prop::collection::vec(prop::collection::vec(coordinate, m), 1..=8),
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn agrees_with_inclusion_exclusion((m, points) in point_set()) {
        let r = vec![1.05; m];
        let hv = hypervolume(&points, &r).expect("consistent dimensions");
        let expected = brute_force(&points, &r);
        prop_assert!((hv - expected).abs() < 1e-9, "m = {}: {} vs {}", m, hv, expected);
    }
}
