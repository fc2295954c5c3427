//! `softjet post --measured FILE.csv`: a user's measurements overlaid on the figures they fit.
//!
//! The file is comma-separated text. Lines starting with `#` are comments; `# label: TEXT`
//! names the data in legends (default: "measured (FILE)"). The first other line is the header:
//! every column is `quantity (unit)`. The first column is the x axis, either `time (s)` (a time
//! series: any of the other quantities below may follow) or `rate (Hz)` (speed against
//! pulsation rate: then exactly one `speed` column follows). Every later line is one row of
//! numbers. Values are converted to SI on reading; the figures show them in their own units.
//!
//! | quantity (aliases) | units | drawn on |
//! |---|---|---|
//! | time (t) | s, ms | x axis |
//! | rate (pulsation rate, frequency, pulse rate) | Hz, pps, 1/s | x axis of speed-vs-rate |
//! | position (distance, x) | m, cm, mm | motion: position x |
//! | speed (velocity, u, mean speed) | m/s, cm/s, mm/s | motion: velocity U; speed-vs-rate |
//! | thrust | N, mN | thrust |
//! | chamber volume (volume) | m^3, ml, cm^3 | chamber |
//! | expelled volume | m^3, ml, cm^3 | inflation (free inflation) |
//! | chamber pressure (pressure) | Pa, kPa | chamber |
//! | contraction (cable contraction) | m, mm | cables |
//!
//! A file that does not read as above is bad input: [`MeasuredError`] names the file, line,
//! column and the header cell.

use crate::figures::Planned;
use crate::plot::Line;
use std::path::{Path, PathBuf};

/// What a measured column is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// Time, s.
    Time,
    /// Pulsation rate, Hz.
    Rate,
    /// Body position, m.
    Position,
    /// Body speed, m/s.
    Speed,
    /// Thrust, N.
    Thrust,
    /// Chamber volume, m³.
    ChamberVolume,
    /// Expelled volume, m³.
    ExpelledVolume,
    /// Chamber pressure, Pa.
    ChamberPressure,
    /// Cable contraction, m.
    Contraction,
}

impl Quantity {
    const ALL: [(Quantity, &'static [&'static str]); 9] = [
        (Quantity::Time, &["time", "t"]),
        (
            Quantity::Rate,
            &["rate", "pulsation rate", "frequency", "pulse rate"],
        ),
        (Quantity::Position, &["position", "distance", "x"]),
        (Quantity::Speed, &["speed", "velocity", "u", "mean speed"]),
        (Quantity::Thrust, &["thrust"]),
        (Quantity::ChamberVolume, &["chamber volume", "volume"]),
        (Quantity::ExpelledVolume, &["expelled volume"]),
        (Quantity::ChamberPressure, &["chamber pressure", "pressure"]),
        (Quantity::Contraction, &["contraction", "cable contraction"]),
    ];

    fn parse(name: &str) -> Option<Quantity> {
        let name = name.trim().to_lowercase();
        Self::ALL
            .iter()
            .find(|(_, names)| names.contains(&name.as_str()))
            .map(|(q, _)| *q)
    }

    /// The units it may be given in, with their factor to SI.
    pub fn units(self) -> &'static [(&'static str, f64)] {
        match self {
            Quantity::Time => &[("s", 1.0), ("ms", 1e-3)],
            Quantity::Rate => &[("Hz", 1.0), ("pps", 1.0), ("1/s", 1.0)],
            Quantity::Position | Quantity::Contraction => &[("m", 1.0), ("cm", 1e-2), ("mm", 1e-3)],
            Quantity::Speed => &[("m/s", 1.0), ("cm/s", 1e-2), ("mm/s", 1e-3)],
            Quantity::Thrust => &[("N", 1.0), ("mN", 1e-3)],
            Quantity::ChamberVolume | Quantity::ExpelledVolume => {
                &[("m^3", 1.0), ("ml", 1e-6), ("mL", 1e-6), ("cm^3", 1e-6)]
            }
            Quantity::ChamberPressure => &[("Pa", 1.0), ("kPa", 1e3)],
        }
    }

    /// The figure and panel (its y label's start) it is drawn on, and the factor from SI to
    /// that panel's units; `None` for the x quantities.
    pub fn target(self) -> Option<(&'static str, &'static str, f64)> {
        match self {
            Quantity::Time | Quantity::Rate => None,
            Quantity::Position => Some(("motion", "position x (m)", 1.0)),
            Quantity::Speed => Some(("motion", "velocity U (mm/s)", 1e3)),
            Quantity::Thrust => Some(("thrust", "force (mN)", 1e3)),
            Quantity::ChamberVolume => Some(("chamber", "chamber volume (ml)", 1e6)),
            Quantity::ExpelledVolume => Some(("inflation", "volume still to refill (ml)", 1e6)),
            Quantity::ChamberPressure => Some(("chamber", "chamber pressure (kPa)", 1e-3)),
            Quantity::Contraction => Some(("cables", "contraction (mm)", 1e3)),
        }
    }

    fn accepted() -> String {
        Self::ALL
            .iter()
            .map(|(_, names)| names[0])
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// One column, in SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// What it is.
    pub quantity: Quantity,
    /// The header cell as written.
    pub header: String,
    /// The values, SI.
    pub values: Vec<f64>,
}

