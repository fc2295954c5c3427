//! A design sweep from Rust: the nozzle diameter of Table II test 1 with the lumped model, run
//! in memory, printed as a Markdown table of mean speed, volume per cycle and stroke ratio.
//!
//! ```text
//! cargo run --release -p softjet-solver --example design_sweep -- [END_TIME_S]
//! ```
//! END_TIME_S: overrides `time.end` of the case (default 40 s), e.g. `6` for a quick check.

use softjet_solver::case::validate;
use softjet_solver::prelude::*;
use std::path::Path;

/// Nozzle diameters, m (Nozzle-1 of the paper is 30 mm, Nozzle-3 20 mm).
const DIAMETERS: [f64; 5] = [0.015, 0.020, 0.025, 0.030, 0.035];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let end_time: Option<f64> = std::env::args().nth(1).map(|s| s.parse()).transpose()?;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/serchi2013/test1.toml");
    let base = load_case(&path)?;

    println!(
        "| nozzle diameter (mm) | mean speed (mm/s) | volume per cycle (ml) | stroke ratio L/D |"
    );
    println!("|---|---|---|---|");
    for d in DIAMETERS {
        let mut loaded = base.clone();
        loaded.case.nozzle.diameter = d;
        if let Some(end) = end_time {
            loaded.case.time.end = end;
        }
        // A changed case is validated like a case file (e.g. the nozzle must fit the body).
        let problems = validate(&loaded.case);
        if !problems.is_empty() {
            println!("| {:.0} | invalid: {problems:?} | | |", 1e3 * d);
            continue;
        }
        let (summary, _) = run_case_in_memory(&loaded)?;
        let swim = summary.swim.ok_or("a swim case has swim metrics")?;
        println!(
            "| {:.0} | {:.2} | {:.2} | {:.2} |",
            1e3 * d,
            1e3 * swim.mean_speed_m_per_s,
            1e6 * swim.expelled_volume_per_cycle_m3,
            swim.stroke_ratio
        );
    }
    Ok(())
}
