//! Constrained non-dominated sorting, crowding distance and elitist survival
//! (Deb et al. 2002, Sections III-A, III-B, IV and VI-B).
//!
//! Objectives come as one flat row-major buffer (`n` rows of `m` values), so that the
//! sort and the crowding computation read contiguous memory.

use std::cmp::Ordering;

use super::staircase::Staircase;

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
/// (equal violation shares a front), and feasible ones by Pareto dominance. The list ends
/// with the first front that brings the count to `needed` members.
fn constrained_fronts(
    objectives: &[f64],
    m: usize,
    violation: &[f64],
    needed: usize,
) -> Vec<Vec<usize>> {
    let (feasible, mut infeasible): (Vec<usize>, Vec<usize>) =
        (0..violation.len()).partition(|&i| violation[i] <= 0.0);
    infeasible.sort_by(|&a, &b| violation[a].total_cmp(&violation[b]));
    let by_violation = infeasible
        .chunk_by(|&a, &b| violation[a] == violation[b])
        .map(<[usize]>::to_vec);
    let mut count = 0;
    pareto_fronts(&feasible, objectives, m)
        .into_iter()
        .chain(by_violation)
        .take_while(|front| {
            let more = count < needed;
            count += front.len();
            more
        })
        .collect()
}

/// Pareto fronts of the members `ids`, the same fronts as Deb's fast non-dominated sort
/// (Deb et al. 2002, Section III-A) but found by efficient non-dominated sort with binary
/// search (Zhang et al. 2015): members are taken in lexicographic order, so a member can only
/// be dominated by earlier ones, and each goes to the first front that does not dominate it.
/// Fronts are searched by bisection, which is valid because a front that does not dominate a
/// member is followed by fronts that do not either. Fronts come out in increasing index order.
fn pareto_fronts(ids: &[usize], objectives: &[f64], m: usize) -> Vec<Vec<usize>> {
    let row = |i: usize| &objectives[i * m..i * m + m];
    let mut order = ids.to_vec();
    order.sort_by(|&a, &b| lexicographic(row(a), row(b)));
    let mut fronts: Vec<Front> = Vec::new();
    let mut previous: Option<(usize, usize)> = None;
    for &i in &order {
        let p = row(i);
        let k = match previous {
            // Equal vectors do not dominate each other: they share a front.
            Some((j, k)) if row(j) == p => k,
            _ => first_front_not_dominating(&fronts, p, objectives, m),
        };
        if k == fronts.len() {
            fronts.push(Front::default());
        }
        fronts[k].add(i, p);
        previous = Some((i, k));
    }
    fronts
        .into_iter()
        .map(|f| {
            let mut members = f.members;
            members.sort_unstable();
            members
        })
        .collect()
}

fn first_front_not_dominating(fronts: &[Front], p: &[f64], objectives: &[f64], m: usize) -> usize {
    let (mut lo, mut hi) = (0, fronts.len());
    while lo < hi {
        let mid = (lo + hi) / 2;
        if fronts[mid].dominates(p, objectives, m) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    lo
}

/// One front under construction. For up to three objectives the members' (f2, f3) staircase
/// answers "does an earlier member dominate p" in O(log n): earlier members already have
/// f1 <= p's, and the missing objectives are taken as 0 so that the same test works for one
/// and two objectives. Beyond three, members are compared one by one.
#[derive(Debug, Default)]
struct Front {
    members: Vec<usize>,
    stair: Staircase,
}

impl Front {
    fn add(&mut self, i: usize, p: &[f64]) {
        self.members.push(i);
        if p.len() <= 3 {
            self.stair.insert(tail(p));
        }
    }

    /// Whether a member dominates `p`, which is not equal to any member and does not
    /// precede any member lexicographically.
    fn dominates(&self, p: &[f64], objectives: &[f64], m: usize) -> bool {
        if m <= 3 {
            return self.stair.covers(tail(p));
        }
        self.members
            .iter()
            .rev()
            .any(|&q| dominance(&objectives[q * m..q * m + m], p) == Ordering::Less)
    }
}

/// (f2, f3) of a vector of at most three objectives, missing ones as 0.
fn tail(p: &[f64]) -> (f64, f64) {
    (
        p.get(1).copied().unwrap_or(0.0),
        p.get(2).copied().unwrap_or(0.0),
    )
}

/// Lexicographic order in which -0 and 0 are equal, so that equal vectors are adjacent.
fn lexicographic(a: &[f64], b: &[f64]) -> Ordering {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x + 0.0).total_cmp(&(y + 0.0)))
        .find(|o| o.is_ne())
        .unwrap_or(Ordering::Equal)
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
    for &i in front {
        out[i] = if front.len() <= 2 { f64::INFINITY } else { 0.0 };
    }
    if front.len() <= 2 {
        return;
    }
    // (value, member) pairs: sorting them avoids an indirect load per comparison, and the
    // member index breaks ties so the order is unique.
    let mut column: Vec<(f64, usize)> = Vec::with_capacity(front.len());
    let last = front.len() - 1;
    for k in 0..m {
        column.clear();
        column.extend(front.iter().map(|&i| (objectives[i * m + k], i)));
        column.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let range = column[last].0 - column[0].0;
        if !(range > 0.0 && range.is_finite()) {
            continue;
        }
        out[column[0].1] = f64::INFINITY;
        out[column[last].1] = f64::INFINITY;
        for w in column.windows(3) {
            let gap = (w[2].0 - w[0].0) / range;
            if gap.is_finite() {
                out[w[1].1] += gap;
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

    /// Fronts by definition: repeatedly peel the members no remaining member dominates.
    fn peeled_fronts(objectives: &[f64], m: usize, n: usize) -> Vec<Vec<usize>> {
        let mut left: Vec<usize> = (0..n).collect();
        let mut fronts = Vec::new();
        let row = |i: usize| &objectives[i * m..i * m + m];
        while !left.is_empty() {
            let (front, rest): (Vec<usize>, Vec<usize>) = left.iter().partition(|&&i| {
                !left
                    .iter()
                    .any(|&j| dominance(row(j), row(i)) == Ordering::Less)
            });
            fronts.push(front);
            left = rest;
        }
        fronts
    }

    proptest::proptest! {
        #[test]
        fn sort_matches_the_definition(
            m in 1usize..=5,
            raw in proptest::collection::vec(0u8..=4, 0..=200),
        ) {
            let n = raw.len() / m;
            let objectives: Vec<f64> = raw[..n * m].iter().map(|&v| f64::from(v)).collect();
            let ids: Vec<usize> = (0..n).collect();
            proptest::prop_assert_eq!(pareto_fronts(&ids, &objectives, m), peeled_fronts(&objectives, m, n));
        }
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
