//! Durable runs, as a user meets them: `kill -9` at any moment leaves a readable result that
//! says it is incomplete and is at most a couple of seconds stale; a run killed or interrupted
//! and continued with `--resume` ends with the very datasets of an uninterrupted run; a failed
//! run never replaces an earlier run's summary.
#![cfg(unix)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant, SystemTime};

mod common;
use common::{repo, stderr};

fn scratch(name: &str) -> PathBuf {
    common::scratch_in("durable", name)
}

/// The bundled case `rel` with `edit` applied, written into `dir`.
fn case(dir: &Path, rel: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let text = std::fs::read_to_string(repo().join(rel)).unwrap();
    let path = dir.join("case.toml");
    std::fs::write(&path, edit(text)).unwrap();
    path
}

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_softjet"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the softjet binary runs")
}

fn run(args: &[&str]) -> Output {
    spawn(args).wait_with_output().unwrap()
}

fn signal(child: &Child, sig: i32) {
    // SAFETY: signalling our own child process.
    unsafe {
        libc::kill(child.id() as i32, sig);
    }
}

fn str_attr(loc: &hdf5::Location, name: &str) -> String {
    loc.attr(name)
        .unwrap()
        .read_scalar::<hdf5::types::VarLenUnicode>()
        .unwrap()
        .to_string()
}

