//! Convergence on problems with known Pareto fronts: population 100, 250 generations,
//! the paper's other defaults, median over five seeds.
//!
//! The yardstick for two objectives is the largest hypervolume that 100 points on the true
//! front can have (computed exactly over a dense sample of the front), not the volume under
//! the continuous front: N points leave a staircase gap of about (∫ sqrt|f2'| df1)^2 / 2N
//! even when placed optimally, 0.82 % of ZDT2's continuous volume at N = 100, so "within 1 %
//! of the continuous front" would test the population size rather than the optimizer.
//! For DTLZ2 see `dtlz2_converges_onto_the_sphere`.

use std::sync::atomic::AtomicBool;

use servopt::moo::testproblems::{Dtlz2, KnownFront, MixedZdt, Tnk, Zdt, ZdtShape};
use servopt::moo::{normalized_hypervolume, Config, GenerationReport, Nsga2, Stop};

const POPULATION: usize = 100;
const GENERATIONS: usize = 250;
const SEEDS: [u64; 5] = [1, 2, 3, 4, 5];

/// The final report of a default run on `problem`, hypervolume normalized by its true front.
fn final_report<P: KnownFront>(problem: &P, seed: u64) -> GenerationReport {
    let config = Config {
        population: POPULATION,
        generations: GENERATIONS,
        seed,
        threads: 1,
        hv_bounds: Some(problem.front_bounds()),
        ..Config::default()
    };
    let mut engine = Nsga2::new(problem, config).expect("valid setup");
    let stop = engine.run(&mut |_: &GenerationReport| {}, &AtomicBool::new(false));
    assert_eq!(stop.expect("run completes"), Stop::Completed);
    engine.report()
}

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

fn median_hypervolume<P: KnownFront>(problem: &P) -> f64 {
    median(
        SEEDS
            .iter()
            .map(|&s| final_report(problem, s).hypervolume)
            .collect(),
    )
}

/// Largest normalized hypervolume of `n` points chosen from `samples` points of the true
/// front, by dynamic programming over the points sorted by f1: choosing point j followed by
/// point k adds the rectangle (x_k - x_j) * (1.1 - y_j).
fn best_hypervolume<P: KnownFront>(problem: &P, n: usize, samples: usize) -> f64 {
    let bounds = problem.front_bounds();
    let mut points: Vec<(f64, f64)> = problem
        .true_front(samples)
        .iter()
        .map(|f| {
            let scale = |k: usize| (f[k] - bounds.ideal[k]) / (bounds.nadir[k] - bounds.ideal[k]);
            (scale(0), scale(1))
        })
        .collect();
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    let r = 1.1;
    let height: Vec<f64> = points.iter().map(|p| r - p.1).collect();
    // best[j]: largest volume of the current count of points whose leftmost is j.
    let mut best: Vec<f64> = points.iter().map(|p| (r - p.0) * (r - p.1)).collect();
    for _ in 1..n.min(points.len()) {
        let mut next = vec![f64::NEG_INFINITY; points.len()];
        for j in 0..points.len() {
            for k in j + 1..points.len() {
                let v = (points[k].0 - points[j].0) * height[j] + best[k];
                next[j] = next[j].max(v);
            }
        }
        best = next;
    }
    best.into_iter().fold(f64::NEG_INFINITY, f64::max)
}

fn assert_within_one_percent<P: KnownFront>(name: &str, problem: &P) {
    let reached = median_hypervolume(problem);
    let best = best_hypervolume(problem, POPULATION, 800);
    let continuous = problem.true_hypervolume();
    eprintln!("{name}: median {reached:.5}, best of N {best:.5}, continuous {continuous:.5}");
    assert!(
        best < continuous,
        "{name}: an N-point front cannot beat the continuous one"
    );
    assert!(
        reached >= 0.99 * best,
        "{name}: median hypervolume {reached:.5} is more than 1 % below {best:.5} \
         (continuous front {continuous:.5})"
    );
}

#[test]
fn zdt1_reaches_the_front() {
    assert_within_one_percent("ZDT1", &Zdt::standard(ZdtShape::Zdt1));
}

