//! The six Table II ring tests at 2π f (`cases/serchi2013/test$t-ring.toml`) as a regression
//! table (issue 19; docs/validation.md §6.2).
//!
//! - `table2_at_the_bundled_length_matches_the_documented_table` (ignored: six 40 s runs,
//!   about 6 min of CPU on an idle core, which does not fit CI's 15 min beside the rest) runs
//!   each case as bundled, in memory through the same driver and summary as `softjet run`, and
//!   compares with the `testN-2pif` rows of the table in docs/validation.md §6.2 to the table's
//!   own precision: speed and volume per cycle within 0.5 % (the printed figures round to 0.1
//!   and a 2 ms step error is about 1e-4; a change of the physics moves them by more), the
//!   valve's share of the refill and the contact time within one percentage point, the number
//!   of touches within 5 % (events of a near-grazing contact), status completed, and the
//!   energy balance errors at most 1.5x the table's (they are errors: smaller passes).
//!   Run it with `scripts/regression-table` (= `cargo test --release -p softjet-solver --test
//!   regression_table -- --ignored --nocapture`).
//! - `table2_short_runs_match_the_stored_values` (CI) runs 4 s of each and compares with the
//!   values stored in `solver/tests/regression/table2-4s.json`, written by the same test with
//!   `SOFTJET_WRITE_REGRESSION=1` on the build named in that file, to a relative 1e-4:
//!   run-to-run the results are bitwise equal, and 1e-4 is what a change of the answer by more
//!   than the step error at 2 ms (about 1e-4, docs/validation.md §6) exceeds. It is not room
//!   for a change of round-off: the symmetric robot's ring loses its four-fold symmetry under
//!   the refill's suction (test 2: the asymmetry grows about sevenfold per 50 ms, from 1e-7 m
//!   at 1.3 s to 1 mm at 1.55 s), an instability seeded by round-off, so a change of the
//!   linear solver's round-off moved tests 2-6's 4 s values by up to about 1 % (session 11)
//!   while test 1 and the 40 s table stayed within their tolerances. A deliberate change of the
//!   physics or of the arithmetic regenerates the file, with the reason in the commit.

use softjet_solver::analyses::run_case_in_memory;
use softjet_solver::case::LoadedCase;
use std::path::{Path, PathBuf};

const TESTS: [u32; 6] = [1, 2, 3, 4, 5, 6];

/// Summary keys stored and compared by the short form.
const STORED: [&str; 9] = [
    "mean_speed_m_per_s",
    "final_position_m",
    "expelled_volume_per_cycle_m3",
    "max_expelled_volume_m3",
    "mean_thrust_n",
    "refill_valve_fraction",
    "contact_time_fraction",
    "contact_touches",
    "steps",
];
const STORED_TOLERANCE: f64 = 1e-4;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn case(test: u32, end: Option<f64>) -> LoadedCase {
    let path = root().join(format!("cases/serchi2013/test{test}-ring.toml"));
    let mut loaded = softjet_solver::case::load(&path).expect("bundled cases are valid");
    if let Some(end) = end {
        loaded.case.time.end = end;
    }
    loaded
}

/// The run's summary as `softjet run --json` prints it.
fn run(test: u32, end: Option<f64>) -> serde_json::Value {
    let (summary, _) = run_case_in_memory(&case(test, end)).expect("the case runs");
    summary.to_json()
}

fn num(v: &serde_json::Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("summary key {key}: {}", v[key]))
}

