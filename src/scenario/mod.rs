//! Scenario and catalog files: parsing, validation and conversion to SI.
//!
//! A scenario (`scenarios/*.toml`) describes the robot, its powertrains, the task and the
//! search settings; a catalog (`catalog/*.toml`) lists the candidate motors (Appendix,
//! Tables 4-7). Both are read with unit-suffixed keys ([`mod@file`]), validated, and converted to
//! the SI types of [`types`] once, here. Every error names its file, key path, line and
//! column ([`ScenarioError`], [`Issue`]).
//!
//! The default scenario and the paper's catalog are embedded in the binary, so
//! `servopt` runs with no files at all: [`load_default`].

mod checker;
pub mod convert;
pub mod error;
pub mod file;
pub mod frames;
pub mod lint;
pub(crate) mod locate;
pub mod ranges;
pub mod types;
pub mod urdf;

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use checker::Checker;
use convert::Provenance;
pub use error::{Issue, ScenarioError};
use locate::{Pending, Source};
pub use types::*;

/// The default scenario's text, `scenarios/nachi-major-axes.toml` at build time.
pub const DEFAULT_SCENARIO_TOML: &str = include_str!("../../scenarios/nachi-major-axes.toml");
/// Name under which errors in the embedded default scenario are reported.
pub const DEFAULT_SCENARIO_FILE: &str = "<embedded>/scenarios/nachi-major-axes.toml";
/// Catalogs a scenario can name instead of a path: (name, text).
pub const EMBEDDED_CATALOGS: &[(&str, &str)] = &[
    ("paper-pmsm", include_str!("../../catalog/paper-pmsm.toml")),
    ("cobot-pmsm", include_str!("../../catalog/cobot-pmsm.toml")),
];

/// Reducer catalogs a scenario can name in `scenario.reducer_catalog` instead of a path: the
/// name, the file it was embedded from (what its issues cite) and its text.
pub const EMBEDDED_REDUCER_CATALOGS: &[(&str, &str, &str)] = &[(
    "robot-reducers",
    "catalog/reducers-robot.toml",
    include_str!("../../catalog/reducers-robot.toml"),
)];

/// A scenario together with the catalog it selects motors from.
#[derive(Debug, Clone, PartialEq)]
pub struct Loaded {
    pub scenario: Scenario,
    pub catalog: Catalog,
}

/// Scenario and catalog files larger than this are refused before they are read: the shipped
/// ones are 15 and 25 kB, and a mistaken path (a log, a disk image) must not be read whole.
pub const MAX_FILE_BYTES: u64 = 16 << 20;

/// Where the catalog came from, as `check` reports it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CatalogOrigin {
    /// An embedded catalog named by `scenario.catalog`.
    Embedded(String),
    /// The command line's `--catalog FILE`.
    Override(PathBuf),
    /// A file named by `scenario.catalog`, inside the scenario's directory.
    Beside(PathBuf),
    /// A file named by `scenario.catalog` by an absolute path, or one that leaves the
    /// scenario's directory through `..`. It is read (a user may keep catalogs in a sibling
    /// folder), and `check` says so.
    Outside(PathBuf),
}

impl std::fmt::Display for CatalogOrigin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CatalogOrigin::Embedded(name) => write!(f, "embedded catalog \"{name}\""),
            CatalogOrigin::Override(p) => write!(f, "{} (--catalog)", p.display()),
            CatalogOrigin::Beside(p) => write!(f, "{} (scenario.catalog)", p.display()),
            CatalogOrigin::Outside(p) => write!(
                f,
                "{} (scenario.catalog; outside the scenario's directory)",
                p.display()
            ),
        }
    }
}

/// A scenario and catalog as loaded, with what `check` reports beyond them: the warnings of
/// [`ranges`], where the catalog came from, and the texts, so that problems found later (the
/// pre-flight of `crate::design::preflight`) are located in them too.
#[derive(Debug, Clone)]
pub struct Checked {
    pub loaded: Loaded,
    /// Values inside their plausible range but outside its usual band.
    pub warnings: Vec<Issue>,
    pub catalog_origin: CatalogOrigin,
    scenario_file: String,
    scenario_text: String,
    catalog_file: String,
    catalog_text: String,
}

impl Checked {
    /// An issue at `key` of the scenario file.
    pub fn scenario_issue(&self, key: &str, message: String) -> Issue {
        locate_one(&self.scenario_file, &self.scenario_text, key, message)
    }

