//! The NSGA-II driver (Deb et al. 2002, Section III-C and Fig. 2): crowded binary tournament,
//! SBX and polynomial mutation, evaluation, and elitist survival of parents plus offspring.
//!
//! Determinism: every random number is drawn on the calling thread from one ChaCha8 stream,
//! and only the evaluations run in parallel, collected in order; a seed therefore gives the
//! same run bit for bit whatever the thread count.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::checkpoint::{setup_hash, Checkpoint, RngState};
use super::config::Bounds;
use super::config::Config;
use super::encoding::Codec;
use super::error::MooError;
use super::executor::{Costed, Executor, Local};
use super::fingerprint::{key, same_bits, KeySet};
use super::hypervolume::{front_bounds, normalized_volume};
use super::operators::{mutate, mutate_one, sbx};
use super::problem::{Evaluation, Problem};
use super::ranking::{rank, survivors, Ranking};

/// What a non-finite objective or constraint adds to a design's violation: large enough to
/// lose to any plausible finite violation, small enough that sums stay finite.
pub const NON_FINITE_PENALTY: f64 = 1e100;

/// How many designs the report shows when none is feasible.
pub const LEAST_INFEASIBLE_SHOWN: usize = 10;

/// Tries to push a duplicate child away by mutating one more gene before resampling it.
const REMUTATIONS: usize = 10;
/// Uniform resamples of a duplicate child after that, before dropping it.
const RESAMPLES: usize = 10;

/// One evaluated design, in the problem's units. Non-finite objectives are stored as
/// `f64::MAX` and non-finite constraints as `-NON_FINITE_PENALTY`, with the penalty counted
/// in `violation`, so every stored value is finite (and serializable).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Design {
    pub x: Vec<f64>,
    pub objectives: Vec<f64>,
    pub constraints: Vec<f64>,
    /// Sum of `max(0, -c_j)` plus penalties; 0 means feasible.
    pub violation: f64,
    /// The design's evaluation number in its run, 1-based: the n-th design the run evaluated
    /// has id n. Evaluations are numbered in the order the engine draws them (not the order
    /// threads finish them), so ids do not depend on the thread count, and they are saved in
    /// checkpoints, so a resumed run goes on numbering where it stopped. 0 only in files
    /// written before ids existed.
    #[serde(default)]
    pub id: u64,
    /// The problem's [`Evaluation::label`], carried for its callers and never read here.
    /// Checkpoints written before it existed lack it; a resumed run takes it from the
    /// re-evaluation that checks the population.
    #[serde(default, skip_serializing_if = "super::problem::is_zero")]
    pub label: u32,
}

impl Design {
    pub fn is_feasible(&self) -> bool {
        self.violation == 0.0
    }
}

/// A population member: its design plus the encoded genome the operators work on.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Individual {
    genome: Vec<f64>,
    design: Design,
}

impl Individual {
    pub fn design(&self) -> &Design {
        &self.design
    }

    /// The design's evaluation number, [`Design::id`].
    pub fn id(&self) -> u64 {
        self.design.id
    }
}

/// What one generation produced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GenerationReport {
    /// 0 is the initial population; each `step` adds one.
    pub generation: usize,
    /// Problem evaluations so far, the initial population included.
    pub evaluations: usize,
    /// Feasible members of the population.
    pub feasible: usize,
    /// No member is feasible: `front` then holds the least-infeasible designs instead.
    pub no_feasible: bool,
    /// The population's first non-dominated front, or up to [`LEAST_INFEASIBLE_SHOWN`]
    /// designs of lowest violation when `no_feasible`.
    pub front: Vec<Design>,
    /// Exact hypervolume of the front normalized by the run's fixed bounds (see
    /// [`Nsga2::hv_bounds`]), so that values compare across generations; 0 when
    /// `no_feasible`.
    pub hypervolume: f64,
    /// Wall time spent in the problem's `evaluate`, seconds.
    pub eval_seconds: f64,
    /// Wall time of the generation outside evaluation, seconds.
    pub engine_seconds: f64,
}

