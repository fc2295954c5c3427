//! Runs a swim case in memory (no result file) and prints its mean speed and volume per cycle:
//! the shortest way to use softjet from Rust.
//!
//! ```text
//! cargo run --release -p softjet-solver --example swim_metrics -- [CASE] [END_TIME_S]
//! ```
//! CASE: a case file (default: the bundled `cases/serchi2013/test1-ring.toml`).
//! END_TIME_S: overrides `time.end` (default: the case's, 40 s for the bundled case), e.g. `3`
//! for a quick check (5.6 cycles of the bundled case's 0.53 s; at least two are needed for a
//! whole cycle in the last half).

use softjet_solver::prelude::*;
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args.next().map(PathBuf::from).unwrap_or_else(|| {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../cases/serchi2013/test1-ring.toml")
    });
    let end_time: Option<f64> = args.next().map(|s| s.parse()).transpose()?;

    // The swim itself.
    let mut loaded = load_case(&path)?;
    if let Some(end) = end_time {
        loaded.case.time.end = end;
    }
    let (summary, series) = run_case_in_memory(&loaded)?;
    let swim = summary.swim.ok_or("not a swim case")?;
    let ([t0, t1], n) = (swim.averaging_window_s, series.time.len());
    let (speed, volume) = (swim.mean_speed_m_per_s, swim.expelled_volume_per_cycle_m3);
    println!(
        "{} ({n} samples): {}",
        summary.case,
        summary.status.as_str()
    );
    println!(
        "  mean speed        {:.2} mm/s ({t0:.2} to {t1:.2} s)",
        1e3 * speed
    );
    println!("  volume per cycle  {:.2} ml", 1e6 * volume);
    Ok(())
}
