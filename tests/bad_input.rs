//! Bad case files as a user writes them, and what `softjet` says: every message is asserted
//! with its place (the `-->` line), the numbered source line and the carets under the
//! offending key or value, as cargo prints them. Each test runs `check` (and `run` where the
//! two could differ) on test1.toml with one edit; nothing here runs a solver.

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::repo;

fn scratch(name: &str) -> PathBuf {
    common::scratch_in("bad", name)
}

/// `base` (a bundled case) with `edit` applied, written as DIR/case.toml.
fn edited(name: &str, base: &str, edit: impl Fn(String) -> String) -> (PathBuf, PathBuf) {
    let dir = scratch(name);
    let text = std::fs::read_to_string(repo().join(base)).unwrap();
    let path = dir.join("case.toml");
    let edited = edit(text);
    std::fs::write(&path, &edited).unwrap();
    (dir, path)
}

/// Runs `command` on the case from its folder (so that messages name it as the user typed
/// it); returns (exit code, stderr).
fn on(command: &str, path: &Path) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_softjet"))
        .current_dir(path.parent().unwrap())
        .args([command, path.file_name().unwrap().to_str().unwrap()])
        .output()
        .expect("the softjet binary runs");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!err.contains("panicked"), "{err}");
    (out.status.code(), err)
}

/// Asserts that `err` holds, in this order and on consecutive lines where the blocks are
/// given together, the lines of `block` (each trimmed of trailing space).
fn assert_block(err: &str, block: &[&str]) {
    let lines: Vec<&str> = err.lines().map(str::trim_end).collect();
    let found = lines
        .windows(block.len())
        .any(|w| w.iter().zip(block).all(|(a, b)| a == b));
    assert!(
        found,
        "expected the lines\n{}\nin:\n{err}",
        block.join("\n")
    );
}

/// test1.toml edited, refused by `check` and `run` (exit 2, nothing written), and each block
/// of lines found in the message.
fn refused(name: &str, edit: impl Fn(String) -> String, blocks: &[&[&str]]) -> String {
    refused_from(name, "cases/serchi2013/test1.toml", edit, blocks)
}

fn refused_from(
    name: &str,
    base: &str,
    edit: impl Fn(String) -> String,
    blocks: &[&[&str]],
) -> String {
    let (dir, path) = edited(name, base, edit);
    let mut last = String::new();
    for command in ["check", "run"] {
        let (code, err) = on(command, &path);
        assert_eq!(code, Some(2), "{name} ({command}): {err}");
        for block in blocks {
            assert_block(&err, block);
        }
        last = err;
    }
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "{name}: a refused case must write nothing"
    );
    last
}

#[test]
fn a_syntax_error_is_shown_at_its_place() {
    refused(
        "syntax",
        |t| t.replace("length = 0.02\n", "length = = 0.02\n"),
        &[&[
            "  --> case.toml:29:10",
            "   |",
            "29 | length = = 0.02",
            "   |          ^",
        ]],
    );
}

#[test]
fn a_misspelt_key_gets_a_suggestion() {
    let err = refused(
        "misspelt",
        |t| t.replace("[nozzle]\n", "[nozzle]\ndiametre = 0.03\n"),
        &[&[
            "error: nozzle.diametre: unknown key `diametre` in [nozzle]",
            "  --> case.toml:29:1",
            "   |",
            "29 | diametre = 0.03",
            "   | ^^^^^^^^ unknown",
            "   |",
            "   = help: did you mean `diameter`?",
        ]],
    );
    assert!(err.contains("error: invalid case file"), "{err}");
}

#[test]
fn a_key_in_the_wrong_table_is_sent_home() {
    refused(
        "wrong-table",
        |t| t.replace("[wall]\n", "[wall]\nrod_length = 0.014\n"),
        &[&[
            "error: wall.rod_length: unknown key `rod_length` in [wall]",
            "  --> case.toml:20:1",
            "   |",
            "20 | rod_length = 0.014",
            "   | ^^^^^^^^^^ unknown",
            "   |",
            "   = help: `rod_length` belongs in [actuation]",
        ]],
    );
}

#[test]
fn a_misspelt_table_and_a_misspelt_value_get_suggestions() {
    refused(
        "misspelt-value",
        |t| {
            t.replace("model = \"lumped\"", "model = \"lumpd\"")
                .replace("[time]\n", "[tiem]\n")
        },
        &[
            &[
                // The gutter is as wide as the numbers of the lines shown, as rustc's.
                "error: case.model: unknown value \"lumpd\": expected one of \"lumped\", \"ring\" or \"shell\"",
                " --> case.toml:8:9",
                "  |",
                "8 | model = \"lumpd\"",
                "  |         ^^^^^^^ unknown value",
                "  |",
                "  = help: did you mean \"lumped\"?",
            ],
            &[
                "error: tiem: unknown table [tiem]",
                "  --> case.toml:38:2",
                "   |",
                "38 | [tiem]",
                "   |  ^^^^ unknown",
                "   |",
                "   = help: did you mean `time`?",
            ],
        ],
    );
}