/// One generation's numbers, as a run's history keeps them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    pub generation: usize,
    pub evaluations: usize,
    pub feasible: usize,
    pub hypervolume: f64,
    pub front_size: usize,
}

impl Progress {
    pub fn of(r: &GenerationReport) -> Self {
        Progress {
            generation: r.generation,
            evaluations: r.evaluations,
            feasible: r.feasible,
            hypervolume: r.hypervolume,
            front_size: r.front.len(),
        }
    }
}

/// Called after each generation of [`Nsga2::run`].
pub trait Observer {
    fn observe(&mut self, report: &GenerationReport);
}

impl<F: FnMut(&GenerationReport)> Observer for F {
    fn observe(&mut self, report: &GenerationReport) {
        self(report)
    }
}

/// Why [`Nsga2::run`] returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// `config.generations` reached.
    Completed,
    /// The cancel flag was set; the population is that of the last completed generation.
    Cancelled,
}

/// The NSGA-II solver for one problem, its evaluations run by `E`.
pub struct Nsga2<'a, P: Problem + ?Sized, E: Executor = Local> {
    problem: &'a P,
    config: Config,
    codec: Codec,
    /// Runs each generation's evaluations: [`Local`] threads unless the caller gave another.
    executor: E,
    rng: ChaCha8Rng,
    population: Vec<Individual>,
    /// What each member of `population` cost to evaluate, in its order (seconds of one
    /// thread, NaN when the executor did not measure it): the children's predicted costs are
    /// their parents' (see [`predicted_cost`]), which an executor spreading a batch over
    /// workers uses to start the costly designs first. Scheduling only: not in checkpoints
    /// (a resumed run measures them again when it re-evaluates its population).
    costs: Vec<f64>,
    /// Ranks and crowding of `population`, for the tournament and the report.
    ranking: Ranking,
    generation: usize,
    evaluations: usize,
    /// Every generation's progress, the initial population's first; kept in checkpoints, so
    /// that a resumed run has its whole history.
    history: Vec<Progress>,
    /// The hypervolume's normalization, fixed for the run (see [`Nsga2::hv_bounds`]).
    hv_bounds: Option<Bounds>,
    hash: String,
    eval_seconds: f64,
    engine_seconds: f64,
}

impl<'a, P: Problem + ?Sized> Nsga2<'a, P> {
    /// Validates the settings, then draws and evaluates the initial population.
    pub fn new(problem: &'a P, config: Config) -> Result<Self, MooError> {
        let never = AtomicBool::new(false);
        Self::new_or_cancel(problem, config, &never)?
            .ok_or_else(|| MooError::Problem("cancelled".into()))
    }

    /// [`Nsga2::new`], abandoned once `cancel` is set (checked before each evaluation):
    /// `None` then.
    pub fn new_or_cancel(
        problem: &'a P,
        config: Config,
        cancel: &AtomicBool,
    ) -> Result<Option<Self>, MooError> {
        let local = Local::new(config.threads)?;
        Self::new_on(problem, config, cancel, local)
    }

    /// Continues a run from `checkpoint`. `config` may differ from the saved one only in
    /// settings that do not change the search (threads, generations, hypervolume bounds);
    /// anything else, or another problem, is refused with [`MooError::CheckpointMismatch`].
    /// Pass `checkpoint.config.clone()` to continue with the saved settings.
    ///
    /// The population is re-evaluated (one generation's cost) and a member whose stored
    /// evaluation differs bit for bit is refused with [`MooError::CheckpointCorrupt`]: an
    /// edited checkpoint must not steer the run, even one whose digest was recomputed.
    pub fn resume(
        problem: &'a P,
        config: Config,
        checkpoint: Checkpoint,
    ) -> Result<Self, MooError> {
        let local = Local::new(config.threads)?;
        Self::resume_on(problem, config, checkpoint, local)
    }
}

