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
pub mod lint;
pub(crate) mod locate;
pub mod types;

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
pub const EMBEDDED_CATALOGS: &[(&str, &str)] =
    &[("paper-pmsm", include_str!("../../catalog/paper-pmsm.toml"))];

/// A scenario together with the catalog it selects motors from.
#[derive(Debug, Clone, PartialEq)]
pub struct Loaded {
    pub scenario: Scenario,
    pub catalog: Catalog,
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
    let (text, file) = match path {
        Some(p) => (read(p)?, p.display().to_string()),
        None => (
            DEFAULT_SCENARIO_TOML.to_string(),
            DEFAULT_SCENARIO_FILE.to_string(),
        ),
    };
    let source = Source {
        file: &file,
        text: &text,
    };
    let scenario = scenario_from_text(source, path.map(Path::to_path_buf))?;
    let catalog = match catalog_override {
        Some(p) => load_catalog(p)?,
        None => referenced_catalog(&scenario, source)?,
    };
    Ok(Loaded { scenario, catalog })
}

/// Parse and validate scenario text; `file` names it in errors. The catalog is not loaded.
pub fn parse_scenario(text: &str, file: &str) -> Result<Scenario, ScenarioError> {
    scenario_from_text(Source { file, text }, None)
}

/// Parse and validate catalog text; `file` names it in errors.
pub fn parse_catalog(text: &str, file: &str) -> Result<Catalog, ScenarioError> {
    let source = Source { file, text };
    let parsed: file::CatalogFile = toml::from_str(text).map_err(|e| parse_error(source, &e))?;
    let mut c = Checker::default();
    let catalog = convert::catalog_from_file(&parsed, sha256_hex(text), &mut c);
    finish(source, c, catalog)
}

/// Read, parse and validate a catalog file.
pub fn load_catalog(path: &Path) -> Result<Catalog, ScenarioError> {
    parse_catalog(&read(path)?, &path.display().to_string())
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
) -> Result<Scenario, ScenarioError> {
    let parsed: file::ScenarioFile =
        toml::from_str(source.text).map_err(|e| parse_error(source, &e))?;
    let mut c = Checker::default();
    let origin = Provenance {
        source: path,
        hash: sha256_hex(source.text),
    };
    let scenario = convert::scenario_from_file(&parsed, origin, &mut c);
    finish(source, c, scenario)
}

fn finish<T>(source: Source<'_>, c: Checker, value: T) -> Result<T, ScenarioError> {
    if c.is_clean() {
        Ok(value)
    } else {
        Err(ScenarioError::Invalid(source.issues(c.into_pending())))
    }
}

fn parse_error(source: Source<'_>, err: &toml::de::Error) -> ScenarioError {
    ScenarioError::Invalid(vec![source.parse_issue(err)])
}

fn read(path: &Path) -> Result<String, ScenarioError> {
    std::fs::read_to_string(path).map_err(|source| ScenarioError::Read {
        path: path.to_path_buf(),
        source,
    })
}

/// The catalog named by `scenario.catalog`: embedded, or a file next to the scenario.
/// A file that cannot be read is reported at that key of the scenario file.
fn referenced_catalog(scenario: &Scenario, source: Source<'_>) -> Result<Catalog, ScenarioError> {
    let reference = scenario.catalog.as_str();
    if let Some(text) = embedded_catalog(reference) {
        return parse_catalog(text, &format!("<embedded>/catalog/{reference}.toml"));
    }
    let dir = scenario
        .source
        .as_deref()
        .and_then(Path::parent)
        .unwrap_or(Path::new(""));
    let path = dir.join(reference);
    match std::fs::read_to_string(&path) {
        Ok(text) => parse_catalog(&text, &path.display().to_string()),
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
