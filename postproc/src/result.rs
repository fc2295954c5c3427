//! Reading a result file (layout: docs/case-format.md, "Result file").
//!
//! Everything is read into memory: a 40 s run stored every 10 ms is a few thousand samples per
//! dataset. Datasets are found by walking the groups rather than by a fixed list, so data that a
//! later model adds (`/chamber/pressure`, `/valve/*`, `/energy/*`, thrust components under
//! `/body`) are picked up without changing this reader; the figures ask for them by name.

use hdf5::types::{TypeDescriptor, VarLenUnicode};
use softjet_solver::output::{FAILED_RESULT_FILE, RESULT_FILE};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A result file could not be found or read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// Neither a result file nor a folder holding one.
    #[error("{}: no result file (expected a run folder with {RESULT_FILE} or {FAILED_RESULT_FILE}, or the file itself)", path.display())]
    NotFound {
        /// The path given.
        path: PathBuf,
    },
    /// The file exists but is not a readable result.
    #[error("cannot read result file {}: {what}", path.display())]
    Unreadable {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        what: String,
    },
}

/// One time series: `n` rows of `width` values, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Path in the file without the leading slash, e.g. `body/velocity`.
    pub path: String,
    /// The `units` attribute.
    pub units: String,
    /// The `description` attribute ("" when absent).
    pub description: String,
    /// Values per sample (1, or n_cables for per-cable data).
    pub width: usize,
    /// The values, row-major (flags as 0.0 / 1.0).
    pub values: Vec<f64>,
}

impl Series {
    /// Column `j` (for `width == 1`, the series itself).
    pub fn column(&self, j: usize) -> Vec<f64> {
        assert!(
            j < self.width,
            "column {j} of a width-{} series",
            self.width
        );
        self.values
            .iter()
            .skip(j)
            .step_by(self.width)
            .copied()
            .collect()
    }
}

/// The wall outline snapshots.
#[derive(Debug, Clone, PartialEq)]
pub struct WallSnapshots {
    /// Undeformed outline (y, z), m.
    pub reference: Vec<[f64; 2]>,
    /// Snapshot times, s.
    pub times: Vec<f64>,
    /// Outline at each snapshot time, m.
    pub nodes: Vec<Vec<[f64; 2]>>,
}

impl WallSnapshots {
    /// Nodes per outline.
    pub fn n_nodes(&self) -> usize {
        self.reference.len()
    }
}

/// A result file in memory.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// The file read.
    pub path: PathBuf,
    /// The run folder (the file's folder), where figures and reports go.
    pub run_dir: PathBuf,
    /// Root attributes (case_name, model, analysis, status, message, softjet_version, ...).
    pub attrs: BTreeMap<String, String>,
    /// The resolved case (`/case` attribute `resolved_toml`), parsed; empty if absent.
    pub case: toml::Table,
    /// The `/summary` attributes as JSON values.
    pub summary: serde_json::Map<String, serde_json::Value>,
    /// `/time`, s (for a static sweep: the sweep point index).
    pub time: Vec<f64>,
    /// Every dataset that shares `/time`, by path (`body/velocity`, ...).
    pub series: BTreeMap<String, Series>,
    /// `/wall`, if stored.
    pub wall: Option<WallSnapshots>,
}

/// The result file that `path` names: the file itself, or a run folder's `result.h5`, else its
/// `result.failed.h5`.
pub fn locate(path: &Path) -> Result<PathBuf, ReadError> {
    if path.is_file() {
        return Ok(path.to_path_buf());
    }
    if path.is_dir() {
        for name in [RESULT_FILE, FAILED_RESULT_FILE] {
            let p = path.join(name);
            if p.is_file() {
                return Ok(p);
            }
        }
    }
    Err(ReadError::NotFound {
        path: path.to_path_buf(),
    })
}

impl RunResult {
    /// Reads the result that `path` names (see [`locate`]).
    pub fn open(path: &Path) -> Result<RunResult, ReadError> {
        let file_path = locate(path)?;
        let unreadable = |what: String| ReadError::Unreadable {
            path: file_path.clone(),
            what,
        };
        // Also the file of a run killed while it wrote (SWMR mode, docs/case-format.md).
        let file = softjet_solver::output::open_result(&file_path)
            .map_err(|e| unreadable(format!("not an HDF5 file ({e})")))?;
        let mut attrs = BTreeMap::new();
        for name in file.attr_names().map_err(|e| unreadable(e.to_string()))? {
            if let Some(s) = str_attr(&file, &name) {
                attrs.insert(name, s);
            }
        }
        let case = match file
            .group("case")
            .ok()
            .and_then(|g| str_attr(&g, "resolved_toml"))
        {
            Some(text) => text
                .parse::<toml::Table>()
                .map_err(|e| unreadable(format!("/case resolved_toml: {e}")))?,
            None => toml::Table::new(),
        };
        let summary = match file.group("summary") {
            Ok(g) => read_attrs_json(&g),
            Err(_) => serde_json::Map::new(),
        };
        let time = file
            .dataset("time")
            .and_then(|d| d.read_raw::<f64>())
            .map_err(|e| unreadable(format!("/time: {e}")))?;
        let n = time.len();
        let mut series = BTreeMap::new();
        for group_name in file.member_names().map_err(|e| unreadable(e.to_string()))? {
            let Ok(group) = file.group(&group_name) else {
                continue;
            };
            if group_name == "wall" {
                continue;
            }
            for name in group.member_names().unwrap_or_default() {
                let Ok(ds) = group.dataset(&name) else {
                    continue;
                };
                let shape = ds.shape();
                if shape.is_empty() || shape[0] != n || shape.len() > 2 {
                    continue;
                }
                let path = format!("{group_name}/{name}");
                let values = read_f64(&ds).map_err(|e| unreadable(format!("/{path}: {e}")))?;
                series.insert(
                    path.clone(),
                    Series {
                        path,
                        units: str_attr(&ds, "units").unwrap_or_default(),
                        description: str_attr(&ds, "description").unwrap_or_default(),
                        width: shape.get(1).copied().unwrap_or(1),
                        values,
                    },
                );
            }
        }
        let wall = match file.group("wall") {
            Ok(g) => Some(read_wall(&g).map_err(|e| unreadable(format!("/wall: {e}")))?),
            Err(_) => None,
        };
        let run_dir = file_path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        Ok(RunResult {
            path: file_path,
            run_dir,
            attrs,
            case,
            summary,
            time,
            series,
            wall,
        })
    }

