//! Saving and resuming a run.
//!
//! A checkpoint holds everything the next generation depends on: the population with its
//! evaluations (parents are never re-evaluated), the RNG position, the counters and the
//! configuration. Resuming from it continues the run exactly as if it had not stopped.
//! Floats are written by serde_json in shortest round-trip form and read back with its
//! `float_roundtrip` feature, so they come back bit for bit.

use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::config::{Bounds, Config};
use super::engine::{Individual, Progress};
use super::error::MooError;
use super::problem::{Problem, Variable};

/// The saved state of a run; see the module docs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// Layout version of this struct, [`Checkpoint::FORMAT`].
    pub format: u32,
    /// [`setup_hash`] of the run that wrote it.
    pub hash: String,
    pub config: Config,
    pub generation: usize,
    pub evaluations: usize,
    pub rng: RngState,
    pub population: Vec<Individual>,
    /// Every generation's progress up to this one, so that a resumed run keeps its whole
    /// history. Empty in checkpoints written before it was kept.
    #[serde(default)]
    pub history: Vec<Progress>,
    /// The run's hypervolume normalization once frozen (`Nsga2::hv_bounds`), so that a
    /// resumed run's values compare with the earlier ones.
    #[serde(default)]
    pub hv_bounds: Option<Bounds>,
}

impl Checkpoint {
    pub const FORMAT: u32 = 1;

    /// Writes the checkpoint atomically: to `<path>.tmp` in the same directory, flushed to
    /// disk, then renamed over `path`, so a crash leaves either the old or the new file.
    pub fn save(&self, path: &Path) -> Result<(), MooError> {
        let json = serde_json::to_vec(self)?;
        write_atomic(path, &json)
    }

    pub fn load(path: &Path) -> Result<Self, MooError> {
        let bytes = fs::read(path).map_err(|source| io_error(path, source))?;
        let checkpoint: Self = serde_json::from_slice(&bytes)?;
        if checkpoint.format != Self::FORMAT {
            return Err(MooError::CheckpointCorrupt(format!(
                "format {} is not the supported {}",
                checkpoint.format,
                Self::FORMAT
            )));
        }
        Ok(checkpoint)
    }
}

/// Position of the ChaCha8 stream. The word position is a decimal string because it is a
/// u128, which JSON numbers do not carry exactly.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RngState {
    pub seed: [u8; 32],
    pub stream: u64,
    pub word_pos: String,
}

impl RngState {
    pub(crate) fn save(rng: &ChaCha8Rng) -> Self {
        Self {
            seed: rng.get_seed(),
            stream: rng.get_stream(),
            word_pos: rng.get_word_pos().to_string(),
        }
    }

    pub(crate) fn restore(&self) -> Result<ChaCha8Rng, MooError> {
        use rand::SeedableRng;
        let word_pos: u128 = self.word_pos.parse().map_err(|_| {
            MooError::CheckpointCorrupt(format!("bad RNG position {:?}", self.word_pos))
        })?;
        let mut rng = ChaCha8Rng::from_seed(self.seed);
        rng.set_stream(self.stream);
        rng.set_word_pos(word_pos);
        Ok(rng)
    }
}

/// What the hash covers: the settings that shape the search, the problem's interface and its
/// [`Problem::identity`].
/// Threads, the generation limit and the hypervolume bounds are left out on purpose: they
/// do not change the trajectory, and a resumed run may well change them.
#[derive(Serialize)]
struct HashedSetup<'a> {
    population: usize,
    crossover_probability: f64,
    eta_c: f64,
    mutation_probability: f64,
    eta_m: f64,
    seed: u64,
    variables: &'a [Variable],
    n_objectives: usize,
    n_constraints: usize,
    /// Left out when empty, so that problems without one keep the hashes they had.
    #[serde(skip_serializing_if = "String::is_empty")]
    identity: String,
}

/// Hex SHA-256 identifying a run's search settings, problem variables and problem identity.
pub fn setup_hash<P: Problem + ?Sized>(problem: &P, config: &Config) -> Result<String, MooError> {
    let variables = problem.variables();
    let setup = HashedSetup {
        population: config.population,
        crossover_probability: config.crossover_probability,
        eta_c: config.eta_c,
        mutation_probability: config.mutation_rate(variables.len()),
        eta_m: config.eta_m,
        seed: config.seed,
        variables,
        n_objectives: problem.n_objectives(),
        n_constraints: problem.n_constraints(),
        identity: problem.identity(),
    };
    let digest = Sha256::digest(serde_json::to_vec(&setup)?);
    Ok(digest.iter().map(|b| format!("{b:02x}")).collect())
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), MooError> {
    let mut tmp_name = path.as_os_str().to_owned();
    tmp_name.push(".tmp");
    let tmp = PathBuf::from(tmp_name);
    let mut file = File::create(&tmp).map_err(|e| io_error(&tmp, e))?;
    file.write_all(bytes).map_err(|e| io_error(&tmp, e))?;
    file.sync_all().map_err(|e| io_error(&tmp, e))?;
    drop(file);
    fs::rename(&tmp, path).map_err(|e| io_error(path, e))?;
    sync_parent(path);
    Ok(())
}

/// Flushes the directory entry of the rename. Best effort: some file systems refuse to
/// sync a directory, and the data itself is already on disk.
fn sync_parent(path: &Path) {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

fn io_error(path: &Path, source: std::io::Error) -> MooError {
    MooError::Io {
        path: path.to_path_buf(),
        reason: source,
    }
}
