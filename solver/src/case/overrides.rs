//! Parameter overrides (`--set nozzle.diameter=0.012`) and cases read from standard input.
//!
//! An override replaces one value of the parsed TOML document before the document is
//! deserialised and validated, so an overridden value is typed and checked exactly like one
//! written in the file: the document with its overrides is written back to TOML and read by
//! [`super::parse_str`], the one reader of case text. A problem at an overridden key (an unknown
//! key, a value of the wrong type, a value out of range) is reported against the override that
//! put it there; any other problem keeps its place in the file.
//!
//! The value is read as a TOML value (`0.012`, `"x"`, `[0.0, 0.5]`, `true`); text that is not
//! a TOML value is taken as a string, so `--set actuation.rate_reading=paper-model` needs no
//! shell quoting. A key path names tables by dots and array elements by `[i]`
//! (`wall.attachment_angles[1]`); missing tables on the way are created.

use super::{spans::SpanTree, CaseError, LoadedCase, Origin, Problem};
use std::fmt;
use std::io::Read;
use std::path::{Path, PathBuf};

/// The case path that means standard input.
pub const STDIN_PATH: &str = "-";

/// One `key.path=value` override.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// Where it came from, for messages: `--set nozzle.diameter=0.012`, or a study's axis.
    pub origin: String,
    /// TOML path of the key, e.g. `nozzle.diameter`.
    pub key: String,
    /// The value.
    pub value: toml::Value,
}

/// An override that is not `key.path=value`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("--set {given}: {reason}")]
pub struct OverrideSyntaxError {
    /// The argument as given.
    pub given: String,
    /// What is wrong with it.
    pub reason: String,
}

impl Override {
    /// Parses a command-line `key.path=value`.
    pub fn parse_arg(given: &str) -> Result<Override, OverrideSyntaxError> {
        let err = |reason: &str| OverrideSyntaxError {
            given: given.to_string(),
            reason: reason.to_string(),
        };
        let (key, value) = given
            .split_once('=')
            .ok_or_else(|| err("expected KEY.PATH=VALUE, e.g. nozzle.diameter=0.012"))?;
        let key = key.trim();
        check_key(key).map_err(|r| err(&r))?;
        Ok(Override {
            origin: format!("--set {given}"),
            key: key.to_string(),
            value: parse_value(value.trim()),
        })
    }

    /// An override with its value already typed (a study's axis value).
    pub fn new(origin: impl Into<String>, key: impl Into<String>, value: toml::Value) -> Self {
        Override {
            origin: origin.into(),
            key: key.into(),
            value,
        }
    }

    /// `key=value` with the value as TOML (what provenance records).
    pub fn assignment(&self) -> String {
        format!("{}={}", self.key, inline_value(&self.value))
    }
}

/// A value as one line of TOML (`0.012`, `"x"`, `[1, 2]`).
pub fn inline_value(value: &toml::Value) -> String {
    // `Value`'s Display writes the value as it would appear on the right of `=`.
    value.to_string()
}

/// A TOML value, or the text as a string when it is not one.
pub fn parse_value(text: &str) -> toml::Value {
    match toml::from_str::<toml::Table>(&format!("v = {text}\n")) {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| toml::Value::String(text.into())),
        Err(_) => toml::Value::String(text.to_string()),
    }
}

/// A key path: dot-separated bare keys, each optionally indexed `name[3]`.
pub fn check_key(key: &str) -> Result<(), String> {
    if key.is_empty() {
        return Err("the key is empty".into());
    }
    for part in key.split('.') {
        let (name, index) = split_index(part);
        let bare = !name.is_empty()
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        if !bare {
            return Err(format!(
                "`{key}` is not a key path (`table.key` or `table.key[i]`)"
            ));
        }
        if let Some(Err(())) = index {
            return Err(format!("`{part}` has a bad index (expected `name[i]`)"));
        }
    }
    Ok(())
}

type Index = Option<Result<usize, ()>>;

fn split_index(part: &str) -> (&str, Index) {
    match part.find('[') {
        Some(open) if part.ends_with(']') => {
            let index = part[open + 1..part.len() - 1].parse().map_err(|_| ());
            (&part[..open], Some(index))
        }
        Some(open) => (&part[..open], Some(Err(()))),
        None => (part, None),
    }
}

