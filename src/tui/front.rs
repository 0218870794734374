//! The current front as the explorer shows it: entries, table order, plot scales and the
//! designs worth a key of their own (S1, S2 and the knee).

use crate::moo::GenerationReport;

/// An objective axis switches to log10 once its values span this ratio: a few outliers
/// decades away would squash a linear plot into one corner.
const LOG_SPAN: f64 = 10.0;
/// Energy (f1) is always plotted on a log axis: it spans decades across a typical front,
/// and an axis that changed scale from one generation to the next would be confusing.
const ALWAYS_LOG: [bool; 3] = [true, false, false];

/// One front member, by its position in the report.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// The decision vector, which also identifies the design across generations.
    pub x: Vec<f64>,
    pub objectives: [f64; 3],
    pub feasible: bool,
    pub violation: f64,
    /// Smallest constraint margin (the completion margin included).
    pub worst_margin: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sort {
    pub objective: usize,
    pub descending: bool,
}

/// How one objective maps onto a plot axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale {
    pub log: bool,
    /// Smallest and largest value on the axis, already in plot space (log10 when `log`).
    pub min: f64,
    pub max: f64,
}

impl Scale {
    fn fit(values: impl Iterator<Item = f64> + Clone, always_log: bool) -> Self {
        let (lo, hi) = min_max(values.clone());
        let log = lo > 0.0 && (always_log || hi / lo >= LOG_SPAN);
        let (min, max) = if log {
            min_max(values.map(f64::log10))
        } else {
            (lo, hi)
        };
        Scale { log, min, max }
    }

    pub fn to_plot(self, v: f64) -> f64 {
        if self.log {
            v.max(f64::MIN_POSITIVE).log10()
        } else {
            v
        }
    }

    /// 0 at the smallest value, 1 at the largest; 0 everywhere when all values agree.
    pub fn normalized(self, v: f64) -> f64 {
        let span = self.max - self.min;
        if span > 0.0 {
            (self.to_plot(v) - self.min) / span
        } else {
            0.0
        }
    }

    /// Canvas bounds: the values plus a margin, so that points on the edge stay visible; a
    /// linear axis of quantities that cannot be negative stops at 0.
    pub fn bounds(self) -> [f64; 2] {
        let span = self.max - self.min;
        let pad = if span > 0.0 {
            0.06 * span
        } else {
            0.5 * self.max.abs().max(1.0)
        };
        let lo = self.min - pad;
        let lo = if !self.log && self.min >= 0.0 {
            lo.max(0.0)
        } else {
            lo
        };
        [lo, self.max + pad]
    }
}

/// Designs reachable by a key: entry indices.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Picks {
    /// S1: least energy.
    pub s1: Option<usize>,
    /// S2: least tracking error.
    pub s2: Option<usize>,
    /// The knee: nearest to the ideal point once each objective is scaled to 0..1 in plot
    /// space (log10 where the axis is logarithmic), i.e. the most balanced compromise.
    pub knee: Option<usize>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Front {
    pub generation: usize,
    /// No design is feasible: the entries are the least-infeasible ones.
    pub no_feasible: bool,
    pub entries: Vec<Entry>,
    /// Entry indices in table order.
    pub order: Vec<usize>,
    pub sort: Sort,
    pub scales: [Scale; 3],
    pub picks: Picks,
}

impl Front {
    pub fn new(report: &GenerationReport, sort: Sort) -> Self {
        let entries: Vec<Entry> = report.front.iter().map(entry).collect();
        let scales = [0, 1, 2]
            .map(|k| Scale::fit(entries.iter().map(move |e| e.objectives[k]), ALWAYS_LOG[k]));
        let mut front = Front {
            generation: report.generation,
            no_feasible: report.no_feasible,
            order: (0..entries.len()).collect(),
            entries,
            sort,
            scales,
            picks: Picks::default(),
        };
        front.picks = front.find_picks();
        front.sort_by(sort);
        front
    }

    pub fn sort_by(&mut self, sort: Sort) {
        self.sort = sort;
        let e = &self.entries;
        self.order.sort_by(|&a, &b| {
            let ord = e[a].objectives[sort.objective].total_cmp(&e[b].objectives[sort.objective]);
            if sort.descending {
                ord.reverse()
            } else {
                ord
            }
        });
    }

    /// The entry holding decision vector `x`, if it is still on the front.
    pub fn find(&self, x: &[f64]) -> Option<usize> {
        self.entries.iter().position(|e| e.x == x)
    }

    /// Position of an entry in the table.
    pub fn row_of(&self, entry: usize) -> Option<usize> {
        self.order.iter().position(|&i| i == entry)
    }

    /// Entry coordinates on objective `axis` in plot space.
    pub fn plot_value(&self, entry: usize, axis: usize) -> f64 {
        self.scales[axis].to_plot(self.entries[entry].objectives[axis])
    }

    /// The entry after (`forward`) or before `from` when ordered by objective `axis`, or
    /// `from` at either end: moving along a plot's axis.
    pub fn step_along(&self, from: usize, axis: usize, forward: bool) -> usize {
        let mut by_axis: Vec<usize> = (0..self.entries.len()).collect();
        by_axis.sort_by(|&a, &b| {
            let (ea, eb) = (&self.entries[a], &self.entries[b]);
            ea.objectives[axis]
                .total_cmp(&eb.objectives[axis])
                .then(a.cmp(&b))
        });
        let Some(pos) = by_axis.iter().position(|&i| i == from) else {
            return from;
        };
        let next = if forward {
            (pos + 1).min(by_axis.len() - 1)
        } else {
            pos.saturating_sub(1)
        };
        by_axis[next]
    }

    fn find_picks(&self) -> Picks {
        let argmin = |key: &dyn Fn(&Entry) -> f64| {
            (0..self.entries.len())
                .min_by(|&a, &b| key(&self.entries[a]).total_cmp(&key(&self.entries[b])))
        };
        let s = self.scales;
        Picks {
            s1: argmin(&|e| e.objectives[0]),
            s2: argmin(&|e| e.objectives[1]),
            knee: argmin(&|e| {
                (0..3)
                    .map(|k| s[k].normalized(e.objectives[k]).powi(2))
                    .sum::<f64>()
            }),
        }
    }
}

fn entry(d: &crate::moo::Design) -> Entry {
    let mut objectives = [0.0; 3];
    for (o, v) in objectives.iter_mut().zip(&d.objectives) {
        *o = *v;
    }
    Entry {
        x: d.x.clone(),
        objectives,
        feasible: d.is_feasible(),
        violation: d.violation,
        worst_margin: worst_margin(&d.constraints),
    }
}

/// The smallest margin of a constraint vector laid out as `design::problem::constraint_vector`
/// lays it out: the margins, then the completion margin, which counts only when negative (it
/// is 0 for every completed run and would otherwise always be the worst).
fn worst_margin(constraints: &[f64]) -> f64 {
    let Some((&completion, margins)) = constraints.split_last() else {
        return 0.0;
    };
    let worst = margins.iter().copied().fold(f64::INFINITY, f64::min);
    if completion < 0.0 {
        worst.min(completion)
    } else {
        worst
    }
}

fn min_max(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if lo.is_finite() && hi.is_finite() {
        (lo, hi)
    } else {
        (0.0, 1.0)
    }
}
