//! Case files: parsing, validation with source positions, and the resolved case.
//!
//! Every problem of a file is reported in one pass ([`diagnose`]):
//! 1. the TOML parse, recovering past errors, so that every syntax error and every duplicate key
//!    is reported (a duplicate names its key and shows where it was first defined);
//! 2. a structural pass over the spanned tree against the schema read from the serde derives
//!    (`introspect.rs`, `check.rs`): unknown keys with "did you mean", wrong types, missing
//!    keys and tables; bad keys are then removed or given placeholders so that
//! 3. serde builds the [`Case`] and [`validate`] checks the physics (positive sizes, a nozzle
//!    narrower than the body, a contraction the geometry can take, a sane time step, distinct
//!    cable angles) and the keys that must agree; problems that only echo a repaired key are
//!    dropped;
//! 4. without errors, keys that the chosen model or analysis ignores become warnings
//!    (`ignored.rs`).
//!
//! Each problem is placed in the file through the spanned parse tree (`spans.rs`) and rendered
//! as cargo does ([`Problem::render`]): `error: nozzle.diameter: ...`, then
//! `--> test1.toml:30:12`, the line and a caret run under the value. A problem can also come
//! from a command-line override ([`Origin::Override`]); a case read from standard input is
//! named `<stdin>` ([`source_name`]).

mod check;
mod diagnostic;
mod ignored;
mod introspect;
pub mod overrides;
mod schema;
mod spans;
mod validate;

pub use diagnostic::{source_name, Origin, Problem, Severity};
pub use overrides::{load_with_overrides, LoadError, Override};
pub use schema::*;
pub use validate::validate;

use serde::Deserialize;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use toml::de::DeTable;

/// Why a case could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    /// The file could not be read. The operating system's reason is the error's source, not
    /// part of its message, so that a printed chain says it once.
    #[error("cannot read case file {}", source_name(path))]
    Read {
        /// The path as given.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file was read but is not a valid case.
    #[error("{}", format_problems(path, problems))]
    Invalid {
        /// The path as given (`-` for standard input).
        path: PathBuf,
        /// The text the problems' spans refer to.
        text: String,
        /// Every problem found, in file order.
        problems: Vec<Problem>,
    },
}

impl CaseError {
    /// The error as cargo would print it: every problem with its snippet, then a summary line;
    /// ends in a newline. A read error is one line with its reason.
    pub fn render(&self) -> String {
        match self {
            CaseError::Read { source, .. } => format!("error: {self}: {source}\n"),
            CaseError::Invalid {
                path,
                text,
                problems,
            } => {
                let name = source_name(path);
                let mut out = String::new();
                for p in problems {
                    out.push_str(&p.render(&name, text));
                    out.push('\n');
                }
                out.push_str(&format!("error: {}\n", summary_line(path, problems.len())));
                out
            }
        }
    }
}

fn summary_line(path: &Path, n: usize) -> String {
    format!(
        "invalid case file {} ({n} problem{})",
        source_name(path),
        if n == 1 { "" } else { "s" }
    )
}

fn format_problems(path: &Path, problems: &[Problem]) -> String {
    let name = source_name(path);
    let mut out = format!("{}:", summary_line(path, problems.len()));
    for p in problems {
        out.push_str(&format!("\n  {}", p.one_line(&name)));
    }
    out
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
    /// Keys the file gives that the chosen model or analysis ignores.
    pub warnings: Vec<Problem>,
    /// The overrides applied to the text (`key=value`, in order; [`overrides`]).
    pub overrides: Vec<String>,
}

impl LoadedCase {
    /// The resolved case as TOML: every parameter, defaults included.
    pub fn resolved_toml(&self) -> String {
        self.case.resolved_toml()
    }

    /// The warnings, cargo style (empty when there are none).
    pub fn render_warnings(&self) -> String {
        let name = source_name(&self.path);
        self.warnings
            .iter()
            .map(|w| w.render(&name, &self.text) + "\n")
            .collect()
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
    from_text(path, text)
}

/// Parses and validates case text read from `path` (which names it in messages; `-` is
/// standard input, named `<stdin>`).
pub fn from_text(path: &Path, text: String) -> Result<LoadedCase, CaseError> {
    match diagnose(&text) {
        Ok((case, warnings)) => Ok(LoadedCase {
            path: path.to_path_buf(),
            text,
            case,
            warnings,
            overrides: Vec::new(),
        }),
        Err(problems) => Err(CaseError::Invalid {
            path: path.to_path_buf(),
            text,
            problems,
        }),
    }
}

/// Parses and validates case text; the problems are in file order.
pub fn parse_str(text: &str) -> Result<Case, Vec<Problem>> {
    diagnose(text).map(|(case, _)| case)
}

/// The schema of a case file, read once from the serde derives.
fn schema() -> &'static introspect::Schema {
    static SCHEMA: OnceLock<introspect::Schema> = OnceLock::new();
    SCHEMA.get_or_init(introspect::Schema::of::<Case>)
}

