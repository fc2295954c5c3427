//! A study's table (one row per run: the swept values, the run's status, the collected summary
//! keys) in CSV, JSON and HDF5, and its figures: every collected key against every numeric
//! axis, one line per combination of the other axes' values.
//!
//! Layout of a study folder (written by `softjet sweep`, docs/studies.md):
//! `runs/<folder>/` (one run each: result.h5, summary.json, run.json), `study.csv`,
//! `study.json`, `study.h5`, and `figures/` from `softjet post STUDY_DIR`.
//!
//! `study.h5`: one group `/table` with a 1-D dataset per column (numbers as f64 with NaN for
//! a missing value, text as variable-length UTF-8), the column order in the group's `columns`
//! attribute, and the study name and axes as attributes of `/`.

use crate::plot::{self, Line, Panel, StackedFigure};
use crate::PostError;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// File names in a study folder.
pub const STUDY_CSV: &str = "study.csv";
/// The table as JSON (also what `softjet post` reads).
pub const STUDY_JSON: &str = "study.json";
/// The table as HDF5.
pub const STUDY_H5: &str = "study.h5";

/// One run's row.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyRow {
    /// The run's folder name (under `runs/`).
    pub run: String,
    /// One value per axis.
    pub axes: Vec<Value>,
    /// "completed", "failed", "interrupted", "missing" (never run).
    pub status: String,
    /// The run's exit code (as `softjet run` would exit), `None` if it never ran.
    pub exit_code: Option<i32>,
    /// The run's message (the solver's on a failure).
    pub message: String,
    /// One value per collected key (`null` where the summary lacks it).
    pub values: Vec<Value>,
}

/// The table of a study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyTable {
    /// `[study] name`.
    pub study: String,
    /// The axis keys, in the study's order.
    pub axis_keys: Vec<String>,
    /// The collected summary keys.
    pub keys: Vec<String>,
    /// The rows, in study order.
    pub rows: Vec<StudyRow>,
}

fn io_error(path: &Path, e: impl std::fmt::Display) -> PostError {
    PostError::Write {
        path: path.to_path_buf(),
        source: std::io::Error::other(e.to_string()),
    }
}

fn csv_field(v: &Value) -> String {
    let text = match v {
        Value::Null => String::new(),
        Value::String(s) => s.clone(),
        other => other.to_string(),
    };
    if text.contains([',', '"', '\n']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text
    }
}

impl StudyTable {
    /// The column names: run, the axes, status, exit_code, message, the keys.
    pub fn columns(&self) -> Vec<String> {
        let mut c = vec!["run".to_string()];
        c.extend(self.axis_keys.iter().cloned());
        c.extend(["status", "exit_code", "message"].map(String::from));
        c.extend(self.keys.iter().cloned());
        c
    }

    fn cells(&self, row: &StudyRow) -> Vec<Value> {
        let mut c = vec![Value::String(row.run.clone())];
        c.extend(row.axes.iter().cloned());
        c.push(Value::String(row.status.clone()));
        c.push(row.exit_code.map_or(Value::Null, Value::from));
        c.push(Value::String(row.message.clone()));
        c.extend(row.values.iter().cloned());
        c
    }

    /// The table as CSV text (RFC 4180 quoting; arrays as JSON text; missing values empty).
    pub fn to_csv(&self) -> String {
        let mut out = self.columns().join(",");
        out.push('\n');
        for row in &self.rows {
            let cells: Vec<String> = self.cells(row).iter().map(csv_field).collect();
            out.push_str(&cells.join(","));
            out.push('\n');
        }
        out
    }

    /// Writes study.csv, study.json and study.h5 into `dir`; returns their paths.
    pub fn write(&self, dir: &Path) -> Result<Vec<PathBuf>, PostError> {
        std::fs::create_dir_all(dir).map_err(|e| io_error(dir, e))?;
        let csv = dir.join(STUDY_CSV);
        std::fs::write(&csv, self.to_csv()).map_err(|e| io_error(&csv, e))?;
        let json = dir.join(STUDY_JSON);
        let text = serde_json::to_string_pretty(self).map_err(|e| io_error(&json, e))?;
        std::fs::write(&json, text + "\n").map_err(|e| io_error(&json, e))?;
        let h5 = dir.join(STUDY_H5);
        self.write_h5(&h5).map_err(|e| io_error(&h5, e))?;
        Ok(vec![csv, json, h5])
    }