/// Sets `key` in the document; the reason when the path cannot hold a value.
pub fn apply(doc: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    check_key(key)?;
    let parts: Vec<&str> = key.split('.').collect();
    let mut table = doc;
    for (i, part) in parts.iter().enumerate() {
        let last = i + 1 == parts.len();
        let (name, index) = split_index(part);
        let done: String = parts[..=i].join(".");
        match index {
            None if last => {
                table.insert(name.to_string(), value);
                return Ok(());
            }
            None => {
                let entry = table
                    .entry(name.to_string())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()));
                table = entry
                    .as_table_mut()
                    .ok_or_else(|| format!("`{done}` is a value, not a table"))?;
            }
            Some(index) => {
                let index = index.map_err(|()| format!("`{part}` has a bad index"))?;
                let array = table
                    .get_mut(name)
                    .and_then(toml::Value::as_array_mut)
                    .ok_or_else(|| format!("`{name}` is not an array in the case"))?;
                let len = array.len();
                let element = array
                    .get_mut(index)
                    .ok_or_else(|| format!("`{done}`: index {index} past the {len} elements"))?;
                if last {
                    *element = value;
                    return Ok(());
                }
                table = element
                    .as_table_mut()
                    .ok_or_else(|| format!("`{done}` is a value, not a table"))?;
            }
        }
    }
    unreachable!("a checked key path has at least one part")
}

/// A case with overrides that could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// Reading, or the problems of the case with its overrides in place: each placed in the
    /// file as written, or at the override that put the offending value there
    /// ([`super::Origin::Override`]); [`CaseError::render`] prints them cargo style.
    #[error(transparent)]
    Case(#[from] CaseError),
    /// Standard input could not be read.
    #[error("cannot read the case from standard input: {0}")]
    Stdin(std::io::Error),
}

impl LoadError {
    /// The error as the CLI prints it (cargo style for a case's problems).
    pub fn render(&self) -> String {
        match self {
            LoadError::Case(e) => e.render(),
            LoadError::Stdin(_) => format!("error: {self}\n"),
        }
    }
}

/// Does a problem at `problem_key` belong to the override of `key`?
fn belongs_to(problem_key: &str, key: &str) -> bool {
    problem_key == key
        || problem_key
            .strip_prefix(key)
            .is_some_and(|rest| rest.starts_with('.') || rest.starts_with('['))
}

