//! Settings of the NSGA-II run.

use serde::{Deserialize, Serialize};

use super::error::MooError;

/// Fixed normalization bounds for the hypervolume: objective `i` maps to
/// `(f_i - ideal_i) / (nadir_i - ideal_i)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bounds {
    pub ideal: Vec<f64>,
    pub nadir: Vec<f64>,
}

/// NSGA-II settings. Defaults are the servopt paper's (Padilla-Garcia et al., Table 2); the
/// operators' distribution indices are also Deb et al.'s (2002) choice.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// Population size N; also the number of offspring per generation.
    pub population: usize,
    /// Number of generations `run` goes to (counted from the initial population, generation 0).
    pub generations: usize,
    /// Probability that a selected pair undergoes SBX at all.
    pub crossover_probability: f64,
    /// SBX distribution index: larger keeps children closer to their parents.
    pub eta_c: f64,
    /// Per-variable mutation probability; `None` means 1/n for n variables.
    pub mutation_probability: Option<f64>,
    /// Polynomial mutation distribution index.
    pub eta_m: f64,
    pub seed: u64,
    /// Evaluation threads; 0 lets rayon choose (one per core), 1 evaluates on the calling
    /// thread. Does not change results.
    pub threads: usize,
    /// Hypervolume normalization; `None` uses each front's own ideal and nadir.
    pub hv_bounds: Option<Bounds>,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            population: 100,
            generations: 1300,
            crossover_probability: 0.7,
            eta_c: 20.0,
            mutation_probability: None,
            eta_m: 20.0,
            seed: 0,
            threads: 0,
            hv_bounds: None,
        }
    }
}

impl Config {
    /// Checks the settings against a problem with `n_variables` and `n_objectives`.
    pub fn validate(&self, n_variables: usize, n_objectives: usize) -> Result<(), MooError> {
        if self.population < 2 {
            return Err(bad("population must be at least 2"));
        }
        check_probability("crossover_probability", self.crossover_probability)?;
        if let Some(p) = self.mutation_probability {
            check_probability("mutation_probability", p)?;
        }
        check_index("eta_c", self.eta_c)?;
        check_index("eta_m", self.eta_m)?;
        if let Some(bounds) = &self.hv_bounds {
            check_bounds(bounds, n_objectives)?;
        }
        if n_variables == 0 {
            return Err(MooError::Problem("no decision variables".into()));
        }
        Ok(())
    }

    /// The mutation probability in force for `n_variables`.
    pub fn mutation_rate(&self, n_variables: usize) -> f64 {
        self.mutation_probability
            .unwrap_or(1.0 / n_variables.max(1) as f64)
    }
}

fn bad(reason: &str) -> MooError {
    MooError::Config(reason.to_string())
}

fn check_probability(name: &str, p: f64) -> Result<(), MooError> {
    if (0.0..=1.0).contains(&p) {
        Ok(())
    } else {
        Err(MooError::Config(format!(
            "{name} must be in [0, 1], got {p}"
        )))
    }
}

fn check_index(name: &str, eta: f64) -> Result<(), MooError> {
    if eta.is_finite() && eta >= 0.0 {
        Ok(())
    } else {
        Err(MooError::Config(format!(
            "{name} must be finite and >= 0, got {eta}"
        )))
    }
}

fn check_bounds(bounds: &Bounds, n_objectives: usize) -> Result<(), MooError> {
    if bounds.ideal.len() != n_objectives || bounds.nadir.len() != n_objectives {
        return Err(MooError::Config(format!(
            "hv_bounds need {n_objectives} values in ideal and nadir"
        )));
    }
    let ordered = bounds
        .ideal
        .iter()
        .zip(&bounds.nadir)
        .all(|(i, n)| i.is_finite() && n.is_finite() && n > i);
    if ordered {
        Ok(())
    } else {
        Err(bad("hv_bounds must be finite with nadir > ideal"))
    }
}
