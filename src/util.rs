//! Small helpers shared by every layer: output files and number formatting. They know nothing
//! of motors or robots, so the optimizer (`moo`) may use them as well as the shells.

use std::fmt;
use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// An output file could not be written. Names the file the caller asked for (not the
/// temporary), so that a full disk or a missing directory points at what the user typed.
#[derive(Debug, thiserror::Error)]
// `reason`, not `source`: the message carries it, and a `source` would make error chains
// print it twice.
#[error("writing {}: {reason}", path.display())]
pub struct WriteError {
    pub path: PathBuf,
    pub reason: io::Error,
}

/// Write `bytes` to `path` so that readers see either the old file or the whole new one:
/// write a temporary file in the same directory, fsync it, rename it over `path` (a rename
/// within one file system is atomic), then fsync the directory. Used for every output a
/// crash or a full disk must never leave half-written.
///
/// The temporary's name is unique to this call (process id, a process-wide counter and a
/// random suffix) and is created exclusively, so two threads or two processes writing the
/// same path never share or clobber each other's temporary: the last rename wins whole.
///
/// A path that is a device or a pipe (`/dev/stdout`, a FIFO) is written to directly:
/// renaming over it would replace the device node rather than write into it. A symbolic
/// link to a regular file is followed, so the link itself survives.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    let named = |reason| WriteError {
        path: path.to_path_buf(),
        reason,
    };
    match fs::metadata(path) {
        Ok(m) if !m.is_file() && !m.is_dir() => return write_stream(path, bytes).map_err(named),
        Ok(m) if m.is_file() && fs::symlink_metadata(path).is_ok_and(|l| l.is_symlink()) => {
            let target = fs::canonicalize(path).map_err(named)?;
            return replace(&target, bytes).map_err(named);
        }
        _ => {}
    }
    replace(path, bytes).map_err(named)
}

fn replace(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let dir = parent(path);
    let name = path
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "path has no file name"))?;
    let mut tmp_name = name.to_os_string();
    tmp_name.push(temp_suffix());
    let tmp = dir.join(tmp_name);
    // A replaced file keeps its permissions (a private 0600 file stays private).
    let permissions = fs::metadata(path).ok().map(|m| m.permissions());
    let written = write_synced(&tmp, bytes)
        .and_then(|()| permissions.map_or(Ok(()), |p| fs::set_permissions(&tmp, p)))
        .and_then(|()| fs::rename(&tmp, path));
    if written.is_err() {
        // Best effort: the temporary file is garbage either way.
        let _ = fs::remove_file(&tmp);
        return written;
    }
    sync_dir(dir);
    Ok(())
}

/// `.tmp.<pid>.<n>.<random>`: the pid separates processes, the counter threads of one
/// process, and the random part guards against a pid reused by a later process while an
/// earlier one's temporary is still lying around.
fn temp_suffix() -> String {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    format!(
        ".tmp.{}.{n}.{:016x}",
        std::process::id(),
        rand::random::<u64>()
    )
}

