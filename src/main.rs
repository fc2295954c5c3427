//! The `softjet` command line: check and run case files, post-process results.
//!
//! Exit codes: 0 success, 2 bad input (case file, arguments), 3 solver failure, 1 anything else
//! (including a run interrupted by Ctrl-C). With `--json` exactly one JSON object goes to stdout
//! and everything else to stderr.

mod progress;
mod sweep;

use anyhow::Context;
use clap::{Parser, Subcommand};
use softjet_postproc as postproc;
use softjet_solver::analyses::shell_statics::{ShellCableModel, ShellStaticParams};
use softjet_solver::analyses::{self, RunOptions};
use softjet_solver::case::{
    self, CaseError, LoadError, LoadedCase, ModelKind, Override, RateReading,
};
use softjet_solver::lumped::LumpedModel;
use softjet_solver::output::{Status, Summary};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

#[derive(Parser)]
#[command(
    name = "softjet",
    version,
    about = "Solver for soft, cable-driven pulsed-jet underwater thrusters",
    long_about = "Solver for soft, cable-driven pulsed-jet underwater thrusters.\n\nCase files are \
                  TOML (docs/case-format.md); results are HDF5 (one result.h5 per run folder)."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Parse and validate a case; print the resolved case and derived quantities.
    Check {
        /// The case file (`-`: standard input).
        case: PathBuf,
        /// Override a value of the case, typed and checked like the file (repeatable):
        /// `--set nozzle.diameter=0.012`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Print one JSON object (derived quantities and the resolved case) instead.
        #[arg(long)]
        json: bool,
    },
    /// Run a swim case with the lumped and the ring model, each at both readings of the
    /// paper's rate (w = 2 f as its model section, w = 2π f as the experiments); side by side.
    Compare {
        /// The case file (its `model` key and rod speed are overridden; with an explicit
        /// `angular_velocity` both models run at it instead; `-`: standard input).
        case: PathBuf,
        /// Override a value of the case (repeatable): `--set nozzle.diameter=0.012`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output folder (default: runs/<case name>-compare/); the runs go to
        /// DIR/lumped-paper-rate, DIR/ring-2pif, DIR/ring-paper-rate and DIR/lumped-2pif (or
        /// DIR/lumped and DIR/ring), the comparison (table, figures) to DIR.
        #[arg(short, long, value_name = "DIR")]
        output: Option<PathBuf>,
        /// Print exactly one JSON object ({"lumped": summary, "ring": summary, "runs": [{label,
        /// model, rate_reading, angular_velocity_rad_per_s, folder, summary}, ...]}) on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Run a case; write DIR/result.h5 and DIR/summary.json, print the summary.
    Run {
        /// The case file (`-`: standard input).
        case: PathBuf,
        /// Override a value of the case, typed and checked like the file, recorded in the
        /// result (repeatable): `--set nozzle.diameter=0.012 --set time.end=4`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output folder (default: runs/<case name>/).
        #[arg(short, long, value_name = "DIR")]
        output: Option<PathBuf>,
        /// Print exactly one JSON object (the summary) on stdout; everything else on stderr.
        #[arg(long)]
        json: bool,
        /// Print where the wall time went (model stages, output), on stderr.
        #[arg(long)]
        timings: bool,
        /// Continue the run in folder RUN from its last checkpoint (RUN/checkpoint.bin,
        /// written every output.checkpoint_interval and at an interruption); the case must be
        /// the one the checkpoint was written for.
        #[arg(long, value_name = "RUN", conflicts_with = "output")]
        resume: Option<PathBuf>,
    },
    /// Run the cases of a study (docs/studies.md) in parallel, each in its own folder, and
    /// write the table (study.csv, study.json, study.h5). `softjet sweep merge STUDY` builds
    /// the table from the folders of sharded runs.
    #[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
    Sweep {
        #[command(subcommand)]
        action: Option<SweepAction>,
        /// The study file.
        #[arg(required = true)]
        study: Option<PathBuf>,
        /// Study folder (default: runs/<study name>/); the runs go to DIR/runs/<folder>/.
        #[arg(short, long, value_name = "DIR")]
        output: Option<PathBuf>,
        /// Runs at a time (default: the cores).
        #[arg(short, long, value_name = "N")]
        jobs: Option<usize>,
        /// Run only the K-th of N disjoint parts (1 <= K <= N), e.g. one Slurm array task.
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        /// Print the table as one JSON object on stdout.
        #[arg(long)]
        json: bool,
        /// Check the study and every run's case and list the runs; run nothing.
        #[arg(long)]
        dry_run: bool,
    },
    /// Figures, report.md and wall.xdmf from a result (or, with --compare, several overlaid;
    /// on a study folder, every collected key against every axis).
    Post {
        /// Run folders, result files (result.h5 / result.failed.h5) or study folders.
        #[arg(required = true, value_name = "RESULT")]
        results: Vec<PathBuf>,
        /// Overlay the results; write figures, summary.md/.csv and report.md into DIR.
        #[arg(long)]
        compare: bool,
        /// Also write RUN/timeseries.csv.
        #[arg(long)]
        csv: bool,
        /// Output folder of --compare (default: runs/compare/).
        #[arg(short, long, value_name = "DIR", requires = "compare")]
        output: Option<PathBuf>,
        /// Overlay measurements (CSV with `quantity (unit)` headers: `time (s),speed (mm/s)`
        /// or `rate (Hz),speed (mm/s)`; format in postproc/src/measured.rs) on every figure
        /// they fit. Repeatable.
        #[arg(long, value_name = "FILE.csv")]
        measured: Vec<PathBuf>,
    },
}

