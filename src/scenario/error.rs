//! Errors of the scenario layer: every problem names its file, key path, line and column.

use std::fmt;
use std::path::PathBuf;

/// One problem in a scenario or catalog file.
///
/// Displayed as `file:line:col: key: message`, the format compilers use, so editors and
/// terminals can jump to it. `message` reads "expected ..., found ..." for validation rules
/// and is the TOML parser's own text for syntax errors and unknown or missing keys.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Issue {
    /// The file as given on the command line, or `<embedded>/...` for the built-in texts.
    pub file: String,
    /// Key path such as `robot.links[3].mass_kg`; `<document>` when no key applies.
    pub key: String,
    /// 1-based.
    pub line: usize,
    /// 1-based, in characters.
    pub column: usize,
    pub message: String,
}

impl fmt::Display for Issue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let Issue {
            file,
            key,
            line,
            column,
            message,
        } = self;
        write!(f, "{file}:{line}:{column}: {key}: {message}")
    }
}

#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The file was read but is not a valid scenario or catalog; at least one issue.
    #[error("{}", render(.0))]
    Invalid(Vec<Issue>),
}

impl ScenarioError {
    /// The located problems (empty for a read error).
    pub fn issues(&self) -> &[Issue] {
        match self {
            ScenarioError::Read { .. } => &[],
            ScenarioError::Invalid(issues) => issues,
        }
    }
}

fn render(issues: &[Issue]) -> String {
    let lines: Vec<String> = issues.iter().map(Issue::to_string).collect();
    lines.join("\n")
}
