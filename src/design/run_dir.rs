//! A run directory, as `servopt optimize --out` and the explorer write it:
//!
//! - `checkpoint.json`: the engine's state, the whole history included (see
//!   [`crate::moo::Checkpoint`]); a run resumes from it;
//! - `front.toml`, `front.csv`: the front of the last saved generation;
//! - `history.csv`: one row per generation since the start, rewritten whole from the
//!   checkpoint's history, so that a resume after a crash loses none of it;
//! - `pins.toml`: the explorer's pinned designs;
//! - `servopt.lock`: present while a run writes to the directory.
//!
//! Every file is replaced atomically. A directory holding an earlier run is refused unless
//! the run resumes it or `--force` replaces it, and a locked directory is always refused.
//!
//! The lock is a file created exclusively (`create_new`) holding the writer's process id,
//! removed when the run ends. A lock whose process no longer runs (a `kill -9`, a power cut)
//! is stale: it is taken over, which is safe because that process cannot write any more. The
//! liveness check reads `/proc/<pid>`; where there is no `/proc` a lock is never taken as
//! stale, and the message says which file to remove.

use std::fs::{self, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::design::evaluate::Evaluator;
use crate::design::front::{front_csv, front_file, history_csv, members, MemberCache, RunInfo};
use crate::moo::{Checkpoint, GenerationReport};
use crate::util::write_atomic;

pub const CHECKPOINT: &str = "checkpoint.json";
pub const FRONT_TOML: &str = "front.toml";
pub const FRONT_CSV: &str = "front.csv";
pub const HISTORY: &str = "history.csv";
pub const PINS: &str = "pins.toml";
pub const LOCK: &str = "servopt.lock";
/// The files a run writes; `--force` removes these, and only these.
const RUN_FILES: [&str; 5] = [CHECKPOINT, FRONT_TOML, FRONT_CSV, HISTORY, PINS];

/// How a run means to use its directory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Intent {
    /// A new run: the directory must be missing or empty.
    New,
    /// A new run replacing whatever run the directory holds.
    Force,
    /// Continue the run the directory holds: it must have a checkpoint.
    Resume,
}

#[derive(Debug, thiserror::Error)]
pub enum RunDirError {
    #[error(
        "{} holds files of an earlier run; pass --resume to continue it or --force to replace it",
        .0.display()
    )]
    NotEmpty(PathBuf),
    #[error(
        "{} is being written by servopt process {pid}; if no such process runs, remove {}",
        .dir.display(), .lock.display()
    )]
    Locked {
        dir: PathBuf,
        lock: PathBuf,
        pid: String,
    },
    #[error("{} has no {CHECKPOINT} to resume from", .0.display())]
    NoCheckpoint(PathBuf),
    #[error("cannot write to {}: {source}", .path.display())]
    NotWritable { path: PathBuf, source: io::Error },
    #[error("{}: {source}", .path.display())]
    Io { path: PathBuf, source: io::Error },
}

/// A run directory held by this process (its lock is released on drop).
#[derive(Debug)]
pub struct RunDir {
    path: PathBuf,
    lock: PathBuf,
    members: Mutex<MemberCache>,
}