impl<'a, P: Problem + ?Sized, E: Executor> Nsga2<'a, P, E> {
    /// [`Nsga2::new_or_cancel`] with the evaluations run by `executor` (another process's
    /// workers, say) instead of threads of this one; `config.threads` is then not used.
    pub fn new_on(
        problem: &'a P,
        config: Config,
        cancel: &AtomicBool,
        executor: E,
    ) -> Result<Option<Self>, MooError> {
        let rng = ChaCha8Rng::seed_from_u64(config.seed);
        let mut engine = Self::empty(problem, config, rng, executor)?;
        let start = Instant::now();
        let mut seen = KeySet::default();
        let n = engine.config.population;
        // a population no memory can hold is an error, not a capacity-overflow panic
        let mut children: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
        children
            .try_reserve_exact(n)
            .map_err(|_| MooError::Config(format!("population {n} is too large to allocate")))?;
        let unknown = vec![f64::NAN; n];
        for _ in 0..n {
            let genome = engine.codec.random_genome(&mut engine.rng);
            // A space smaller than the population forces duplicates.
            let child = engine.unique(genome.clone(), &mut seen).unwrap_or_else(|| {
                let x = engine.codec.decode(&genome);
                (genome, x)
            });
            children.push(child);
        }
        let Some((population, costs)) = engine.evaluate(children, &unknown, cancel)? else {
            return Ok(None);
        };
        engine.population = population;
        engine.costs = costs;
        engine.refresh_ranking();
        engine.freeze_bounds();
        engine.engine_seconds = start.elapsed().as_secs_f64() - engine.eval_seconds;
        let progress = Progress::of(&engine.report());
        engine.history.push(progress);
        Ok(Some(engine))
    }

    /// [`Nsga2::resume`] with the evaluations run by `executor` (see [`Nsga2::new_on`]).
    pub fn resume_on(
        problem: &'a P,
        config: Config,
        checkpoint: Checkpoint,
        executor: E,
    ) -> Result<Self, MooError> {
        let rng = checkpoint.rng.restore()?;
        let mut engine = Self::empty(problem, config, rng, executor)?;
        if checkpoint.hash != engine.hash {
            return Err(MooError::CheckpointMismatch {
                expected: engine.hash,
                found: checkpoint.hash,
            });
        }
        engine.check_saved(&checkpoint.population)?;
        let (labels, costs) = engine.verify_saved(&checkpoint.population, checkpoint.generation)?;
        engine.costs = costs;
        engine.population = checkpoint.population;
        for (member, label) in engine.population.iter_mut().zip(labels) {
            member.design.label = label;
        }
        engine.generation = checkpoint.generation;
        engine.evaluations = checkpoint.evaluations;
        engine.history = checkpoint.history;
        if engine.hv_bounds.is_none() {
            engine.hv_bounds = checkpoint.hv_bounds;
        }
        engine.refresh_ranking();
        engine.freeze_bounds();
        Ok(engine)
    }

    fn empty(
        problem: &'a P,
        config: Config,
        rng: ChaCha8Rng,
        executor: E,
    ) -> Result<Self, MooError> {
        if problem.n_objectives() == 0 {
            return Err(MooError::Problem("no objectives".into()));
        }
        config.validate(problem.variables().len(), problem.n_objectives())?;
        let codec = Codec::new(problem.variables())?;
        let hash = setup_hash(problem, &config)?;
        Ok(Self {
            problem,
            codec,
            executor,
            rng,
            population: Vec::new(),
            costs: Vec::new(),
            ranking: Ranking::default(),
            generation: 0,
            evaluations: 0,
            history: Vec::new(),
            hv_bounds: config.hv_bounds.clone(),
            config,
            hash,
            eval_seconds: 0.0,
            engine_seconds: 0.0,
        })
    }