#[test]
fn zdt2_reaches_the_front() {
    assert_within_one_percent("ZDT2", &Zdt::standard(ZdtShape::Zdt2));
}

#[test]
fn zdt3_reaches_the_front() {
    assert_within_one_percent("ZDT3", &Zdt::standard(ZdtShape::Zdt3));
}

#[test]
fn tnk_reaches_the_constrained_front() {
    let problem = Tnk::default();
    assert_within_one_percent("TNK", &problem);
    assert!(final_report(&problem, 1)
        .front
        .iter()
        .all(|d| d.is_feasible()));
}

#[test]
fn mixed_integer_front_has_the_known_integers() {
    let problem = MixedZdt::default();
    assert_within_one_percent("MixedZdt", &problem);
    let front = final_report(&problem, 1).front;
    assert!(front.len() > POPULATION / 2);
    for design in front {
        assert_eq!(design.x[1..5], MixedZdt::INTEGERS, "{:?}", design.x);
        assert_eq!(design.x[6], MixedZdt::LOG_INTEGER, "{:?}", design.x);
        assert!(
            (design.x[5] / MixedZdt::LOG_REAL - 1.0).abs() < 0.05,
            "{:?}",
            design.x
        );
    }
}

/// On a two-dimensional front 100 points cannot come within 1 % of the continuous volume
/// 1.1^3 - pi/6: a regular 105-point (Das-Dennis) set on the sphere is 7.2 % below it, and
/// NSGA-II's crowding distance spreads points less evenly in three objectives (a further
/// ~6 %, the known weakness that led to NSGA-III). So the test asks for convergence, the
/// front's median distance from the origin within 1 % of the true radius 1, and for a
/// volume of at least 85 % of the continuous one (measured: about 87 %).
#[test]
fn dtlz2_converges_onto_the_sphere() {
    let problem = Dtlz2::standard();
    let reports: Vec<GenerationReport> = SEEDS.iter().map(|&s| final_report(&problem, s)).collect();
    let radius_excess = median(
        reports
            .iter()
            .map(|r| {
                let radii = r
                    .front
                    .iter()
                    .map(|d| d.objectives.iter().map(|f| f * f).sum::<f64>().sqrt() - 1.0);
                median(radii.collect())
            })
            .collect(),
    );
    let hv = median(reports.iter().map(|r| r.hypervolume).collect());
    let continuous = problem.true_hypervolume();
    eprintln!(
        "DTLZ2: median radius 1 + {radius_excess:.4}, median {hv:.5}, continuous {continuous:.5}"
    );
    assert!(radius_excess < 0.01, "median radius 1 + {radius_excess:.4}");
    assert!(
        hv >= 0.85 * continuous,
        "median hypervolume {hv:.5} of {continuous:.5}"
    );
}

#[test]
fn dense_fronts_match_analytic_volumes() {
    let zdt1 = Zdt::standard(ZdtShape::Zdt1);
    let zdt2 = Zdt::standard(ZdtShape::Zdt2);
    // Under the continuous front plus the strip past f1 = 1: 0.1 + int f2 + 0.11.
    assert!((zdt1.true_hypervolume() - (0.21 + 2.0 / 3.0)).abs() < 1e-3);
    assert!((zdt2.true_hypervolume() - (0.21 + 1.0 / 3.0)).abs() < 1e-3);
    // A sampled sphere's staircase approaches the exact volume from below, its gap
    // shrinking with the grid spacing.
    let dtlz2 = Dtlz2::standard();
    let exact = dtlz2.true_hypervolume();
    let gap = |samples: usize| {
        let front = dtlz2.true_front(samples);
        exact - normalized_hypervolume(&front, Some(&dtlz2.front_bounds())).expect("3 objectives")
    };
    let (coarse, fine) = (gap(625), gap(2500));
    assert!(
        fine > 0.0 && fine < 0.6 * coarse,
        "gaps {coarse} then {fine}"
    );
    assert!((dtlz2.true_hypervolume() - (1.331 - std::f64::consts::PI / 6.0)).abs() < 1e-12);
}
