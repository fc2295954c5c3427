//! The command line as a user meets it: real case files, exit codes, messages, result files.

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::{repo, softjet, stderr};

fn scratch(name: &str) -> PathBuf {
    common::scratch_in("cli", name)
}

/// test1.toml with `edit` applied, written into `dir`.
fn edited_case(dir: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    let text = std::fs::read_to_string(repo().join("cases/serchi2013/test1.toml")).unwrap();
    let path = dir.join("case.toml");
    std::fs::write(&path, edit(text)).unwrap();
    path
}

/// Runs `check` on an edited test1 and asserts exit code 2 with `needles` in the message.
fn assert_rejected(name: &str, edit: impl Fn(String) -> String, needles: &[&str]) {
    let dir = scratch(name);
    let path = edited_case(&dir, edit);
    for command in ["check", "run"] {
        let out = softjet(&[command, path.to_str().unwrap()]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{name} ({command}): {err}");
        for needle in needles {
            assert!(
                err.contains(needle),
                "{name} ({command}): {needle:?} not in:\n{err}"
            );
        }
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
    assert!(
        !dir.join("runs").exists() && std::fs::read_dir(&dir).unwrap().count() == 1,
        "{name}: a rejected case must write nothing"
    );
}

#[test]
fn malformed_toml_is_placed() {
    assert_rejected(
        "malformed",
        |t| t.replace("length = 0.02\n", "length = = 0.02\n"),
        &["case.toml:29:10", "TOML syntax error"],
    );
}

#[test]
fn unknown_key_is_named() {
    assert_rejected(
        "unknown",
        |t| t.replace("[nozzle]\n", "[nozzle]\ndiametre = 0.03\n"),
        &["case.toml:29:1", "nozzle.diametre: unknown key"],
    );
}

#[test]
fn wrong_type_is_named() {
    assert_rejected(
        "wrong-type",
        |t| t.replace("diameter = 0.03\n", "diameter = \"thirty\"\n"),
        &["case.toml:30:12", "nozzle.diameter: expected a number"],
    );
}

#[test]
fn negative_diameter_is_named() {
    assert_rejected(
        "negative",
        |t| t.replace("diameter = 0.03\n", "diameter = -0.03\n"),
        &["nozzle.diameter: must be positive", "case.toml:30:12"],
    );
}

#[test]
fn nozzle_wider_than_the_body_is_named() {
    assert_rejected(
        "wide",
        |t| t.replace("diameter = 0.03\n", "diameter = 0.09\n"),
        &["case.toml:30:12", "nozzle.diameter:", "wider than the body"],
    );
}

#[test]
fn every_problem_is_reported_at_once() {
    assert_rejected(
        "several",
        |t| {
            t.replace("diameter = 0.03\n", "diameter = -0.03\n")
                .replace("step = 1.0e-3\n", "step = 0.5\n")
                .replace("cables = 4", "attachment_angles_deg = [0.0, 90.0, 90.0]")
        },
        &[
            "4 problems",
            "nozzle.diameter",
            "time.step",
            "output.interval",
            "wall.attachment_angles_deg[2]",
        ],
    );
}

#[test]
fn added_mass_modes_beyond_the_mesh_and_added_mass_in_vacuum_are_rejected() {
    assert_rejected(
        "added-mass-modes",
        |t| t.replace("[wall]\n", "[wall]\nadded_mass_modes = 32\n"),
        &[
            "wall.added_mass_modes",
            "(wall.elements − 1)/2 = 31",
            "got 32",
        ],
    );
    assert_rejected(
        "added-mass-dynamic-wall",
        |t| {
            t.replace("model = \"lumped\"", "model = \"ring\"")
                .replace("analysis = \"swim\"", "analysis = \"dynamic-wall\"")
                .replace("[wall]\n", "[wall]\nadded_mass = true\n")
        },
        &["wall.added_mass", "in vacuum"],
    );
}

#[test]
fn a_stroke_the_geometry_cannot_take_is_rejected() {
    assert_rejected(
        "stroke",
        |t| t.replace("rod_length = 0.014", "rod_length = 0.040"),
        &["actuation.rod_length", "fairlead"],
    );
}

#[test]
fn a_missing_file_is_bad_input() {
    let out = softjet(&["run", "no/such/case.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("cannot read case file no/such/case.toml"));
}

#[test]
fn check_prints_the_papers_stroke_ratios() {
    for (test, ratio) in [(1, "4.7"), (3, "4.7"), (5, "15.9")] {
        let path = repo().join(format!("cases/serchi2013/test{test}.toml"));
        let out = softjet(&["check", path.to_str().unwrap()]);
        assert!(out.status.success(), "{}", stderr(&out));
        let text = String::from_utf8_lossy(&out.stdout);
        let needle = format!("stroke ratio of the nominal 100.0 ml stroke: L/D = {ratio}");
        assert!(
            text.contains(&needle),
            "test {test}: {needle:?} not in\n{text}"
        );
    }
}

/// `check --json` of a case text: (exit code, derived quantities or stderr).
fn check_json(name: &str, text: &str) -> (Option<i32>, serde_json::Value, String) {
    let dir = scratch(name);
    let path = dir.join("case.toml");
    std::fs::write(&path, text).unwrap();
    let out = softjet(&["check", "--json", path.to_str().unwrap()]);
    let v = serde_json::from_slice(&out.stdout).unwrap_or(serde_json::Value::Null);
    (out.status.code(), v, stderr(&out))
}

#[test]
fn the_rate_reading_sets_the_rod_speed_and_defaults_by_model() {
    let case = |model: &str, actuation: &str| {
        format!(
            "[case]\nname = \"r\"\nmodel = \"{model}\"\n[actuation]\n{actuation}\n\
             [nozzle]\nlength = 0.02\ndiameter = 0.03\n[time]\nend = 1.0\nstep = 2.0e-3\n"
        )
    };
    let tau = std::f64::consts::TAU;
    for (model, actuation, reading, w) in [
        (
            "ring",
            "pulsation_label_hz = 1.88",
            "pulse-frequency",
            tau * 1.88,
        ),
        ("lumped", "pulsation_label_hz = 1.88", "paper-model", 3.76),
        (
            "ring",
            "pulsation_label_hz = 2.66\nrate_reading = \"paper-model\"",
            "paper-model",
            5.32,
        ),
        (
            "lumped",
            "pulsation_label_hz = 2.66\nrate_reading = \"pulse-frequency\"",
            "pulse-frequency",
            tau * 2.66,
        ),
    ] {
        let (code, v, err) = check_json("reading", &case(model, actuation));
        assert_eq!(code, Some(0), "{model} {actuation}: {err}");
        let got = v["case"]["actuation"]["angular_velocity"].as_f64().unwrap();
        assert!(
            (got - w).abs() < 1e-12 * w,
            "{model} {actuation}: w = {got}"
        );
        assert_eq!(v["case"]["actuation"]["rate_reading"], reading);
        assert_eq!(v["derived"]["rate_reading"], reading);
        let rpm = v["derived"]["rod_speed_rpm"].as_f64().unwrap();
        assert!((rpm - w * 60.0 / tau).abs() < 1e-3, "{rpm}");
    }
    // An explicit w is used as given; no reading is recorded.
    let (code, v, err) = check_json(
        "explicit",
        &case("ring", "pulsation_label_hz = 1.88\nangular_velocity = 3.76"),
    );
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(v["case"]["actuation"]["angular_velocity"], 3.76);
    assert!(v["case"]["actuation"]["rate_reading"].is_null());
    // The human output says which reading and the rpm.
    let dir = scratch("reading-text");
    let path = dir.join("case.toml");
    std::fs::write(&path, case("ring", "pulsation_label_hz = 1.88")).unwrap();
    let out = softjet(&["check", path.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains(
            "rod speed w = 11.8124 rad/s (112.8 rpm), from rate_reading \"pulse-frequency\""
        ),
        "{text}"
    );
}

#[test]
fn a_bad_rate_reading_or_a_disagreeing_pair_is_rejected() {
    assert_rejected(
        "reading-value",
        |t| t.replace("\"paper-model\"", "\"paper\""),
        &[
            "case.toml:26:16",
            "error: actuation.rate_reading: unknown value \"paper\"",
            "pulse-frequency",
            "paper-model",
        ],
    );
    assert_rejected(
        "reading-both",
        |t| t.replace("rate_reading", "angular_velocity = 11.81\nrate_reading"),
        &[
            "case.toml:26:20",
            "error: actuation.angular_velocity:",
            "11.81 rad/s is given together with rate_reading = \"paper-model\"",
            "3.760000 rad/s",
            "not both",
        ],
    );
    assert_rejected(
        "reading-no-label",
        |t| t.replace("pulsation_label_hz = 1.88", ""),
        &[
            "actuation.rate_reading",
            "reads actuation.pulsation_label_hz, which the case does not give",
        ],
    );
    assert_rejected(
        "motor-voltage",
        |t| {
            t.replace(
                "rod_length = 0.014",
                "rod_length = 0.014\nmotor_voltage = 12.0",
            )
        },
        &[
            "actuation.motor_voltage",
            "must be in (0, 8.4] V (got 12 V)",
        ],
    );
    assert_rejected(
        "motor-both",
        |t| {
            t.replace(
                "rod_length = 0.014",
                "rod_length = 0.014\nmotor_voltage = 6.0\nmotor_stall_torque = 0.2",
            )
        },
        &["actuation.motor_stall_torque", "0.192000 N m", "not both"],
    );
}

#[test]
fn the_motor_voltage_follows_the_table_i_line() {
    let tau = std::f64::consts::TAU;
    for (volts, rpm, stall) in [
        (3.0, 85.0, 0.110),
        (6.0, 169.0, 0.192),
        (6.5, 183.0, 0.2056667),
        (8.0, 225.0, 0.2466667),
    ] {
        let text = std::fs::read_to_string(repo().join("cases/serchi2013/test1-ring.toml"))
            .unwrap()
            .replace(
                "[nozzle]",
                &format!("drive = \"motor\"\nmotor_voltage = {volts}\n\n[nozzle]"),
            );
        let (code, v, err) = check_json("voltage", &text);
        assert_eq!(code, Some(0), "{volts} V: {err}");
        let a = &v["case"]["actuation"];
        let speed = a["motor_no_load_speed"].as_f64().unwrap() * 60.0 / tau;
        let torque = a["motor_stall_torque"].as_f64().unwrap();
        assert!((speed - rpm).abs() < 1e-9, "{volts} V: {speed} rpm");
        assert!((torque - stall).abs() < 1e-7, "{volts} V: {torque} N m");
    }
}

#[test]
fn the_paper_rate_variants_are_the_ring_cases_at_the_paper_rate() {
    use softjet_solver::case::{load, parse_str};
    for test in 1..=6 {
        let text =
            std::fs::read_to_string(repo().join(format!("cases/serchi2013/test{test}-ring.toml")))
                .unwrap();
        let edited = text.replace("\"pulse-frequency\"", "\"paper-model\"");
        assert_ne!(text, edited, "test {test}: the ring case says its reading");
        let variant =
            load(&repo().join(format!("cases/serchi2013/paper-rate/test{test}-ring.toml")))
                .unwrap();
        let mut expected = parse_str(&edited).unwrap();
        expected.case.name = variant.case.case.name.clone();
        expected.case.description = variant.case.case.description.clone();
        // The lumped-only keys the ring files carry are the defaults the variants leave out.
        assert_eq!(variant.case, expected, "test {test}");
        let w = variant.case.actuation.angular_velocity();
        assert!(
            (w - [3.76, 5.32][(test + 1) % 2]).abs() < 1e-15,
            "test {test}: {w}"
        );
    }
}

#[test]
fn every_bundled_case_validates() {
    let mut n = 0;
    let mut stack = vec![repo().join("cases")];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            // cases/studies/ holds study files, checked by tests/sweep.rs.
            if path.is_dir() && !path.ends_with("cases/studies") {
                stack.push(path);
            } else if path.is_file() && path.extension().is_some_and(|e| e == "toml") {
                let out = softjet(&["check", "--json", path.to_str().unwrap()]);
                assert!(out.status.success(), "{}: {}", path.display(), stderr(&out));
                let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
                assert_eq!(v["valid"], true);
                n += 1;
            }
        }
    }
    assert!(n >= 6, "expected the six Table II cases, found {n}");
}

#[test]
fn run_json_prints_one_object_with_the_swim_keys() {
    let dir = scratch("run-json");
    let path = edited_case(&dir, |t| t.replace("end = 40.0", "end = 5.0"));
    let out_dir = dir.join("out");
    let out = softjet(&[
        "run",
        path.to_str().unwrap(),
        "-o",
        out_dir.to_str().unwrap(),
        "--json",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(
        text.trim().lines().count(),
        1,
        "exactly one JSON line: {text}"
    );
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for key in [
        "case",
        "model",
        "analysis",
        "status",
        "message",
        "simulated_time_s",
        "wall_time_s",
        "steps",
        "mean_speed_m_per_s",
        "final_position_m",
        "cycles",
        "expelled_volume_per_cycle_m3",
        "max_expelled_volume_m3",
        "stroke_ratio",
        "peak_thrust_n",
        "mean_thrust_n",
        "mass_balance_error",
    ] {
        assert!(v.get(key).is_some(), "summary lacks {key}: {v}");
    }
    assert_eq!(v["status"], "completed");
    assert_eq!(v["model"], "lumped");
    assert_eq!(v["steps"], 5000);
    assert!(v["mean_speed_m_per_s"].as_f64().unwrap() > 0.0);
    assert!(v["mass_balance_error"].as_f64().unwrap() < 1e-10);
    assert!(out_dir.join("result.h5").is_file());
    assert!(out_dir.join("summary.json").is_file());
    assert!(!out_dir.join("result.h5.partial").exists());
}

#[test]
fn a_failed_run_keeps_its_data_and_an_earlier_result() {
    // A NaN after a while: Cd = 1e308 makes the drag overflow to infinity once the body moves.
    let dir = scratch("failed");
    let out_dir = dir.join("out");
    let good = edited_case(&dir, |t| t.replace("end = 40.0", "end = 2.0"));
    let out = softjet(&[
        "run",
        good.to_str().unwrap(),
        "-o",
        out_dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let before = std::fs::read(out_dir.join("result.h5")).unwrap();
    let bad = edited_case(&dir, |t| {
        t.replace("end = 40.0", "end = 2.0")
            .replace("drag_coefficient = 0.8", "drag_coefficient = 1e308")
    });
    let out = softjet(&[
        "run",
        bad.to_str().unwrap(),
        "-o",
        out_dir.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["status"], "failed");
    assert!(v["message"].as_str().unwrap().contains("non-finite"), "{v}");
    assert_eq!(std::fs::read(out_dir.join("result.h5")).unwrap(), before);
    assert!(out_dir.join("result.failed.h5").is_file());
    // The failed file can be post-processed like any other; its report tells the truth (and,
    // beside the completed result, goes under the `.failed` name).
    let failed = out_dir.join("result.failed.h5");
    let out = softjet(&["post", failed.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let report = std::fs::read_to_string(out_dir.join("report.failed.md")).unwrap();
    assert!(report.contains("| status | failed |"), "{report}");
    assert!(report.contains("non-finite"), "{report}");
}

fn str_attr(loc: &hdf5::Location, name: &str) -> String {
    loc.attr(name)
        .unwrap()
        .read_scalar::<hdf5::types::VarLenUnicode>()
        .unwrap()
        .to_string()
}

#[test]
fn the_result_file_has_the_documented_layout_and_units() {
    let dir = scratch("layout");
    let path = edited_case(&dir, |t| t.replace("end = 40.0", "end = 3.0"));
    let out_dir = dir.join("out");
    let out = softjet(&[
        "run",
        path.to_str().unwrap(),
        "-o",
        out_dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let file = hdf5::File::open(out_dir.join("result.h5")).unwrap();
    assert_eq!(str_attr(&file, "status"), "completed");
    assert_eq!(str_attr(&file, "model"), "lumped");
    assert_eq!(str_attr(&file, "case_name"), "serchi2013-test1");
    for key in ["softjet_version", "git_commit", "created_utc", "analysis"] {
        assert!(!str_attr(&file, key).is_empty(), "{key}");
    }
    let case = file.group("case").unwrap();
    assert_eq!(
        str_attr(&case, "toml"),
        std::fs::read_to_string(&path).unwrap()
    );
    assert!(str_attr(&case, "resolved_toml").contains("added_mass = \"daniel\""));
    let n = file.dataset("time").unwrap().shape()[0];
    assert_eq!(n, 301);
    for (name, units) in [
        ("time", "s"),
        ("body/position", "m"),
        ("body/velocity", "m/s"),
        ("body/acceleration", "m/s^2"),
        ("body/thrust", "N"),
        ("body/drag", "N"),
        ("chamber/volume", "m^3"),
        ("chamber/expelled_volume", "m^3"),
        ("nozzle/velocity", "m/s"),
        ("nozzle/flow_rate", "m^3/s"),
        ("cables/contraction", "m"),
        ("cables/taut", "1"),
        ("rod/angle", "rad"),
        ("rod/angular_velocity", "rad/s"),
        ("wall/reference_nodes", "m"),
        ("wall/snapshot_time", "s"),
        ("wall/nodes", "m"),
    ] {
        let ds = file
            .dataset(name)
            .unwrap_or_else(|_| panic!("{name} missing"));
        assert_eq!(str_attr(&ds, "units"), units, "{name}");
        if !name.starts_with("wall/") {
            assert_eq!(ds.shape()[0], n, "{name} shares /time");
        }
    }
    assert_eq!(file.dataset("cables/taut").unwrap().shape(), vec![n, 4]);
    let nodes = file.dataset("wall/nodes").unwrap().shape();
    assert_eq!(nodes, vec![61, 96, 2]);
    let speed: f64 = file
        .group("summary")
        .unwrap()
        .attr("mean_speed_m_per_s")
        .unwrap()
        .read_scalar()
        .unwrap();
    assert!(speed > 0.0);
}

#[cfg(unix)]
#[test]
fn ctrl_c_keeps_a_readable_file_marked_interrupted() {
    let dir = scratch("interrupt");
    let path = edited_case(&dir, |t| t.replace("end = 40.0", "end = 20000.0"));
    let out_dir = dir.join("out");
    let child = Command::new(env!("CARGO_BIN_EXE_softjet"))
        .args([
            "run",
            path.to_str().unwrap(),
            "-o",
            out_dir.to_str().unwrap(),
            "--json",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the run is under way (its partial file exists), then interrupt it.
    let partial = out_dir.join("result.h5.partial");
    let start = std::time::Instant::now();
    while !partial.exists() && start.elapsed().as_secs() < 30 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    // SAFETY: sending SIGINT to our own child process.
    unsafe {
        libc::kill(child.id() as i32, libc::SIGINT);
    }
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["status"], "interrupted");
    let t = v["simulated_time_s"].as_f64().unwrap();
    assert!(t > 0.0 && t < 20000.0, "{t}");
    let file = hdf5::File::open(out_dir.join("result.failed.h5")).unwrap();
    assert_eq!(str_attr(&file, "status"), "interrupted");
    assert!(file.dataset("time").unwrap().shape()[0] > 10);
    assert!(!out_dir.join("result.h5").exists());
}

/// Every bundled case, its end time cut to `end` (cases without `[time]` run as they are).
fn bundled_cases() -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![repo().join("cases")];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            // cases/studies/ holds study files, checked by tests/sweep.rs.
            if path.is_dir() && !path.ends_with("cases/studies") {
                stack.push(path);
            } else if path.is_file() && path.extension().is_some_and(|e| e == "toml") {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

#[test]
fn every_bundled_case_runs_in_a_shortened_form() {
    let dir = scratch("bundled");
    for (i, path) in bundled_cases().iter().enumerate() {
        let text = std::fs::read_to_string(path).unwrap();
        let short: String = text
            .lines()
            .map(|l| {
                if l.trim_start().starts_with("end = ") {
                    "end = 0.6".to_string()
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n");
        let case = dir.join(format!("case{i}.toml"));
        std::fs::write(&case, short).unwrap();
        let out_dir = dir.join(format!("out{i}"));
        let mut args = vec![
            "run",
            case.to_str().unwrap(),
            "-o",
            out_dir.to_str().unwrap(),
            "--json",
        ];
        // The shell's cases have no time span: shortened, they run on the coarsest mesh (the
        // whole capsule's compliance on a quarter).
        if text.contains("model = \"shell\"") {
            args.extend([
                "--set",
                "shell.refinement=1",
                "--set",
                "shell.thickness_points=2",
                "--set",
                "shell.sector=\"quarter\"",
            ]);
        }
        let out = softjet(&args);
        assert!(out.status.success(), "{}: {}", path.display(), stderr(&out));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["status"], "completed", "{}", path.display());
        assert!(out_dir.join("result.h5").is_file());
    }
}

#[test]
fn ring_static_reports_the_documented_keys() {
    let dir = scratch("ring-static");
    let path = repo().join("cases/verification/ring-static-sweep.toml");
    let out_dir = dir.join("out");
    let out = softjet(&[
        "run",
        path.to_str().unwrap(),
        "-o",
        out_dir.to_str().unwrap(),
        "--json",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["analysis"], "static");
    for key in [
        "enclosed_area_m2",
        "reference_area_m2",
        "attachment_inward_displacement_m",
        "midway_outward_displacement_m",
        "cable_tension_n",
        "newton_iterations",
    ] {
        assert!(v.get(key).is_some(), "static summary lacks {key}: {v}");
    }
    // Taut cables pull every attachment the full 28 mm towards the centred fairlead.
    for d in v["attachment_inward_displacement_m"].as_array().unwrap() {
        assert!((d.as_f64().unwrap() - 0.028).abs() < 1e-9, "{d}");
    }
    let ratio = v["enclosed_area_m2"].as_f64().unwrap() / v["reference_area_m2"].as_f64().unwrap();
    // The converged A/A₀ = 0.19168 (Richardson over 64/128/256 elements against the exact
    // inner circle: `full_contraction_area_converges_at_second_order`) plus the case's
    // 64-element offset, 0.0032 (its second-order discretisation error and A₀'s faceting,
    // docs/validation.md §2.6); to 10 % of that offset.
    assert!((ratio - 0.19168 - 0.0032).abs() < 3e-4, "A/A0 = {ratio}");
    let file = hdf5::File::open(out_dir.join("result.h5")).unwrap();
    assert_eq!(
        file.dataset("static/enclosed_area").unwrap().shape(),
        vec![15]
    );
    assert_eq!(
        file.dataset("static/cable_tension").unwrap().shape(),
        vec![15, 4]
    );
}

#[test]
fn a_fast_release_leaves_the_cables_slack_in_the_taut_dataset() {
    let dir = scratch("slack");
    let out_dir = dir.join("out");
    let path = repo().join("cases/verification/ring-dynamic-release.toml");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("end = 1.2", "end = 0.8");
    let case = dir.join("case.toml");
    std::fs::write(&case, text).unwrap();
    let out = softjet(&[
        "run",
        case.to_str().unwrap(),
        "-o",
        out_dir.to_str().unwrap(),
        "--json",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let file = hdf5::File::open(out_dir.join("result.h5")).unwrap();
    let time: Vec<f64> = file.dataset("time").unwrap().read_raw().unwrap();
    let gap: Vec<f64> = file.dataset("cables/gap").unwrap().read_raw().unwrap();
    let taut: Vec<u8> = file.dataset("cables/taut").unwrap().read_raw().unwrap();
    // Cable 0 during the pull (t < 0.5 s) is taut; just after the 10 ms release it is slack with
    // a visible gap while the wall springs back; the next pull (from 0.6 s) catches the wall and
    // the cable is taut and pulling again.
    let row = |t: f64| time.iter().position(|&x| x >= t - 1e-9).unwrap();
    let tension: Vec<f64> = file.dataset("cables/tension").unwrap().read_raw().unwrap();
    assert_eq!(taut[4 * row(0.4)], 1);
    let after = row(0.515);
    assert_eq!(taut[4 * after], 0, "slack after the release");
    assert!(gap[4 * after] > 1e-4, "gap {}", gap[4 * after]);
    let again = row(0.75);
    assert_eq!(taut[4 * again], 1, "taut again in the second pull");
    assert!(
        tension[4 * again] > 0.01,
        "pulling again: {} N",
        tension[4 * again]
    );
}

/// Runs an edited, shortened test case into `dir/<name>` and returns that folder.
fn short_run(dir: &Path, name: &str, test: u32, end: &str) -> PathBuf {
    let text = std::fs::read_to_string(repo().join(format!("cases/serchi2013/test{test}.toml")))
        .unwrap()
        .replace("end = 40.0", &format!("end = {end}"));
    let case = dir.join(format!("{name}.toml"));
    std::fs::write(&case, text).unwrap();
    let out_dir = dir.join(name);
    let out = softjet(&[
        "run",
        case.to_str().unwrap(),
        "-o",
        out_dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    out_dir
}

#[test]
fn post_draws_every_figure_the_lumped_model_has_data_for() {
    let dir = scratch("post");
    let run = short_run(&dir, "test1", 1, "6.0");
    let out = softjet(&["post", run.to_str().unwrap(), "--csv"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let notes = stderr(&out);
    for (name, labels) in [
        (
            "motion",
            &["position x (m)", "velocity U (mm/s)", "time (s)"][..],
        ),
        ("thrust", &["force (mN)", "thrust", "drag"]),
        ("chamber", &["chamber volume (ml)"]),
        ("cables", &["contraction (mm)", "slack"]),
        ("rod", &["rod angle", "rod speed (rad/s)"]),
        ("filmstrip", &["y (mm)", "z (mm)"]),
    ] {
        let png = run.join("figures").join(format!("{name}.png"));
        let len = std::fs::metadata(&png)
            .unwrap_or_else(|_| panic!("{name}.png missing"))
            .len();
        assert!(len > 10_000, "{name}.png is only {len} bytes");
        let svg = std::fs::read_to_string(run.join("figures").join(format!("{name}.svg"))).unwrap();
        for l in labels {
            assert!(svg.contains(l), "{name}.svg lacks the label {l:?}");
        }
    }
    // What the lumped model does not have is skipped with a note, not drawn empty.
    for skipped in ["valve", "energy"] {
        assert!(!run.join("figures").join(format!("{skipped}.png")).exists());
        assert!(notes.contains(&format!("{skipped} skipped")), "{notes}");
    }
    assert!(notes.contains("/chamber/pressure") && notes.contains("/cables/tension"));
    let report = std::fs::read_to_string(run.join("report.md")).unwrap();
    assert!(report.contains("](figures/filmstrip.png)"), "{report}");
    assert!(report.contains("mean speed (mm/s)"));
    assert!(run.join("wall.xdmf").is_file() && run.join("timeseries.csv").is_file());
}

#[test]
fn post_of_a_missing_result_is_bad_input() {
    let out = softjet(&["post", "no/such/run"]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(
        err.contains("no/such/run") && err.contains("no result file"),
        "{err}"
    );
}

#[test]
fn post_compare_tabulates_and_plots_speed_versus_rate() {
    let dir = scratch("compare");
    let a = short_run(&dir, "test1", 1, "4.0");
    let b = short_run(&dir, "test2", 2, "4.0");
    let out_dir = dir.join("cmp");
    let out = softjet(&[
        "post",
        "--compare",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "-o",
        out_dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let csv = std::fs::read_to_string(out_dir.join("summary.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    assert!(csv.lines().nth(1).unwrap().starts_with("serchi2013-test1,"));
    assert!(csv.lines().next().unwrap().contains("mean speed (mm/s)"));
    let svg = std::fs::read_to_string(out_dir.join("figures/speed-vs-rate.svg")).unwrap();
    for l in [
        "mean speed (mm/s)",
        "pulsation rate as labelled in the paper (Hz)",
        "nozzle 20 x 30 mm",
    ] {
        assert!(svg.contains(l), "speed-vs-rate.svg lacks {l:?}");
    }
    assert!(std::fs::read_to_string(out_dir.join("summary.md"))
        .unwrap()
        .contains("| serchi2013-test2 |"));
}

#[test]
fn compare_runs_both_models_at_both_rate_readings_and_prints_one_json_object() {
    // Not "compare": that folder is post_compare_tabulates_and_plots_speed_versus_rate's, and
    // the two tests run in parallel.
    let dir = scratch("compare-run");
    let case = dir.join("case.toml");
    let text = std::fs::read_to_string(repo().join("cases/serchi2013/test1.toml"))
        .unwrap()
        .replace("end = 40.0", "end = 2.0");
    std::fs::write(&case, text).unwrap();
    let out_dir = dir.join("out");
    let out = softjet(&[
        "compare",
        case.to_str().unwrap(),
        "-o",
        out_dir.to_str().unwrap(),
        "--json",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.trim().lines().count(), 1, "one JSON object: {text}");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["lumped"]["model"], "lumped");
    assert_eq!(v["ring"]["model"], "ring");
    // Each model at both readings of the rates, labelled by model and reading.
    let tau = std::f64::consts::TAU;
    let runs = v["runs"].as_array().unwrap();
    let expected = [
        (
            "lumped, paper rate",
            "lumped",
            "paper-model",
            3.76,
            "lumped-paper-rate",
        ),
        (
            "ring, 2πf",
            "ring",
            "pulse-frequency",
            tau * 1.88,
            "ring-2pif",
        ),
        (
            "ring, paper rate",
            "ring",
            "paper-model",
            3.76,
            "ring-paper-rate",
        ),
        (
            "lumped, 2πf",
            "lumped",
            "pulse-frequency",
            tau * 1.88,
            "lumped-2pif",
        ),
    ];
    assert_eq!(runs.len(), expected.len());
    for (run, (label, model, reading, w, folder)) in runs.iter().zip(expected) {
        assert_eq!(run["label"], label);
        assert_eq!(run["model"], model);
        assert_eq!(run["rate_reading"], reading);
        assert_eq!(run["folder"], folder);
        let got = run["angular_velocity_rad_per_s"].as_f64().unwrap();
        assert!((got - w).abs() < 1e-12 * w, "{label}: {got}");
        let s = &run["summary"];
        assert_eq!(s["status"], "completed", "{label}");
        assert!(s["mean_speed_m_per_s"].as_f64().unwrap() > 0.0, "{label}");
        assert!(out_dir.join(folder).join("result.h5").is_file(), "{label}");
    }
    // The headline keys are each model at its default reading.
    assert_eq!(v["lumped"], runs[0]["summary"]);
    assert_eq!(v["ring"], runs[1]["summary"]);
    // Only the ring model has refill paths to split.
    assert!(v["lumped"].get("refill_valve_fraction").is_none());
    assert!(v["ring"]["refill_valve_fraction"].as_f64().is_some());
    let velocity = std::fs::read_to_string(out_dir.join("figures/compare-velocity.svg")).unwrap();
    let rate = std::fs::read_to_string(out_dir.join("figures/speed-vs-rate.svg")).unwrap();
    for (label, ..) in expected {
        assert!(
            velocity.contains(label),
            "compare-velocity.svg lacks {label:?}"
        );
    }
    assert!(rate.contains("rod revolution frequency") && rate.contains("ring, both rate readings"));
    let table = std::fs::read_to_string(out_dir.join("compare.md")).unwrap();
    assert!(
        table.starts_with(
            "| serchi2013-test1 | lumped, paper rate | ring, 2πf | ring, paper rate | lumped, 2πf |"
        ),
        "{table}"
    );
    assert!(
        table.contains("| rod speed w (rad/s) | 3.76 | 11.81 | 3.76 | 11.81 |"),
        "{table}"
    );
    let summary = std::fs::read_to_string(out_dir.join("summary.md")).unwrap();
    assert!(summary.contains("| ring, 2πf |"), "{summary}");
}

#[test]
fn post_draws_every_figure_for_a_coupled_ring_result() {
    let dir = scratch("post-ring");
    let text = std::fs::read_to_string(repo().join("cases/serchi2013/test1-ring.toml"))
        .unwrap()
        .replace("end = 40.0", "end = 2.0");
    let case = dir.join("case.toml");
    std::fs::write(&case, text).unwrap();
    let run = dir.join("run");
    let out = softjet(&["run", case.to_str().unwrap(), "-o", run.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let out = softjet(&["post", run.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    for name in [
        "motion",
        "thrust",
        "chamber",
        "valve",
        "cables",
        "rod",
        "energy",
        "filmstrip",
    ] {
        for ext in ["png", "svg"] {
            let f = run.join("figures").join(format!("{name}.{ext}"));
            let len = std::fs::metadata(&f)
                .unwrap_or_else(|_| panic!("{name}.{ext} missing: {}", stderr(&out)))
                .len();
            assert!(len > 5_000, "{name}.{ext} is only {len} bytes");
        }
    }
    let valve = std::fs::read_to_string(run.join("figures/valve.svg")).unwrap();
    assert!(valve.contains("opening"), "valve.svg lacks its axis label");
}

#[test]
fn a_core_outside_the_wall_is_named() {
    assert_rejected(
        "core-too-large",
        |t| {
            t.replace("model = \"lumped\"", "model = \"ring\"")
                + "\n[contact]\ncore_radius = 0.036\n"
        },
        &["contact.core_radius", "inside the wall's inner radius"],
    );
}

#[test]
fn a_core_that_makes_the_full_stroke_impossible_is_named() {
    // The full stroke 2 l = 28 mm leaves the attachment's inner surface 7 mm from the fairlead.
    assert_rejected(
        "core-blocks-stroke",
        |t| {
            t.replace("model = \"lumped\"", "model = \"ring\"")
                + "\n[contact]\ncore_radius = 0.0075\n"
        },
        &["actuation.rod_length", "impossible with the core", "0.0070"],
    );
}

#[test]
fn post_measured_overlays_a_csv_and_names_the_line_and_column_of_a_bad_one() {
    let dir = scratch("measured");
    let run = short_run(&dir, "test1", 1, "4.0");
    let good = dir.join("speed.csv");
    std::fs::write(
        &good,
        "# label: tank test\ntime (s),speed (mm/s)\n0.5,1.0\n1.5,5.0\n3.0,10\n",
    )
    .unwrap();
    let out = softjet(&[
        "post",
        run.to_str().unwrap(),
        "--measured",
        good.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let svg = std::fs::read_to_string(run.join("figures/motion.svg")).unwrap();
    assert!(
        svg.contains("tank test"),
        "motion.svg lacks the measured legend"
    );
    // Without units, and with a column that is no quantity: bad input, placed.
    for (name, text, needles) in [
        (
            "no-units.csv",
            "time,speed (mm/s)\n0,1\n",
            &["no-units.csv:1:1: ", "has no units"][..],
        ),
        (
            "wrong-column.csv",
            "time (s),speed (mm/s),colour (1)\n0,1,2\n",
            &[
                "wrong-column.csv:1:23: ",
                "column 3 (`colour (1)`)",
                "unknown quantity `colour`",
            ],
        ),
        (
            "short-row.csv",
            "time (s),speed (mm/s)\n0,1\n0.5\n",
            &["short-row.csv:3:4: ", "the row has 1 fields"],
        ),
    ] {
        let bad = dir.join(name);
        std::fs::write(&bad, text).unwrap();
        let out = softjet(&[
            "post",
            run.to_str().unwrap(),
            "--measured",
            bad.to_str().unwrap(),
        ]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        for n in needles {
            assert!(err.contains(n), "{name}: {n:?} not in {err}");
        }
        assert!(!err.contains("panicked"), "{err}");
    }
}
