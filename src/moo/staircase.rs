//! The non-dominated set of 2-D points kept as a staircase: sorted by increasing x, hence by
//! strictly decreasing y. Shared by the 3-D hypervolume sweep and the non-dominated sort.

/// Steps sorted by increasing x and strictly decreasing y.
#[derive(Debug, Clone, Default)]
pub(crate) struct Staircase {
    steps: Vec<(f64, f64)>,
}

impl Staircase {
    pub fn steps(&self) -> &[(f64, f64)] {
        &self.steps
    }

    /// Whether some step is at or below-left of `p` (weakly dominates it).
    pub fn covers(&self, p: (f64, f64)) -> bool {
        let at_or_left = self.steps.partition_point(|q| q.0 <= p.0);
        at_or_left > 0 && self.steps[at_or_left - 1].1 <= p.1
    }

    /// Adds `p`, dropping the steps it dominates; a covered `p` leaves the staircase as is.
    pub fn insert(&mut self, p: (f64, f64)) {
        if self.covers(p) {
            return;
        }
        let start = self.steps.partition_point(|q| q.0 < p.0);
        let end = start
            + self.steps[start..]
                .iter()
                .take_while(|q| q.1 >= p.1)
                .count();
        self.steps.splice(start..end, [p]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_only_non_dominated_steps() {
        let mut s = Staircase::default();
        for p in [(0.5, 0.5), (0.2, 0.8), (0.6, 0.6), (0.5, 0.4), (0.9, 0.1)] {
            s.insert(p);
        }
        assert_eq!(s.steps(), [(0.2, 0.8), (0.5, 0.4), (0.9, 0.1)]);
        assert!(s.covers((0.5, 0.4)) && s.covers((1.0, 1.0)));
        assert!(!s.covers((0.1, 0.9)) && !s.covers((0.4, 0.5)));
    }
}
