//! Load cases: the scenario as each case sees it, prepared once, and how the outcomes of a
//! design's cases combine into the one outcome the search ranks.
//!
//! Rules (docs/load-cases.md):
//! - weights are normalised to sum 1, so f1 and f2 are duty-weighted means over the cases
//!   (per cycle of the duty), and a one-case scenario keeps its objectives exactly;
//! - f3 is the design's weight, the same in every case;
//! - a design is feasible only if it is feasible in every case: each margin of the combined
//!   outcome is the smallest of that margin over the cases, so the engine's constraint vector
//!   has the length of one case's;
//! - in search mode the cases run in file order and stop at the first infeasible one; the
//!   cases not run leave f1 and f2 infinite (such a design ranks by its violation alone).

use crate::design::evaluate::{resolve_cycle, Objectives, Outcome};
use crate::scenario::{Case, Scenario, Task};
use crate::sim::metrics::Energy;
use crate::sim::RunEnd;

/// Name of the one case of a scenario without `[[cases]]`.
pub const NOMINAL: &str = "nominal";

/// One load case as the evaluator runs it.
#[derive(Debug, Clone)]
pub struct CaseView {
    pub name: String,
    /// Normalised: the weights of a scenario's cases sum to 1.
    pub weight: f64,
    /// The scenario with this case's task, plant scales and bus voltage in place of the
    /// file's `[task]`, `[plant]` and electrical limits; its `cases` and `tasks` are empty.
    pub scenario: Scenario,
}

/// The cases of `s`, in file order; one "nominal" case of weight 1 when it has none.
pub fn views(s: &Scenario) -> Vec<CaseView> {
    if s.cases.is_empty() {
        return vec![CaseView {
            name: NOMINAL.to_string(),
            weight: 1.0,
            scenario: bare(s),
        }];
    }
    let weights = weights(s);
    s.cases
        .iter()
        .zip(weights)
        .map(|(c, weight)| CaseView {
            name: c.name.clone(),
            weight,
            scenario: view(s, c),
        })
        .collect()
}

/// The normalised weights of the scenario's `[[cases]]`, in file order.
pub fn weights(s: &Scenario) -> Vec<f64> {
    normalised(s.cases.iter().map(|c| c.weight).collect())
}

/// Positive finite weights scaled to sum 1. Weights whose sum overflows (each finite, as
/// loading requires) are first scaled by the largest, so that none becomes 0.
fn normalised(mut w: Vec<f64>) -> Vec<f64> {
    let mut total: f64 = w.iter().sum();
    if total == f64::INFINITY {
        let top = w.iter().copied().fold(0.0, f64::max);
        w.iter_mut().for_each(|x| *x /= top);
        total = w.iter().sum();
    }
    w.into_iter().map(|x| x / total).collect()
}

fn bare(s: &Scenario) -> Scenario {
    let mut v = s.clone();
    v.cases.clear();
    v.tasks.clear();
    v
}

fn view(s: &Scenario, c: &Case) -> Scenario {
    let mut v = bare(s);
    v.task = c.task.clone();
    v.plant = c.plant;
    // V_N and V_max of (62)-(63) are fractions of the bus, and so is what the drive can apply
    v.electrical.max_voltage_per_bus *= c.bus_voltage_scale;
    v.electrical.continuous_voltage_per_bus *= c.bus_voltage_scale;
    v
}

/// One case's outcome within a design's.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseOutcome {
    pub name: String,
    /// Normalised weight.
    pub weight: f64,
    /// As one case alone would give it (its own `cases` empty).
    pub outcome: Outcome,
}

/// Combines the outcomes of the cases run, in the order of `views` (fewer than `views` when
/// the search stopped at an infeasible case). `weight` is f3.
pub fn aggregate(views: &[&CaseView], outcomes: Vec<Outcome>, weight: f64) -> Outcome {
    let all_ran = outcomes.len() == views.len();
    let weighted = |f: fn(&Objectives) -> f64| {
        if !all_ran {
            return f64::INFINITY;
        }
        views
            .iter()
            .zip(&outcomes)
            .fold(0.0, |sum, (v, o)| sum + v.weight * f(&o.objectives))
    };
    let objectives = Objectives {
        energy: weighted(|o| o.energy),
        tracking: weighted(|o| o.tracking),
        weight,
    };
    let energy_j = views
        .iter()
        .zip(&outcomes)
        .fold(Energy::default(), |sum, (v, o)| {
            sum.add_scaled(v.weight, &o.metrics.energy_j)
        });
    let (margins, margin_cases) = worst_margins(&outcomes);
    let completion = outcomes
        .iter()
        .map(|o| o.completion)
        .fold(0.0_f64, f64::min);
    let end = outcomes
        .iter()
        .map(|o| o.end)
        .find(|e| *e != RunEnd::Completed)
        .unwrap_or(RunEnd::Completed);
    let governing = governing_case(&outcomes);
    let steps = outcomes.iter().map(|o| o.steps).sum();
    let metrics = outcomes[governing].metrics.clone();
    let cases = views
        .iter()
        .zip(outcomes)
        .map(|(v, outcome)| CaseOutcome {
            name: v.name.clone(),
            weight: v.weight,
            outcome,
        })
        .collect();
    Outcome {
        objectives,
        margins,
        completion,
        end,
        metrics,
        steps,
        cases,
        margin_cases,
        governing,
        energy_j,
    }
}

