//! `softjet sweep STUDY.toml`: the runs of a study in parallel, each in its own folder, and
//! the study's table; `--shard K/N` runs one of N disjoint parts (a Slurm array task), and
//! `softjet sweep merge STUDY.toml` builds the table from the folders the shards filled.
//!
//! Each run is the case `softjet run BASE --set ...` would run (the study's `[set]` table,
//! then one override per axis), run in-process on a rayon pool of `--jobs` threads. Its folder
//! `DIR/runs/<folder>/` gets result.h5, summary.json and `run.json`: the run's record (the
//! hash of its resolved case, exit code, status, message, overrides and summary), written last
//! and atomically. A rerun skips a run whose record says "completed" for the same resolved
//! case (FNV-1a of the resolved TOML), so an interrupted sweep completes only what is
//! missing and an edited study reruns only what changed. A failed run is recorded with its exit
//! code and message and the sweep goes on; the sweep exits 3 when any run failed, 1 when it was
//! interrupted, 2 on bad input (nothing runs then).

pub mod study;

use anyhow::anyhow;
use rayon::prelude::*;
use softjet_postproc::study::{StudyRow, StudyTable};
use softjet_solver::analyses::{self, RunOptions};
use softjet_solver::case::{load_with_overrides, CaseError, LoadError, LoadedCase};
use softjet_solver::output::Status;
use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use study::{value_label, Study, BASE_AXIS};

use crate::progress::{Display, Overall};

/// The record of one run, `runs/<folder>/run.json`.
pub const RUN_RECORD: &str = "run.json";
/// Folder of the runs inside the study folder.
pub const RUNS_DIR: &str = "runs";

/// A sweep that stopped, with the exit code it maps to.
pub struct SweepFailure {
    /// 2 bad input, 1 anything else.
    pub code: u8,
    /// What went wrong.
    pub error: anyhow::Error,
}

fn bad_input(error: anyhow::Error) -> SweepFailure {
    SweepFailure { code: 2, error }
}

fn other(error: anyhow::Error) -> SweepFailure {
    SweepFailure { code: 1, error }
}

/// What the command line asked of a sweep.
pub struct SweepArgs {
    /// The study file.
    pub study: PathBuf,
    /// Study folder (default runs/<study name>/).
    pub output: Option<PathBuf>,
    /// Threads (default: the cores).
    pub jobs: Option<usize>,
    /// `K/N` as given.
    pub shard: Option<String>,
    /// Print the table as one JSON object on stdout.
    pub json: bool,
    /// Check the study and every run's case, list the runs, run nothing.
    pub dry_run: bool,
}

/// `K/N` with 1 <= K <= N.
pub fn parse_shard(given: &str) -> Result<(usize, usize), String> {
    let (k, n) = given
        .split_once('/')
        .ok_or_else(|| format!("--shard {given}: expected K/N, e.g. 2/4"))?;
    let parse = |s: &str, what: &str| {
        s.trim()
            .parse::<usize>()
            .map_err(|_| format!("--shard {given}: {what} `{s}` is not a positive integer"))
    };
    let (k, n) = (parse(k, "K")?, parse(n, "N")?);
    if n == 0 || k == 0 || k > n {
        return Err(format!(
            "--shard {given}: K must be between 1 and N (got K = {k}, N = {n})"
        ));
    }
    Ok((k, n))
}

