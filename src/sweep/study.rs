//! Study files: a base case, axes of values, how the axes combine, the summary keys to collect.
//!
//! ```toml
//! [study]
//! name = "lumped-nozzle-diameter"
//! base = "../serchi2013/test1.toml"      # relative to this file
//! combine = "grid"                       # "grid" (every combination) | "zip" (i-th with i-th)
//! collect = ["mean_speed_m_per_s", "stroke_ratio"]
//!
//! [set]                                  # overrides applied to every run (optional)
//! time.end = 10.0
//!
//! [[axis]]
//! key = "nozzle.diameter"
//! values = [0.02, 0.03]                  # or linear = { from, to, count }, log = { ... }
//!
//! [[axis]]
//! key = "base"                           # the special axis: case files
//! values = ["../serchi2013/test1.toml", "../serchi2013/test5.toml"]
//! ```
//!
//! Every problem is reported with the study file's line and column (exit 2); each run's case
//! is loaded with its overrides before anything runs, so an axis naming an unknown key or a
//! value of the wrong type stops the sweep before its first run.

use serde::Deserialize;
use softjet_solver::case::overrides::{check_key, inline_value};
use softjet_solver::case::Override;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// The axis key that sweeps the base case file itself.
pub const BASE_AXIS: &str = "base";

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyFile {
    study: StudyTable,
    #[serde(default)]
    set: Option<Spanned<toml::Table>>,
    #[serde(default)]
    axis: Vec<Spanned<AxisSpec>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyTable {
    name: Spanned<String>,
    base: Option<Spanned<String>>,
    #[serde(default)]
    combine: Combine,
    collect: Spanned<Vec<Spanned<String>>>,
    description: Option<String>,
}

/// How axes combine into runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Combine {
    /// Every combination, the first axis outermost.
    #[default]
    Grid,
    /// The i-th value of every axis together (axes of equal length).
    Zip,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AxisSpec {
    key: Spanned<String>,
    values: Option<Spanned<Vec<toml::Value>>>,
    linear: Option<Spanned<Range>>,
    log: Option<Spanned<Range>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Range {
    from: f64,
    to: f64,
    count: usize,
}

/// A place in the study file.
#[derive(Debug, Clone, PartialEq)]
pub struct Location {
    /// The study file.
    pub path: PathBuf,
    /// 1-based line.
    pub line: usize,
    /// 1-based column.
    pub column: usize,
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}:{}", self.path.display(), self.line, self.column)
    }
}

/// A study file that cannot be used (bad input, exit 2).
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The file could not be read.
    #[error("cannot read study file {}: {source}", path.display())]
    Read {
        /// The path as given.
        path: PathBuf,
        /// The reason.
        source: std::io::Error,
    },
    /// A problem at a place in the file.
    #[error("{at}: {key}{message}")]
    At {
        /// Where.
        at: Location,
        /// The study key at fault, with ": " (or empty).
        key: String,
        /// What is wrong.
        message: String,
    },
}

/// One axis: a key and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// TOML path of the case key, or [`BASE_AXIS`].
    pub key: String,
    /// The values (for the base axis, case paths resolved against the study file).
    pub values: Vec<toml::Value>,
    /// Where the axis is written.
    pub at: Location,
    /// Short name used in run folder names (the last part of the key when unambiguous).
    pub short: String,
}

/// One run of a study: its axis values and its folder name.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// Position in the study (0-based, study order).
    pub index: usize,
    /// One value per axis.
    pub values: Vec<toml::Value>,
    /// Folder name, from the axis values (stable, filesystem-safe).
    pub folder: String,
}

/// A parsed study.
#[derive(Debug, Clone)]
pub struct Study {
    /// The study file.
    pub path: PathBuf,
    /// `[study] name`.
    pub name: String,
    /// Free text.
    pub description: Option<String>,
    /// The base case file (resolved against the study file), unless the base axis gives it.
    pub base: Option<PathBuf>,
    /// How the axes combine.
    pub combine: Combine,
    /// The summary keys collected into the table.
    pub collect: Vec<String>,
    /// Overrides applied to every run (`[set]`), with their locations.
    pub set: Vec<Override>,
    /// The axes, in file order.
    pub axes: Vec<Axis>,
    /// The runs, in study order.
    pub runs: Vec<RunSpec>,
}

fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
    (line, before[start..].chars().count() + 1)
}