    /// Runs one generation and reports on the new population.
    pub fn step(&mut self) -> Result<GenerationReport, MooError> {
        let never = AtomicBool::new(false);
        Ok(self
            .step_or_cancel(&never)?
            .unwrap_or_else(|| self.report()))
    }

    /// [`Nsga2::step`], abandoned as soon as `cancel` is set: it is checked before each
    /// evaluation, so a generation of slow evaluations stops within about one of them per
    /// thread. `None` when cancelled; the engine is then exactly as before the call (the RNG
    /// included), so a checkpoint taken then resumes the same run. So it is after an error.
    pub fn step_or_cancel(
        &mut self,
        cancel: &AtomicBool,
    ) -> Result<Option<GenerationReport>, MooError> {
        let start = Instant::now();
        let rng = self.rng.clone();
        let (children, predicted) = self.breed();
        let offspring = match self.evaluate(children, &predicted, cancel) {
            Ok(Some(offspring)) => offspring,
            // as if the generation had not started, so that a checkpoint still resumes the run
            other => {
                self.rng = rng;
                return other.map(|_| None);
            }
        };
        self.survive(offspring);
        self.refresh_ranking();
        self.freeze_bounds();
        self.generation += 1;
        self.engine_seconds = start.elapsed().as_secs_f64() - self.eval_seconds;
        let report = self.report();
        self.history.push(Progress::of(&report));
        Ok(Some(report))
    }

    /// Steps until `config.generations`, calling `observer` after each generation. A set
    /// `cancel` abandons the generation under way (see [`Nsga2::step_or_cancel`]).
    pub fn run<O: Observer + ?Sized>(
        &mut self,
        observer: &mut O,
        cancel: &AtomicBool,
    ) -> Result<Stop, MooError> {
        while self.generation < self.config.generations {
            match self.step_or_cancel(cancel)? {
                Some(report) => observer.observe(&report),
                None => return Ok(Stop::Cancelled),
            }
        }
        Ok(Stop::Completed)
    }

    /// The hypervolume's normalization: `config.hv_bounds` when given, else the ideal and
    /// nadir of the first feasible front, frozen from then on (and saved in checkpoints).
    /// Fixed bounds make the hypervolume of one generation comparable with another's; a
    /// front renormalized by its own extremes would not be (its value can fall while the
    /// front improves). Later fronts mostly lie inside the first feasible front's box, as
    /// they dominate it; a part beyond the reference point (1.1 in normalized units) adds
    /// nothing, as in any hypervolume with a fixed reference.
    pub fn hv_bounds(&self) -> Option<&Bounds> {
        self.hv_bounds.as_ref()
    }

    fn freeze_bounds(&mut self) {
        if self.hv_bounds.is_some() {
            return;
        }
        let m = self.problem.n_objectives();
        let feasible: Vec<&[f64]> = self
            .ranking
            .fronts
            .first()
            .into_iter()
            .flatten()
            .map(|&i| &self.population[i].design)
            .filter(|d| d.is_feasible())
            .map(|d| d.objectives.as_slice())
            .collect();
        if feasible.is_empty() {
            return;
        }
        let mut bounds = front_bounds(&feasible, m);
        // A front of one design, or one flat in an objective, has no span to scale by: give
        // that objective its own magnitude as span, so that later designs still fall inside.
        for (lo, hi) in bounds.ideal.iter().zip(bounds.nadir.iter_mut()) {
            let scale = lo.abs().max(1.0);
            if *hi - *lo <= 1e-9 * scale {
                *hi = *lo + scale;
            }
        }
        self.hv_bounds = Some(bounds);
    }

    /// Every generation's progress so far, the initial population's first.
    pub fn history(&self) -> &[Progress] {
        &self.history
    }