/// FNV-1a, 64 bits, as 16 hex digits: the identity of a resolved case (stable across builds
/// and platforms, unlike `std`'s hasher).
pub fn case_hash(resolved_toml: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in resolved_toml.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// A run of the study, its case loaded.
struct Prepared {
    index: usize,
    folder: String,
    loaded: LoadedCase,
    hash: String,
}

/// Loads every run's case; all problems together, each naming its axis value's place in the
/// study file.
fn prepare(study: &Study) -> Result<Vec<Prepared>, SweepFailure> {
    let mut prepared = Vec::new();
    let mut problems = Vec::new();
    for run in &study.runs {
        let (base, overrides) = study.case_of(run);
        match load_with_overrides(&base, &overrides) {
            Ok(loaded) => prepared.push(Prepared {
                index: run.index,
                folder: run.folder.clone(),
                hash: case_hash(&loaded.resolved_toml()),
                loaded,
            }),
            Err(e) => {
                let text = match &e {
                    LoadError::Case(CaseError::Invalid { .. }) => {
                        format!("run `{}`: {e}", run.folder)
                    }
                    LoadError::Case(_) | LoadError::Stdin(_) => e.to_string(),
                };
                // The same axis problem repeats in every run that has the value: once is enough.
                if !problems.contains(&text) {
                    problems.push(text);
                }
            }
        }
    }
    if problems.is_empty() {
        return Ok(prepared);
    }
    // A bad axis value fails every run that has it: the first few say it all.
    const SHOWN: usize = 4;
    let n = problems.len();
    let mut text = problems[..n.min(SHOWN)].join("\n");
    if n > SHOWN {
        text.push_str(&format!("\n... and {} more runs", n - SHOWN));
    }
    Err(bad_input(anyhow!(
        "study {}: {n} run{} cannot be set up:\n{text}",
        study.path.display(),
        if n == 1 { "" } else { "s" },
    )))
}

/// The record of a finished run.
fn record(
    p: &Prepared,
    exit_code: i32,
    status: &str,
    message: &str,
    summary: Option<serde_json::Value>,
) -> serde_json::Value {
    serde_json::json!({
        "run": p.folder,
        "case_hash": p.hash,
        "exit_code": exit_code,
        "status": status,
        "message": message,
        "overrides": p.loaded.overrides,
        "summary": summary,
    })
}

fn read_record(dir: &Path) -> Option<serde_json::Value> {
    let text = std::fs::read_to_string(dir.join(RUN_RECORD)).ok()?;
    serde_json::from_str(&text).ok()
}

fn write_atomic(path: &Path, text: &str) -> std::io::Result<()> {
    let tmp = path.with_extension("json.partial");
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, path)
}

fn is_done(record: &serde_json::Value, hash: &str) -> bool {
    record["case_hash"].as_str() == Some(hash) && record["status"].as_str() == Some("completed")
}

/// Runs one case into `dir`; returns its record (never panics out).
fn run_one(
    p: &Prepared,
    dir: &Path,
    display: &Display,
    interrupt: &'static AtomicBool,
    git_commit: &str,
) -> serde_json::Value {
    let _ = std::fs::remove_file(dir.join(RUN_RECORD));
    let progress = RefCell::new(display.run(&format!("#{} {}", p.index + 1, p.folder)));
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let options = RunOptions {
            output_dir: dir.to_path_buf(),
            git_commit: git_commit.to_string(),
            interrupt,
            progress: Some(Box::new(|t: f64, end: f64| {
                progress.borrow_mut().update(t, end)
            })),
        };
        analyses::run_case(&p.loaded, options)
    }));
    let rec = match outcome {
        Ok(Ok(report)) => {
            let summary = report.summary.to_json();
            let _ = std::fs::write(dir.join("summary.json"), format!("{summary:#}\n"));
            let (code, status) = match report.summary.status {
                Status::Completed => (0, "completed"),
                Status::Failed => (3, "failed"),
                Status::Interrupted | Status::Running => (1, "interrupted"),
            };
            record(p, code, status, &report.summary.message, Some(summary))
        }
        Ok(Err(e)) => {
            let code = match e {
                analyses::RunError::Setup(_) => 2,
                _ => 1,
            };
            record(p, code, "failed", &format!("{e}"), None)
        }
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".into());
            record(
                p,
                101,
                "failed",
                &format!("internal error (panic): {what}"),
                None,
            )
        }
    };
    let status = rec["status"].as_str().unwrap_or("failed").to_string();
    progress.into_inner().finish(&status);
    if let Err(e) = write_atomic(&dir.join(RUN_RECORD), &format!("{rec:#}\n")) {
        display.println(&format!(
            "warning: cannot write {}: {e}",
            dir.join(RUN_RECORD).display()
        ));
    }
    rec
}

fn study_dir(study: &Study, output: Option<PathBuf>) -> PathBuf {
    output.unwrap_or_else(|| PathBuf::from("runs").join(&study.name))
}