/// A measured data file.
#[derive(Debug, Clone, PartialEq)]
pub struct Measured {
    /// The file.
    pub path: PathBuf,
    /// Legend entry.
    pub label: String,
    /// The x column (time or rate).
    pub x: Column,
    /// The other columns.
    pub columns: Vec<Column>,
}

/// A measured file that cannot be read: where and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}:{line}:{column}: {message}", path.display())]
pub struct MeasuredError {
    /// The file.
    pub path: PathBuf,
    /// Line, 1-based (0 when the file could not be read at all).
    pub line: usize,
    /// Column (character), 1-based.
    pub column: usize,
    /// What is wrong, naming the header cell.
    pub message: String,
}

/// Fields of a line with the 1-based character column each starts at.
fn fields(line: &str) -> Vec<(usize, &str)> {
    let mut out = Vec::new();
    let mut start = 0;
    for (i, c) in line.char_indices() {
        if c == ',' {
            out.push((start, &line[start..i]));
            start = i + 1;
        }
    }
    out.push((start, &line[start..]));
    out.into_iter()
        .map(|(b, f)| {
            let lead = f.len() - f.trim_start().len();
            (line[..b + lead].chars().count() + 1, f.trim())
        })
        .collect()
}

/// Reads and checks a measured file (see the module docs).
pub fn read(path: &Path) -> Result<Measured, MeasuredError> {
    let text = std::fs::read_to_string(path).map_err(|e| MeasuredError {
        path: path.to_path_buf(),
        line: 0,
        column: 0,
        message: format!("cannot read the file: {e}"),
    })?;
    parse(path, &text)
}