#[derive(Subcommand)]
enum SweepAction {
    /// Build the study's table from its run folders (after `--shard K/N` runs).
    Merge {
        /// The study file.
        study: PathBuf,
        /// Study folder (default: runs/<study name>/).
        #[arg(short, long, value_name = "DIR")]
        output: Option<PathBuf>,
        /// Print the table as one JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
}

/// An error with the exit code it maps to.
struct Failure {
    code: u8,
    error: anyhow::Error,
}

impl<E: Into<anyhow::Error>> From<E> for Failure {
    fn from(e: E) -> Self {
        Failure {
            code: 1,
            error: e.into(),
        }
    }
}

fn bad_input(error: impl Into<anyhow::Error>) -> Failure {
    Failure {
        code: 2,
        error: error.into(),
    }
}

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

fn main() -> ExitCode {
    // Behave like other command-line tools when stdout is closed early (`softjet check | head`):
    // end quietly on SIGPIPE instead of panicking on a failed print.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    // Sequential sparse factorisations unless asked (linalg::set_factorisation_threads).
    let threads = std::env::var("SOFTJET_FACTORISATION_THREADS")
        .ok()
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or(1);
    softjet_solver::linalg::set_factorisation_threads(threads);
    let result = match cli.command {
        Command::Check { case, set, json } => check(&case, &set, json),
        Command::Run {
            case,
            set,
            output,
            json,
            timings,
            resume,
        } => run(&case, &set, output, resume, json, timings),
        Command::Compare {
            case,
            set,
            output,
            json,
        } => compare(&case, &set, output, json),
        Command::Sweep {
            action,
            study,
            output,
            jobs,
            shard,
            json,
            dry_run,
        } => run_sweep(action, study, output, jobs, shard, json, dry_run),
        Command::Post {
            results,
            compare,
            csv,
            output,
            measured,
        } => post(&results, compare, csv, output, &measured),
    };
    match result {
        Ok(code) => code,
        Err(Failure { code, error }) => {
            if let Some(case_error) = error.downcast_ref::<CaseError>() {
                eprint!("{}", case_error.render());
            } else if let Some(load_error) = error.downcast_ref::<LoadError>() {
                eprint!("{}", load_error.render());
            } else {
                eprintln!("error: {}", chain_once(&error));
            }
            ExitCode::from(code)
        }
    }
}

/// The error and its causes, `: `-separated, each said once: a library error that already
/// quotes its source (many format the OS error into their message) is not followed by it again.
fn chain_once(error: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in error.chain() {
        let text = cause.to_string();
        if out.contains(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}

/// Reads (`-`: standard input) and validates a case with its `--set` overrides.
fn load(path: &Path, set: &[String]) -> Result<LoadedCase, Failure> {
    let overrides = set
        .iter()
        .map(|s| Override::parse_arg(s))
        .collect::<Result<Vec<_>, _>>()
        .map_err(bad_input)?;
    case::load_with_overrides(path, &overrides).map_err(|e| match e {
        LoadError::Case(_) | LoadError::Stdin(_) => bad_input(e),
    })
}

fn run_sweep(
    action: Option<SweepAction>,
    study: Option<PathBuf>,
    output: Option<PathBuf>,
    jobs: Option<usize>,
    shard: Option<String>,
    json: bool,
    dry_run: bool,
) -> Result<ExitCode, Failure> {
    let result = match action {
        Some(SweepAction::Merge {
            study,
            output,
            json,
        }) => sweep::merge(&study, output, json),
        None => {
            ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::Relaxed))
                .context("cannot install the Ctrl-C handler")?;
            let args = sweep::SweepArgs {
                study: study.expect("clap requires the study file"),
                output,
                jobs,
                shard,
                json,
                dry_run,
            };
            sweep::sweep(args, &INTERRUPTED, env!("SOFTJET_GIT_COMMIT"))
        }
    };
    match result {
        Ok(code) => Ok(ExitCode::from(code)),
        Err(sweep::SweepFailure { code, error }) => Err(Failure { code, error }),
    }
}

fn check(path: &Path, set: &[String], json: bool) -> Result<ExitCode, Failure> {
    let loaded = load(path, set)?;
    eprint!("{}", loaded.render_warnings());
    let derived = derived_quantities(&loaded)?;
    if json {
        let resolved: serde_json::Value = serde_json::to_value(&loaded.case)?;
        let out = serde_json::json!({ "valid": true, "derived": derived, "case": resolved });
        println!("{out}");
    } else {
        println!("# {} is valid.", path.display());
        let c = &loaded.case;
        println!(
            "# stroke ratio of the nominal {:.1} ml stroke: L/D = {:.1}",
            1e6 * c.body.max_expelled_volume,
            c.body.max_expelled_volume / c.nozzle.area_times_diameter()
        );
        println!("# {}", rod_speed_line(&c.actuation));
        println!("# Resolved case (every default filled in):\n");
        println!("{}", loaded.resolved_toml());
        println!("# Derived quantities");
        if let Some(map) = derived.as_object() {
            for (k, v) in map {
                println!("{k:<44} {v}");
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Where the rod speed w came from, with its value in rad/s and rpm (a resolved case).
fn rod_speed_line(a: &case::Actuation) -> String {
    let w = a.angular_velocity();
    let rpm = w * 60.0 / std::f64::consts::TAU;
    let source = match (a.rate_reading, a.pulsation_label_hz) {
        (Some(RateReading::PulseFrequency), Some(f)) => {
            format!("rate_reading \"pulse-frequency\": 2π × {f} Hz, one rod revolution per pulse")
        }
        (Some(RateReading::PaperModel), Some(f)) => format!(
            "rate_reading \"paper-model\": 2 × {f} Hz, the paper's model section as published"
        ),
        (None, Some(_)) => "angular_velocity, given explicitly".into(),
        _ => "angular_velocity, the default (no pulsation label)".into(),
    };
    let line = format!("rod speed w = {w:.4} rad/s ({rpm:.1} rpm), from {source}");
    if a.drive == Some(case::Drive::Motor) {
        let (w0, ts) = (
            a.motor_no_load_speed.unwrap_or(f64::NAN),
            a.motor_stall_torque.unwrap_or(f64::NAN),
        );
        format!(
            "{line}\n# drive = \"motor\": the gearmotor line (unloaded {w0:.3} rad/s = {:.0} rpm, stall \
             {ts:.4} N m) sets the rod speed; w above only sets the swim metrics' cycle",
            w0 * 60.0 / std::f64::consts::TAU
        )
    } else {
        line
    }
}

/// Quantities a user wants before running: stroke ratios, periods, the model's volume.
fn derived_quantities(loaded: &LoadedCase) -> Result<serde_json::Value, Failure> {
    use std::f64::consts::{PI, TAU};
    let c = &loaded.case;
    let (area, ad) = (c.nozzle.area(), c.nozzle.area_times_diameter());
    let w = c.actuation.angular_velocity();
    let mut out = serde_json::Map::new();
    let mut put = |k: &str, v: f64| {
        out.insert(k.to_string(), serde_json::json!(round_sig(v, 6)));
    };
    put("nozzle_area_m2", area);
    put("nozzle_area_times_diameter_m3", ad);
    put("nominal_stroke_ratio", c.body.max_expelled_volume / ad);
    put("nominal_stroke_volume_m3", c.body.max_expelled_volume);
    put("rod_angular_velocity_rad_per_s", w);
    put("rod_speed_rpm", w * 60.0 / TAU);
    put("rod_revolution_period_s", TAU / w);
    put("release_half_turn_s", PI / w);
    put("max_cable_contraction_m", 2.0 * c.actuation.rod_length);
    put("added_mass_kg", c.lumped_added_mass());
    if c.case.model == ModelKind::Lumped {
        let model = LumpedModel::new(c.lumped_params())
            .map_err(|e| bad_input(anyhow::anyhow!("lumped geometry: {}", e.message)))?;
        let (v, _) = model
            .expelled_volume(2.0 * c.actuation.rod_length)
            .map_err(|e| bad_input(anyhow::anyhow!("lumped geometry: {}", e.message)))?;
        put("lumped_full_stroke_volume_m3", v);
        put("lumped_full_stroke_ratio", v / ad);
        put("inflation_time_s", c.lumped.inflation_time);
    }
    if c.case.model == ModelKind::Shell {
        // The mesh the run will solve on, and its chamber at rest: cheap to build (no solve).
        let shell = ShellCableModel::try_new(&ShellStaticParams::from_case(c))
            .map_err(|e| bad_input(anyhow::anyhow!("shell: {e}")))?;
        let triads = softjet_solver::shell::NodalTriads::reference(&shell.structure);
        let rest = vec![0.0; shell.n_unknowns()];
        put("shell_reference_volume_m3", shell.volume(&triads, &rest));
        put("shell_sector_copies", shell.copies);
        for (key, n) in [
            ("shell_nodes", shell.mesh.n_nodes()),
            ("shell_elements", shell.mesh.n_elements()),
            ("shell_dofs", shell.n_unknowns()),
            (
                "shell_cable_nodes_per_patch",
                shell.cables.first().map_or(0, |c| c.attachment.len()),
            ),
        ] {
            out.insert(key.to_string(), serde_json::json!(n));
        }
    }
    out.insert(
        "rate_reading".to_string(),
        serde_json::json!(c.actuation.rate_reading.map(RateReading::as_str)),
    );
    Ok(serde_json::Value::Object(out))
}

fn round_sig(x: f64, digits: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(digits - 1 - x.abs().log10().floor() as i32);
    (x * scale).round() / scale
}

fn run(
    path: &Path,
    set: &[String],
    output: Option<PathBuf>,
    resume: Option<PathBuf>,
    json: bool,
    timings: bool,
) -> Result<ExitCode, Failure> {
    let loaded = load(path, set)?;
    eprint!("{}", loaded.render_warnings());
    let resuming = resume.is_some();
    let dir = resume
        .or(output)
        .unwrap_or_else(|| analyses::default_output_dir(Path::new("."), &loaded.case.case.name));
    ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::Relaxed))
        .context("cannot install the Ctrl-C handler")?;

    // A bar on a terminal; off one (a batch job's log) a plain line every 10 s or 10 %.
    let bar = std::cell::RefCell::new(progress::Display::detect().run(""));
    let options = RunOptions {
        output_dir: dir.clone(),
        git_commit: env!("SOFTJET_GIT_COMMIT").to_string(),
        interrupt: &INTERRUPTED,
        progress: Some(Box::new(|t: f64, end: f64| bar.borrow_mut().update(t, end))),
    };
    let report = if resuming {
        analyses::resume_case(&loaded, options)
    } else {
        analyses::run_case(&loaded, options)
    }
    .map_err(|e| match e {
        analyses::RunError::Setup(_) | analyses::RunError::Resume(_) => bad_input(e),
        other => Failure::from(other),
    })?;
    bar.into_inner().finish(report.summary.status.as_str());

    let summary_json = report.summary.to_json();
    write_summary(&dir, &report.summary)?;
    if timings {
        eprintln!("wall time by stage (s):");
        for (stage, seconds) in &report.summary.timings_s {
            eprintln!("  {stage:<24} {seconds:>10.4}");
        }
        eprintln!(
            "  {:<24} {:>10.4}",
            "total loop", report.summary.wall_time_s
        );
    }
    if json {
        println!("{summary_json}");
    } else {
        print_summary(&report.summary);
        println!("result: {}", report.result_path.display());
    }
    match report.summary.status {
        Status::Completed => Ok(ExitCode::SUCCESS),
        Status::Failed => {
            eprintln!(
                "error: the solver failed: {}\n(data up to the failure kept in {})",
                report.summary.message,
                report.result_path.display()
            );
            Ok(ExitCode::from(3))
        }
        Status::Interrupted | Status::Running => {
            eprintln!(
                "interrupted at t = {:.3} s; data so far kept in {}",
                report.summary.simulated_time_s,
                report.result_path.display()
            );
            Ok(ExitCode::from(1))
        }
    }
}

/// Writes the summary beside the result: `summary.json` for a completed run (an earlier
/// failure's `summary.failed.json` then no longer describes the folder and goes), else
/// `summary.failed.json`, so that a failed or interrupted run never replaces the summary of an
/// earlier completed one. Written to a temporary file and renamed: never half a summary.
fn write_summary(dir: &Path, summary: &Summary) -> Result<PathBuf, Failure> {
    let completed = summary.status == Status::Completed;
    let name = if completed {
        "summary.json"
    } else {
        "summary.failed.json"
    };
    let path = dir.join(name);
    let tmp = dir.join(format!("{name}.tmp"));
    std::fs::write(&tmp, format!("{:#}\n", summary.to_json()))
        .and_then(|()| std::fs::rename(&tmp, &path))
        .with_context(|| format!("cannot write {}", path.display()))?;
    if completed {
        let _ = std::fs::remove_file(dir.join("summary.failed.json"));
    }
    Ok(path)
}

fn post_failure(e: postproc::PostError) -> Failure {
    match e {
        postproc::PostError::Read(_) => bad_input(e),
        other => Failure::from(other),
    }
}

fn post(
    results: &[PathBuf],
    compare: bool,
    csv: bool,
    output: Option<PathBuf>,
    measured: &[PathBuf],
) -> Result<ExitCode, Failure> {
    // Every measured file is read before anything is drawn: a bad one is bad input.
    let measured = measured
        .iter()
        .map(|p| postproc::measured::read(p))
        .collect::<Result<Vec<_>, _>>()
        .map_err(bad_input)?;
    if compare {
        let out = output.unwrap_or_else(|| PathBuf::from("runs").join("compare"));
        let info =
            postproc::compare::compare_measured(results, &out, &measured).map_err(post_failure)?;
        for n in &info.notes {
            eprintln!("note: {n}");
        }
        println!(
            "{}",
            std::fs::read_to_string(&info.summary_md).unwrap_or_default()
        );
        println!(
            "{} figure files in {}; tables {} and {}; report {}",
            info.figures.len(),
            out.join(postproc::FIGURES_DIR).display(),
            info.summary_md.display(),
            info.summary_csv.display(),
            info.report.display()
        );
        return Ok(ExitCode::SUCCESS);
    }
    for path in results {
        if postproc::study::is_study_dir(path) {
            let info = postproc::study::post_study(path).map_err(post_failure)?;
            for n in &info.notes {
                eprintln!("note: {n}");
            }
            println!(
                "{}: {} figure files in {}",
                path.display(),
                info.figures.len(),
                path.join(postproc::FIGURES_DIR).display()
            );
            continue;
        }
        let info = postproc::post_measured(path, postproc::PostOptions { csv }, &measured)
            .map_err(post_failure)?;
        for n in &info.notes {
            eprintln!("note: {n}");
        }
        println!(
            "{}: {} figure files, report {}",
            info.result_path.display(),
            info.figures.len(),
            info.report.display()
        );
        if let Some(x) = &info.xdmf {
            println!("  ParaView: {}", x.display());
        }
        if let Some(c) = &info.csv {
            println!("  CSV: {}", c.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Both models on one case (`postproc::compare::run_comparison`): prints the side-by-side table
/// or one JSON object.
fn compare(
    path: &Path,
    set: &[String],
    output: Option<PathBuf>,
    json: bool,
) -> Result<ExitCode, Failure> {
    use postproc::compare::{self, ComparisonError};
    let loaded = load(path, set)?;
    let dir = output.unwrap_or_else(|| {
        analyses::default_output_dir(
            Path::new("."),
            &format!("{}-compare", loaded.case.case.name),
        )
    });
    ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::Relaxed))
        .context("cannot install the Ctrl-C handler")?;
    let options = compare::ComparisonOptions {
        output_dir: dir.clone(),
        git_commit: env!("SOFTJET_GIT_COMMIT").to_string(),
        interrupt: &INTERRUPTED,
        on_run: Some(Box::new(|run: &str| eprintln!("running {run} ..."))),
    };
    let c = compare::run_comparison(&loaded, options).map_err(|e| match e {
        ComparisonError::NotSwim { .. }
        | ComparisonError::Invalid { .. }
        | ComparisonError::Run(analyses::RunError::Setup(_)) => bad_input(e),
        ComparisonError::Incomplete { .. } => Failure {
            code: 3,
            error: e.into(),
        },
        ComparisonError::Post(p) => post_failure(p),
        ComparisonError::Run(other) => Failure::from(other),
    })?;
    if json {
        println!("{}", c.json);
    } else {
        println!("{}", c.table);
        println!(
            "figures (velocity histories and more) in {}; tables {} and {}",
            dir.join(postproc::FIGURES_DIR).display(),
            dir.join(compare::COMPARE_MD).display(),
            c.figures.summary_csv.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn print_summary(s: &Summary) {
    println!(
        "{} ({} model, {}): {} after {} steps, {:.3} s simulated in {:.3} s",
        s.case,
        s.model,
        s.analysis,
        s.status.as_str(),
        s.steps,
        s.simulated_time_s,
        s.wall_time_s
    );
    if let Some(w) = &s.swim {
        println!(
            "  mean speed (last-half cycles)   {:.4} m/s   ({:.1} mm/s)",
            w.mean_speed_m_per_s,
            1e3 * w.mean_speed_m_per_s
        );
        println!(
            "  final position                  {:.4} m",
            w.final_position_m
        );
        println!("  cycles                          {}", w.cycles);
        println!(
            "  expelled volume per cycle       {:.2} ml   (max {:.2} ml)",
            1e6 * w.expelled_volume_per_cycle_m3,
            1e6 * w.max_expelled_volume_m3
        );
        println!("  stroke ratio L/D                {:.2}", w.stroke_ratio);
        println!(
            "  thrust peak / mean              {:.4} N / {:.5} N",
            w.peak_thrust_n, w.mean_thrust_n
        );
        println!(
            "  mass balance error              {:.2e}",
            w.mass_balance_error
        );
        if let Some(e) = w.energy_balance_error {
            println!("  energy balance error            {e:.2e}");
        }
        if let Some(e) = w.energy_balance_error_ground {
            println!("  ... in the ground frame         {e:.2e}");
        }
    }
    if let Some(st) = &s.statics {
        let mm = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{:.3}", 1e3 * x))
                .collect::<Vec<_>>()
                .join(", ")
        };
        println!(
            "  enclosed area                   {:.4e} m²  ({:.4} of the undeformed {:.4e} m²)",
            st.enclosed_area_m2,
            st.enclosed_area_m2 / st.reference_area_m2,
            st.reference_area_m2
        );
        println!(
            "  expelled volume w_eff ΔA        {:.2} ml",
            1e6 * st.expelled_volume_m3
        );
        println!(
            "  attachment inward displacement  [{}] mm",
            mm(&st.attachment_inward_displacement_m)
        );
        println!(
            "  midway outward displacement     [{}] mm",
            mm(&st.midway_outward_displacement_m)
        );
        let t: Vec<String> = st
            .cable_tension_n
            .iter()
            .map(|t| format!("{t:.4}"))
            .collect();
        println!("  cable tension                   [{}] N", t.join(", "));
        println!("  Newton iterations               {}", st.newton_iterations);
    }
    if s.model == "shell" && s.analysis == "static" {
        if let (Some(v), Some(c)) = (
            s.extra.get("expelled_volume_m3").and_then(|v| v.as_f64()),
            s.extra.get("contraction_m").and_then(|v| v.as_f64()),
        ) {
            println!(
                "  expelled volume at c = {:.1} mm  {:.2} ml (no effective width; the paper \
                 estimates 100 ml at 28 mm)",
                1e3 * c,
                1e6 * v
            );
        }
    }
    for (k, v) in &s.extra {
        println!("  {:<33} {v}", k.replace('_', " "));
    }
}