#[test]
fn a_wrong_type_is_underlined() {
    refused(
        "wrong-type",
        |t| t.replace("diameter = 0.03\n", "diameter = \"thirty\"\n"),
        &[&[
            "error: nozzle.diameter: expected a number, found a string \"thirty\"",
            "  --> case.toml:30:12",
            "   |",
            "30 | diameter = \"thirty\"",
            "   |            ^^^^^^^^ expected a number",
        ]],
    );
}

#[test]
fn every_problem_of_a_file_is_reported_in_one_pass() {
    // Two type errors, an unknown key, a missing key, a range error and a cross-key check.
    let err = refused(
        "one-pass",
        |t| {
            t.replace("mass = 0.550 ", "mass = \"heavy\"")
                .replace("cables = 4 ", "cables = 4.5")
                .replace("length = 0.02\n", "")
                .replace("[time]\n", "[time]\nstop = 3.0\n")
                .replace("volume_coefficient = 3.0", "volume_coefficient = -3.0")
                .replace("diameter = 0.03", "diameter = 0.09")
        },
        &[
            &["error: body.mass: expected a number, found a string \"heavy\""],
            &["error: wall.cables: expected a non-negative integer, found a number 4.5"],
            &[
                "error: nozzle.length: missing key `length` in [nozzle]",
                "  --> case.toml:28:1",
                "   |",
                "28 | [nozzle]",
                "   | ^^^^^^^^ this table needs `length`",
                "   |",
                "   = help: add `length` (a number) to [nozzle]: it has no default",
            ],
            &[
                "error: nozzle.diameter: the nozzle (0.09 m) is wider than the body's inner diameter 0.07 m",
                "  --> case.toml:29:12",
                "   |",
                "29 | diameter = 0.09",
                "   |            ^^^^",
            ],
            &[
                "error: lumped.volume_coefficient: must be positive and finite (got -3)",
                "  --> case.toml:33:22",
            ],
            &["error: time.stop: unknown key `stop` in [time]", "  --> case.toml:38:1"],
            &["error: invalid case file case.toml (6 problems)"],
        ],
    );
    // File order.
    let at = |s: &str| err.find(s).unwrap();
    assert!(at("body.mass") < at("wall.cables") && at("wall.cables") < at("nozzle.length"));
    assert!(at("nozzle.diameter") < at("time.stop"));
}

#[test]
fn a_missing_table_is_named_not_blamed_on_the_first() {
    let err = refused(
        "missing-table",
        |t| {
            t.replace("[nozzle]\n", "")
                .replace("length = 0.02\n", "")
                .replace("diameter = 0.03\n", "")
                .replace("flow_coefficient = 0.6   # Cf, paper Sec. VI\n", "")
        },
        &[&[
            "error: nozzle: missing table [nozzle]",
            " --> case.toml",
            "  = help: add a [nozzle] table with `length` and `diameter` (they have no default)",
        ]],
    );
    assert!(!err.contains("error: case"), "{err}");
}

#[test]
fn duplicate_keys_and_tables_are_named_with_their_first_definition() {
    refused(
        "duplicate-key",
        |t| t.replace("diameter = 0.03\n", "diameter = 0.03\ndiameter = 0.04\n"),
        &[&[
            "error: nozzle.diameter: duplicate key `diameter`: it is already set",
            "  --> case.toml:31:1",
            "   |",
            "30 | diameter = 0.03",
            "   | -------- first defined here",
            "31 | diameter = 0.04",
            "   | ^^^^^^^^ defined again here",
            "   |",
            "   = help: keep one of the two",
        ]],
    );
    // Both at once, and the rest of the file still checked (the unknown key).
    refused(
        "duplicate-table",
        |t| {
            t.replace("diameter = 0.03\n", "diameter = 0.03\ndiameter = 0.04\n")
                .replace("[time]\n", "[time]\nstop = 1.0\n")
                + "\n[nozzle]\nexit_loss = 1.0\n"
        },
        &[
            &[
                "error: nozzle.diameter: duplicate key `diameter`: it is already set",
                "  --> case.toml:31:1",
            ],
            &[
                "error: nozzle: the table [nozzle] is defined twice",
                "  --> case.toml:48:2",
                "   |",
                "48 | [nozzle]",
                "   |  ^^^^^^ defined again here",
                "   |",
                "   = help: write each table once and put all its keys under it",
            ],
            &["error: time.stop: unknown key `stop` in [time]"],
            &["error: invalid case file case.toml (3 problems)"],
        ],
    );
}

#[test]
fn a_range_error_at_a_default_points_at_its_table_and_names_the_key_to_set() {
    // The default step (1 ms) is longer than this end time.
    refused(
        "default",
        |t| t.replace("end = 40.0\nstep = 1.0e-3\n", "end = 0.0005\n"),
        &[&[
            "error: time.step: must not exceed time.end = 0.0005 s (got 0.001 s) (the default; \
             set `time.step` explicitly)",
            "  --> case.toml:38:1",
            "   |",
            "38 | [time]",
            "   | ^^^^^^ `time.step` is not set in this table",
        ]],
    );
}