#[test]
fn table2_short_runs_match_the_stored_values() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/regression/table2-4s.json");
    if std::env::var_os("SOFTJET_WRITE_REGRESSION").is_some() {
        let mut cases = serde_json::Map::new();
        for t in TESTS {
            let s = run(t, Some(4.0));
            let kept: serde_json::Map<_, _> = STORED
                .iter()
                .map(|k| (k.to_string(), s[*k].clone()))
                .collect();
            cases.insert(format!("test{t}"), kept.into());
        }
        let out = serde_json::json!({
            "end_s": 4.0,
            "tolerance": STORED_TOLERANCE,
            "produced_by": "SOFTJET_WRITE_REGRESSION=1 cargo test -p softjet-solver \
                            --test regression_table table2_short_runs",
            "cases": cases,
        });
        std::fs::create_dir_all(file.parent().unwrap()).unwrap();
        std::fs::write(&file, serde_json::to_string_pretty(&out).unwrap() + "\n").unwrap();
        println!("wrote {}", file.display());
        return;
    }
    let stored: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).expect("the stored table exists"))
            .expect("valid JSON");
    let tol = num(&stored, "tolerance");
    let mut failures = Vec::new();
    for t in TESTS {
        let s = run(t, Some(num(&stored, "end_s")));
        assert_eq!(s["status"], "completed", "test{t}: {}", s["message"]);
        let reference = &stored["cases"][format!("test{t}")];
        for key in STORED {
            let (got, want) = (num(&s, key), num(reference, key));
            let ok = (got - want).abs() <= tol * want.abs();
            println!(
                "test{t} {key:30} {got:>16.9e} {want:>16.9e} {}",
                if ok { "ok" } else { "DIFFERS" }
            );
            if !ok {
                failures.push(format!("test{t} {key}: {got:e} against {want:e}"));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The `testN-2pif` rows of docs/validation.md §6.2 (`scripts/table2-ring`): status, end (s),
/// speed (mm/s), V per cycle (ml), refill via valve (%), contact time (%), touches, max
/// penetration (mm), energy body, energy ground, contact work / motor work, wall (s).
fn documented_rows() -> Vec<(u32, Vec<String>)> {
    let text = std::fs::read_to_string(root().join("docs/validation.md")).unwrap();
    let rows: Vec<_> = text
        .lines()
        .filter_map(|l| {
            let rest = l.strip_prefix("| test")?;
            let (t, rest) = rest.split_once("-2pif |")?;
            let cells = rest.split('|').map(|c| c.trim().to_string()).collect();
            Some((t.parse().ok()?, cells))
        })
        .collect();
    assert_eq!(rows.iter().map(|r| r.0).collect::<Vec<_>>(), TESTS);
    rows
}

#[test]
#[ignore = "six 40 s runs (about 6 min of CPU): scripts/regression-table"]
fn table2_at_the_bundled_length_matches_the_documented_table() {
    let pct = |s: &str| s.trim_end_matches(" %").parse::<f64>().unwrap() / 100.0;
    let f = |s: &str| s.parse::<f64>().unwrap();
    let mut failures = Vec::new();
    for (t, cells) in documented_rows() {
        let s = run(t, None);
        let mut check = |name: &str, got: f64, want: f64, ok: bool| {
            println!(
                "test{t} {name:28} {got:>12.5e} {want:>12.5e} {}",
                if ok { "ok" } else { "DIFFERS" }
            );
            if !ok {
                failures.push(format!(
                    "test{t} {name}: {got:e} against the table's {want:e}"
                ));
            }
        };
        assert_eq!(s["status"], cells[0].as_str(), "test{t}: {}", s["message"]);
        for (key, col, unit) in [
            ("mean_speed_m_per_s", 2, 1e-3),
            ("expelled_volume_per_cycle_m3", 3, 1e-6),
        ] {
            let (got, want) = (num(&s, key), f(&cells[col]) * unit);
            check(key, got, want, (got - want).abs() <= 5e-3 * want);
        }
        for (key, col) in [("refill_valve_fraction", 4), ("contact_time_fraction", 5)] {
            let (got, want) = (num(&s, key), pct(&cells[col]));
            check(key, got, want, (got - want).abs() <= 0.01);
        }
        let (got, want) = (num(&s, "contact_touches"), f(&cells[6]));
        check(
            "contact_touches",
            got,
            want,
            (got - want).abs() <= 0.05 * want,
        );
        for (key, col) in [
            ("energy_balance_error", 8),
            ("energy_balance_error_ground", 9),
        ] {
            let (got, want) = (num(&s, key), f(&cells[col]));
            check(key, got, want, got <= 1.5 * want);
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
