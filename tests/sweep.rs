//! Overrides, standard-input cases and studies as a user meets them: `--set`, `softjet sweep`
//! (parallel, resumable, sharded, merged), the table, the figures and the bad-input messages.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

mod common;
use common::{repo, softjet, stderr};

fn scratch(name: &str) -> PathBuf {
    common::scratch_in("sweep", name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn test1() -> PathBuf {
    repo().join("cases/serchi2013/test1.toml")
}

/// A 4-run lumped study of 2 s runs in `dir`, its base the bundled test1.
fn write_study(dir: &Path, diameters: &str) -> PathBuf {
    let text = format!(
        "[study]\nname = \"t\"\nbase = \"{}\"\ncollect = [\"mean_speed_m_per_s\", \
         \"stroke_ratio\"]\n\n[set]\ntime.end = 2.0\n\n[[axis]]\nkey = \"nozzle.diameter\"\n\
         values = {diameters}\n\n[[axis]]\nkey = \"actuation.rate_reading\"\n\
         values = [\"paper-model\", \"pulse-frequency\"]\n",
        s(&test1())
    );
    let path = dir.join("study.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn set_overrides_are_typed_and_recorded_and_a_case_may_come_on_stdin() {
    let dir = scratch("set");
    let out = softjet(&[
        "run",
        s(&test1()),
        "--set",
        "time.end=1.5",
        "--set",
        "nozzle.diameter=0.02",
        "-o",
        s(&dir.join("a")),
        "--json",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["simulated_time_s"], 1.5);
    assert_eq!(
        v["overrides"],
        serde_json::json!(["time.end=1.5", "nozzle.diameter=0.02"])
    );
    assert_eq!(
        read_json(&dir.join("a/summary.json"))["overrides"],
        v["overrides"]
    );
    let file = hdf5::File::open(dir.join("a/result.h5")).unwrap();
    let attr = |g: &str, name: &str| -> String {
        let a = file.group(g).unwrap().attr(name).unwrap();
        a.read_scalar::<hdf5::types::VarLenUnicode>()
            .unwrap()
            .to_string()
    };
    assert_eq!(
        attr("case", "overrides"),
        "time.end=1.5\nnozzle.diameter=0.02"
    );
    assert_eq!(
        attr("summary", "overrides"),
        "time.end=1.5\nnozzle.diameter=0.02"
    );
    assert!(attr("case", "resolved_toml").contains("diameter = 0.02"));

    // The same case on standard input gives the same numbers.
    let mut child = Command::new(env!("CARGO_BIN_EXE_softjet"))
        .args([
            "run",
            "-",
            "--set",
            "time.end=1.5",
            "--set",
            "nozzle.diameter=0.02",
        ])
        .args(["-o", s(&dir.join("b")), "--json"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    use std::io::Write;
    let text = std::fs::read(test1()).unwrap();
    child.stdin.take().unwrap().write_all(&text).unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let w: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(w["mean_speed_m_per_s"], v["mean_speed_m_per_s"]);
}

#[test]
fn a_bad_override_names_itself_and_the_key() {
    for (set, needles) in [
        (
            "nozzle.diamter=0.03",
            &["--set nozzle.diamter=0.03", "unknown key `diamter`"][..],
        ),
        (
            "nozzle.diameter=wide",
            &["--set nozzle.diameter=wide", "nozzle.diameter"][..],
        ),
        (
            "nozzle.diameter=-1",
            &["--set nozzle.diameter=-1", "nozzle.diameter"][..],
        ),
        (
            "nozzle.diameter",
            &["--set nozzle.diameter", "KEY.PATH=VALUE"][..],
        ),
    ] {
        for command in ["check", "run", "compare"] {
            let out = softjet(&[command, s(&test1()), "--set", set]);
            let err = stderr(&out);
            assert_eq!(out.status.code(), Some(2), "{set} ({command}): {err}");
            for n in needles {
                assert!(err.contains(n), "{set} ({command}): {n:?} not in {err}");
            }
        }
    }
}

#[test]
fn a_sweep_matches_single_runs_resumes_and_reruns_only_what_changed() {
    let dir = scratch("resume");
    let study = write_study(&dir, "[0.02, 0.03]");
    let out_dir = dir.join("out");
    let out = softjet(&["sweep", s(&study), "-o", s(&out_dir), "--jobs", "2"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let table = read_json(&out_dir.join("study.json"));
    let rows = table["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    assert!(out_dir.join("study.csv").is_file() && out_dir.join("study.h5").is_file());
    assert_eq!(
        rows[3]["run"],
        "diameter-0.03__rate_reading-pulse-frequency"
    );
    // Each row is the single run with the same overrides. Measured: equal, or 1 ulp apart in
    // some keys (expelled volume, stroke ratio of the 40 s lumped-12 study): the cause is not
    // identified (a reduction whose order differs between the sweep's rayon pool and the
    // global one is the suspect); the sweep's tables themselves do not depend on --jobs.
    let close = |a: &serde_json::Value, b: &serde_json::Value| {
        let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
        (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
    };
    let single = softjet(&[
        "run",
        s(&test1()),
        "--set",
        "time.end=2.0",
        "--set",
        "nozzle.diameter=0.03",
        "--set",
        "actuation.rate_reading=pulse-frequency",
        "-o",
        s(&dir.join("single")),
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&single.stdout).unwrap();
    assert!(
        close(&rows[3]["values"][0], &v["mean_speed_m_per_s"]),
        "{v}"
    );
    assert!(close(&rows[3]["values"][1], &v["stroke_ratio"]), "{v}");

    // A rerun runs nothing; a run whose record is gone (interrupted) runs again, alone.
    let again = softjet(&["sweep", s(&study), "-o", s(&out_dir)]);
    assert!(
        stderr(&again).contains("4 runs, 0 to do, 4 already completed"),
        "{}",
        stderr(&again)
    );
    let record = out_dir.join("runs/diameter-0.02__rate_reading-paper-model/run.json");
    std::fs::remove_file(&record).unwrap();
    let again = softjet(&["sweep", s(&study), "-o", s(&out_dir)]);
    assert!(
        stderr(&again).contains("4 runs, 1 to do, 3 already completed"),
        "{}",
        stderr(&again)
    );
    assert_eq!(read_json(&out_dir.join("study.json")), table);

    // An edited study reruns only the runs whose resolved case changed.
    let study = write_study(&dir, "[0.02, 0.025]");
    let again = softjet(&["sweep", s(&study), "-o", s(&out_dir)]);
    assert!(
        stderr(&again).contains("4 runs, 2 to do, 2 already completed"),
        "{}",
        stderr(&again)
    );

    // The figures: each key against the numeric axis.
    let post = softjet(&["post", s(&out_dir)]);
    assert!(post.status.success(), "{}", stderr(&post));
    assert!(out_dir
        .join("figures/mean_speed_m_per_s-vs-nozzle_diameter.svg")
        .is_file());
}

#[test]
fn shards_merge_into_the_local_table() {
    let dir = scratch("shards");
    let study = write_study(&dir, "[0.02, 0.03]");
    let local = dir.join("local");
    assert!(softjet(&["sweep", s(&study), "-o", s(&local)])
        .status
        .success());
    let sharded = dir.join("sharded");
    // Merging before any shard ran is bad input; after one shard, runs are missing.
    assert_eq!(
        softjet(&["sweep", "merge", s(&study), "-o", s(&sharded)])
            .status
            .code(),
        Some(2)
    );
    for k in ["1/2", "2/2"] {
        let out = softjet(&[
            "sweep",
            s(&study),
            "--shard",
            k,
            "-o",
            s(&sharded),
            "--jobs",
            "1",
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        assert!(stderr(&out).contains("2 runs, 2 to do"), "{}", stderr(&out));
    }
    let out = softjet(&["sweep", "merge", s(&study), "-o", s(&sharded)]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(
        std::fs::read(local.join("study.csv")).unwrap(),
        std::fs::read(sharded.join("study.csv")).unwrap()
    );
    assert_eq!(
        read_json(&local.join("study.json")),
        read_json(&sharded.join("study.json"))
    );
}

#[test]
fn bad_studies_exit_2_with_the_location() {
    let dir = scratch("bad");
    let study = write_study(&dir, "[0.02, 0.03]");
    let text = std::fs::read_to_string(&study).unwrap();
    let cases = [
        (
            "unknown-key",
            text.replace("\"nozzle.diameter\"", "\"nozzle.diamter\""),
            "nozzle.diamter",
        ),
        (
            "wrong-type",
            text.replace("[0.02, 0.03]", "[0.02, \"wide\"]"),
            "nozzle.diameter",
        ),
        ("empty", text.replace("[0.02, 0.03]", "[]"), "has no values"),
    ];
    for (name, edited, needle) in cases {
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, edited).unwrap();
        let out = softjet(&["sweep", s(&path), "-o", s(&dir.join(name))]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(needle), "{name}: {needle:?} not in {err}");
        // The study file's line and column of the axis.
        let at = format!("{}:1", s(&path));
        assert!(err.contains(&at), "{name}: {at:?} not in {err}");
        assert!(
            !dir.join(name).exists(),
            "{name}: nothing runs on bad input"
        );
    }
    let out = softjet(&["sweep", s(&study), "--shard", "3/2"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("--shard 3/2: K must be between 1 and N"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn every_bundled_study_validates() {
    let mut n = 0;
    for entry in std::fs::read_dir(repo().join("cases/studies")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let out = softjet(&["sweep", s(&path), "--dry-run"]);
            assert!(out.status.success(), "{}: {}", path.display(), stderr(&out));
            n += 1;
        }
    }
    assert!(n >= 5, "{n} studies");
}

#[test]
fn off_a_terminal_a_run_prints_plain_progress_lines() {
    let dir = scratch("progress");
    let out = softjet(&["run", s(&test1()), "--set", "time.end=2", "-o", s(&dir)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let err = stderr(&out);
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("t = ")).collect();
    // The first sample, then every 10 % of the simulated time (a 2 s lumped run is quicker
    // than 10 s of wall time).
    assert!(lines.len() >= 10, "{err}");
    assert!(
        lines.iter().all(|l| l.len() <= 80 && l.contains("sim s/s")),
        "{err}"
    );
    assert!(err.contains("completed after"), "{err}");
}