fn parent(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

fn write_synced(path: &Path, bytes: &[u8]) -> io::Result<()> {
    // `create_new`: a name that somehow exists already is an error, never someone's file.
    let mut file = OpenOptions::new().write(true).create_new(true).open(path)?;
    file.write_all(bytes)?;
    file.sync_all()
}

fn write_stream(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut file = OpenOptions::new().write(true).open(path)?;
    file.write_all(bytes)?;
    file.flush()
}

/// Flushes the directory entry of the rename. Best effort: some file systems refuse to
/// sync a directory, and the data itself is already on disk.
fn sync_dir(dir: &Path) {
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// An output that would replace a user's file.
#[derive(Debug, thiserror::Error)]
#[error("{} already exists; pass --force to replace it", path.display())]
pub struct OutputExists {
    pub path: PathBuf,
}

/// Refuses, unless `force`, an output path that names an existing regular file (or a link
/// to one). Devices and pipes are allowed: writing into them replaces nothing. Call it
/// before the work, so a refusal costs nothing.
pub fn check_new_output(path: &Path, force: bool) -> Result<(), OutputExists> {
    match fs::metadata(path) {
        Ok(m) if m.is_file() && !force => Err(OutputExists {
            path: path.to_path_buf(),
        }),
        _ => Ok(()),
    }
}

/// Whether two paths name the same existing file (after links and `..`).
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (fs::canonicalize(a), fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// A number for people: fixed-point inside a readable range, scientific past it, so that
/// 1e308 does not print as 309 digits and 3e-9 does not print as a bare 0.0000. With a
/// precision (`{:.4}`) that many decimals; without one the shortest form that reads back
/// exactly. Width, fill and alignment are honoured: `format!("{:>14.4}", Num(x))`. The
/// formatter of every human-readable table and summary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

/// Magnitudes from here up print in scientific notation.
const LARGE: f64 = 1e9;

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        // Below the smallest step the fixed form can show, it would print zero.
        let tiny = f
            .precision()
            .map_or(1e-5, |d| 0.5 * 10f64.powi(-(d.min(300) as i32)));
        let scientific = x.is_finite() && x != 0.0 && (x.abs() >= LARGE || x.abs() < tiny);
        let text = match (f.precision(), scientific) {
            (Some(d), true) => format!("{x:.d$e}"),
            (Some(d), false) => format!("{x:.d$}"),
            (None, true) => format!("{x:e}"),
            (None, false) => format!("{x}"),
        };
        // Not `f.pad`: it would read the precision as a maximum length and cut the text.
        let pad = f.width().unwrap_or(0).saturating_sub(text.chars().count());
        let (left, right) = match f.align() {
            Some(fmt::Alignment::Left) => (0, pad),
            Some(fmt::Alignment::Center) => (pad / 2, pad - pad / 2),
            // Numbers align right by default.
            _ => (pad, 0),
        };
        let fill = f.fill().to_string();
        write!(f, "{}{text}{}", fill.repeat(left), fill.repeat(right))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_the_whole_file_and_leaves_no_temporary() -> Result<(), WriteError> {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("out.json");
        write_atomic(&path, b"old contents")?;
        write_atomic(&path, b"new")?;
        assert_eq!(fs::read(&path).expect("reads"), b"new");
        assert_eq!(fs::read_dir(dir.path()).expect("lists").count(), 1);
        Ok(())
    }

    #[test]
    fn a_missing_directory_is_reported_with_the_file() {
        let err = write_atomic(Path::new("/nonexistent-servopt-dir/x"), b"x").err();
        let text = err.map(|e| e.to_string()).unwrap_or_default();
        assert!(
            text.starts_with("writing /nonexistent-servopt-dir/x: "),
            "{text}"
        );
    }

    #[test]
    fn racing_writers_never_share_a_temporary() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("shared.json");
        std::thread::scope(|s| {
            for t in 0..8u8 {
                let path = &path;
                s.spawn(move || {
                    for _ in 0..50 {
                        write_atomic(path, &[t; 4096]).expect("every write succeeds");
                    }
                });
            }
        });
        let bytes = fs::read(&path).expect("reads");
        assert_eq!(bytes.len(), 4096);
        assert!(
            bytes.iter().all(|&b| b == bytes[0]),
            "one writer's whole file"
        );
        assert_eq!(fs::read_dir(dir.path()).expect("lists").count(), 1);
    }

    #[test]
    #[cfg(unix)]
    fn a_full_device_is_named() {
        let err = write_atomic(Path::new("/dev/full"), b"x").err();
        let text = err.map(|e| e.to_string()).unwrap_or_default();
        assert!(text.starts_with("writing /dev/full: "), "{text}");
        assert!(
            Path::new("/dev/full").exists(),
            "the device node is not replaced"
        );
    }

    #[test]
    #[cfg(unix)]
    fn a_link_is_written_through_and_permissions_are_kept() {
        use std::os::unix::fs::{symlink, PermissionsExt};
        let dir = tempfile::tempdir().expect("temp dir");
        let target = dir.path().join("target.toml");
        let link = dir.path().join("link.toml");
        fs::write(&target, "old").expect("writes");
        fs::set_permissions(&target, fs::Permissions::from_mode(0o600)).expect("chmod");
        symlink(&target, &link).expect("links");
        write_atomic(&link, b"new").expect("writes through the link");
        assert!(fs::symlink_metadata(&link).expect("stat").is_symlink());
        assert_eq!(fs::read(&target).expect("reads"), b"new");
        let mode = fs::metadata(&target).expect("stat").permissions().mode();
        assert_eq!(mode & 0o777, 0o600);
    }

    #[test]
    fn existing_files_need_force_and_devices_do_not() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("kept.csv");
        assert!(check_new_output(&path, false).is_ok());
        fs::write(&path, "x").expect("writes");
        let err = check_new_output(&path, false).err().map(|e| e.to_string());
        assert!(err.is_some_and(|e| e.contains("kept.csv") && e.contains("--force")));
        assert!(check_new_output(&path, true).is_ok());
        assert!(check_new_output(Path::new("/dev/null"), false).is_ok());
    }

    #[test]
    fn numbers_switch_to_scientific_past_a_size() {
        assert_eq!(format!("{:.4}", Num(1.5)), "1.5000");
        assert_eq!(format!("{:.2}", Num(1e308)), "1.00e308");
        assert_eq!(format!("{:.3}", Num(-2.5e12)), "-2.500e12");
        assert_eq!(format!("{:.4}", Num(3e-9)), "3.0000e-9");
        assert_eq!(format!("{:.4}", Num(0.0)), "0.0000");
        assert_eq!(format!("{:>10.1}", Num(2.0)), "       2.0");
        assert_eq!(format!("{:<12.1}|", Num(-1e10)), "-1.0e10     |");
        assert_eq!(format!("{:.3}", Num(f64::INFINITY)), "inf");
        assert_eq!(format!("{}", Num(0.25)), "0.25");
        assert_eq!(format!("{:<6}|", Num(120.0)), "120   |");
        assert_eq!(format!("{}", Num(1e308)), "1e308");
    }
}

/// `name` with every character other than ASCII letters, digits, `-` and `_` as `_`: safe in a
/// file name on any system (load-case names in CSV and figure files).
pub fn file_safe(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}