    /// A scalar series (`width == 1`) by path, if stored.
    pub fn scalar(&self, path: &str) -> Option<&[f64]> {
        self.series
            .get(path)
            .filter(|s| s.width == 1)
            .map(|s| &s.values[..])
    }

    /// A root attribute, or "" when absent.
    pub fn attr(&self, name: &str) -> &str {
        self.attrs.get(name).map(String::as_str).unwrap_or("")
    }

    /// A number from the resolved case by dotted path (`actuation.angular_velocity`).
    pub fn case_f64(&self, dotted: &str) -> Option<f64> {
        let mut parts = dotted.split('.');
        let first = parts.next()?;
        let mut v = self.case.get(first)?;
        for p in parts {
            v = v.get(p)?;
        }
        v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
    }

    /// The simulated time the run reached (s): the last sample's time, or `None` without
    /// samples and for a static analysis, whose `/time` counts its sweep points.
    pub fn simulated_time(&self) -> Option<f64> {
        if self.attr("analysis") == "static" {
            return None;
        }
        self.time.last().copied()
    }

    /// A number from the summary attributes.
    pub fn summary_f64(&self, key: &str) -> Option<f64> {
        self.summary.get(key).and_then(|v| v.as_f64())
    }

    /// A short name for tables and legends: the case name, else the file's folder name.
    pub fn label(&self) -> String {
        let name = self.attr("case_name");
        if name.is_empty() {
            self.run_dir
                .file_name()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "run".to_string())
        } else {
            name.to_string()
        }
    }
}

fn str_attr(loc: &hdf5::Location, name: &str) -> Option<String> {
    loc.attr(name)
        .ok()?
        .read_scalar::<VarLenUnicode>()
        .ok()
        .map(|s| s.to_string())
}

fn read_attrs_json(loc: &hdf5::Location) -> serde_json::Map<String, serde_json::Value> {
    use serde_json::Value;
    let mut out = serde_json::Map::new();
    for name in loc.attr_names().unwrap_or_default() {
        let Ok(attr) = loc.attr(&name) else { continue };
        let Ok(desc) = attr.dtype().and_then(|t| t.to_descriptor()) else {
            continue;
        };
        let value = match desc {
            TypeDescriptor::VarLenUnicode | TypeDescriptor::VarLenAscii => attr
                .read_scalar::<VarLenUnicode>()
                .map(|s| Value::from(s.as_str())),
            TypeDescriptor::Unsigned(_) | TypeDescriptor::Integer(_) if attr.is_scalar() => {
                attr.read_scalar::<i64>().map(Value::from)
            }
            _ if attr.is_scalar() => attr
                .read_scalar::<f64>()
                .map(|x| serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)),
            _ => attr.read_raw::<f64>().map(|xs| {
                Value::Array(
                    xs.into_iter()
                        .map(|x| serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number))
                        .collect(),
                )
            }),
        };
        if let Ok(v) = value {
            out.insert(name, v);
        }
    }
    out
}

fn read_f64(ds: &hdf5::Dataset) -> hdf5::Result<Vec<f64>> {
    match ds.dtype()?.to_descriptor()? {
        TypeDescriptor::Unsigned(_) | TypeDescriptor::Boolean => {
            Ok(ds.read_raw::<u8>()?.into_iter().map(f64::from).collect())
        }
        _ => ds.read_raw::<f64>(),
    }
}

fn pairs(flat: &[f64]) -> Vec<[f64; 2]> {
    flat.chunks_exact(2).map(|p| [p[0], p[1]]).collect()
}

fn read_wall(g: &hdf5::Group) -> hdf5::Result<WallSnapshots> {
    let reference = pairs(&g.dataset("reference_nodes")?.read_raw::<f64>()?);
    let times = g.dataset("snapshot_time")?.read_raw::<f64>()?;
    let nodes_ds = g.dataset("nodes")?;
    let shape = nodes_ds.shape();
    let n_nodes = reference.len();
    if shape.len() != 3 || shape[1] != n_nodes || shape[2] != 2 || shape[0] != times.len() {
        return Err(hdf5::Error::from(
            format!(
                "nodes has shape {shape:?}, expected [{}, {n_nodes}, 2]",
                times.len()
            )
            .as_str(),
        ));
    }
    let flat = nodes_ds.read_raw::<f64>()?;
    let nodes = flat.chunks_exact(2 * n_nodes.max(1)).map(pairs).collect();
    Ok(WallSnapshots {
        reference,
        times,
        nodes,
    })
}