    /// The report for the current population, with the timings of the last generation.
    pub fn report(&self) -> GenerationReport {
        let feasible = self
            .population
            .iter()
            .filter(|i| i.design.is_feasible())
            .count();
        let no_feasible = feasible == 0;
        // Infeasible fronts are ordered by violation, so the first ones flattened are the
        // least infeasible designs.
        let members: Vec<usize> = if no_feasible {
            self.ranking
                .fronts
                .iter()
                .flatten()
                .take(LEAST_INFEASIBLE_SHOWN)
                .copied()
                .collect()
        } else {
            self.ranking.fronts.first().cloned().unwrap_or_default()
        };
        let front: Vec<Design> = members
            .iter()
            .map(|&i| self.population[i].design.clone())
            .collect();
        let hypervolume = if no_feasible {
            0.0
        } else {
            let points: Vec<&[f64]> = front.iter().map(|d| d.objectives.as_slice()).collect();
            normalized_volume(
                &points,
                self.hv_bounds.as_ref(),
                self.problem.n_objectives(),
            )
        };
        GenerationReport {
            generation: self.generation,
            evaluations: self.evaluations,
            feasible,
            no_feasible,
            front,
            hypervolume,
            eval_seconds: self.eval_seconds,
            engine_seconds: self.engine_seconds,
        }
    }