#[test]
fn an_os_error_is_said_once() {
    let out = Command::new(env!("CARGO_BIN_EXE_softjet"))
        .args(["check", "no/such/case.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr).trim_end(),
        "error: cannot read case file no/such/case.toml: No such file or directory (os error 2)"
    );
}

#[test]
fn keys_the_model_ignores_are_warned_about_and_the_case_runs() {
    // (A swim case's keys of the other model are not reported: `softjet compare` reads them.)
    let (_dir, path) = edited("ignored", "cases/serchi2013/test1-ring.toml", |t| {
        t.replace("[wall]\n", "[wall]\nyoungs_modulus = 5.0e4\n")
            + "\n[static]\ncontraction = 0.01\n"
    });
    let (code, err) = on("check", &path);
    assert_eq!(code, Some(0), "{err}");
    assert_block(
        &err,
        &[
            "warning: wall.youngs_modulus: ignored: the wall material is \"neo-hookean\", which does not read it",
            "  --> case.toml:27:1",
            "   |",
            "27 | youngs_modulus = 5.0e4",
            "   | ^^^^^^^^^^^^^^ ignored",
        ],
    );
    assert_block(
        &err,
        &[
            "warning: static: the table is ignored: [static] is read by analysis = \"static\" only; this case's is \"swim\"",
        ],
    );
    assert!(!err.contains("error"), "{err}");
}

#[test]
fn a_static_contraction_the_geometry_cannot_take_is_refused_by_check() {
    // No core: the nearest attachment's inner surface is 35 mm from the fairlead; a 36 mm
    // pull would take it through. The solver could only fail on it.
    refused_from(
        "static-contraction",
        "cases/verification/ring-static-sweep.toml",
        |t| {
            t.replace("contraction = 0.028", "contraction = 0.036")
                + "\n[contact]\nenabled = false\n"
        },
        &[&[
            "error: static.contraction: the contraction 0.036 m is more than the geometry allows: \
             the nearest cable attachment's inner surface is only 0.0350 m from the fairlead (at \
             most 98 % of it, 0.0343 m, can be travelled)",
            "  --> case.toml:22:15",
            "   |",
            "22 | contraction = 0.036",
            "   |               ^^^^^",
        ]],
    );
}

/// Every bundled case checks clean: no warnings (a user running a bundled case should never be
/// told that part of it is ignored).
#[test]
fn every_bundled_case_checks_without_warnings() {
    fn cases(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
        for entry in std::fs::read_dir(dir).expect("cases/ is readable") {
            let path = entry.expect("an entry").path();
            if path.is_dir() {
                cases(&path, out);
            } else if path.extension().is_some_and(|e| e == "toml") {
                out.push(path);
            }
        }
    }
    let mut all = Vec::new();
    cases(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("cases"),
        &mut all,
    );
    assert!(all.len() > 20, "{} cases", all.len());
    for path in all {
        let text = std::fs::read_to_string(&path).expect("a case file");
        // Study files and measured data are not cases.
        if !text.contains("[case]") {
            continue;
        }
        let (code, err) = on("check", &path);
        assert_eq!(code, Some(0), "{}: {err}", path.display());
        assert!(!err.contains("warning:"), "{}: {err}", path.display());
    }
}

/// The rod's revolution bounds the step only where the rod turns: the damped-ring case steps
/// 0.1 s under prescribed tensions (beyond the 50-per-revolution bound of the default rod), and
/// the same step with the rod programme is refused at `time.step`.
#[test]
fn the_rod_bounds_the_step_only_where_it_drives_the_run() {
    let base = "cases/verification/ring-damped-point-loads.toml";
    let (code, err) = on("check", std::path::Path::new(base));
    assert_eq!(code, Some(0), "{err}");
    refused_from(
        "rod-step",
        base,
        |t| {
            t.replace("programme = \"tensions\"", "programme = \"rod\"")
                .lines()
                .filter(|l| !l.starts_with("cable_tensions"))
                .collect::<Vec<_>>()
                .join("\n")
        },
        &[&["error: time.step: must resolve a rod revolution (1.6711 s) with at least 50 steps: at most 3.342e-2 s (got 0.1 s)"]],
    );
}

#[test]
fn prescribed_tensions_of_the_wrong_count_or_sign_are_refused_at_the_key() {
    let base = "cases/verification/ring-damped-point-loads.toml";
    let err = refused_from(
        "tensions-count",
        base,
        |t| {
            t.replace(
                "[1.0e-5, 1.0e-5, 1.0e-5, 1.0e-5]",
                "[1.0e-5, 1.0e-5, -1.0e-5]",
            )
        },
        &[&["error: dynamic_wall.cable_tensions: one tension per cable: wall.cables = 4, got 3"]],
    );
    assert!(err.contains("dynamic_wall.cable_tensions[2]"), "{err}");
    assert!(err.contains("case.toml:29:"), "{err}");
    refused_from(
        "tensions-missing",
        base,
        |t| {
            t.lines()
                .filter(|l| !l.starts_with("cable_tensions"))
                .collect::<Vec<_>>()
                .join("\n")
        },
        &[&[
            "error: dynamic_wall.programme: \"tensions\" needs dynamic_wall.cable_tensions (N, one per cable)",
        ]],
    );
}
