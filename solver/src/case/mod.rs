//! Case files: parsing, validation with source positions, and the resolved case.
//!
//! A case is read in two passes over the same text. serde (with `deny_unknown_fields`) turns
//! it into a [`Case`], reporting syntax errors, unknown keys, wrong types and missing keys;
//! then [`validate`] checks the physics (positive sizes, a nozzle narrower than the body, a rod
//! contraction the geometry can take, a sane time step, distinct cable angles) and collects
//! every problem, not just the first. Each problem is mapped back to its place in the file
//! through a spanned parse tree, so the user reads `test1.toml:14:12: nozzle.diameter: ...`.

pub mod overrides;
mod schema;
mod spans;
mod validate;

pub use overrides::{load_with_overrides, LoadError, Override};
pub use schema::*;
pub use validate::validate;

use std::fmt;
use std::path::{Path, PathBuf};

/// One thing wrong with a case file, placed in the file.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// 1-based line of the offending key or value (of its table, or the file start, when the
    /// key is absent and its default is at fault).
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// TOML path of the key, e.g. `nozzle.diameter`; empty for a syntax error.
    pub key: String,
    /// What is wrong, with the offending value where there is one.
    pub message: String,
}

/// Why a case could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    /// The file could not be read.
    #[error("cannot read case file {}: {source}", path.display())]
    Read {
        /// The path as given.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file was read but is not a valid case.
    #[error("{}", format_problems(path, problems))]
    Invalid {
        /// The path as given.
        path: PathBuf,
        /// Every problem found, in file order.
        problems: Vec<Problem>,
    },
}

fn format_problems(path: &Path, problems: &[Problem]) -> String {
    let mut out = format!(
        "invalid case file {} ({} problem{}):",
        path.display(),
        problems.len(),
        if problems.len() == 1 { "" } else { "s" }
    );
    for p in problems {
        out.push_str(&format!("\n  {}", ProblemAt { path, problem: p }));
    }
    out
}

struct ProblemAt<'a> {
    path: &'a Path,
    problem: &'a Problem,
}

impl fmt::Display for ProblemAt<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let p = self.problem;
        write!(f, "{}:{}:{}: ", self.path.display(), p.line, p.column)?;
        if !p.key.is_empty() {
            write!(f, "{}: ", p.key)?;
        }
        write!(f, "{}", p.message)
    }
}

/// A case read from a file: the verbatim text beside the validated case.
#[derive(Debug, Clone)]
pub struct LoadedCase {
    /// Where it was read from.
    pub path: PathBuf,
    /// The file's text, verbatim (stored in result files).
    pub text: String,
    /// The validated case with every default filled in.
    pub case: Case,
    /// The overrides applied to the text (`key=value`, in order; [`overrides`]).
    pub overrides: Vec<String>,
}

impl LoadedCase {
    /// The resolved case as TOML: every parameter, defaults included.
    pub fn resolved_toml(&self) -> String {
        self.case.resolved_toml()
    }
}

impl Case {
    /// This case as TOML with every default written out.
    pub fn resolved_toml(&self) -> String {
        toml::to_string(self).expect("a validated case always serialises to TOML")
    }
}

/// Reads, parses and validates a case file.
pub fn load(path: &Path) -> Result<LoadedCase, CaseError> {
    let text = std::fs::read_to_string(path).map_err(|source| CaseError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let case = parse_str(&text).map_err(|problems| CaseError::Invalid {
        path: path.to_path_buf(),
        problems,
    })?;
    Ok(LoadedCase {
        path: path.to_path_buf(),
        text,
        case,
        overrides: Vec::new(),
    })
}

/// Parses and validates case text; the problems are in file order.
pub fn parse_str(text: &str) -> Result<Case, Vec<Problem>> {
    let tree = match spans::SpanTree::parse(text) {
        Ok(tree) => tree,
        Err(problem) => return Err(vec![problem]),
    };
    let mut case: Case = match toml::from_str(text) {
        Ok(case) => case,
        Err(err) => return Err(vec![tree.problem_from_toml_error(&err)]),
    };
    case.resolve();
    let mut problems: Vec<Problem> = validate(&case)
        .into_iter()
        .map(|(key, message)| tree.problem_at_key(&key, message))
        .collect();
    if problems.is_empty() {
        Ok(case)
    } else {
        problems.sort_by_key(|p| (p.line, p.column));
        Err(problems)
    }
}