    /// The full state, for [`Checkpoint::save`] and [`Nsga2::resume`].
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            format: Checkpoint::FORMAT,
            hash: self.hash.clone(),
            config: self.config.clone(),
            generation: self.generation,
            evaluations: self.evaluations,
            rng: RngState::save(&self.rng),
            population: self.population.clone(),
            history: self.history.clone(),
            hv_bounds: self.hv_bounds.clone(),
        }
    }

    pub fn population(&self) -> &[Individual] {
        &self.population
    }

    pub fn generation(&self) -> usize {
        self.generation
    }

    pub fn evaluations(&self) -> usize {
        self.evaluations
    }

    pub fn config(&self) -> &Config {
        &self.config
    }

    /// Hex SHA-256 of the search settings and the problem's variables (see [`Checkpoint`]).
    pub fn hash(&self) -> &str {
        &self.hash
    }

    /// Up to N children by crowded tournament, SBX and mutation. A child that duplicates a
    /// member or an earlier child and cannot be made unique is dropped, so that the
    /// population never holds two copies of a design once it has none. With each child, its
    /// predicted cost.
    fn breed(&mut self) -> (Vec<(Vec<f64>, Vec<f64>)>, Vec<f64>) {
        let n = self.config.population;
        let mut seen: KeySet = self.population.iter().map(|i| key(&i.design.x)).collect();
        let mut contestants = Contestants::new(n);
        let mut children = Vec::with_capacity(n);
        let mut predicted = Vec::with_capacity(n);
        let rate = self.config.mutation_rate(self.codec.len());
        for pair in 0..n.div_ceil(2) {
            let a = self.tournament(&mut contestants);
            let b = self.tournament(&mut contestants);
            let (pa, pb) = (&self.population[a].genome, &self.population[b].genome);
            let (ca, cb) = (self.cost(a), self.cost(b));
            let ((c1, c2), costs) = if self.rng.random::<f64>() < self.config.crossover_probability
            {
                let both = predicted_cost(ca, cb);
                let children = sbx(
                    pa,
                    pb,
                    self.codec.intervals(),
                    self.config.eta_c,
                    &mut self.rng,
                );
                (children, [both, both])
            } else {
                ((pa.to_vec(), pb.to_vec()), [ca, cb])
            };
            // With an odd N the last pair has room for one child.
            let room = (n - 2 * pair).min(2);
            for (mut child, cost) in [c1, c2].into_iter().zip(costs).take(room) {
                mutate(
                    &mut child,
                    self.codec.intervals(),
                    rate,
                    self.config.eta_m,
                    &mut self.rng,
                );
                if let Some(child) = self.unique(child, &mut seen) {
                    children.push(child);
                    predicted.push(cost);
                }
            }
        }
        (children, predicted)
    }

    /// What member `i` cost to evaluate; NaN when unknown.
    fn cost(&self, i: usize) -> f64 {
        self.costs.get(i).copied().unwrap_or(f64::NAN)
    }

    /// Binary tournament under the crowded-comparison operator with constrained domination
    /// (Deb et al. 2002, Sections III-C and VI-B); ties go to a coin flip.
    fn tournament(&mut self, contestants: &mut Contestants) -> usize {
        let a = contestants.next(&mut self.rng);
        let b = contestants.next(&mut self.rng);
        let (da, db) = (&self.population[a].design, &self.population[b].design);
        let order = da
            .violation
            .total_cmp(&db.violation)
            .then(self.ranking.rank[a].cmp(&self.ranking.rank[b]))
            .then(self.ranking.crowding[b].total_cmp(&self.ranking.crowding[a]));
        match order {
            std::cmp::Ordering::Less => a,
            std::cmp::Ordering::Greater => b,
            std::cmp::Ordering::Equal => {
                if self.rng.random::<bool>() {
                    a
                } else {
                    b
                }
            }
        }
    }

    /// Returns `genome` with its decoded vector, altered if needed so that the decoded
    /// vector is not in `seen`: first by mutating one more gene at a time, then by uniform
    /// resampling. `None` when all attempts collide (a tiny or crowded discrete space).
    fn unique(&mut self, mut genome: Vec<f64>, seen: &mut KeySet) -> Option<(Vec<f64>, Vec<f64>)> {
        for attempt in 0..=REMUTATIONS + RESAMPLES {
            if attempt > REMUTATIONS {
                genome = self.codec.random_genome(&mut self.rng);
            } else if attempt > 0 {
                mutate_one(
                    &mut genome,
                    self.codec.intervals(),
                    self.config.eta_m,
                    &mut self.rng,
                );
            }
            let x = self.codec.decode(&genome);
            if seen.insert(key(&x)) {
                return Some((genome, x));
            }
        }
        None
    }

    /// Evaluates in parallel, in order, then checks and sanitizes the results and numbers
    /// them on from the evaluation counter; with what each cost. `None`, with nothing
    /// changed, once `cancel` is seen set before an evaluation.
    #[allow(clippy::type_complexity)]
    fn evaluate(
        &mut self,
        children: Vec<(Vec<f64>, Vec<f64>)>,
        predicted: &[f64],
        cancel: &AtomicBool,
    ) -> Result<Option<(Vec<Individual>, Vec<f64>)>, MooError> {
        let start = Instant::now();
        let xs: Vec<&[f64]> = children.iter().map(|(_, x)| x.as_slice()).collect();
        // the batch belongs to the next generation, or is the initial population's
        let generation = self.generation + usize::from(!self.population.is_empty());
        let evaluations = self.evaluate_all(generation, &xs, predicted, cancel);
        self.eval_seconds = start.elapsed().as_secs_f64();
        let Some(Costed { evaluations, costs }) = evaluations? else {
            return Ok(None);
        };
        let first = self.evaluations as u64 + 1;
        let evaluated: Vec<Individual> = children
            .into_iter()
            .zip(evaluations)
            .zip(first..)
            .map(|(((genome, x), e), id)| {
                let design = self.design(x, e, id)?;
                Ok(Individual { genome, design })
            })
            .collect::<Result<_, MooError>>()?;
        self.evaluations += evaluated.len();
        Ok(Some((evaluated, costs)))
    }

    /// The problem's evaluations of `xs`, in order, by the executor, with what each cost;
    /// `None` when `cancel` was raised before every design was evaluated.
    fn evaluate_all(
        &self,
        generation: usize,
        xs: &[&[f64]],
        predicted: &[f64],
        cancel: &AtomicBool,
    ) -> Result<Option<Costed>, MooError> {
        let problem = self.problem;
        let evaluate = |x: &[f64]| problem.evaluate(x);
        let evaluations = self
            .executor
            .evaluate_costed(generation, xs, predicted, &evaluate, cancel)?;
        match evaluations {
            Some(c) if c.evaluations.len() != xs.len() || c.costs.len() != xs.len() => {
                Err(MooError::Executor(format!(
                    "the executor returned {} evaluations and {} costs for {} designs",
                    c.evaluations.len(),
                    c.costs.len(),
                    xs.len()
                )))
            }
            other => Ok(other),
        }
    }

    fn design(&self, x: Vec<f64>, e: Evaluation, id: u64) -> Result<Design, MooError> {
        self.check_shape(&e.objectives, &e.constraints)?;
        let non_finite_objectives = e.objectives.iter().filter(|f| !f.is_finite()).count();
        let objectives: Vec<f64> = e
            .objectives
            .iter()
            .map(|&f| if f.is_finite() { f } else { f64::MAX })
            .collect();
        let constraints: Vec<f64> = e
            .constraints
            .iter()
            .map(|&c| {
                if c.is_finite() {
                    c
                } else {
                    -NON_FINITE_PENALTY
                }
            })
            .collect();
        let shortfall: f64 = constraints.iter().map(|&c| (-c).max(0.0)).sum();
        let penalty = NON_FINITE_PENALTY * non_finite_objectives as f64;
        // `penalty` is +0 when there is none, which also turns a -0 shortfall into +0, so
        // every feasible design compares equal in the tournament.
        let violation = (shortfall + penalty).min(f64::MAX);
        Ok(Design {
            x,
            objectives,
            constraints,
            violation,
            id,
            label: e.label,
        })
    }

    fn check_shape(&self, objectives: &[f64], constraints: &[f64]) -> Result<(), MooError> {
        let (m, c) = (self.problem.n_objectives(), self.problem.n_constraints());
        if objectives.len() == m && constraints.len() == c {
            Ok(())
        } else {
            Err(MooError::EvaluationShape {
                objectives: objectives.len(),
                constraints: constraints.len(),
                expected_objectives: m,
                expected_constraints: c,
            })
        }
    }

    /// Keeps the best N of parents and offspring (Deb et al. 2002, Fig. 2).
    fn survive(&mut self, (offspring, costs): (Vec<Individual>, Vec<f64>)) {
        let mut merged = std::mem::take(&mut self.population);
        merged.extend(offspring);
        let mut merged_costs = std::mem::take(&mut self.costs);
        merged_costs.resize(merged.len() - costs.len(), f64::NAN);
        merged_costs.extend(costs);
        let (objectives, violation) = flatten(&merged, self.problem.n_objectives());
        let keep = survivors(
            &objectives,
            self.problem.n_objectives(),
            &violation,
            self.config.population,
        );
        // `keep` holds distinct indices, so each member is taken once.
        self.population = keep
            .iter()
            .map(|&i| std::mem::take(&mut merged[i]))
            .collect();
        self.costs = keep.iter().map(|&i| merged_costs[i]).collect();
    }

    fn refresh_ranking(&mut self) {
        let m = self.problem.n_objectives();
        let (objectives, violation) = flatten(&self.population, m);
        self.ranking = rank(&objectives, m, &violation);
    }

    fn check_saved(&self, population: &[Individual]) -> Result<(), MooError> {
        if population.len() != self.config.population {
            return Err(MooError::CheckpointCorrupt(format!(
                "{} members, the population is {}",
                population.len(),
                self.config.population
            )));
        }
        for member in population {
            let d = &member.design;
            self.check_shape(&d.objectives, &d.constraints)
                .map_err(|e| MooError::CheckpointCorrupt(e.to_string()))?;
            let consistent = self.codec.contains(&member.genome)
                && same_bits(&self.codec.decode(&member.genome), &d.x)
                && d.violation >= 0.0
                && d.objectives
                    .iter()
                    .chain(&d.constraints)
                    .all(|v| v.is_finite());
            if !consistent {
                return Err(MooError::CheckpointCorrupt(
                    "a member's genome, decision vector or evaluation is out of range".into(),
                ));
            }
        }
        Ok(())
    }

    /// Re-evaluates a saved population and refuses the first member whose stored evaluation
    /// differs bit for bit from the problem's. Evaluation is a pure function of `x`, so an
    /// honest checkpoint always matches; a mismatch means an edit (or a problem changed
    /// behind an unchanged identity). Returns the fresh labels, which are not compared (a
    /// checkpoint written before labels existed holds none), and what each member cost.
    fn verify_saved(
        &self,
        population: &[Individual],
        generation: usize,
    ) -> Result<(Vec<u32>, Vec<f64>), MooError> {
        let xs: Vec<&[f64]> = population.iter().map(|m| m.design.x.as_slice()).collect();
        let never = AtomicBool::new(false);
        let unknown = vec![f64::NAN; xs.len()];
        let Some(Costed { evaluations, costs }) =
            self.evaluate_all(generation, &xs, &unknown, &never)?
        else {
            return Ok((Vec::new(), unknown));
        };
        let mut labels = Vec::with_capacity(population.len());
        for (k, (member, e)) in population.iter().zip(evaluations).enumerate() {
            let fresh = self.design(member.design.x.clone(), e, member.design.id)?;
            if let Some(what) = first_difference(&member.design, &fresh) {
                return Err(MooError::CheckpointCorrupt(format!(
                    "population member {} of {}: {what}; the checkpoint was edited, or the \
                     problem changed since it was written",
                    k + 1,
                    population.len()
                )));
            }
            labels.push(fresh.label);
        }
        Ok((labels, costs))
    }
}