    fn write_h5(&self, path: &Path) -> hdf5::Result<()> {
        use hdf5::types::VarLenUnicode;
        let text = |s: &str| -> hdf5::Result<VarLenUnicode> {
            s.parse()
                .map_err(|e| hdf5::Error::from(format!("{e}").as_str()))
        };
        let file = hdf5::File::create(path)?;
        let attr = |loc: &hdf5::Location, name: &str, value: &str| -> hdf5::Result<()> {
            loc.new_attr::<VarLenUnicode>()
                .shape(())
                .create(name)?
                .write_scalar(&text(value)?)
        };
        attr(&file, "study", &self.study)?;
        attr(&file, "axes", &self.axis_keys.join("\n"))?;
        attr(&file, "keys", &self.keys.join("\n"))?;
        let group = file.create_group("table")?;
        let columns = self.columns();
        attr(&group, "columns", &columns.join("\n"))?;
        let rows: Vec<Vec<Value>> = self.rows.iter().map(|r| self.cells(r)).collect();
        for (j, name) in columns.iter().enumerate() {
            let column: Vec<&Value> = rows.iter().map(|r| &r[j]).collect();
            // A column is numeric when every present value is a number (missing: NaN).
            let numeric = column.iter().all(|v| v.is_number() || v.is_null())
                && column.iter().any(|v| v.is_number());
            if numeric {
                let xs: Vec<f64> = column
                    .iter()
                    .map(|v| v.as_f64().unwrap_or(f64::NAN))
                    .collect();
                group
                    .new_dataset_builder()
                    .with_data(xs.as_slice())
                    .create(name.as_str())?;
            } else {
                let xs = column
                    .iter()
                    .map(|v| text(&csv_field(v).trim_matches('"').replace("\"\"", "\"")))
                    .collect::<hdf5::Result<Vec<_>>>()?;
                group
                    .new_dataset_builder()
                    .with_data(xs.as_slice())
                    .create(name.as_str())?;
            }
        }
        Ok(())
    }

    /// Reads study.json from a study folder.
    pub fn read(dir: &Path) -> Result<StudyTable, PostError> {
        let path = dir.join(STUDY_JSON);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            PostError::Read(crate::ReadError::Unreadable {
                path: path.clone(),
                what: e.to_string(),
            })
        })?;
        serde_json::from_str(&text).map_err(|e| {
            PostError::Read(crate::ReadError::Unreadable {
                path: path.clone(),
                what: format!("not a study table: {e}"),
            })
        })
    }
}

/// Is `dir` a study folder (it holds study.json)?
pub fn is_study_dir(dir: &Path) -> bool {
    dir.is_dir() && dir.join(STUDY_JSON).is_file()
}

/// What `post` on a study wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyPostInfo {
    /// Figure files (PNG and SVG).
    pub figures: Vec<PathBuf>,
    /// What was skipped and why.
    pub notes: Vec<String>,
}

/// A key or axis name as an axis label: the unit suffix spelled out.
fn label(key: &str) -> String {
    const UNITS: [(&str, &str); 9] = [
        ("_rad_per_s", "rad/s"),
        ("_m_per_s", "m/s"),
        ("_m3", "m³"),
        ("_m2", "m²"),
        ("_n", "N"),
        ("_s", "s"),
        ("_m", "m"),
        ("_hz", "Hz"),
        ("_pa", "Pa"),
    ];
    for (suffix, unit) in UNITS {
        if let Some(stem) = key.strip_suffix(suffix) {
            return format!("{} ({unit})", stem.replace('_', " "));
        }
    }
    key.replace('_', " ")
}

