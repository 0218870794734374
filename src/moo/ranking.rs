//! Constrained non-dominated sorting, crowding distance and elitist survival
//! (Deb et al. 2002, Sections III-A, III-B, IV and VI-B).
//!
//! Objectives come as one flat row-major buffer (`n` rows of `m` values) to keep the
//! O(M N^2) comparison loop on contiguous memory.

use std::cmp::Ordering;

/// The fronts of a set and, for each member, its front index and crowding distance.
#[derive(Debug, Clone, Default)]
pub(crate) struct Ranking {
    pub fronts: Vec<Vec<usize>>,
    pub rank: Vec<usize>,
    pub crowding: Vec<f64>,
}

/// Ranks every member of the set and computes crowding within each front: what the
/// crowded tournament needs.
pub(crate) fn rank(objectives: &[f64], m: usize, violation: &[f64]) -> Ranking {
    let n = violation.len();
    let fronts = constrained_fronts(objectives, m, violation, n);
    let mut rank = vec![0; n];
    let mut crowding = vec![0.0; n];
    for (r, front) in fronts.iter().enumerate() {
        for &i in front {
            rank[i] = r;
        }
        crowding_distance(front, objectives, m, &mut crowding);
    }
    Ranking {
        fronts,
        rank,
        crowding,
    }
}

/// Elitist survival: the indices of the `keep` best members, whole fronts first and the
/// front that does not fit truncated by decreasing crowding distance (Deb et al. 2002, Fig. 2).
pub(crate) fn survivors(
    objectives: &[f64],
    m: usize,
    violation: &[f64],
    keep: usize,
) -> Vec<usize> {
    let fronts = constrained_fronts(objectives, m, violation, keep);
    let mut chosen = Vec::with_capacity(keep);
    for front in fronts {
        if chosen.len() + front.len() <= keep {
            chosen.extend_from_slice(&front);
            continue;
        }
        let mut crowding = vec![0.0; violation.len()];
        crowding_distance(&front, objectives, m, &mut crowding);
        let mut last = front;
        // Stable: equal distances keep their order, so the choice is reproducible.
        last.sort_by(|&a, &b| crowding[b].total_cmp(&crowding[a]));
        chosen.extend_from_slice(&last[..keep - chosen.len()]);
        break;
    }
    chosen
}

/// Fronts under constrained domination (Deb et al. 2002, Section VI-B): every feasible member
/// dominates every infeasible one, infeasible members are ordered by total violation alone
/// (equal violation shares a front), and feasible ones by Pareto dominance. Peeling stops once
/// the fronts hold at least `needed` members.
pub(crate) fn constrained_fronts(
    objectives: &[f64],
    m: usize,
    violation: &[f64],
    needed: usize,
) -> Vec<Vec<usize>> {
    let (feasible, mut infeasible): (Vec<usize>, Vec<usize>) =
        (0..violation.len()).partition(|&i| violation[i] <= 0.0);
    let mut fronts = pareto_fronts(&feasible, objectives, m, needed);
    let mut count = feasible.len().min(needed);
    infeasible.sort_by(|&a, &b| violation[a].total_cmp(&violation[b]));
    for group in infeasible.chunk_by(|&a, &b| violation[a] == violation[b]) {
        if count >= needed {
            break;
        }
        count += group.len();
        fronts.push(group.to_vec());
    }
    fronts
}

/// Deb's fast non-dominated sort on the members `ids`: each pair is compared once, then
/// fronts are peeled by decrementing domination counts.
fn pareto_fronts(ids: &[usize], objectives: &[f64], m: usize, needed: usize) -> Vec<Vec<usize>> {
    let n = ids.len();
    let row = |i: usize| &objectives[ids[i] * m..ids[i] * m + m];
    // dominates[a * n + b]: member a dominates member b.
    let mut dominates = vec![false; n * n];
    let mut dominated_count = vec![0u32; n];
    for a in 0..n {
        let fa = row(a);
        for b in a + 1..n {
            match dominance(fa, row(b)) {
                Ordering::Less => {
                    dominates[a * n + b] = true;
                    dominated_count[b] += 1;
                }
                Ordering::Greater => {
                    dominates[b * n + a] = true;
                    dominated_count[a] += 1;
                }
                Ordering::Equal => {}
            }
        }
    }
    let mut fronts = Vec::new();
    let mut current: Vec<usize> = (0..n).filter(|&i| dominated_count[i] == 0).collect();
    let mut count = 0;
    while !current.is_empty() && count < needed {
        let mut next = Vec::new();
        for &a in &current {
            for b in 0..n {
                if dominates[a * n + b] {
                    dominated_count[b] -= 1;
                    if dominated_count[b] == 0 {
                        next.push(b);
                    }
                }
            }
        }
        count += current.len();
        fronts.push(current.iter().map(|&i| ids[i]).collect());
        next.sort_unstable();
        current = next;
    }
    fronts
}