/// Every problem of the text in one pass: syntax errors (all that the parser recovers from;
/// duplicate keys named), then unknown keys, wrong types and missing keys, then the physical
/// and cross-key validation of what could be read. Without errors, the case and its warnings
/// (ignored keys).
pub fn diagnose(text: &str) -> Result<(Case, Vec<Problem>), Vec<Problem>> {
    let (root, errors) = DeTable::parse_recoverable(text);
    let mut problems = Vec::new();
    let mut syntax = false;
    for err in &errors {
        match spans::duplicate_key(text, &root, err) {
            Some(p) => problems.push(p),
            None => {
                syntax = true;
                problems.push(spans::syntax_problem(text, err));
            }
        }
    }
    if syntax {
        return Err(sorted(problems));
    }
    let checked = check::check(text, &root, schema());
    problems.extend(checked.problems);
    let tree = spans::SpanTree::new(text, root);
    let mut case = match Case::deserialize(toml::de::Deserializer::from(checked.tree)) {
        Ok(case) => case,
        Err(err) => {
            // With the structural problems reported, serde's first error is one of them.
            if problems.is_empty() {
                problems.push(tree.problem_from_toml_error(&err));
            }
            return Err(sorted(problems));
        }
    };
    case.resolve();
    // A placeholder model or analysis would make every other check a guess.
    if !checked
        .repaired
        .iter()
        .any(|k| k == "case" || k.starts_with("case."))
    {
        for (key, message) in validate(&case) {
            if !echoes_repair(&key, &message, &checked.repaired) {
                problems.push(tree.problem_at_key(&key, message));
            }
        }
    }
    if !problems.is_empty() {
        return Err(sorted(problems));
    }
    let warnings = ignored::ignored(&case, &tree.present_keys())
        .into_iter()
        .map(|(key, why)| tree.warning_at_key(&key, why))
        .collect();
    Ok((case, sorted(warnings)))
}

/// Whether a validation problem is about a key that was removed or replaced by a placeholder
/// (its default or placeholder is at fault, not the file), or mentions one.
fn echoes_repair(key: &str, message: &str, repaired: &[String]) -> bool {
    repaired.iter().any(|r| {
        let leaf = r.rsplit('.').next().unwrap_or(r);
        let table = r.split('.').next().unwrap_or("");
        key == r
            || key.starts_with(&format!("{r}["))
            || key.starts_with(&format!("{r}."))
            || message.contains(r.as_str())
            || (key.split('.').next() == Some(table) && mentions_word(message, leaf))
    })
}

fn mentions_word(text: &str, word: &str) -> bool {
    text.match_indices(word).any(|(i, _)| {
        let before = text[..i].chars().next_back();
        let after = text[i + word.len()..].chars().next();
        let boundary = |c: Option<char>| c.is_none_or(|c| !(c.is_alphanumeric() || c == '_'));
        boundary(before) && boundary(after)
    })
}

fn sorted(mut problems: Vec<Problem>) -> Vec<Problem> {
    // Placed problems in file order; those at no line (missing tables) first.
    problems.sort_by_key(|p| (p.line, p.column));
    problems
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = "[case]\nname = \"x\"\nmodel = \"lumped\"\n[nozzle]\nlength = 0.02\n";

    #[test]
    fn a_placeholder_does_not_echo_as_a_validation_problem() {
        // A placeholder diameter (1 m) would be "wider than the body"; only the type is wrong.
        let p = parse_str(&format!("{BASE}diameter = \"wide\"\n")).unwrap_err();
        assert_eq!(p.len(), 1, "{p:?}");
        assert!(p[0].message.starts_with("expected a number"), "{p:?}");
        // The same for a missing table: one problem, placed nowhere.
        let p = parse_str("[case]\nname = \"x\"\nmodel = \"ring\"\n").unwrap_err();
        assert_eq!(p.len(), 1, "{p:?}");
        assert_eq!(
            (p[0].key.as_str(), &p[0].origin),
            ("nozzle", &Origin::Source)
        );
    }

    #[test]
    fn structural_and_validation_problems_come_together_in_file_order() {
        let text = format!("{BASE}diameter = -0.03\n[time]\nstep = \"fast\"\nend = -1.0\n");
        let p = parse_str(&text).unwrap_err();
        let keys: Vec<&str> = p.iter().map(|p| p.key.as_str()).collect();
        assert_eq!(keys, ["nozzle.diameter", "time.step", "time.end"], "{p:?}");
    }
}