impl Study {
    /// Reads and checks a study file (not the cases; see [`Study::overrides`]).
    pub fn load(path: &Path) -> Result<Study, StudyError> {
        let text = std::fs::read_to_string(path).map_err(|source| StudyError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Study::parse(path, &text)
    }

    /// [`Study::load`] on text already read.
    pub fn parse(path: &Path, text: &str) -> Result<Study, StudyError> {
        let at = |offset: usize| {
            let (line, column) = line_column(text, offset);
            Location {
                path: path.to_path_buf(),
                line,
                column,
            }
        };
        let fail = |offset: usize, key: &str, message: String| StudyError::At {
            at: at(offset),
            key: if key.is_empty() {
                String::new()
            } else {
                format!("{key}: ")
            },
            message,
        };
        let file: StudyFile = toml::from_str(text).map_err(|e| {
            let offset = e.span().map(|s| s.start).unwrap_or(0);
            fail(
                offset,
                "",
                e.message()
                    .trim()
                    .replace("expected f64", "expected a number"),
            )
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let s = file.study;
        if s.name.get_ref().trim().is_empty() {
            return Err(fail(s.name.span().start, "study.name", "is empty".into()));
        }
        let collect: Vec<String> = s
            .collect
            .get_ref()
            .iter()
            .map(|k| k.get_ref().clone())
            .collect();
        if collect.is_empty() {
            return Err(fail(
                s.collect.span().start,
                "study.collect",
                "names no summary key".into(),
            ));
        }

        let mut set = Vec::new();
        if let Some(table) = &file.set {
            let offset = table.span().start;
            let mut leaves = Vec::new();
            flatten("", table.get_ref(), &mut leaves);
            for (key, value) in leaves {
                let origin = format!("{} [set] {key} = {}", at(offset), inline_value(&value));
                set.push(Override::new(origin, key, value));
            }
        }

        let mut axes: Vec<Axis> = Vec::new();
        for (i, spanned) in file.axis.iter().enumerate() {
            let a = spanned.get_ref();
            let name = format!("axis[{i}]");
            let key = a.key.get_ref().trim().to_string();
            let key_at = a.key.span().start;
            if key != BASE_AXIS {
                check_key(&key).map_err(|m| fail(key_at, &format!("{name}.key"), m))?;
            }
            if axes.iter().any(|b| b.key == key) {
                return Err(fail(
                    key_at,
                    &format!("{name}.key"),
                    format!("`{key}` is swept twice"),
                ));
            }
            let given = [a.values.is_some(), a.linear.is_some(), a.log.is_some()];
            if given.iter().filter(|g| **g).count() != 1 {
                return Err(fail(
                    spanned.span().start,
                    &name,
                    "give exactly one of `values`, `linear` and `log`".into(),
                ));
            }
            let values = if let Some(v) = &a.values {
                v.get_ref().clone()
            } else {
                let (r, log) = match (&a.linear, &a.log) {
                    (Some(r), _) => (r, false),
                    (_, Some(r)) => (r, true),
                    _ => unreachable!("one of the three is given"),
                };
                let range_at = r.span().start;
                let r = r.get_ref();
                let what = if log { "log" } else { "linear" };
                if log && (r.from <= 0.0 || r.to <= 0.0) {
                    return Err(fail(
                        range_at,
                        &format!("{name}.{what}"),
                        format!(
                            "a logarithmic range needs from, to > 0 (got {} and {})",
                            r.from, r.to
                        ),
                    ));
                }
                if !(r.from.is_finite() && r.to.is_finite()) {
                    return Err(fail(
                        range_at,
                        &format!("{name}.{what}"),
                        "from and to must be finite".into(),
                    ));
                }
                if r.count == 1 && r.from != r.to {
                    return Err(fail(
                        range_at,
                        &format!("{name}.{what}"),
                        "count = 1 needs from = to".into(),
                    ));
                }
                range_values(r.from, r.to, r.count, log)
                    .into_iter()
                    .map(toml::Value::Float)
                    .collect()
            };
            let values_at = a
                .values
                .as_ref()
                .map(|v| v.span().start)
                .or(a.linear.as_ref().map(|r| r.span().start))
                .or(a.log.as_ref().map(|r| r.span().start))
                .unwrap_or(key_at);
            if values.is_empty() {
                return Err(fail(
                    values_at,
                    &name,
                    format!("the axis `{key}` has no values"),
                ));
            }
            let values = if key == BASE_AXIS {
                let mut paths = Vec::new();
                for v in values {
                    let p = v.as_str().ok_or_else(|| {
                        fail(
                            values_at,
                            &format!("{name}.values"),
                            format!("the base axis lists case files (strings), got {v}"),
                        )
                    })?;
                    paths.push(toml::Value::String(
                        dir.join(p).to_string_lossy().into_owned(),
                    ));
                }
                paths
            } else {
                values
            };
            axes.push(Axis {
                key,
                values,
                at: at(key_at),
                short: String::new(),
            });
        }

        let base_axis = axes.iter().any(|a| a.key == BASE_AXIS);
        let base = match (&s.base, base_axis) {
            (Some(b), false) => Some(dir.join(b.get_ref())),
            (None, true) => None,
            (Some(b), true) => {
                return Err(fail(
                    b.span().start,
                    "study.base",
                    "give the base case either here or as the `base` axis, not both".into(),
                ))
            }
            (None, false) => {
                return Err(fail(
                    0,
                    "study.base",
                    "missing: name the base case file".into(),
                ))
            }
        };
        let combine = s.combine;
        if combine == Combine::Zip {
            if let Some(first) = axes.first() {
                for a in &axes[1..] {
                    if a.values.len() != first.values.len() {
                        return Err(StudyError::At {
                            at: a.at.clone(),
                            key: format!("axis `{}`: ", a.key),
                            message: format!(
                                "combine = \"zip\" needs axes of equal length: {} values here, {} in `{}`",
                                a.values.len(),
                                first.values.len(),
                                first.key
                            ),
                        });
                    }
                }
            }
        }
        short_names(&mut axes);
        let runs = combine_runs(&axes, combine);
        let mut seen = std::collections::BTreeMap::new();
        for r in &runs {
            if let Some(other) = seen.insert(r.folder.clone(), r.index) {
                return Err(fail(
                    0,
                    "",
                    format!(
                        "runs {other} and {} get the same folder name `{}`; make the axis values distinct",
                        r.index, r.folder
                    ),
                ));
            }
        }
        Ok(Study {
            path: path.to_path_buf(),
            name: s.name.into_inner(),
            description: s.description,
            base,
            combine,
            collect,
            set,
            axes,
            runs,
        })
    }

    /// The base case file and the overrides of one run (the `[set]` table, then its axes).
    pub fn case_of(&self, run: &RunSpec) -> (PathBuf, Vec<Override>) {
        let mut base = self.base.clone();
        let mut overrides = self.set.clone();
        for (axis, value) in self.axes.iter().zip(&run.values) {
            if axis.key == BASE_AXIS {
                base = value.as_str().map(PathBuf::from);
            } else {
                let origin = format!("{}: axis {} = {}", axis.at, axis.key, inline_value(value));
                overrides.push(Override::new(origin, axis.key.clone(), value.clone()));
            }
        }
        (
            base.expect("a study has a base case or a base axis"),
            overrides,
        )
    }

    /// The runs of shard `k` of `n` (1-based): every n-th run from the k-th.
    pub fn shard(&self, k: usize, n: usize) -> Vec<&RunSpec> {
        self.runs.iter().filter(|r| r.index % n == k - 1).collect()
    }
}

/// Leaf values of a nested table as dotted paths, in the table's order.
fn flatten(prefix: &str, table: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in table {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(inner) => flatten(&key, inner, out),
            other => out.push((key, other.clone())),
        }
    }
}

/// `count` values from `from` to `to`, equally spaced (or in ratio), rounded to 12 significant
/// digits so that folder names and tables read `0.3`, not `0.30000000000000004`.
pub fn range_values(from: f64, to: f64, count: usize, log: bool) -> Vec<f64> {
    (0..count)
        .map(|i| {
            let s = if count == 1 {
                0.0
            } else {
                i as f64 / (count - 1) as f64
            };
            let x = if log {
                (from.ln() + s * (to.ln() - from.ln())).exp()
            } else {
                from + s * (to - from)
            };
            round_sig(x, 12)
        })
        .collect()
}

fn round_sig(x: f64, digits: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let text = format!("{:.*e}", (digits - 1) as usize, x);
    text.parse().unwrap_or(x)
}

/// The last part of each key, unless two axes share it; then the whole key.
fn short_names(axes: &mut [Axis]) {
    let last = |k: &str| k.rsplit('.').next().unwrap_or(k).to_string();
    let lasts: Vec<String> = axes.iter().map(|a| last(&a.key)).collect();
    for (i, a) in axes.iter_mut().enumerate() {
        let unique = lasts.iter().filter(|l| **l == lasts[i]).count() == 1;
        a.short = if unique {
            lasts[i].clone()
        } else {
            a.key.clone()
        };
    }
}

/// A value as it appears in a folder name: numbers as written, strings bare, a case file by
/// its stem.
pub fn value_label(axis: &Axis, value: &toml::Value) -> String {
    match value {
        toml::Value::String(s) if axis.key == BASE_AXIS => Path::new(s)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| s.clone()),
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(x) => format!("{x}"),
        other => inline_value(other),
    }
}

/// Keeps the portable file-name characters; anything else becomes `_`.
fn safe(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The folder of a run: `short-value` per axis, joined by `__`.
fn folder_name(axes: &[Axis], values: &[toml::Value]) -> String {
    if axes.is_empty() {
        return "base".into();
    }
    axes.iter()
        .zip(values)
        .map(|(a, v)| format!("{}-{}", safe(&a.short), safe(&value_label(a, v))))
        .collect::<Vec<_>>()
        .join("__")
}

fn combine_runs(axes: &[Axis], combine: Combine) -> Vec<RunSpec> {
    let tuples: Vec<Vec<toml::Value>> = if axes.is_empty() {
        vec![Vec::new()]
    } else {
        match combine {
            Combine::Zip => (0..axes[0].values.len())
                .map(|i| axes.iter().map(|a| a.values[i].clone()).collect())
                .collect(),
            Combine::Grid => {
                let mut out: Vec<Vec<toml::Value>> = vec![Vec::new()];
                for a in axes {
                    out = out
                        .into_iter()
                        .flat_map(|prefix| {
                            a.values.iter().map(move |v| {
                                let mut t = prefix.clone();
                                t.push(v.clone());
                                t
                            })
                        })
                        .collect();
                }
                out
            }
        }
    };
    tuples
        .into_iter()
        .enumerate()
        .map(|(index, values)| RunSpec {
            index,
            folder: folder_name(axes, &values),
            values,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const STUDY: &str = r#"
[study]
name = "s"
base = "case.toml"
collect = ["mean_speed_m_per_s"]

[set]
time.end = 2.0

[[axis]]
key = "nozzle.diameter"
values = [0.02, 0.03]

[[axis]]
key = "actuation.pulsation_label_hz"
linear = { from = 1.0, to = 2.0, count = 3 }
"#;

    fn parse(text: &str) -> Result<Study, StudyError> {
        Study::parse(Path::new("dir/study.toml"), text)
    }

    #[test]
    fn a_grid_runs_every_combination_first_axis_outermost() {
        let s = parse(STUDY).unwrap();
        assert_eq!(s.runs.len(), 6);
        assert_eq!(s.runs[0].folder, "diameter-0.02__pulsation_label_hz-1");
        assert_eq!(s.runs[1].folder, "diameter-0.02__pulsation_label_hz-1.5");
        assert_eq!(s.runs[5].folder, "diameter-0.03__pulsation_label_hz-2");
        assert_eq!(s.base, Some(PathBuf::from("dir/case.toml")));
        assert_eq!(s.set[0].key, "time.end");
        let (_, o) = s.case_of(&s.runs[4]);
        assert_eq!(
            o.iter().map(|o| o.assignment()).collect::<Vec<_>>(),
            [
                "time.end=2.0",
                "nozzle.diameter=0.03",
                "actuation.pulsation_label_hz=1.5"
            ]
        );
    }

    #[test]
    fn zip_pairs_values_and_needs_equal_lengths() {
        let text = STUDY.replace("name = \"s\"", "name = \"s\"\ncombine = \"zip\"");
        let e = parse(&text).unwrap_err().to_string();
        assert!(
            e.contains("dir/study.toml:16:7") && e.contains("equal length"),
            "{e}"
        );
        let text = text.replace("count = 3", "count = 2");
        assert_eq!(parse(&text).unwrap().runs.len(), 2);
    }

    #[test]
    fn ranges_are_rounded_and_logarithmic_ranges_geometric() {
        assert_eq!(range_values(0.1, 0.3, 3, false), [0.1, 0.2, 0.3]);
        assert_eq!(range_values(1.0, 100.0, 3, true), [1.0, 10.0, 100.0]);
    }

    #[test]
    fn shards_are_disjoint_and_cover_the_study() {
        let s = parse(STUDY).unwrap();
        let mut all: Vec<usize> = (1..=4)
            .flat_map(|k| s.shard(k, 4))
            .map(|r| r.index)
            .collect();
        all.sort();
        assert_eq!(all, (0..6).collect::<Vec<_>>());
    }

    #[test]
    fn bad_studies_are_placed_in_the_file() {
        let empty = STUDY.replace("values = [0.02, 0.03]", "values = []");
        let e = parse(&empty).unwrap_err().to_string();
        assert!(
            e.contains("dir/study.toml:12:10") && e.contains("no values"),
            "{e}"
        );
        let typo = STUDY.replace("linear = {", "linaer = {");
        let e = parse(&typo).unwrap_err().to_string();
        assert!(
            e.contains("dir/study.toml:16:1") && e.contains("unknown field"),
            "{e}"
        );
        let bad_key = STUDY.replace("\"nozzle.diameter\"", "\"nozzle..diameter\"");
        let e = parse(&bad_key).unwrap_err().to_string();
        assert!(
            e.contains("dir/study.toml:11:7") && e.contains("not a key path"),
            "{e}"
        );
        let wrong = STUDY.replace("count = 3", "count = \"three\"");
        let e = parse(&wrong).unwrap_err().to_string();
        assert!(e.contains("dir/study.toml:16:"), "{e}");
    }
}
