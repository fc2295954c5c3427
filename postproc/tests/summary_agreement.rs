//! `report.md` and the run's summary agree to the last printed digit: the report takes every
//! swim number the summary has (one implementation, `softjet_solver::output::metrics`), over the
//! same window.

use softjet_postproc::export::format_value;
use softjet_postproc::{post, PostOptions};
use softjet_solver::analyses::{run_case, RunOptions};
use softjet_solver::case;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Runs `cases/serchi2013/<name>.toml` shortened to `end` seconds into a scratch folder.
fn shortened_run(name: &str, end: f64) -> (PathBuf, serde_json::Value) {
    let dir = std::env::temp_dir().join(format!("softjet-agree-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut loaded = case::load(&repo().join(format!("cases/serchi2013/{name}.toml"))).unwrap();
    loaded.case.time.end = end;
    let interrupt = AtomicBool::new(false);
    let options = RunOptions {
        output_dir: dir.clone(),
        git_commit: "test".into(),
        interrupt: &interrupt,
        progress: None,
    };
    let report = run_case(&loaded, options).unwrap();
    (dir, report.summary.to_json())
}

/// The value column of the report's summary row `quantity`.
fn report_value<'a>(report: &'a str, quantity: &str) -> &'a str {
    let prefix = format!("| {quantity} | ");
    let line = report
        .lines()
        .find(|l| l.starts_with(&prefix))
        .unwrap_or_else(|| panic!("no row {quantity:?} in\n{report}"));
    line[prefix.len()..].trim_end_matches(" |")
}

fn assert_agree(name: &str, end: f64, rows: &[(&str, &str, f64)]) {
    let (dir, summary) = shortened_run(name, end);
    let info = post(&dir, PostOptions::default()).unwrap();
    let report = std::fs::read_to_string(info.report).unwrap();
    assert!(report.contains("from the run's summary"), "{report}");
    for &(quantity, key, scale) in rows {
        let value = summary[key].as_f64().unwrap_or_else(|| panic!("{key}"));
        assert_eq!(
            report_value(&report, quantity),
            format_value(scale * value),
            "{name}: {quantity} against summary {key} = {value}"
        );
    }
    let [a, b] = [0, 1].map(|i| summary["averaging_window_s"][i].as_f64().unwrap());
    assert!(
        report.contains(&format!("({a:.2} to {b:.2} s;")),
        "{name}: window {a}..{b} not in the report"
    );
}

#[test]
fn lumped_report_agrees_with_its_summary() {
    assert_agree(
        "test1",
        6.0,
        &[
            ("mean speed (mm/s)", "mean_speed_m_per_s", 1e3),
            ("V_e per cycle (ml)", "expelled_volume_per_cycle_m3", 1e6),
            ("stroke ratio L/D", "stroke_ratio", 1.0),
            ("mean thrust (mN)", "mean_thrust_n", 1e3),
        ],
    );
}

#[test]
fn ring_report_agrees_with_its_summary() {
    // 3 s at the case's 2π f (0.53 s cycles): two whole cycles in the window; the spin-up and
    // the 10 ms sampling are what used to make the two disagree.
    assert_agree(
        "test1-ring",
        3.0,
        &[
            ("mean speed (mm/s)", "mean_speed_m_per_s", 1e3),
            ("V_e per cycle (ml)", "expelled_volume_per_cycle_m3", 1e6),
            ("stroke ratio L/D", "stroke_ratio", 1.0),
            ("mean thrust (mN)", "mean_thrust_n", 1e3),
            (
                "refill via valve (ml/cycle)",
                "refill_valve_per_cycle_m3",
                1e6,
            ),
            (
                "refill via nozzle (ml/cycle)",
                "refill_nozzle_per_cycle_m3",
                1e6,
            ),
        ],
    );
}
