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
    /// The evaluation number (`moo::Design::id`), which identifies the design in its run.
    pub id: u64,
    pub x: Vec<f64>,
    pub objectives: [f64; 3],
    pub feasible: bool,
    pub violation: f64,
    /// Smallest constraint margin (the completion margin included).
    pub worst_margin: f64,
    /// The constraint vector as `design::problem::constraint_vector` lays it out.
    pub constraints: Vec<f64>,
    /// The design's worst load case, its position in the scenario's `[[cases]]`
    /// (`design::problem::case_label`); 0 without cases.
    pub label: u32,
}

/// A column the table can be sorted by.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Column {
    Id,
    /// f1, f2 or f3, 0-based.
    Objective(usize),
    /// The worst margin (the violation for infeasible designs, which sorts the same way
    /// reversed: the least infeasible first when descending).
    WorstMargin,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sort {
    pub column: Column,
    pub descending: bool,
}

impl Sort {
    fn key(self, e: &Entry) -> f64 {
        match self.column {
            Column::Id => e.id as f64,
            Column::Objective(k) => e.objectives[k],
            Column::WorstMargin if e.feasible => e.worst_margin,
            Column::WorstMargin => -e.violation,
        }
    }
}

/// Caps on what the table and the plots show, in the objectives' own units.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Filter {
    /// Upper bound on f1, f2, f3.
    pub max: [Option<f64>; 3],
    /// Lower bound on the worst margin (infeasible designs never pass it).
    pub min_margin: Option<f64>,
}

impl Filter {
    pub fn is_empty(&self) -> bool {
        self.max.iter().all(Option::is_none) && self.min_margin.is_none()
    }

    pub fn passes(&self, e: &Entry) -> bool {
        let capped = self
            .max
            .iter()
            .zip(e.objectives)
            .all(|(cap, f)| cap.is_none_or(|c| f <= c));
        let margin = self
            .min_margin
            .is_none_or(|m| e.feasible && e.worst_margin >= m);
        capped && margin
    }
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

/// Designs reachable by a key: entry indices, among those the filter shows.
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
    /// Indices of the entries that pass `filter`, in table order.
    pub order: Vec<usize>,
    pub sort: Sort,
    pub filter: Filter,
    pub scales: [Scale; 3],
    pub picks: Picks,
}

impl Front {
    pub fn new(report: &GenerationReport, sort: Sort, filter: Filter) -> Self {
        let entries: Vec<Entry> = report.front.iter().map(entry).collect();
        let scales = [0, 1, 2]
            .map(|k| Scale::fit(entries.iter().map(move |e| e.objectives[k]), ALWAYS_LOG[k]));
        let mut front = Front {
            generation: report.generation,
            no_feasible: report.no_feasible,
            order: (0..entries.len()).collect(),
            entries,
            sort,
            filter,
            scales,
            picks: Picks::default(),
        };
        front.arrange(sort, filter);
        front
    }

    /// Sorts and filters the table; ties go by id, so the order never depends on the
    /// report's.
    pub fn arrange(&mut self, sort: Sort, filter: Filter) {
        self.sort = sort;
        self.filter = filter;
        let e = &self.entries;
        self.order = (0..e.len()).filter(|&i| filter.passes(&e[i])).collect();
        self.order.sort_by(|&a, &b| {
            let ord = sort
                .key(&e[a])
                .total_cmp(&sort.key(&e[b]))
                .then(e[a].id.cmp(&e[b].id));
            if sort.descending {
                ord.reverse()
            } else {
                ord
            }
        });
        self.picks = self.find_picks();
    }

    /// The row an entry not in the table would take in it: where the sort puts it.
    pub fn row_for(&self, entry: &Entry) -> usize {
        let key = self.sort.key(entry);
        self.order
            .iter()
            .take_while(|&&i| {
                let k = self.sort.key(&self.entries[i]);
                if self.sort.descending {
                    k > key
                } else {
                    k < key
                }
            })
            .count()
    }

    /// The entry of design `id`, if it is on the front.
    pub fn find(&self, id: u64) -> Option<usize> {
        self.entries.iter().position(|e| e.id == id)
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
        let mut by_axis: Vec<usize> = self.order.clone();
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
        // Among the designs shown: a pick hidden by the filter could not be seen or chosen.
        let argmin = |key: &dyn Fn(&Entry) -> f64| {
            let mut shown = self.order.clone();
            shown.sort_unstable();
            shown
                .into_iter()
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
        id: d.id,
        x: d.x.clone(),
        objectives,
        feasible: d.is_feasible(),
        violation: d.violation,
        worst_margin: worst_margin(&d.constraints),
        constraints: d.constraints.clone(),
        label: d.label,
    }
}

/// The smallest margin of a constraint vector laid out as `design::problem::constraint_vector`
/// lays it out: the margins, then the completion margin, which counts only when negative (it
/// is 0 for every completed run and would otherwise always be the worst).
pub fn worst_margin(constraints: &[f64]) -> f64 {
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