/// `softjet sweep STUDY.toml`: returns the exit code.
pub fn sweep(
    args: SweepArgs,
    interrupt: &'static AtomicBool,
    git_commit: &str,
) -> Result<u8, SweepFailure> {
    let study = Study::load(&args.study).map_err(|e| bad_input(e.into()))?;
    let shard = match &args.shard {
        Some(s) => Some(parse_shard(s).map_err(|e| bad_input(anyhow!(e)))?),
        None => None,
    };
    if args.jobs == Some(0) {
        return Err(bad_input(anyhow!(
            "--jobs 0: at least one thread is needed"
        )));
    }
    let prepared = prepare(&study)?;
    let dir = study_dir(&study, args.output);
    let runs_dir = dir.join(RUNS_DIR);
    if args.dry_run {
        println!(
            "study {} is valid: {} runs ({:?} of {} axes) into {}",
            study.name,
            prepared.len(),
            study.combine,
            study.axes.len(),
            runs_dir.display()
        );
        if let Some(d) = &study.description {
            println!("  {d}");
        }
        for p in &prepared {
            let set = &p.loaded.overrides[study.set.len()..];
            println!("  {:<48} {}", p.folder, set.join(" "));
        }
        return Ok(0);
    }
    std::fs::create_dir_all(&runs_dir)
        .map_err(|e| other(anyhow!("cannot create {}: {e}", runs_dir.display())))?;
    let mine: Vec<&Prepared> = match shard {
        Some((k, n)) => study
            .shard(k, n)
            .iter()
            .map(|r| &prepared[r.index])
            .collect(),
        None => prepared.iter().collect(),
    };
    let (todo, skipped): (Vec<&Prepared>, Vec<&Prepared>) = mine.iter().copied().partition(|p| {
        !read_record(&runs_dir.join(&p.folder)).is_some_and(|r| is_done(&r, &p.hash))
    });
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let display = Display::detect();
    let shard_text = shard.map_or(String::new(), |(k, n)| format!(" (shard {k}/{n})"));
    display.println(&format!(
        "sweep {}{shard_text}: {} runs, {} to do, {} already completed; {jobs} job{} into {}",
        study.name,
        mine.len(),
        todo.len(),
        skipped.len(),
        if jobs == 1 { "" } else { "s" },
        dir.display()
    ));
    let overall = Overall::new(&display, todo.len());
    let (done, failed) = (AtomicUsize::new(0), AtomicUsize::new(0));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| other(anyhow!("cannot start {jobs} threads: {e}")))?;
    let wall = std::time::Instant::now();
    pool.install(|| {
        todo.par_iter().for_each(|p| {
            if interrupt.load(Ordering::Relaxed) {
                return;
            }
            let rec = run_one(
                p,
                &runs_dir.join(&p.folder),
                &display,
                interrupt,
                git_commit,
            );
            if rec["exit_code"] != 0 {
                failed.fetch_add(1, Ordering::Relaxed);
                display.println(&format!(
                    "run {} {} (exit {}): {}",
                    p.folder,
                    rec["status"].as_str().unwrap_or(""),
                    rec["exit_code"],
                    rec["message"].as_str().unwrap_or("")
                ));
            }
            overall.set(
                done.fetch_add(1, Ordering::Relaxed) + 1,
                failed.load(Ordering::Relaxed),
            );
        })
    });
    overall.finish();
    let wall = wall.elapsed().as_secs_f64();
    display.println(&format!(
        "sweep {}{shard_text}: {} runs in {wall:.2} s of wall time",
        study.name,
        done.load(Ordering::Relaxed)
    ));
    if shard.is_some() {
        eprintln!(
            "shard done; `softjet sweep merge {}` builds the table",
            args.study.display()
        );
        return Ok(exit_code(&study, &prepared, &runs_dir, shard, interrupt));
    }
    let table = build_table(&study, &prepared, &runs_dir);
    let files = table.write(&dir).map_err(|e| other(e.into()))?;
    report_table(&table, &files, args.json);
    Ok(exit_code(&study, &prepared, &runs_dir, shard, interrupt))
}

/// 0 when every run (of the shard) completed, 3 when any failed, 1 when interrupted.
fn exit_code(
    _study: &Study,
    prepared: &[Prepared],
    runs_dir: &Path,
    shard: Option<(usize, usize)>,
    interrupt: &AtomicBool,
) -> u8 {
    if interrupt.load(Ordering::Relaxed) {
        return 1;
    }
    let mine = prepared
        .iter()
        .filter(|p| shard.is_none_or(|(k, n)| p.index % n == k - 1));
    let mut code = 0;
    for p in mine {
        match read_record(&runs_dir.join(&p.folder)) {
            Some(r) if is_done(&r, &p.hash) => {}
            _ => code = 3,
        }
    }
    code
}