    /// An issue at `key` of the catalog file.
    pub fn catalog_issue(&self, key: &str, message: String) -> Issue {
        locate_one(&self.catalog_file, &self.catalog_text, key, message)
    }
}

fn locate_one(file: &str, text: &str, key: &str, message: String) -> Issue {
    let source = Source { file, text };
    let pending = Pending {
        key: key.to_string(),
        message,
    };
    source.issues(vec![pending]).remove(0)
}

/// The embedded default scenario with its embedded catalog.
pub fn load_default() -> Result<Loaded, ScenarioError> {
    load(None, None)
}

/// Load a scenario file (`None`: the embedded default) and its catalog.
///
/// The catalog is `catalog_override` when given; otherwise the scenario's `scenario.catalog`,
/// an embedded catalog name or a path relative to the scenario file's directory.
pub fn load(path: Option<&Path>, catalog_override: Option<&Path>) -> Result<Loaded, ScenarioError> {
    load_checked(path, catalog_override).map(|c| c.loaded)
}

/// [`load`], keeping the warnings, the catalog's origin and the texts.
pub fn load_checked(
    path: Option<&Path>,
    catalog_override: Option<&Path>,
) -> Result<Checked, ScenarioError> {
    let (scenario_text, scenario_file) = match path {
        Some(p) => (read_text(p)?, p.display().to_string()),
        None => (
            DEFAULT_SCENARIO_TOML.to_string(),
            DEFAULT_SCENARIO_FILE.to_string(),
        ),
    };
    let source = Source {
        file: &scenario_file,
        text: &scenario_text,
    };
    let (mut scenario, mut warnings) = scenario_from_text(source, path.map(Path::to_path_buf))?;
    let (catalog_file, catalog_text, catalog_origin) = match catalog_override {
        Some(p) => (
            p.display().to_string(),
            read_text(p)?,
            CatalogOrigin::Override(p.to_path_buf()),
        ),
        None => referenced_catalog(&scenario, source)?,
    };
    let catalog_source = Source {
        file: &catalog_file,
        text: &catalog_text,
    };
    let (catalog, catalog_warnings) = catalog_from_text(catalog_source)
        .map_err(|e| name_the_reference(e, &catalog_origin, source))?;
    warnings.extend(catalog_warnings);
    let (errors, list_warnings) = convert::resolve_motor_lists(&mut scenario, &catalog);
    if !errors.is_empty() {
        return Err(ScenarioError::Invalid(source.issues(errors)));
    }
    warnings.extend(source.issues(list_warnings));
    Ok(Checked {
        loaded: Loaded { scenario, catalog },
        warnings,
        catalog_origin,
        scenario_file,
        scenario_text,
        catalog_file,
        catalog_text,
    })
}

/// A catalog named by `scenario.catalog` that is invalid may be a file the user never meant
/// (`/etc/os-release`): its errors are followed by one at that key, saying where it came from.
fn name_the_reference(
    e: ScenarioError,
    origin: &CatalogOrigin,
    scenario: Source<'_>,
) -> ScenarioError {
    let from_the_scenario = matches!(origin, CatalogOrigin::Beside(_) | CatalogOrigin::Outside(_));
    match e {
        ScenarioError::Invalid(mut issues) if from_the_scenario => {
            let message = format!(
                "expected a valid catalog file, found {origin}, which the errors above are about"
            );
            issues.extend(scenario.issues(vec![Pending {
                key: "scenario.catalog".into(),
                message,
            }]));
            ScenarioError::Invalid(issues)
        }
        other => other,
    }
}

/// Parse and validate scenario text; `file` names it in errors. The catalog is not loaded.
pub fn parse_scenario(text: &str, file: &str) -> Result<Scenario, ScenarioError> {
    scenario_from_text(Source { file, text }, None).map(|(s, _)| s)
}

/// Parse and validate catalog text; `file` names it in errors.
pub fn parse_catalog(text: &str, file: &str) -> Result<Catalog, ScenarioError> {
    catalog_from_text(Source { file, text }).map(|(c, _)| c)
}

fn catalog_from_text(source: Source<'_>) -> Result<(Catalog, Vec<Issue>), ScenarioError> {
    let parsed: file::CatalogFile =
        toml::from_str(source.text).map_err(|e| parse_error(source, &e))?;
    let mut c = Checker::default();
    let catalog = convert::catalog_from_file(&parsed, sha256_hex(source.text), &mut c);
    finish(source, c, catalog)
}