/// [`read`] on text already in memory (`path` names it in errors).
pub fn parse(path: &Path, text: &str) -> Result<Measured, MeasuredError> {
    let fail = |line: usize, column: usize, message: String| MeasuredError {
        path: path.to_path_buf(),
        line,
        column,
        message,
    };
    let mut label = format!(
        "measured ({})",
        path.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    );
    // The header's line and its columns: (column, quantity, factor to SI, cell).
    type Header = (usize, Vec<(usize, Quantity, f64, String)>);
    let mut header: Option<Header> = None;
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let n = i + 1;
        let line = raw.trim_end_matches('\r');
        let trimmed = line.trim();
        if trimmed.is_empty() {
            continue;
        }
        if let Some(comment) = trimmed.strip_prefix('#') {
            if let Some(l) = comment.trim().strip_prefix("label:") {
                label = l.trim().to_string();
            }
            continue;
        }
        let cells = fields(line);
        match header.as_ref().map(|h| h.1.clone()) {
            None => {
                let mut cols = Vec::new();
                for (k, (col, cell)) in cells.iter().enumerate() {
                    let what = format!("column {} (`{cell}`)", k + 1);
                    let (name, unit) = match (cell.find('('), cell.ends_with(')')) {
                        (Some(open), true) => {
                            (&cell[..open], cell[open + 1..cell.len() - 1].trim())
                        }
                        _ => {
                            return Err(fail(
                                n,
                                *col,
                                format!(
                                    "{what} has no units: write the header cell as \
                                     `quantity (unit)`, e.g. `time (s)` or `speed (mm/s)`"
                                ),
                            ))
                        }
                    };
                    let quantity = Quantity::parse(name).ok_or_else(|| {
                        fail(
                            n,
                            *col,
                            format!(
                                "{what}: unknown quantity `{}`; expected one of {}",
                                name.trim(),
                                Quantity::accepted()
                            ),
                        )
                    })?;
                    let factor = quantity
                        .units()
                        .iter()
                        .find(|(u, _)| *u == unit)
                        .map(|(_, f)| *f)
                        .ok_or_else(|| {
                            let units: Vec<&str> = quantity.units().iter().map(|u| u.0).collect();
                            fail(
                                n,
                                *col,
                                format!(
                                    "{what}: `{}` cannot be in `{unit}`; expected one of {}",
                                    name.trim(),
                                    units.join(", ")
                                ),
                            )
                        })?;
                    let x_quantity = matches!(quantity, Quantity::Time | Quantity::Rate);
                    if k == 0 && !x_quantity {
                        return Err(fail(
                            n,
                            *col,
                            format!(
                                "{what}: the first column must be `time (s)` (a time series) \
                                 or `rate (Hz)` (speed against rate)"
                            ),
                        ));
                    }
                    if k > 0 && x_quantity {
                        return Err(fail(
                            n,
                            *col,
                            format!("{what}: only the first column may be time or rate"),
                        ));
                    }
                    if k > 0
                        && cols
                            .iter()
                            .any(|c: &(usize, Quantity, f64, String)| c.1 == quantity)
                    {
                        return Err(fail(
                            n,
                            *col,
                            format!("{what}: that quantity is already a column"),
                        ));
                    }
                    if k > 0 && cols[0].1 == Quantity::Rate && quantity != Quantity::Speed {
                        return Err(fail(
                            n,
                            *col,
                            format!("{what}: against rate only `speed` can be plotted"),
                        ));
                    }
                    cols.push((*col, quantity, factor, cell.to_string()));
                }
                if cols.len() < 2 {
                    return Err(fail(
                        n,
                        line.chars().count() + 1,
                        "the header has one column: give the x column and at least one quantity"
                            .into(),
                    ));
                }
                header = Some((n, cols));
            }
            Some(cols) => {
                if cells.len() != cols.len() {
                    let column = cells
                        .get(cols.len())
                        .map(|c| c.0)
                        .unwrap_or(line.chars().count() + 1);
                    return Err(fail(
                        n,
                        column,
                        format!(
                            "the row has {} fields, the header {} ({})",
                            cells.len(),
                            cols.len(),
                            cols.iter()
                                .map(|c| c.3.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    ));
                }
                let mut row = Vec::with_capacity(cells.len());
                for ((col, cell), (_, _, factor, head)) in cells.iter().zip(&cols) {
                    let v: f64 = cell.parse().map_err(|_| {
                        fail(
                            n,
                            *col,
                            format!("column `{head}`: `{cell}` is not a number"),
                        )
                    })?;
                    if !v.is_finite() {
                        return Err(fail(
                            n,
                            *col,
                            format!("column `{head}`: `{cell}` is not finite"),
                        ));
                    }
                    row.push(v * factor);
                }
                rows.push(row);
            }
        }
    }
    let Some((header_line, cols)) = header else {
        return Err(fail(
            1,
            1,
            "the file has no header line (`time (s),speed (mm/s)` or `rate (Hz),speed (mm/s)`)"
                .into(),
        ));
    };
    if rows.is_empty() {
        return Err(fail(
            header_line + 1,
            1,
            "the file has a header but no rows of numbers".into(),
        ));
    }
    let mut columns: Vec<Column> = cols
        .iter()
        .enumerate()
        .map(|(k, (_, quantity, _, header))| Column {
            quantity: *quantity,
            header: header.clone(),
            values: rows.iter().map(|r| r[k]).collect(),
        })
        .collect();
    let x = columns.remove(0);
    Ok(Measured {
        path: path.to_path_buf(),
        label,
        x,
        columns,
    })
}

impl Measured {
    /// Adds the measurements to every planned figure they fit (see the module docs): as
    /// black points, clipped to the figure's x range so that the cycle-resolved figures keep
    /// their window. Returns one note per column that found no figure.
    pub fn overlay(&self, planned: &mut [Planned]) -> Vec<String> {
        let mut notes = Vec::new();
        for column in &self.columns {
            let mut drawn = false;
            let Some((figure, panel_label, scale)) = (match self.x.quantity {
                Quantity::Rate => Some(("speed-vs-rate", "mean speed (mm/s)", 1e3)),
                _ => column.quantity.target(),
            }) else {
                continue;
            };
            for p in planned.iter_mut() {
                let Planned::Stacked(name, fig) = p else {
                    continue;
                };
                if *name != figure {
                    continue;
                }
                for panel in fig
                    .panels
                    .iter_mut()
                    .filter(|p| p.y_label.starts_with(panel_label))
                {
                    let (lo, hi) = panel
                        .lines
                        .iter()
                        .flat_map(|l| l.x.iter())
                        .filter(|v| v.is_finite())
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                            (a.min(v), b.max(v))
                        });
                    let keep = |x: f64| {
                        self.x.quantity == Quantity::Rate || !lo.is_finite() || (x >= lo && x <= hi)
                    };
                    let (x, y): (Vec<f64>, Vec<f64>) = self
                        .x
                        .values
                        .iter()
                        .zip(&column.values)
                        .filter(|(x, _)| keep(**x))
                        .map(|(&x, &y)| (x, scale * y))
                        .unzip();
                    if x.is_empty() {
                        notes.push(format!(
                            "measured {}: no `{}` point lies within the {figure} figure's \
                             {:.2}-{:.2} s",
                            self.path.display(),
                            column.header,
                            lo,
                            hi
                        ));
                        drawn = true;
                        continue;
                    }
                    panel.lines.push(Line::measured(self.label.clone(), x, y));
                    drawn = true;
                }
            }
            if !drawn {
                notes.push(format!(
                    "measured {}: no figure here shows `{}`{}",
                    self.path.display(),
                    column.header,
                    if self.x.quantity == Quantity::Rate {
                        " (speed against rate goes on `post --compare`'s speed-vs-rate)"
                    } else {
                        ""
                    }
                ));
            }
        }
        notes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_str(text: &str) -> Result<Measured, MeasuredError> {
        parse(Path::new("m.csv"), text)
    }

    #[test]
    fn a_time_series_reads_into_si_with_its_label() {
        let m = parse_str("# label: robot, Nozzle-1\ntime (s), speed (mm/s), thrust (mN)\n0, 0, 10\n0.5, 12.5, 20\n")
            .unwrap();
        assert_eq!(m.label, "robot, Nozzle-1");
        assert_eq!(m.x.quantity, Quantity::Time);
        assert_eq!(m.x.values, vec![0.0, 0.5]);
        assert_eq!(m.columns[0].quantity, Quantity::Speed);
        assert!((m.columns[0].values[1] - 0.0125).abs() < 1e-15);
        assert!((m.columns[1].values[0] - 0.010).abs() < 1e-15);
        let r = parse_str("rate (Hz),speed (mm/s)\n1.88,22\n2.66,15\n").unwrap();
        assert_eq!(r.x.quantity, Quantity::Rate);
    }

    #[test]
    fn bad_files_name_the_line_the_column_and_the_header_cell() {
        let cases = [
            ("time,speed (mm/s)\n0,1\n", 1, 1, "has no units"),
            (
                "time (s), speed\n0,1\n",
                1,
                11,
                "column 2 (`speed`) has no units",
            ),
            ("time (s),speed (km/h)\n0,1\n", 1, 10, "cannot be in `km/h`"),
            (
                "time (s),colour (1)\n0,1\n",
                1,
                10,
                "unknown quantity `colour`",
            ),
            ("speed (mm/s),time (s)\n0,1\n", 1, 1, "first column must be"),
            ("rate (Hz),thrust (N)\n1,1\n", 1, 11, "only `speed`"),
            (
                "time (s),speed (mm/s)\n0,1\n0.1,x\n",
                3,
                5,
                "`x` is not a number",
            ),
            (
                "time (s),speed (mm/s)\n0,1,2\n",
                2,
                5,
                "the row has 3 fields",
            ),
            ("time (s),speed (mm/s)\n0\n", 2, 2, "the row has 1 fields"),
            ("time (s),speed (mm/s)\n", 2, 1, "no rows"),
            ("# only a comment\n", 1, 1, "no header"),
        ];
        for (text, line, column, what) in cases {
            let e = parse_str(text).unwrap_err();
            assert_eq!((e.line, e.column), (line, column), "{text:?}: {e}");
            assert!(e.to_string().contains(what), "{text:?}: {e}");
            assert!(
                e.to_string()
                    .starts_with(&format!("m.csv:{line}:{column}: ")),
                "{e}"
            );
        }
    }
}