/// Pareto dominance for minimization: `Less` if `a` dominates `b`, `Greater` if `b`
/// dominates `a`, `Equal` if neither (including identical vectors).
pub(crate) fn dominance(a: &[f64], b: &[f64]) -> Ordering {
    let mut a_better = false;
    let mut b_better = false;
    for (x, y) in a.iter().zip(b) {
        if x < y {
            a_better = true;
        } else if y < x {
            b_better = true;
        }
    }
    match (a_better, b_better) {
        (true, false) => Ordering::Less,
        (false, true) => Ordering::Greater,
        _ => Ordering::Equal,
    }
}

/// Crowding distance within one front (Deb et al. 2002, Section III-B), written into
/// `out[i]` for each member `i`. The extremes of each objective get infinity so that the
/// front's ends are kept. An objective that is constant over the front (or whose range is
/// not finite) carries no spacing information and is skipped, so it marks no extremes.
pub(crate) fn crowding_distance(front: &[usize], objectives: &[f64], m: usize, out: &mut [f64]) {
    let at = |i: usize, k: usize| objectives[i * m + k];
    for &i in front {
        out[i] = if front.len() <= 2 { f64::INFINITY } else { 0.0 };
    }
    if front.len() <= 2 {
        return;
    }
    let mut order = front.to_vec();
    let last = order.len() - 1;
    for k in 0..m {
        order.sort_by(|&a, &b| at(a, k).total_cmp(&at(b, k)));
        let range = at(order[last], k) - at(order[0], k);
        if !(range > 0.0 && range.is_finite()) {
            continue;
        }
        out[order[0]] = f64::INFINITY;
        out[order[last]] = f64::INFINITY;
        for w in 1..last {
            let gap = (at(order[w + 1], k) - at(order[w - 1], k)) / range;
            if gap.is_finite() {
                out[order[w]] += gap;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fronts_follow_dominance_and_constraints() {
        // (objectives, violation): 0 and 1 non-dominated, 2 dominated by 0,
        // 3 dominates all but is infeasible, 4 is less infeasible than 3.
        let obj = [0.0, 1.0, 1.0, 0.0, 0.5, 1.5, -1.0, -1.0, 5.0, 5.0];
        let viol = [0.0, 0.0, 0.0, 2.0, 1.0];
        let fronts = constrained_fronts(&obj, 2, &viol, 5);
        assert_eq!(fronts, vec![vec![0, 1], vec![2], vec![4], vec![3]]);
    }

    #[test]
    fn crowding_marks_extremes_and_sums_gaps() {
        let obj = [0.0, 4.0, 1.0, 2.0, 3.0, 1.0, 4.0, 0.0];
        let mut out = vec![0.0; 4];
        crowding_distance(&[0, 1, 2, 3], &obj, 2, &mut out);
        assert!(out[0].is_infinite() && out[3].is_infinite());
        assert!((out[1] - (3.0 / 4.0 + 3.0 / 4.0)).abs() < 1e-12);
        assert!((out[2] - (3.0 / 4.0 + 2.0 / 4.0)).abs() < 1e-12);
    }

    #[test]
    fn survivors_truncate_last_front_by_crowding() {
        // One front of five points on a line; keep three: the two ends and the loneliest.
        let obj = [0.0, 10.0, 1.0, 9.0, 2.0, 8.0, 8.0, 2.0, 10.0, 0.0];
        let kept = survivors(&obj, 2, &[0.0; 5], 3);
        assert_eq!(kept, vec![0, 4, 3]);
    }
}