/// Per margin, the smallest over the cases (value and limit of that case), and which case it
/// was (the first on a tie).
fn worst_margins(outcomes: &[Outcome]) -> (Vec<crate::design::Margin>, Vec<usize>) {
    let mut margins = outcomes[0].margins.clone();
    let mut which = vec![0; margins.len()];
    for (c, o) in outcomes.iter().enumerate().skip(1) {
        for (i, m) in o.margins.iter().enumerate() {
            if m.margin < margins[i].margin {
                margins[i] = *m;
                which[i] = c;
            }
        }
    }
    (margins, which)
}

/// The case with the smallest worst margin (the first on a tie): the one whose metrics the
/// combined outcome shows.
fn governing_case(outcomes: &[Outcome]) -> usize {
    let mut best = 0;
    for (c, o) in outcomes.iter().enumerate().skip(1) {
        if o.worst_margin() < outcomes[best].worst_margin() {
            best = c;
        }
    }
    best
}

/// The case in which the design's smallest margin occurs (the first on a tie), or the first
/// case whose run did not complete when that is worse ("nominal" for a scenario without
/// `[[cases]]`); `None` only for the outcome of one case itself, which lists no cases.
/// What the front file's `worst_case` column and a design file's margins name.
pub fn worst_case(o: &Outcome) -> Option<&str> {
    worst_case_index(o).map(|c| o.cases[c].name.as_str())
}

/// [`worst_case`] as the case's position in file order (in `o.cases`, which holds the cases
/// in that order, up to the one a search stopped at).
pub fn worst_case_index(o: &Outcome) -> Option<usize> {
    let margin = o
        .margins
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.margin.total_cmp(&b.1.margin));
    let by_margin = margin.and_then(|(i, m)| Some((*o.margin_cases.get(i)?, m.margin)));
    let unfinished = o
        .cases
        .iter()
        .position(|c| c.outcome.completion < 0.0)
        .map(|c| (c, o.cases[c].outcome.completion));
    let case = match (by_margin, unfinished) {
        (Some((c, m)), Some((u, done))) => Some(if done < m { u } else { c }),
        (a, b) => a.or(b).map(|(c, _)| c),
    }?;
    (case < o.cases.len()).then_some(case)
}

/// Sets `resolved_duration` of every task of `s` (the `[task]`, each `[tasks.<name>]` and
/// each case's own copy) to its resolved cycle's time, so that `Task::duration` counts the
/// moves timed by their limits. A task that cannot be resolved is left as it is: the
/// evaluator reports why.
pub fn time_tasks(s: &mut Scenario) {
    let time = |t: &Task| {
        let mut one = bare(s);
        one.task = t.clone();
        resolve_cycle(&one).ok().map(|c| c.duration)
    };
    let task = time(&s.task);
    let named: Vec<Option<f64>> = s.tasks.iter().map(|(_, t)| time(t)).collect();
    let cases: Vec<Option<f64>> = s.cases.iter().map(|c| time(&c.task)).collect();
    s.task.resolved_duration = task;
    for ((_, t), d) in s.tasks.iter_mut().zip(named) {
        t.resolved_duration = d;
    }
    for (c, d) in s.cases.iter_mut().zip(cases) {
        c.task.resolved_duration = d;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_are_normalised_and_absent_cases_are_one_nominal() {
        let loaded = crate::scenario::load_default().unwrap();
        let mut s = loaded.scenario;
        let v = views(&s);
        assert_eq!(v.len(), 1);
        assert_eq!((v[0].name.as_str(), v[0].weight), (NOMINAL, 1.0));
        assert_eq!(v[0].scenario.task, s.task);
        let case = |name: &str, weight: f64, bus: f64| Case {
            name: name.into(),
            weight,
            task_name: None,
            task: s.task.clone(),
            plant: s.plant,
            bus_voltage_scale: bus,
        };
        s.cases = vec![case("a", 3.0, 1.0), case("b", 1.0, 0.5)];
        let v = views(&s);
        assert_eq!(
            v.iter().map(|c| c.weight).collect::<Vec<_>>(),
            vec![0.75, 0.25]
        );
        s.cases[0].weight = f64::MAX;
        s.cases[1].weight = f64::MAX / 4.0;
        let huge: Vec<f64> = views(&s).iter().map(|c| c.weight).collect();
        assert_eq!(huge, vec![0.8, 0.2], "weights whose sum overflows");
        let el = |i: usize| v[i].scenario.electrical;
        assert_eq!(el(1).max_voltage_per_bus, 0.5 * el(0).max_voltage_per_bus);
        assert_eq!(
            el(1).continuous_voltage_per_bus,
            0.5 * el(0).continuous_voltage_per_bus
        );
    }
}