/// The table from the runs' records (a missing or stale record: status "missing").
fn build_table(study: &Study, prepared: &[Prepared], runs_dir: &Path) -> StudyTable {
    let rows = prepared
        .iter()
        .map(|p| {
            let spec = &study.runs[p.index];
            let axes = study
                .axes
                .iter()
                .zip(&spec.values)
                .map(|(a, v)| {
                    if a.key == BASE_AXIS {
                        serde_json::Value::String(value_label(a, v))
                    } else {
                        serde_json::to_value(v).unwrap_or(serde_json::Value::Null)
                    }
                })
                .collect();
            let rec = read_record(&runs_dir.join(&p.folder))
                .filter(|r| r["case_hash"].as_str() == Some(p.hash.as_str()));
            match rec {
                Some(r) => StudyRow {
                    run: p.folder.clone(),
                    axes,
                    status: r["status"].as_str().unwrap_or("failed").to_string(),
                    exit_code: r["exit_code"].as_i64().map(|c| c as i32),
                    message: r["message"].as_str().unwrap_or("").to_string(),
                    values: study
                        .collect
                        .iter()
                        .map(|k| r["summary"].get(k).cloned().unwrap_or_default())
                        .collect(),
                },
                None => StudyRow {
                    run: p.folder.clone(),
                    axes,
                    status: "missing".into(),
                    exit_code: None,
                    message:
                        "no record of this run for this case (not run yet, or the study changed)"
                            .into(),
                    values: vec![serde_json::Value::Null; study.collect.len()],
                },
            }
        })
        .collect();
    StudyTable {
        study: study.name.clone(),
        axis_keys: study.axes.iter().map(|a| a.key.clone()).collect(),
        keys: study.collect.clone(),
        rows,
    }
}

fn report_table(table: &StudyTable, files: &[PathBuf], json: bool) {
    if json {
        println!(
            "{}",
            serde_json::to_string(table).expect("a table serialises")
        );
    } else {
        print!("{}", table.to_csv());
    }
    let names: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
    eprintln!("table: {}", names.join(", "));
    let count = |s: &str| table.rows.iter().filter(|r| r.status == s).count();
    eprintln!(
        "{} runs: {} completed, {} failed, {} interrupted, {} missing",
        table.rows.len(),
        count("completed"),
        count("failed"),
        count("interrupted"),
        count("missing")
    );
}

/// `softjet sweep merge STUDY.toml`: the table from the folders the shards filled.
pub fn merge(study_path: &Path, output: Option<PathBuf>, json: bool) -> Result<u8, SweepFailure> {
    let study = Study::load(study_path).map_err(|e| bad_input(e.into()))?;
    let prepared = prepare(&study)?;
    let dir = study_dir(&study, output);
    let runs_dir = dir.join(RUNS_DIR);
    if !runs_dir.is_dir() {
        return Err(bad_input(anyhow!(
            "{}: no runs folder; run the shards first (`softjet sweep {} --shard K/N`)",
            runs_dir.display(),
            study_path.display()
        )));
    }
    let table = build_table(&study, &prepared, &runs_dir);
    let files = table.write(&dir).map_err(|e| other(e.into()))?;
    report_table(&table, &files, json);
    let missing = table.rows.iter().filter(|r| r.status == "missing").count();
    if missing > 0 {
        eprintln!("error: {missing} runs have no record; run their shards again");
        return Ok(1);
    }
    Ok(if table.rows.iter().all(|r| r.status == "completed") {
        0
    } else {
        3
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_k_above_n_is_refused() {
        assert_eq!(parse_shard("2/4"), Ok((2, 4)));
        for bad in ["5/4", "0/4", "1/0", "x/2", "3"] {
            assert!(parse_shard(bad).is_err(), "{bad}");
        }
        assert!(parse_shard("5/4").unwrap_err().contains("between 1 and N"));
    }

    #[test]
    fn the_case_hash_is_fnv1a() {
        // Reference values of FNV-1a 64.
        assert_eq!(case_hash(""), "cbf29ce484222325");
        assert_eq!(case_hash("a"), "af63dc4c8601ec8c");
    }
}