/// Every dataset of `file` by path, as raw bytes of its values (f64 or u8) with its shape.
fn datasets(file: &hdf5::File) -> Vec<(String, Vec<usize>, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![file.group("/").unwrap()];
    while let Some(g) = stack.pop() {
        for name in g.member_names().unwrap() {
            if let Ok(ds) = g.dataset(&name) {
                let bytes = match ds.dtype().unwrap().size() {
                    1 => ds.read_raw::<u8>().unwrap(),
                    _ => ds
                        .read_raw::<f64>()
                        .unwrap()
                        .iter()
                        .flat_map(|x| x.to_bits().to_le_bytes())
                        .collect(),
                };
                out.push((ds.name(), ds.shape(), bytes));
            } else if let Ok(sub) = g.group(&name) {
                stack.push(sub);
            }
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

/// What a reader finds in the result of a killed run: the partial file opens (in SWMR read
/// mode, as a killed SWMR writer leaves it), says `running`, and every series holds at least
/// the rows of `/time`, at increasing times, all finite. Returns the rows and the last time.
fn assert_readable_and_incomplete(partial: &Path) -> (usize, f64) {
    let file = softjet_solver::output::open_result(partial)
        .unwrap_or_else(|e| panic!("{}: {e}", partial.display()));
    assert_eq!(str_attr(&file, "status"), "running");
    let time: Vec<f64> = file.dataset("time").unwrap().read_raw().unwrap();
    let n = time.len();
    assert!(time.windows(2).all(|w| w[0] < w[1]), "increasing times");
    for (path, shape, bytes) in datasets(&file) {
        if path.starts_with("/wall") || path == "/time" {
            continue;
        }
        assert!(shape[0] >= n, "{path}: {} rows, /time {n}", shape[0]);
        if bytes.len() == shape.iter().product::<usize>() * 8 {
            let finite = bytes
                .chunks(8)
                .all(|b| f64::from_le_bytes(b.try_into().unwrap()).is_finite());
            assert!(finite, "{path}");
        }
    }
    (n, time.last().copied().unwrap_or(f64::NAN))
}

/// h5py (when importable: CI installs it) opens the file as a user would, in SWMR mode.
fn assert_h5py_reads(partial: &Path) {
    let probe = Command::new("python3").args(["-c", "import h5py"]).output();
    if !probe.is_ok_and(|o| o.status.success()) {
        eprintln!(
            "h5py not importable: the h5py check of {} skipped",
            partial.display()
        );
        return;
    }
    let script = "import sys, h5py\n\
                  f = h5py.File(sys.argv[1], 'r', libver='latest', swmr=True)\n\
                  n = f['time'].shape[0]\n\
                  assert f.attrs['status'] in ('running', b'running'), f.attrs['status']\n\
                  assert f['body/velocity'].shape[0] >= n\n\
                  print(n)\n";
    let out = Command::new("python3")
        .args(["-c", script, partial.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "h5py: {}", stderr(&out));
}

/// A ring swim killed by SIGKILL at several moments, the first within its first second:
/// whatever survives opens, is marked incomplete, has consistent series, and (once the run
/// has been going a while) was flushed within the last two seconds before the kill; the later
/// ones are read (by this crate and by h5py) while the run is still writing.
#[test]
fn kill_9_at_any_moment_leaves_a_readable_result_marked_incomplete() {
    for (k, delay_ms) in [300_u64, 900, 2600, 4200].into_iter().enumerate() {
        let dir = scratch(&format!("kill-{k}"));
        // Long enough that no kill comes after the end.
        let path = case(&dir, "cases/serchi2013/test1-ring.toml", |t| {
            t.replace("end = 40.0", "end = 400.0")
        });
        let out_dir = dir.join("out");
        let child = spawn(&[
            "run",
            path.to_str().unwrap(),
            "-o",
            out_dir.to_str().unwrap(),
        ]);
        std::thread::sleep(Duration::from_millis(delay_ms));
        let partial = out_dir.join("result.h5.partial");
        if delay_ms >= 2000 {
            // A reader watching the running result (SWMR): this crate's reader and h5py.
            let (rows, _) = assert_readable_and_incomplete(&partial);
            assert!(rows > 1, "{rows} rows while running");
            assert_h5py_reads(&partial);
        }
        let killed_at = SystemTime::now();
        signal(&child, libc::SIGKILL);
        let out = child.wait_with_output().unwrap();
        assert_eq!(out.status.code(), None, "killed by a signal");
        if !partial.exists() {
            // Killed before the model was built: nothing was computed yet.
            assert!(delay_ms < 1000, "no result file {delay_ms} ms into the run");
            eprintln!("kill after {delay_ms} ms: before the result file was created");
            continue;
        }
        let (rows, last) = assert_readable_and_incomplete(&partial);
        assert_h5py_reads(&partial);
        let stale = killed_at
            .duration_since(std::fs::metadata(&partial).unwrap().modified().unwrap())
            .unwrap_or_default();
        eprintln!(
            "kill after {delay_ms} ms: {rows} rows to t = {last:.3} s, last write {:.2} s \
             before the kill",
            stale.as_secs_f64()
        );
        if delay_ms >= 2000 {
            assert!(rows > 1, "{delay_ms} ms: {rows} rows");
            assert!(stale < Duration::from_secs(2), "{stale:?} stale");
        }
        assert!(!out_dir.join("summary.json").exists());
        assert!(!out_dir.join("result.h5").exists());
    }
}

/// Steps of a run folder's checkpoint, waiting up to `timeout` for one to appear.
fn wait_for_checkpoint(dir: &Path, timeout: Duration) -> bool {
    let start = Instant::now();
    while start.elapsed() < timeout {
        if dir.join("checkpoint.bin").is_file() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    false
}

/// Runs `case_path` whole into `whole`, and into `broken` interrupted by `sig` (SIGKILL after
/// its first checkpoint, or SIGINT) and continued with `--resume` until it completes; every
/// dataset of the two results is the same bit for bit, and so is the summary (but its wall
/// times).
fn assert_resume_is_bitwise(case_path: &Path, whole: &Path, broken: &Path, sig: i32) {
    let c = case_path.to_str().unwrap();
    let out = run(&["run", c, "-o", whole.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let child = spawn(&["run", c, "-o", broken.to_str().unwrap()]);
    assert!(
        wait_for_checkpoint(broken, Duration::from_secs(120)),
        "no checkpoint"
    );
    std::thread::sleep(Duration::from_millis(150));
    signal(&child, sig);
    let out = child.wait_with_output().unwrap();
    assert!(!out.status.success(), "the run was stopped before its end");
    let out = run(&["run", c, "--resume", broken.to_str().unwrap(), "--json"]);
    assert!(out.status.success(), "resume: {}", stderr(&out));
    let resumed: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let a = hdf5::File::open(whole.join("result.h5")).unwrap();
    let b = hdf5::File::open(broken.join("result.h5")).unwrap();
    let (da, db) = (datasets(&a), datasets(&b));
    assert_eq!(
        da.iter().map(|d| &d.0).collect::<Vec<_>>(),
        db.iter().map(|d| &d.0).collect::<Vec<_>>()
    );
    for (x, y) in da.iter().zip(&db) {
        assert_eq!(x.1, y.1, "{}: shape", x.0);
        assert!(x.2 == y.2, "{}: values differ", x.0);
    }
    assert!(!da.is_empty());
    let summary = |dir: &Path| {
        let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let o = v.as_object_mut().unwrap();
        o.remove("wall_time_s");
        o.remove("timings_s");
        v
    };
    assert_eq!(summary(whole), summary(broken));
    assert_eq!(resumed["status"], "completed");
    for stale in [
        "checkpoint.bin",
        "result.failed.h5",
        "result.h5.partial",
        "summary.failed.json",
    ] {
        assert!(!broken.join(stale).exists(), "{stale} left behind");
    }
}

#[test]
fn a_ring_swim_killed_and_resumed_has_the_datasets_of_the_uninterrupted_run() {
    let dir = scratch("resume-ring");
    let path = case(&dir, "cases/serchi2013/test1-ring.toml", |t| {
        t.replace("end = 40.0", "end = 12.0")
            .replace("[output]\n", "[output]\ncheckpoint_interval = 2.0\n")
    });
    assert_resume_is_bitwise(
        &path,
        &dir.join("whole"),
        &dir.join("broken"),
        libc::SIGKILL,
    );
}

#[test]
fn a_lumped_swim_interrupted_and_resumed_has_the_datasets_of_the_uninterrupted_run() {
    let dir = scratch("resume-lumped");
    let path = case(&dir, "cases/serchi2013/test1.toml", |t| {
        t.replace("end = 40.0", "end = 400.0")
            .replace("[output]\n", "[output]\ncheckpoint_interval = 5.0\n")
    });
    assert_resume_is_bitwise(&path, &dir.join("whole"), &dir.join("broken"), libc::SIGINT);
}

#[test]
fn resume_refuses_another_case_and_a_folder_without_checkpoint() {
    let dir = scratch("resume-refused");
    let path = case(&dir, "cases/serchi2013/test1.toml", |t| {
        t.replace("end = 40.0", "end = 400.0")
    });
    let out_dir = dir.join("out");
    let child = spawn(&[
        "run",
        path.to_str().unwrap(),
        "-o",
        out_dir.to_str().unwrap(),
    ]);
    assert!(wait_for_checkpoint(&out_dir, Duration::from_secs(60)));
    signal(&child, libc::SIGINT);
    child.wait_with_output().unwrap();
    let other = dir.join("other.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&other, text.replace("diameter = 0.03", "diameter = 0.031")).unwrap();
    let out = run(&[
        "run",
        other.to_str().unwrap(),
        "--resume",
        out_dir.to_str().unwrap(),
    ]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("another case") && err.contains("diameter"),
        "{err}"
    );
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let out = run(&[
        "run",
        path.to_str().unwrap(),
        "--resume",
        empty.to_str().unwrap(),
    ]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("no checkpoint"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// A completed run's summary.json and result.h5 survive a later failed and a later interrupted
/// run into the same folder byte for byte; those write summary.failed.json instead.
#[test]
fn a_failed_or_interrupted_run_leaves_the_earlier_summary_byte_identical() {
    let dir = scratch("summary");
    let out_dir = dir.join("out");
    let o = out_dir.to_str().unwrap();
    let good = case(&dir, "cases/serchi2013/test1.toml", |t| {
        t.replace("end = 40.0", "end = 2.0")
    });
    let out = run(&["run", good.to_str().unwrap(), "-o", o]);
    assert!(out.status.success(), "{}", stderr(&out));
    let summary = std::fs::read(out_dir.join("summary.json")).unwrap();
    let result = std::fs::read(out_dir.join("result.h5")).unwrap();

    let bad = dir.join("bad.toml");
    let text = std::fs::read_to_string(&good).unwrap();
    std::fs::write(
        &bad,
        text.replace("drag_coefficient = 0.8", "drag_coefficient = 1e308"),
    )
    .unwrap();
    let out = run(&["run", bad.to_str().unwrap(), "-o", o]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    let failed: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("summary.failed.json")).unwrap())
            .unwrap();
    assert_eq!(failed["status"], "failed");
    // The loop's wall time up to the failure (it was NaN, written as null).
    assert!(
        failed["wall_time_s"].as_f64().is_some_and(|t| t > 0.0),
        "{}",
        failed["wall_time_s"]
    );

    let long = dir.join("long.toml");
    std::fs::write(&long, text.replace("end = 2.0", "end = 4000.0")).unwrap();
    let child = spawn(&["run", long.to_str().unwrap(), "-o", o]);
    std::thread::sleep(Duration::from_millis(700));
    signal(&child, libc::SIGINT);
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let interrupted: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("summary.failed.json")).unwrap())
            .unwrap();
    assert_eq!(interrupted["status"], "interrupted");

    assert_eq!(
        std::fs::read(out_dir.join("summary.json")).unwrap(),
        summary
    );
    assert_eq!(std::fs::read(out_dir.join("result.h5")).unwrap(), result);
    // Posting the failed result beside the completed one leaves the completed one's
    // figures and report alone.
    let out = run(&["post", o]);
    assert!(out.status.success(), "{}", stderr(&out));
    let figure = out_dir.join("figures").join("chamber.png");
    let report = std::fs::read(out_dir.join("report.md")).unwrap();
    let drawn = std::fs::metadata(&figure)
        .map(|m| m.modified().unwrap())
        .ok();
    let failed_file = out_dir.join("result.failed.h5");
    let out = run(&["post", failed_file.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(std::fs::read(out_dir.join("report.md")).unwrap(), report);
    assert_eq!(
        std::fs::metadata(&figure)
            .map(|m| m.modified().unwrap())
            .ok(),
        drawn
    );
    let failed_report = std::fs::read_to_string(out_dir.join("report.failed.md")).unwrap();
    assert!(failed_report.contains("interrupted"), "{failed_report}");
    assert!(out_dir.join("figures.failed").is_dir());
}