/// Read, parse and validate a catalog file.
pub fn load_catalog(path: &Path) -> Result<Catalog, ScenarioError> {
    parse_catalog(&read_text(path)?, &path.display().to_string())
}

/// The text of an embedded catalog, by name.
pub fn embedded_catalog(name: &str) -> Option<&'static str> {
    EMBEDDED_CATALOGS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| *text)
}

/// Serialise a scenario back to the file format (unit-suffixed keys, no comments).
pub fn scenario_to_toml(s: &Scenario) -> Result<String, toml::ser::Error> {
    toml::to_string(&convert::scenario_to_file(s))
}

/// Serialise a catalog back to the file format.
pub fn catalog_to_toml(c: &Catalog) -> Result<String, toml::ser::Error> {
    toml::to_string(&convert::catalog_to_file(c))
}

/// Hex SHA-256 of a text's bytes: ties exports and checkpoints to the exact file.
pub fn sha256_hex(text: &str) -> String {
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn scenario_from_text(
    source: Source<'_>,
    path: Option<PathBuf>,
) -> Result<(Scenario, Vec<Issue>), ScenarioError> {
    let parsed: file::ScenarioFile =
        toml::from_str(source.text).map_err(|e| parse_error(source, &e))?;
    let (reducers, mut warnings) = match &parsed.scenario.reducer_catalog {
        Some(reference) => {
            let (r, w) = referenced_reducer_catalog(reference, path.as_deref(), source)?;
            (Some(r), w)
        }
        None => (None, Vec::new()),
    };
    let mut c = Checker::default();
    let origin = Provenance {
        source: path,
        hash: sha256_hex(source.text),
    };
    let scenario = convert::scenario_from_file(&parsed, origin, reducers, &mut c);
    let (scenario, more) = finish(source, c, scenario)?;
    warnings.extend(more);
    Ok((scenario, warnings))
}

/// The reducer catalog named by `scenario.reducer_catalog`, embedded or a file beside the
/// scenario, validated; its errors name its own file.
fn referenced_reducer_catalog(
    reference: &str,
    scenario_path: Option<&Path>,
    scenario: Source<'_>,
) -> Result<(ReducerCatalog, Vec<Issue>), ScenarioError> {
    let (file, text) = match EMBEDDED_REDUCER_CATALOGS
        .iter()
        .find(|(n, _, _)| *n == reference)
    {
        Some((_, file, text)) => (format!("<embedded>/{file}"), text.to_string()),
        None => {
            let dir = scenario_path
                .and_then(Path::parent)
                .unwrap_or(Path::new(""));
            let path = dir.join(reference);
            let bytes = read_regular(&path).map_err(|err| {
                let names: Vec<&str> = EMBEDDED_REDUCER_CATALOGS.iter().map(|(n, _, _)| *n).collect();
                let message = format!(
                    "expected an embedded reducer catalog ({names:?}) or a reducer catalog file relative to the scenario, found \"{reference}\" ({}: {err})",
                    path.display()
                );
                ScenarioError::Invalid(scenario.issues(vec![Pending {
                    key: "scenario.reducer_catalog".into(),
                    message,
                }]))
            })?;
            (path.display().to_string(), utf8(&path, bytes)?)
        }
    };
    let source = Source {
        file: &file,
        text: &text,
    };
    parse_reducer_catalog_source(source, reference)
}

fn parse_reducer_catalog_source(
    source: Source<'_>,
    reference: &str,
) -> Result<(ReducerCatalog, Vec<Issue>), ScenarioError> {
    let parsed: file::ReducerCatalogFile =
        toml::from_str(source.text).map_err(|e| parse_error(source, &e))?;
    let mut c = Checker::default();
    let cat =
        convert::reducer_catalog_from_file(&parsed, reference, sha256_hex(source.text), &mut c);
    finish(source, c, cat)
}

/// Parse and validate reducer catalog text; `file` names it in errors. Returns the catalog
/// and its warnings (the torque-density lint, unusual values).
pub fn parse_reducer_catalog(
    text: &str,
    file: &str,
) -> Result<(ReducerCatalog, Vec<Issue>), ScenarioError> {
    parse_reducer_catalog_source(Source { file, text }, file)
}

/// The value and its located warnings, or every located error.
fn finish<T>(source: Source<'_>, c: Checker, value: T) -> Result<(T, Vec<Issue>), ScenarioError> {
    let (errors, warnings) = c.into_parts();
    if errors.is_empty() {
        Ok((value, source.issues(warnings)))
    } else {
        Err(ScenarioError::Invalid(source.issues(errors)))
    }
}

fn parse_error(source: Source<'_>, err: &toml::de::Error) -> ScenarioError {
    ScenarioError::Invalid(vec![source.parse_issue(err)])
}

/// The text of a regular file of at most [`MAX_FILE_BYTES`], for every TOML file servopt
/// reads (scenario, catalog, design). A named pipe, a device or a directory is refused before
/// it is opened: reading a FIFO would block forever. Text that is not UTF-8 is refused at the
/// line and column of its first bad byte.
pub fn read_text(path: &Path) -> Result<String, ScenarioError> {
    let read_error = |source| ScenarioError::Read {
        path: path.to_path_buf(),
        source,
    };
    utf8(path, read_regular(path).map_err(read_error)?)
}

/// `bytes` as text, or an issue at the line and column of the first byte that is not UTF-8.
fn utf8(path: &Path, bytes: Vec<u8>) -> Result<String, ScenarioError> {
    String::from_utf8(bytes).map_err(|e| {
        let good = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        // `good` is valid UTF-8 by construction
        let before = std::str::from_utf8(good).unwrap_or_default();
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        ScenarioError::Invalid(vec![Issue {
            file: path.display().to_string(),
            key: "<document>".into(),
            line,
            column,
            message: format!(
                "expected UTF-8 text, found the byte 0x{:02x}",
                e.as_bytes()[good.len()]
            ),
        }])
    })
}

fn read_regular(path: &Path) -> std::io::Result<Vec<u8>> {
    use std::io::{Error, ErrorKind, Read};
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        let what = if meta.is_dir() {
            "a directory"
        } else {
            "not a regular file (a named pipe, socket or device)"
        };
        return Err(Error::new(
            ErrorKind::InvalidInput,
            format!("{what}; expected a TOML file"),
        ));
    }
    if meta.len() > MAX_FILE_BYTES {
        let message = format!(
            "{} bytes, more than the {MAX_FILE_BYTES} a scenario or catalog may have",
            meta.len()
        );
        return Err(Error::new(ErrorKind::InvalidInput, message));
    }
    let mut bytes = Vec::new();
    // the size may change between the check and the read: never read more than the cap
    std::fs::File::open(path)?
        .take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(Error::new(
            ErrorKind::InvalidInput,
            "grew past the size limit while read",
        ));
    }
    Ok(bytes)
}