/// Reads the case text from a file, or from standard input when the path is `-`.
pub fn read_source(path: &Path) -> Result<(PathBuf, String), LoadError> {
    if path == Path::new(STDIN_PATH) {
        let mut text = String::new();
        std::io::stdin()
            .read_to_string(&mut text)
            .map_err(LoadError::Stdin)?;
        Ok((PathBuf::from("<stdin>"), text))
    } else {
        let text = std::fs::read_to_string(path).map_err(|source| CaseError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Ok((path.to_path_buf(), text))
    }
}

/// Reads (a file, or standard input for `-`), applies the overrides in order, parses and
/// validates a case.
pub fn load_with_overrides(path: &Path, overrides: &[Override]) -> Result<LoadedCase, LoadError> {
    let (path, text) = read_source(path)?;
    parse_with_overrides(&path, text, overrides)
}

/// [`load_with_overrides`] on text already read; `path` only names it in messages.
pub fn parse_with_overrides(
    path: &Path,
    text: String,
    overrides: &[Override],
) -> Result<LoadedCase, LoadError> {
    if overrides.is_empty() {
        return Ok(super::from_text(path, text)?);
    }
    // The file's own syntax first: a file that is not TOML is reported as such, in place.
    let Ok(mut doc) = toml::from_str::<toml::Table>(&text) else {
        return Ok(super::from_text(path, text)?);
    };
    let invalid = |text: String, problems: Vec<Problem>| {
        LoadError::Case(CaseError::Invalid {
            path: path.to_path_buf(),
            text,
            problems,
        })
    };
    let mut problems = Vec::new();
    for o in overrides {
        if let Err(reason) = apply(&mut doc, &o.key, o.value.clone()) {
            problems.push(Problem::in_override(&o.origin, &o.key, reason));
        }
    }
    if !problems.is_empty() {
        return Err(invalid(text, problems));
    }
    let merged = toml::to_string(&doc).expect("a parsed TOML document serialises");
    // Problems and warnings of the merged text, placed again: at the override in force for
    // their key (the last one of that key), or in the file as written.
    let (root, _) = toml::de::DeTable::parse_recoverable(&text);
    let tree = SpanTree::new(&text, root);
    let replace = |p: Problem| {
        let placed = match overrides.iter().rev().find(|o| belongs_to(&p.key, &o.key)) {
            Some(o) => Problem::in_override(&o.origin, &p.key, p.message.clone()),
            None => tree.problem_at_key(&p.key, p.message.clone()),
        };
        Problem {
            severity: p.severity,
            help: p.help,
            label: if matches!(placed.origin, Origin::Text(_)) {
                p.label
            } else {
                String::new()
            },
            ..placed
        }
    };
    match super::diagnose(&merged) {
        Ok((case, warnings)) => {
            let warnings = warnings.into_iter().map(replace).collect();
            Ok(LoadedCase {
                path: path.to_path_buf(),
                case,
                warnings,
                overrides: overrides.iter().map(Override::assignment).collect(),
                text,
            })
        }
        Err(found) => {
            let problems: Vec<Problem> = found.into_iter().map(replace).collect();
            drop(tree);
            Err(invalid(text, problems))
        }
    }
}

impl fmt::Display for Override {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.origin)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CASE: &str = "cases/serchi2013/test1.toml";

    fn base() -> (PathBuf, String) {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(CASE);
        let text = std::fs::read_to_string(&path).unwrap();
        (path, text)
    }

    fn with(args: &[&str]) -> Result<LoadedCase, LoadError> {
        let (path, text) = base();
        let o: Vec<Override> = args
            .iter()
            .map(|a| Override::parse_arg(a).unwrap())
            .collect();
        parse_with_overrides(&path, text, &o)
    }

    #[test]
    fn values_are_typed_like_the_file() {
        let c = with(&["nozzle.diameter=0.012", "case.name=\"x\"", "time.end=4"]).unwrap();
        assert_eq!(c.case.nozzle.diameter, 0.012);
        assert_eq!(c.case.case.name, "x");
        assert_eq!(c.case.time.end, 4.0);
        assert_eq!(
            c.overrides,
            ["nozzle.diameter=0.012", "case.name=\"x\"", "time.end=4"]
        );
        // An unquoted string where the key is a string.
        let c = with(&["case.name=plain-name"]).unwrap();
        assert_eq!(c.case.case.name, "plain-name");
        assert!(c.resolved_toml().contains("plain-name"));
    }

    #[test]
    fn an_unknown_key_names_the_override() {
        let e = with(&["nozzle.diamter=0.03"]).unwrap_err().render();
        assert!(
            e.contains("error: nozzle.diamter: unknown key `diamter` in [nozzle]\n"),
            "{e}"
        );
        assert!(
            e.contains("--> --set nozzle.diamter=0.03 (command line)"),
            "{e}"
        );
    }

    #[test]
    fn a_wrong_type_names_the_override() {
        let e = with(&["nozzle.diameter=wide"]).unwrap_err().to_string();
        assert!(
            e.contains("--set nozzle.diameter=wide: nozzle.diameter:"),
            "{e}"
        );
        let rendered = with(&["nozzle.diameter=wide"]).unwrap_err().render();
        assert!(
            rendered.contains("--> --set nozzle.diameter=wide (command line)"),
            "{rendered}"
        );
        assert!(e.contains("expected a number"), "{e}");
    }

    #[test]
    fn a_value_out_of_range_names_the_override() {
        let e = with(&["nozzle.diameter=-0.01"]).unwrap_err().to_string();
        assert!(
            e.contains("--set nozzle.diameter=-0.01: nozzle.diameter:"),
            "{e}"
        );
    }

    #[test]
    fn a_value_cannot_be_a_table() {
        let e = with(&["nozzle.diameter.x=1"]).unwrap_err().to_string();
        assert!(
            e.contains("`nozzle.diameter` is a value, not a table"),
            "{e}"
        );
    }

    #[test]
    fn syntax_of_the_argument() {
        assert!(Override::parse_arg("nozzle.diameter").is_err());
        assert!(Override::parse_arg("=1").is_err());
        assert!(Override::parse_arg("a..b=1").is_err());
        assert!(Override::parse_arg("a[x]=1").is_err());
        let o = Override::parse_arg("wall.attachment_angles[1]=[1, 2]").unwrap();
        assert_eq!(o.value.as_array().map(Vec::len), Some(2));
    }

    #[test]
    fn arrays_are_indexed() {
        let mut doc: toml::Table = toml::from_str("[w]\na = [1.0, 2.0]\n").unwrap();
        apply(&mut doc, "w.a[1]", toml::Value::Float(5.0)).unwrap();
        assert_eq!(doc["w"]["a"][1].as_float(), Some(5.0));
        assert!(apply(&mut doc, "w.a[2]", toml::Value::Float(5.0)).is_err());
        // Missing tables are created.
        apply(&mut doc, "v.max_area", toml::Value::Float(1e-4)).unwrap();
        assert_eq!(doc["v"]["max_area"].as_float(), Some(1e-4));
    }

    #[test]
    fn other_problems_keep_their_place_in_the_file() {
        let (path, text) = base();
        let text = text.replace("\nlength = 0.02\n", "\nlength = -0.02\n");
        let line = 1 + text.lines().position(|l| l == "length = -0.02").unwrap();
        let o = [Override::parse_arg("nozzle.diameter=0.02").unwrap()];
        let e = parse_with_overrides(&path, text, &o).unwrap_err();
        let LoadError::Case(CaseError::Invalid { problems, .. }) = &e else {
            panic!("{e}")
        };
        assert!(
            problems
                .iter()
                .all(|p| !matches!(p.origin, Origin::Override(_))),
            "{e}"
        );
        let p = problems
            .iter()
            .find(|p| p.key == "nozzle.length")
            .expect("{e}");
        assert_eq!((p.line, p.column), (line, 10), "{e}");
    }
}
