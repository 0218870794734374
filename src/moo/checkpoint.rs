//! Saving and resuming a run.
//!
//! A checkpoint holds everything the next generation depends on: the population with its
//! evaluations, the RNG position, the counters and the configuration. Resuming from it
//! continues the run exactly as if it had not stopped. Floats are written by serde_json in
//! shortest round-trip form and read back with its `float_roundtrip` feature, so they come
//! back bit for bit.
//!
//! Integrity, twice over: the file carries a SHA-256 digest of its content, checked by
//! [`Checkpoint::load`] (damage and hand edits), and [`Nsga2::resume`](super::Nsga2::resume)
//! re-evaluates the population and refuses any stored evaluation that differs bit for bit
//! (a deliberate edit with a recomputed digest; evaluation is deterministic, so an honest
//! checkpoint always matches). The second check costs one generation's evaluations.
//!
//! Fields added to a design after checkpoints were first written (its problem label) are left
//! out of the file while they hold their default, so that an older checkpoint, which lacks
//! them, still matches its digest and resumes; the resumed run takes the labels from the
//! re-evaluation.

use std::fs;
use std::path::Path;

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::config::{Bounds, Config};
use super::engine::{Individual, Progress};
use super::error::MooError;
use super::problem::{Problem, Variable};
use crate::util::write_atomic;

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
    pub const FORMAT: u32 = 2;

    /// Writes the checkpoint atomically (see [`write_atomic`]: a crash leaves either the old
    /// or the new file), sealed with the SHA-256 [`digest`](Checkpoint::digest) of its content.
    pub fn save(&self, path: &Path) -> Result<(), MooError> {
        let sealed = SealedRef {
            digest: self.digest()?,
            checkpoint: self,
        };
        let json = serde_json::to_vec(&sealed)?;
        write_atomic(path, &json).map_err(|e| io_error(&e.path, e.reason))
    }

    /// Reads a checkpoint and checks its format and its digest: a damaged or hand-edited
    /// file is refused here. (A tamperer who recomputes the digest is caught by
    /// [`Nsga2::resume`](super::Nsga2::resume), which re-evaluates the population.)
    pub fn load(path: &Path) -> Result<Self, MooError> {
        let bytes = fs::read(path).map_err(|source| io_error(path, source))?;
        let sealed: Sealed = serde_json::from_slice(&bytes)?;
        let checkpoint = sealed.checkpoint;
        if checkpoint.format != Self::FORMAT {
            return Err(MooError::CheckpointCorrupt(format!(
                "format {} is not the supported {}",
                checkpoint.format,
                Self::FORMAT
            )));
        }
        let found = sealed.digest.unwrap_or_default();
        if found != checkpoint.digest()? {
            return Err(MooError::CheckpointCorrupt(format!(
                "{}: its content does not match its recorded SHA-256 digest: the file was \
                 damaged or edited; restore it or start a new run",
                path.display()
            )));
        }
        Ok(checkpoint)
    }

    /// Hex SHA-256 of the checkpoint's canonical JSON (the bytes serde_json writes for it,
    /// floats in shortest round-trip form). Every field is covered, including any added
    /// later, since it hashes the serialization rather than a list of fields.
    pub fn digest(&self) -> Result<String, MooError> {
        Ok(hex(&Sha256::digest(serde_json::to_vec(self)?)))
    }
}

/// The file's layout: the checkpoint's fields plus `digest`.
#[derive(Serialize)]
struct SealedRef<'a> {
    digest: String,
    #[serde(flatten)]
    checkpoint: &'a Checkpoint,
}

#[derive(Deserialize)]
struct Sealed {
    #[serde(default)]
    digest: Option<String>,
    #[serde(flatten)]
    checkpoint: Checkpoint,
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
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
    Ok(hex(&Sha256::digest(serde_json::to_vec(&setup)?)))
}

fn io_error(path: &Path, source: std::io::Error) -> MooError {
    MooError::Io {
        path: path.to_path_buf(),
        reason: source,
    }
}