impl RunDir {
    /// Creates the directory if needed, takes its lock (which also proves it writable
    /// before any work is done) and checks it suits `intent`.
    pub fn open(path: &Path, intent: Intent) -> Result<Self, RunDirError> {
        fs::create_dir_all(path).map_err(|source| RunDirError::NotWritable {
            path: path.to_path_buf(),
            source,
        })?;
        let lock = take_lock(path)?;
        let dir = RunDir {
            path: path.to_path_buf(),
            lock,
            members: Mutex::default(),
        };
        match intent {
            Intent::New if !dir.is_empty()? => Err(RunDirError::NotEmpty(dir.path.clone())),
            Intent::Resume if !dir.file(CHECKPOINT).exists() => {
                Err(RunDirError::NoCheckpoint(dir.path.clone()))
            }
            Intent::Force => {
                for name in RUN_FILES {
                    match fs::remove_file(dir.file(name)) {
                        Err(e) if e.kind() != io::ErrorKind::NotFound => {
                            return Err(io_error(&dir.file(name), e))
                        }
                        _ => {}
                    }
                }
                Ok(dir)
            }
            _ => Ok(dir),
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn file(&self, name: &str) -> PathBuf {
        self.path.join(name)
    }

    /// Writes `bytes` to the file `name` atomically.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<(), RunDirError> {
        let path = self.file(name);
        write_atomic(&path, bytes).map_err(|e| io_error(&e.path, e.reason))
    }

    /// The checkpoint, then `history.csv` from the history it carries.
    pub fn save_checkpoint(&self, checkpoint: &Checkpoint) -> Result<(), RunDirError> {
        let path = self.file(CHECKPOINT);
        checkpoint.save(&path).map_err(|e| other(&path, e))?;
        let csv = history_csv(&checkpoint.history).map_err(|e| other(&self.file(HISTORY), e))?;
        self.write(HISTORY, csv.as_bytes())
    }

    /// `front.toml` and `front.csv` for `report`'s front, re-simulated for its margins.
    pub fn save_front(
        &self,
        ev: &Evaluator,
        info: RunInfo,
        report: &GenerationReport,
    ) -> Result<(), RunDirError> {
        let members = {
            let mut cache = self.members.lock().unwrap_or_else(|e| e.into_inner());
            members(ev, report, &mut cache)
        };
        let front = front_file(ev, info, &members);
        let toml = toml::to_string(&front).map_err(|e| other(&self.file(FRONT_TOML), e))?;
        self.write(FRONT_TOML, toml.as_bytes())?;
        let csv = front_csv(ev, &members).map_err(|e| other(&self.file(FRONT_CSV), e))?;
        self.write(FRONT_CSV, csv.as_bytes())
    }

    fn is_empty(&self) -> Result<bool, RunDirError> {
        let entries = fs::read_dir(&self.path).map_err(|e| io_error(&self.path, e))?;
        for entry in entries {
            let entry = entry.map_err(|e| io_error(&self.path, e))?;
            if entry.file_name() != LOCK {
                return Ok(false);
            }
        }
        Ok(true)
    }
}

impl Drop for RunDir {
    fn drop(&mut self) {
        // Best effort: a lock left behind is found stale by the next run.
        let _ = fs::remove_file(&self.lock);
    }
}

/// The checkpoint of a run directory, with its history; reading needs no lock, so a run
/// being written can be browsed. A checkpoint from before the history was kept in it takes
/// the history from `history.csv`, up to its generation.
pub fn load_checkpoint(dir: &Path) -> anyhow::Result<Checkpoint> {
    use anyhow::Context;
    let mut cp = Checkpoint::load(&dir.join(CHECKPOINT))
        .with_context(|| format!("reading the run in {}", dir.display()))?;
    if cp.history.is_empty() {
        cp.history = read_history(&dir.join(HISTORY));
        cp.history.retain(|r| r.generation <= cp.generation);
    }
    Ok(cp)
}

/// The rows of a `history.csv` (none when it is missing or unreadable).
fn read_history(path: &Path) -> Vec<crate::moo::Progress> {
    let Ok(mut r) = csv::Reader::from_path(path) else {
        return Vec::new();
    };
    r.deserialize().filter_map(Result::ok).collect()
}

fn take_lock(dir: &Path) -> Result<PathBuf, RunDirError> {
    let lock = dir.join(LOCK);
    // Two attempts: the second after removing a stale lock.
    for _ in 0..2 {
        match OpenOptions::new().write(true).create_new(true).open(&lock) {
            Ok(mut file) => {
                file.write_all(std::process::id().to_string().as_bytes())
                    .and_then(|()| file.sync_all())
                    .map_err(|source| RunDirError::NotWritable {
                        path: lock.clone(),
                        source,
                    })?;
                return Ok(lock);
            }
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {
                let pid = fs::read_to_string(&lock).unwrap_or_default();
                let pid = pid.trim().to_string();
                if !is_stale(&pid) {
                    return Err(RunDirError::Locked {
                        dir: dir.to_path_buf(),
                        lock,
                        pid,
                    });
                }
                let _ = fs::remove_file(&lock);
            }
            Err(source) => {
                return Err(RunDirError::NotWritable {
                    path: dir.to_path_buf(),
                    source,
                })
            }
        }
    }
    Err(RunDirError::Locked {
        dir: dir.to_path_buf(),
        lock,
        pid: "unknown".into(),
    })
}

/// A lock is stale when its process id names no running process (see the module docs).
fn is_stale(pid: &str) -> bool {
    let proc = Path::new("/proc");
    match pid.parse::<u32>() {
        Ok(pid) => proc.is_dir() && !proc.join(pid.to_string()).exists(),
        // Not written by servopt, or cut short while being written: no process to wait for.
        Err(_) => proc.is_dir(),
    }
}

fn io_error(path: &Path, source: io::Error) -> RunDirError {
    RunDirError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn other(path: &Path, e: impl std::error::Error + Send + Sync + 'static) -> RunDirError {
    io_error(path, io::Error::other(e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_writer_is_refused_and_the_lock_goes_with_the_first() {
        let tmp = tempfile::tempdir().expect("temp dir");
        let dir = tmp.path().join("run");
        let first = RunDir::open(&dir, Intent::New).expect("opens");
        let second = RunDir::open(&dir, Intent::Force);
        assert!(
            matches!(second, Err(RunDirError::Locked { .. })),
            "{second:?}"
        );
        drop(first);
        assert!(!dir.join(LOCK).exists());
        RunDir::open(&dir, Intent::New).expect("free again");
    }

    #[test]
    fn a_stale_lock_is_taken_over() {
        let tmp = tempfile::tempdir().expect("temp dir");
        // Process ids stop well below this on Linux (pid_max is at most 2^22).
        fs::write(tmp.path().join(LOCK), "4294967295").expect("writes");
        let dir = RunDir::open(tmp.path(), Intent::New).expect("stale lock taken over");
        let pid = fs::read_to_string(dir.file(LOCK)).expect("reads");
        assert_eq!(pid, std::process::id().to_string());
    }

    #[test]
    fn an_earlier_run_is_kept_unless_resumed_or_forced() {
        let tmp = tempfile::tempdir().expect("temp dir");
        fs::write(tmp.path().join(CHECKPOINT), "{}").expect("writes");
        fs::write(tmp.path().join("notes.txt"), "mine").expect("writes");
        let err = RunDir::open(tmp.path(), Intent::New).expect_err("refused");
        assert!(err.to_string().contains("--resume"), "{err}");
        drop(RunDir::open(tmp.path(), Intent::Resume).expect("resumes"));
        drop(RunDir::open(tmp.path(), Intent::Force).expect("forced"));
        assert!(!tmp.path().join(CHECKPOINT).exists());
        assert!(tmp.path().join("notes.txt").exists(), "only run files go");
        let err = RunDir::open(tmp.path(), Intent::Resume).expect_err("nothing to resume");
        assert!(matches!(err, RunDirError::NoCheckpoint(_)));
    }

    #[test]
    fn an_unwritable_place_fails_before_any_work() {
        let tmp = tempfile::tempdir().expect("temp dir");
        let file = tmp.path().join("a-file");
        fs::write(&file, "x").expect("writes");
        let err = RunDir::open(&file.join("run"), Intent::New).expect_err("not a directory");
        assert!(matches!(err, RunDirError::NotWritable { .. }), "{err:?}");
    }

    #[test]
    fn a_read_only_directory_fails_before_any_work() {
        use std::os::unix::fs::PermissionsExt;
        let tmp = tempfile::tempdir().expect("temp dir");
        let dir = tmp.path().join("ro");
        fs::create_dir(&dir).expect("creates");
        fs::set_permissions(&dir, fs::Permissions::from_mode(0o555)).expect("chmod");
        // Root writes anywhere: then there is nothing to check.
        if fs::write(dir.join("probe"), "x").is_ok() {
            return;
        }
        let err = RunDir::open(&dir, Intent::New).expect_err("read-only");
        assert!(matches!(err, RunDirError::NotWritable { .. }), "{err:?}");
    }
}