/// Figures of every collected key against every numeric axis into `dir/figures/`: one line per
/// combination of the other axes' values; failed runs are left out (a gap in the line).
pub fn post_study(dir: &Path) -> Result<StudyPostInfo, PostError> {
    let table = StudyTable::read(dir)?;
    let out = dir.join(crate::FIGURES_DIR);
    let mut info = StudyPostInfo {
        figures: Vec::new(),
        notes: Vec::new(),
    };
    for (a, axis) in table.axis_keys.iter().enumerate() {
        let xs: Vec<Option<f64>> = table.rows.iter().map(|r| r.axes[a].as_f64()).collect();
        if xs.iter().any(Option::is_none) {
            info.notes.push(format!(
                "axis `{axis}` is not numeric: no figures against it (see {STUDY_CSV})"
            ));
            continue;
        }
        // Lines: rows grouped by the values of the other axes, in study order.
        let mut groups: Vec<(String, Vec<usize>)> = Vec::new();
        for (i, r) in table.rows.iter().enumerate() {
            let name: Vec<String> = table
                .axis_keys
                .iter()
                .enumerate()
                .filter(|(b, _)| *b != a)
                .map(|(b, k)| {
                    let v = match &r.axes[b] {
                        Value::String(s) => Path::new(s)
                            .file_stem()
                            .map(|s| s.to_string_lossy().into_owned())
                            .unwrap_or_else(|| s.clone()),
                        other => other.to_string(),
                    };
                    format!("{} {v}", k.rsplit('.').next().unwrap_or(k))
                })
                .collect();
            let name = name.join(", ");
            match groups.iter_mut().find(|(n, _)| *n == name) {
                Some((_, rows)) => rows.push(i),
                None => groups.push((name, vec![i])),
            }
        }
        for (k, key) in table.keys.iter().enumerate() {
            let mut lines = Vec::new();
            for (g, (name, rows)) in groups.iter().enumerate() {
                let mut pts: Vec<(f64, f64)> = rows
                    .iter()
                    .filter(|&&i| table.rows[i].status == "completed")
                    .filter_map(|&i| Some((xs[i]?, table.rows[i].values[k].as_f64()?)))
                    .collect();
                pts.sort_by(|p, q| p.0.total_cmp(&q.0));
                if pts.is_empty() {
                    continue;
                }
                let mut line = Line::new(
                    name.clone(),
                    pts.iter().map(|p| p.0).collect(),
                    pts.iter().map(|p| p.1).collect(),
                    g,
                );
                line.markers = true;
                line.dashed = g >= plot::PALETTE.len();
                lines.push(line);
            }
            if lines.is_empty() {
                info.notes.push(format!(
                    "`{key}` against `{axis}`: no completed run has a number for it"
                ));
                continue;
            }
            // The legend in the upper corner the lines leave free: the left one when they rise.
            let rising = lines
                .iter()
                .filter(|l| l.y.len() > 1)
                .map(|l| l.y[l.y.len() - 1] - l.y[0])
                .sum::<f64>()
                > 0.0;
            let fig = StackedFigure {
                x_label: label(axis.rsplit('.').next().unwrap_or(axis)),
                panels: vec![Panel {
                    y_label: label(key),
                    lines,
                    ..Panel::default()
                }],
                pad_x: true,
                legend: if rising {
                    plot::Corner::UpperLeft
                } else {
                    plot::Corner::UpperRight
                },
            };
            let name = format!("{key}-vs-{}", axis.replace('.', "_"));
            info.figures
                .extend(plot::save(&fig, &out, &name).map_err(PostError::from)?);
        }
    }
    Ok(info)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> StudyTable {
        let row = |run: &str, d: f64, rate: &str, status: &str, v: Value| StudyRow {
            run: run.into(),
            axes: vec![Value::from(d), Value::from(rate)],
            status: status.into(),
            exit_code: Some(if status == "completed" { 0 } else { 3 }),
            message: if status == "completed" {
                String::new()
            } else {
                "Newton failed, at t = 1.2 s".into()
            },
            values: vec![v],
        };
        StudyTable {
            study: "t".into(),
            axis_keys: vec!["nozzle.diameter".into(), "actuation.rate_reading".into()],
            keys: vec!["mean_speed_m_per_s".into()],
            rows: vec![
                row("a", 0.02, "paper-model", "completed", Value::from(0.01)),
                row("b", 0.03, "paper-model", "completed", Value::from(0.02)),
                row("c", 0.02, "pulse-frequency", "failed", Value::Null),
                row("d", 0.03, "pulse-frequency", "completed", Value::from(0.03)),
            ],
        }
    }

    #[test]
    fn csv_quotes_and_leaves_missing_values_empty() {
        let csv = table().to_csv();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(
            lines[0],
            "run,nozzle.diameter,actuation.rate_reading,status,exit_code,message,mean_speed_m_per_s"
        );
        assert_eq!(
            lines[3],
            "c,0.02,pulse-frequency,failed,3,\"Newton failed, at t = 1.2 s\","
        );
    }

    #[test]
    fn the_table_round_trips_and_draws() {
        let dir = std::env::temp_dir().join(format!("softjet-study-{}", std::process::id()));
        let t = table();
        let files = t.write(&dir).unwrap();
        assert_eq!(files.len(), 3);
        assert_eq!(StudyTable::read(&dir).unwrap(), t);
        let f = hdf5::File::open(dir.join(STUDY_H5)).unwrap();
        let d: Vec<f64> = f
            .dataset("table/nozzle.diameter")
            .unwrap()
            .read_raw()
            .unwrap();
        assert_eq!(d, [0.02, 0.03, 0.02, 0.03]);
        let v: Vec<f64> = f
            .dataset("table/mean_speed_m_per_s")
            .unwrap()
            .read_raw()
            .unwrap();
        assert!(v[2].is_nan());
        let info = post_study(&dir).unwrap();
        // One numeric axis, one key: PNG and SVG; the text axis is noted.
        assert_eq!(info.figures.len(), 2, "{:?}", info.notes);
        assert!(info.notes.iter().any(|n| n.contains("rate_reading")));
        std::fs::remove_dir_all(&dir).ok();
    }
}