/// Whether a relative path written in a scenario stays inside the scenario's directory.
fn stays_inside(reference: &Path) -> bool {
    use std::path::Component;
    let mut depth = 0i64;
    for part in reference.components() {
        match part {
            Component::Normal(_) => depth += 1,
            Component::CurDir => {}
            Component::ParentDir => depth -= 1,
            Component::RootDir | Component::Prefix(_) => return false,
        }
        if depth < 0 {
            return false;
        }
    }
    true
}

/// The catalog named by `scenario.catalog`: embedded, or a file relative to the scenario:
/// its name, text and origin. A file that cannot be read is reported at that key of the
/// scenario file.
fn referenced_catalog(
    scenario: &Scenario,
    source: Source<'_>,
) -> Result<(String, String, CatalogOrigin), ScenarioError> {
    let reference = scenario.catalog.as_str();
    if let Some(text) = embedded_catalog(reference) {
        let file = format!("<embedded>/catalog/{reference}.toml");
        let origin = CatalogOrigin::Embedded(reference.to_string());
        return Ok((file, text.to_string(), origin));
    }
    let dir = scenario
        .source
        .as_deref()
        .and_then(Path::parent)
        .unwrap_or(Path::new(""));
    let path = dir.join(reference);
    let origin = if stays_inside(Path::new(reference)) {
        CatalogOrigin::Beside(path.clone())
    } else {
        CatalogOrigin::Outside(path.clone())
    };
    match read_regular(&path) {
        Ok(bytes) => Ok((path.display().to_string(), utf8(&path, bytes)?, origin)),
        Err(err) => {
            let names: Vec<&str> = EMBEDDED_CATALOGS.iter().map(|(n, _)| *n).collect();
            let message = format!(
                "expected an embedded catalog ({names:?}) or a catalog file relative to the scenario, found \"{reference}\" ({}: {err})",
                path.display()
            );
            Err(ScenarioError::Invalid(source.issues(vec![Pending {
                key: "scenario.catalog".into(),
                message,
            }])))
        }
    }
}
