//! CSV export of the time series, and the summary rows shared by `report.md` and `--compare`.

use crate::metrics::RunMetrics;
use crate::result::RunResult;
use std::fmt::Write as _;
use std::path::PathBuf;

/// File name of the time-series export.
pub const CSV_FILE: &str = "timeseries.csv";

/// The time series as CSV: one row per sample, a header `dataset [units]` per column
/// (`cables/taut[2] [1]` for column 2 of a per-cable dataset).
pub fn timeseries_csv(r: &RunResult) -> String {
    let mut out = String::from("time [s]");
    for s in r.series.values() {
        for j in 0..s.width {
            let name = if s.width == 1 {
                s.path.clone()
            } else {
                format!("{}[{j}]", s.path)
            };
            let _ = write!(out, ",{name} [{}]", s.units);
        }
    }
    out.push('\n');
    for (i, t) in r.time.iter().enumerate() {
        let _ = write!(out, "{t}");
        for s in r.series.values() {
            for v in &s.values[i * s.width..(i + 1) * s.width] {
                let _ = write!(out, ",{v}");
            }
        }
        out.push('\n');
    }
    out
}

/// Writes `RUN/timeseries.csv`.
pub fn write_csv(r: &RunResult) -> std::io::Result<PathBuf> {
    let path = r.run_dir.join(CSV_FILE);
    std::fs::write(&path, timeseries_csv(r))?;
    Ok(path)
}

/// One row of a summary table: label, then (column, value) pairs in a fixed order.
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryRow {
    /// The run's label (case name).
    pub label: String,
    /// (column heading with units, value); NaN where the run lacks the data.
    pub values: Vec<(String, f64)>,
}

/// The summary row of one run.
pub fn summary_row(r: &RunResult, m: Option<&RunMetrics>) -> SummaryRow {
    let nan = f64::NAN;
    let opt = |x: Option<f64>| x.unwrap_or(nan);
    let mut values: Vec<(&str, f64)> = vec![
        ("nozzle length (mm)", 1e3 * opt(r.case_f64("nozzle.length"))),
        (
            "nozzle diameter (mm)",
            1e3 * opt(r.case_f64("nozzle.diameter")),
        ),
        ("w (rad/s)", opt(r.case_f64("actuation.angular_velocity"))),
        (
            "rate label (Hz)",
            opt(r.case_f64("actuation.pulsation_label_hz")),
        ),
        ("simulated time (s)", opt(r.simulated_time())),
    ];
    if let Some(m) = m {
        let impulse = |name: &str| m.impulse_per_cycle_n_s.get(name).copied().unwrap_or(nan);
        values.extend([
            ("cycles in window", m.window_cycles.len() as f64),
            ("mean speed (mm/s)", 1e3 * m.swim.mean_speed),
            ("V_e per cycle (ml)", 1e6 * m.swim.expelled_volume_per_cycle),
            ("stroke ratio L/D", m.swim.stroke_ratio),
            ("mean thrust (mN)", 1e3 * m.swim.mean_thrust),
            ("thrust impulse per cycle (mN s)", 1e3 * impulse("thrust")),
            ("drag impulse per cycle (mN s)", 1e3 * impulse("drag")),
            (
                "refill via valve (ml/cycle)",
                1e6 * opt(m.refill_valve_per_cycle_m3),
            ),
            (
                "refill via nozzle (ml/cycle)",
                1e6 * opt(m.refill_nozzle_per_cycle_m3),
            ),
            ("slack time fraction", opt(m.slack_fraction)),
            ("jet power (mW)", 1e3 * opt(m.jet_power_w)),
            ("propulsive efficiency", opt(m.propulsive_efficiency)),
            ("jet cost of transport", opt(m.jet_cost_of_transport)),
            ("cost of transport", opt(m.cost_of_transport)),
        ]);
    }
    let mut values: Vec<(String, f64)> = values
        .into_iter()
        .map(|(c, v)| (c.to_string(), v))
        .collect();
    // Thrust components beyond thrust and drag, if the model stores them.
    if let Some(m) = m {
        for (name, &i) in &m.impulse_per_cycle_n_s {
            if name != "thrust" && name != "drag" {
                values.push((format!("{name} impulse per cycle (mN s)"), 1e3 * i));
            }
        }
    }
    SummaryRow {
        label: r.label(),
        values,
    }
}

/// A value as the tables print it: 4 decimals (trailing zeros trimmed) between 0.01 and 1e5,
/// else 4 significant digits in scientific notation; "n/a" when not finite.
pub fn format_value(v: f64) -> String {
    if !v.is_finite() {
        return "n/a".into();
    }
    let a = v.abs();
    if a == 0.0 || (1e-2..1e5).contains(&a) {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        format!("{v:.3e}")
    }
}

/// The columns of all rows (union, in first-seen order).
fn columns(rows: &[SummaryRow]) -> Vec<&str> {
    let mut cols: Vec<&str> = Vec::new();
    for r in rows {
        for (c, _) in &r.values {
            if !cols.contains(&c.as_str()) {
                cols.push(c);
            }
        }
    }
    cols
}

fn value(row: &SummaryRow, col: &str) -> f64 {
    row.values
        .iter()
        .find(|(c, _)| *c == col)
        .map_or(f64::NAN, |(_, v)| *v)
}

/// A markdown table, one row per run.
pub fn markdown_table(rows: &[SummaryRow]) -> String {
    let cols = columns(rows);
    let mut out = String::from("| run |");
    for c in &cols {
        let _ = write!(out, " {c} |");
    }
    out.push_str("\n|---|");
    out.push_str(&"---|".repeat(cols.len()));
    out.push('\n');
    for r in rows {
        let _ = write!(out, "| {} |", r.label);
        for c in &cols {
            let _ = write!(out, " {} |", format_value(value(r, c)));
        }
        out.push('\n');
    }
    out
}

/// A two-column markdown table of one run (quantity, value).
pub fn markdown_transposed(row: &SummaryRow) -> String {
    let mut out = String::from("| quantity | value |\n|---|---|\n");
    for (c, v) in &row.values {
        let _ = writeln!(out, "| {c} | {} |", format_value(*v));
    }
    out
}

/// CSV, one row per run (empty cells where a run lacks the data).
pub fn csv_table(rows: &[SummaryRow]) -> String {
    let cols = columns(rows);
    let mut out = String::from("run");
    for c in &cols {
        let _ = write!(out, ",{c}");
    }
    out.push('\n');
    for r in rows {
        out.push_str(&r.label);
        for c in &cols {
            let v = value(r, c);
            if v.is_finite() {
                let _ = write!(out, ",{v}");
            } else {
                out.push(',');
            }
        }
        out.push('\n');
    }
    out
}