/// A child's predicted evaluation cost from its two parents' measured costs (NaN when
/// neither is known): the mean. Children lie near their parents, and a design's cost
/// follows from where it is (a design that runs to the end of its task costs more than one
/// stopped early).
fn predicted_cost(a: f64, b: f64) -> f64 {
    match (a.is_nan(), b.is_nan()) {
        (false, false) => 0.5 * (a + b),
        (false, true) => a,
        _ => b,
    }
}

/// The first value of `stored` that is not bit for bit the one of `fresh`, described.
fn first_difference(stored: &Design, fresh: &Design) -> Option<String> {
    let pairs = [
        ("objective", &stored.objectives, &fresh.objectives),
        ("constraint", &stored.constraints, &fresh.constraints),
    ];
    for (what, a, b) in pairs {
        for (i, (x, y)) in a.iter().zip(b.iter()).enumerate() {
            if x.to_bits() != y.to_bits() {
                return Some(format!(
                    "stored {what} {} is {x:e}, it re-evaluates to {y:e}",
                    i + 1
                ));
            }
        }
    }
    (stored.violation.to_bits() != fresh.violation.to_bits()).then(|| {
        format!(
            "stored violation is {:e}, it re-evaluates to {:e}",
            stored.violation, fresh.violation
        )
    })
}

/// Row-major objectives and the violations of `members`.
fn flatten(members: &[Individual], m: usize) -> (Vec<f64>, Vec<f64>) {
    let mut objectives = Vec::with_capacity(members.len() * m);
    let mut violation = Vec::with_capacity(members.len());
    for member in members {
        objectives.extend_from_slice(&member.design.objectives);
        violation.push(member.design.violation);
    }
    (objectives, violation)
}

/// Tournament entrants drawn from successive shuffles of the population, as in Deb's code:
/// each member enters the same number of tournaments, give or take one.
struct Contestants {
    order: Vec<usize>,
    next: usize,
}

impl Contestants {
    fn new(n: usize) -> Self {
        Self {
            order: (0..n).collect(),
            next: n,
        }
    }

    fn next(&mut self, rng: &mut ChaCha8Rng) -> usize {
        if self.next == self.order.len() {
            self.order.shuffle(rng);
            self.next = 0;
        }
        self.next += 1;
        self.order[self.next - 1]
    }
}
