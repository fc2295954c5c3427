//! Running a case end to end: model from the case, the time loop with its callbacks (NaN check,
//! progress, interruption, samples, wall snapshots, the per-step record for the metrics), the
//! recorder and the summary.
//!
//! Every analysis is a [`Model`] run by [`drive`] through [`crate::time::Simulation`] and
//! streamed into the [`Recorder`] as it goes: the swims (lumped, coupled ring) with steps that
//! land on the output times ([`Sampling::Landed`]); the static sweep (one step per sweep point),
//! the dynamic wall, the prescribed volume and free inflation on their own time levels
//! ([`Sampling::OwnLevels`], `ring_runs`, [`prescribed_runs`]), which the driver leaves as they
//! are so that their results do not depend on the output settings' landing.
//!
//! Where the results go is the caller's choice: [`run_case`] writes the HDF5 result file (feature
//! `hdf5`), [`run_case_in_memory`] returns a [`MemoryRecorder`], and [`run_case_with`] takes
//! any [`Recorder`].

pub mod dynamic_wall;
pub mod free_inflation;
pub mod modal;
pub mod prescribed_volume;
pub mod shell_statics;
pub mod statics;

#[cfg(test)]
mod bordered_ring_tests;
pub mod checkpointing;
#[cfg(test)]
mod contact_tests;
pub mod prescribed_runs;
mod ring_runs;
mod shell_runs;
#[cfg(test)]
mod wall_tests;

#[cfg(feature = "hdf5")]
pub use checkpointing::resume_case;
pub use checkpointing::CheckpointPlan;
pub use dynamic_wall::{
    run_dynamic_wall, DynamicError, DynamicInfo, DynamicLoads, DynamicParams, DynamicResult,
    DynamicRun, DynamicSample, DynamicWallSolver, Snapshot, WallState,
};
pub use modal::{
    buckling_pressure, natural_modes, natural_modes_in_water, squared_natural_frequencies,
    BucklingError, BucklingInfo, BucklingParams,
};
pub use statics::{
    contraction_sweep, solve_static, ContractionSweep, StaticError, StaticInfo, StaticLoads,
    StaticParams, StaticSolution, StaticSolver,
};

use crate::case::{AnalysisKind, Case, LoadedCase, ModelKind, VolumeProgrammeKind};
use crate::coupled::CoupledModel;
use crate::lumped::{self, LumpedModel};
use crate::output::metrics::swim_metrics;
use crate::output::{
    MemoryRecorder, OutputError, Recorder, Status, StepRecord, Summary, SwimSummary,
};
use crate::time::{nan_check, Flow, Model, Outcome, Schedule, Simulation, SimulationError};
use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// How to run a case into its result folder ([`run_case`]).
pub struct RunOptions<'a> {
    /// Folder of the result file (created if missing).
    pub output_dir: PathBuf,
    /// `git describe` of the build.
    pub git_commit: String,
    /// Set from outside (Ctrl-C) to stop the run cleanly.
    pub interrupt: &'a AtomicBool,
    /// Called every step with (simulated time, end time).
    pub progress: Option<Box<dyn FnMut(f64, f64) + 'a>>,
}

/// How a run is steered, wherever its results go.
#[derive(Default)]
pub struct RunControl<'a> {
    /// Set from outside (Ctrl-C) to stop the run cleanly; `None`: never.
    pub interrupt: Option<&'a AtomicBool>,
    /// Called every step with (simulated time, end time).
    pub progress: Option<Box<dyn FnMut(f64, f64) + 'a>>,
    /// Where and how often to write checkpoints (`None`: never; models that cannot be
    /// checkpointed never write one).
    pub checkpoints: Option<CheckpointPlan>,
    /// The payload of a checkpoint to continue from ([`checkpointing`]): the recorder is
    /// resumed instead of begun, the model restored.
    pub resume: Option<Vec<u8>>,
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// The summary (also stored in the result file).
    pub summary: Summary,
    /// Where the result file ended up.
    pub result_path: PathBuf,
}

/// A run that could not produce a result file at all.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The output folder could not be made.
    #[error("cannot create output folder {}: {source}", path.display())]
    OutputDir {
        /// The folder.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Writing the result file failed.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The model could not be set up.
    #[error("cannot set up the model: {0}")]
    Setup(String),
    /// A run cannot be resumed from its folder's checkpoint (missing, damaged, written for
    /// another case, or an analysis that has no checkpoints).
    #[error("cannot resume: {0}")]
    Resume(String),
    /// A checkpoint could not be written.
    #[error(transparent)]
    Checkpoint(#[from] crate::output::CheckpointError),
}

/// Runs a validated case and writes `output_dir/result.h5` (or `result.failed.h5`).
#[cfg(feature = "hdf5")]
pub fn run_case(loaded: &LoadedCase, options: RunOptions<'_>) -> Result<RunReport, RunError> {
    let dir = &options.output_dir;
    create_output_dir(dir)?;
    let mut recorder = crate::output::Hdf5Recorder::new(dir, run_meta(loaded, &options.git_commit));
    let control = RunControl {
        interrupt: Some(options.interrupt),
        progress: options.progress,
        checkpoints: Some(CheckpointPlan {
            dir: dir.clone(),
            interval: loaded.case.output.checkpoint_interval,
        }),
        resume: None,
    };
    // A checkpoint left by an earlier run in this folder is not this run's.
    checkpointing::remove_checkpoint(dir)?;
    let summary = run_case_with(loaded, &mut recorder, control)?;
    let result_path = recorder
        .result_path()
        .expect("every analysis finishes its recorder")
        .to_path_buf();
    Ok(RunReport {
        summary,
        result_path,
    })
}

/// Runs a validated case without a file: the summary and every recorded series in memory.
pub fn run_case_in_memory(loaded: &LoadedCase) -> Result<(Summary, MemoryRecorder), RunError> {
    let mut recorder = MemoryRecorder::new();
    let summary = run_case_with(loaded, &mut recorder, RunControl::default())?;
    Ok((summary, recorder))
}

/// Runs a validated case into `recorder` and returns the summary (also handed to
/// [`Recorder::finish`]).
pub fn run_case_with(
    loaded: &LoadedCase,
    recorder: &mut dyn Recorder,
    control: RunControl<'_>,
) -> Result<Summary, RunError> {
    let case = &loaded.case;
    match (case.case.model, case.case.analysis) {
        (ModelKind::Ring, AnalysisKind::Static) => {
            return ring_runs::run_static(loaded, recorder, control)
        }
        (ModelKind::Ring, AnalysisKind::DynamicWall) => {
            return ring_runs::run_dynamic_wall(loaded, recorder, control)
        }
        (_, AnalysisKind::PrescribedVolume) => {
            return prescribed_runs::run(loaded, recorder, control)
        }
        (ModelKind::Ring, AnalysisKind::FreeInflation) => {
            return ring_runs::run_free_inflation(loaded, recorder, control)
        }
        (ModelKind::Shell, AnalysisKind::Static) => {
            return shell_runs::run_static(loaded, recorder, control)
        }
        (ModelKind::Shell, AnalysisKind::Compliance) => {
            return shell_runs::run_compliance(loaded, recorder, control)
        }
        (ModelKind::Shell, _) => {
            return Err(RunError::Setup(format!(
                "analysis \"{}\" is not available for the shell model",
                case.case.analysis.as_str()
            )))
        }
        _ => {}
    }
    let (period, ad) = (swim_cycle_period(case), case.nozzle.area_times_diameter());
    match case.case.model {
        ModelKind::Lumped => {
            let params = case.lumped_params();
            let model = LumpedModel::new(params).map_err(|e| RunError::Setup(e.message))?;
            let reference = lumped::reference_outline(&model);
            run_model(
                loaded,
                model,
                Some(&reference),
                recorder,
                control,
                |_, h| SwimSummary::from_metrics(&swim_metrics(h, period, ad)),
            )
        }
        ModelKind::Shell => unreachable!("every shell analysis returned above"),
        ModelKind::Ring => {
            let model = CoupledModel::try_new(case.coupled_params())
                .map_err(|e| RunError::Setup(e.to_string()))?;
            let mut reference = Vec::new();
            model.outline_into(&mut reference);
            run_model(
                loaded,
                model,
                Some(&reference),
                recorder,
                control,
                |m, h| {
                    let metrics = swim_metrics(h, period, ad);
                    let mut swim = SwimSummary::from_metrics(&metrics).with_refill_split(&metrics);
                    // The coupled model's own balances, their largest over the run: the flow
                    // counters against the chamber volume (mass, round-off), the volume
                    // constraint (Newton's tolerance) and the energy ledger in both frames
                    // (docs/physics.md §6.5).
                    let info = m.info();
                    swim.mass_balance_error = info.max_relative_mass_balance_error;
                    swim.volume_constraint_error = Some(info.max_relative_volume_constraint_error);
                    swim.energy_balance_error = Some(info.max_relative_energy_balance_error);
                    swim.energy_balance_error_ground =
                        Some(info.max_relative_energy_balance_error_ground);
                    swim.contact = Some(m.contact_summary());
                    swim
                },
            )
        }
    }
}

/// The period of the swim cycles of `case` (s): the rod revolution 2π/w, or the prescribed
/// sinusoid's own period. The cycles of the swim metrics are k times this from t = 0, in the
/// summary and in `softjet post` alike.
pub fn swim_cycle_period(case: &Case) -> f64 {
    let p = &case.prescribed_volume;
    match (case.case.analysis, p.programme) {
        (AnalysisKind::PrescribedVolume, Some(VolumeProgrammeKind::Sinusoid)) => p
            .period
            .unwrap_or_else(|| case.actuation.revolution_period()),
        _ => case.actuation.revolution_period(),
    }
}

/// Runs a time-stepped `model` of `loaded` (its `[time]` and `[output]` settings) into
/// `recorder`: samples every `output.interval`, wall snapshots every `output.snapshot_interval`
/// when `reference_outline` is given, and `swim` turns the model and its per-step records into
/// the swim keys of the summary.
pub fn run_model<M: Model>(
    loaded: &LoadedCase,
    model: M,
    reference_outline: Option<&[[f64; 2]]>,
    recorder: &mut dyn Recorder,
    control: RunControl<'_>,
    swim: impl Fn(&M, &[StepRecord]) -> SwimSummary,
) -> Result<Summary, RunError> {
    let sampling = Sampling::Landed {
        end: loaded.case.time.end,
        interval: loaded.case.output.interval,
        snapshot_interval: loaded.case.output.snapshot_interval,
    };
    drive(
        loaded,
        model,
        reference_outline,
        recorder,
        control,
        sampling,
        |_| false,
        |m, h, summary| summary.swim = (h.len() >= 2).then(|| swim(m, h)),
    )
}

/// The step a model under [`Sampling::OwnLevels`] is asked for must be its own next step
/// (`own`, what its `max_step` returned): asserts it, naming the model (`what`).
pub(crate) fn assert_own_level(what: &str, dt: f64, own: f64) {
    assert!(
        (dt - own).abs() <= 1e-9 * own,
        "{what} keeps its own time levels: asked for a step of {dt} s, not {own} s"
    );
}

/// How the driver times a model's samples and wall snapshots ([`drive`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sampling {
    /// Steps land on `end` (the stop time), on every multiple of `interval` (a sample) and of
    /// `snapshot_interval` (a wall snapshot, when the run has a reference outline): for models
    /// that take whatever step the driver gives them (the swims).
    Landed {
        /// Stop time, s.
        end: f64,
        /// Time between samples, s.
        interval: f64,
        /// Time between wall snapshots, s.
        snapshot_interval: f64,
    },
    /// The model keeps its own time levels (a fixed grid, an error-controlled step, sweep
    /// points), and they must not change: the driver has no stop time (landing on it would
    /// split the last two steps) and takes the model's `max_step` as it is; the run ends when
    /// the model is finished. Every step is offered to the output, which stores the first
    /// sample at or after each multiple of `interval` (every sample for `None`) and the run's
    /// last; a wall snapshot at the start and every `snapshot_every` steps (0: the start only).
    OwnLevels {
        /// The nominal end, for the progress report only (the model's time unit).
        end: f64,
        /// Time between stored samples (`None`: every step).
        interval: Option<f64>,
        /// Steps between wall snapshots (0: only the one at the start).
        snapshot_every: usize,
    },
}

/// Runs `model` through [`Simulation`] into `recorder`, whatever the analysis: NaN check, the
/// per-step record, progress and interruption on every step, samples and snapshots as
/// `sampling` says, streamed into the recorder as they are taken. `finished` ends an
/// [`Sampling::OwnLevels`] run (by [`Flow::Stop`]); `finish` adds the analysis's own keys to the
/// summary (it sees the model as the run left it, also after a failure, and may rewrite the
/// base keys), which is then handed to [`Recorder::finish`]. A run that fails keeps what it
/// recorded so far, with status `failed` and the error as its message.
#[allow(clippy::too_many_arguments)]
pub fn drive<M: Model>(
    loaded: &LoadedCase,
    model: M,
    reference_outline: Option<&[[f64; 2]]>,
    recorder: &mut dyn Recorder,
    control: RunControl<'_>,
    sampling: Sampling,
    finished: impl Fn(&M) -> bool,
    finish: impl FnOnce(&M, &[StepRecord], &mut Summary),
) -> Result<Summary, RunError> {
    let case = &loaded.case;
    let mut model = model;
    let channels = model.channels();
    let mut history =
        Vec::<StepRecord>::with_capacity((case.time.end / case.time.step) as usize + 2);
    // Rows (samples, wall snapshots) recorded so far and steps taken: a resumed run starts
    // from its checkpoint's.
    let (mut rows0, mut snapshot_rows0, mut steps0) = (0, 0, None);
    let mut log = None;
    match &control.resume {
        Some(payload) => {
            let dir = control
                .checkpoints
                .as_ref()
                .map(|p| p.dir.clone())
                .ok_or_else(|| {
                    RunError::Resume("a resumed run needs its folder (a checkpoint plan)".into())
                })?;
            let point = checkpointing::restore(loaded, &dir, payload, &mut model)?;
            recorder.resume(
                &channels,
                reference_outline,
                point.rows,
                point.snapshot_rows,
            )?;
            (rows0, snapshot_rows0, steps0) = (point.rows, point.snapshot_rows, Some(point.steps));
            history = point.history;
            log = Some(point.log);
        }
        None => {
            match model.surface_mesh() {
                Some(mesh) => recorder.begin_surface(&channels, &mesh)?,
                None => recorder.begin(&channels, reference_outline)?,
            }
            if let Some(plan) = &control.checkpoints {
                log = Some(checkpointing::StepLog::fresh(&plan.dir)?);
            }
        }
    }
    let log = RefCell::new(log);
    let rows = std::cell::Cell::new(rows0);
    let snapshot_rows = std::cell::Cell::new(snapshot_rows0);
    let checkpoints = control.checkpoints.filter(|_| model.checkpoint().is_some());
    let writer = RefCell::new(recorder);
    let history = RefCell::new(history);
    let (stop_time, end) = match sampling {
        Sampling::Landed { end, .. } => (end, end),
        Sampling::OwnLevels { end, .. } => (f64::INFINITY, end),
    };
    let never = AtomicBool::new(false);
    let interrupt = control.interrupt.unwrap_or(&never);
    let mut progress = control.progress;
    let write_error = |e: OutputError| SimulationError::Callback(e.to_string());

    let mut sim = Simulation::new(model, stop_time);
    if let Some(steps) = steps0 {
        sim.resume_after(steps);
    }
    sim.add_callback("nan_check", Schedule::EveryStep, nan_check());
    sim.add_callback("record_and_progress", Schedule::EveryStep, |m: &M, _| {
        history.borrow_mut().push(m.step_record());
        if let Some(p) = progress.as_mut() {
            p(m.time(), end);
        }
        Ok(if interrupt.load(Ordering::Relaxed) {
            Flow::Interrupt("interrupted by the user".into())
        } else {
            Flow::Continue
        })
    });
    let writer_ref = &writer;
    // The driver step after which the last sample was stored.
    let last_row = std::cell::Cell::new(None::<usize>);
    let last_row_ref = &last_row;
    let (rows_ref, snapshot_rows_ref, history_ref, log_ref) =
        (&rows, &snapshot_rows, &history, &log);
    let mut sample = Vec::new();
    let has_channels = !channels.is_empty();
    let mut append = move |m: &M, steps: usize| {
        if !has_channels {
            // Nothing to store (a static analysis without a sweep): no `/time` rows either.
            return Ok(());
        }
        sample.clear();
        m.record_into(&mut sample);
        last_row_ref.set(Some(steps));
        rows_ref.set(rows_ref.get() + 1);
        writer_ref
            .borrow_mut()
            .append(m.time(), &sample)
            .map_err(write_error)
    };
    let mut nodes = Vec::new();
    let mut snapshot = move |m: &M| {
        nodes.clear();
        m.outline_into(&mut nodes);
        snapshot_rows_ref.set(snapshot_rows_ref.get() + 1);
        writer_ref
            .borrow_mut()
            .append_snapshot(m.time(), &nodes)
            .map_err(write_error)
    };
    match sampling {
        Sampling::Landed {
            interval,
            snapshot_interval,
            ..
        } => {
            sim.add_callback(
                "output",
                Schedule::TimeInterval(interval),
                move |m: &M, steps| append(m, steps).map(|()| Flow::Continue),
            );
            if reference_outline.is_some() {
                sim.add_callback(
                    "output",
                    Schedule::TimeInterval(snapshot_interval),
                    move |m: &M, _| snapshot(m).map(|()| Flow::Continue),
                );
            }
        }
        Sampling::OwnLevels {
            interval,
            snapshot_every,
            ..
        } => {
            let mut thinning = interval.map(OutputThinning::new);
            sim.add_callback("output", Schedule::EveryStep, move |m: &M, steps| {
                if thinning.as_mut().is_none_or(|t| t.keep(m.time())) {
                    append(m, steps)?;
                }
                let due = if snapshot_every == 0 {
                    steps == 0
                } else {
                    steps % snapshot_every == 0
                };
                if reference_outline.is_some() && due {
                    snapshot(m)?;
                }
                Ok(Flow::Continue)
            });
            sim.add_callback("finished", Schedule::EveryStep, move |m: &M, _| {
                Ok(if finished(m) {
                    Flow::Stop
                } else {
                    Flow::Continue
                })
            });
        }
    }
    if let Some(plan) = &checkpoints {
        // Last among the callbacks, so that it sees the rows of this time already recorded.
        let interval = plan.interval;
        let mut next = checkpointing::next_checkpoint_time(sim.model.time(), interval);
        sim.add_callback("checkpoint", Schedule::EveryStep, move |m: &M, steps| {
            if m.time() < next - 1e-9 * interval {
                return Ok(Flow::Continue);
            }
            next = checkpointing::next_checkpoint_time(m.time(), interval);
            writer_ref.borrow_mut().flush().map_err(write_error)?;
            let point = checkpointing::RunPoint {
                steps,
                rows: rows_ref.get(),
                snapshot_rows: snapshot_rows_ref.get(),
            };
            let mut log = log_ref.borrow_mut();
            let log = log.as_mut().expect("a checkpointed run has its step log");
            checkpointing::write(plan, loaded, point, &history_ref.borrow(), log, m)
                .map_err(|e| SimulationError::Callback(e.to_string()))?;
            Ok(Flow::Continue)
        });
    }
    let loop_start = std::time::Instant::now();
    let mut result = sim.run();
    // A failed run's loop took time too (the summary said NaN).
    let failed_loop_time = loop_start.elapsed().as_secs_f64();
    if let (Ok(info), Sampling::OwnLevels { .. }) = (&result, sampling) {
        // The run's last sample, when the thinning passed it over.
        if !channels.is_empty() && last_row.get() != Some(info.steps) {
            let mut sample = Vec::new();
            sim.model.record_into(&mut sample);
            if let Err(e) = writer.borrow_mut().append(sim.model.time(), &sample) {
                result = Err(write_error(e));
            }
        }
    }
    let simulated_time = sim.model.time();
    let timings = match &result {
        Ok(info) => info.timings.clone(),
        Err(_) => sim.timings(),
    };
    let model = sim.into_model();

    let history = history.into_inner();
    let (status, message, steps, wall_time) = match &result {
        Ok(info) => match &info.outcome {
            Outcome::Completed => (Status::Completed, String::new(), info.steps, info.wall_time),
            Outcome::Interrupted(reason) => (
                Status::Interrupted,
                reason.clone(),
                info.steps,
                info.wall_time,
            ),
        },
        Err(e) => (
            Status::Failed,
            e.to_string(),
            history.len().saturating_sub(1),
            failed_loop_time,
        ),
    };
    let mut summary = base_summary(loaded, status, message, simulated_time, wall_time, steps);
    let counts = model.solver_counts();
    if !counts.is_empty() {
        let counts: serde_json::Map<String, serde_json::Value> = counts
            .into_iter()
            .map(|(k, v)| (k.to_string(), serde_json::json!(v)))
            .collect();
        summary
            .extra
            .insert("solver".to_string(), serde_json::Value::Object(counts));
    }
    summary.timings_s = timings.into_iter().collect();
    finish(&model, &history, &mut summary);
    let message = summary.message.clone();
    writer
        .into_inner()
        .finish(summary.status, &message, &summary)?;
    if let Some(plan) = &checkpoints {
        match summary.status {
            // The state at the interruption, to continue from exactly there.
            Status::Interrupted => {
                let point = checkpointing::RunPoint {
                    steps,
                    rows: rows.get(),
                    snapshot_rows: snapshot_rows.get(),
                };
                let mut log = log.into_inner();
                let log = log.as_mut().expect("a checkpointed run has its step log");
                checkpointing::write(plan, loaded, point, &history, log, &model)?;
            }
            // Nothing is left to continue.
            Status::Completed => checkpointing::remove_checkpoint(&plan.dir)?,
            // The last periodic checkpoint stays: the state before the failure.
            Status::Failed | Status::Running => {}
        }
    }
    Ok(summary)
}

/// The run of an analysis whose model could not be built although the case is valid (its
/// setup solves, as the static analysis's own load case): the result file holds the status
/// `failed`, `message` and the keys every analysis has.
fn failed_at_setup(
    loaded: &LoadedCase,
    recorder: &mut dyn Recorder,
    reference_outline: Option<&[[f64; 2]]>,
    message: String,
    extra: impl FnOnce(&mut Summary),
) -> Result<Summary, RunError> {
    recorder.begin(&[], reference_outline)?;
    let mut summary = base_summary(loaded, Status::Failed, message.clone(), 0.0, f64::NAN, 0);
    extra(&mut summary);
    recorder.finish(Status::Failed, &message, &summary)?;
    Ok(summary)
}

/// Which samples of a run whose model keeps its own time levels to store: the first at or
/// after each multiple of the output interval (the drivers' steps may be cut, so counting steps
/// would not do); the run's last is added when the run ends.
struct OutputThinning {
    interval: f64,
    next: f64,
}

impl OutputThinning {
    fn new(interval: f64) -> Self {
        OutputThinning {
            interval,
            next: 0.0,
        }
    }

    /// Whether to store the sample at `time`.
    fn keep(&mut self, time: f64) -> bool {
        if time < self.next - 1e-9 * self.interval {
            return false;
        }
        self.next = ((time / self.interval + 1e-9).floor() + 1.0) * self.interval;
        true
    }
}

/// The result file's identification of a run.
#[cfg(feature = "hdf5")]
fn run_meta(loaded: &LoadedCase, git_commit: &str) -> crate::output::RunMeta {
    let case = &loaded.case;
    crate::output::RunMeta {
        case_name: case.case.name.clone(),
        model: case.case.model.as_str().into(),
        analysis: case.case.analysis.as_str().into(),
        softjet_version: env!("CARGO_PKG_VERSION").into(),
        git_commit: git_commit.to_string(),
        case_toml: loaded.text.clone(),
        resolved_toml: loaded.resolved_toml(),
        overrides: loaded.overrides.clone(),
    }
}

#[cfg(feature = "hdf5")]
fn create_output_dir(dir: &Path) -> Result<(), RunError> {
    std::fs::create_dir_all(dir).map_err(|source| RunError::OutputDir {
        path: dir.to_path_buf(),
        source,
    })
}

/// A summary with the keys every analysis has; the analysis adds its own.
fn base_summary(
    loaded: &LoadedCase,
    status: Status,
    message: String,
    simulated_time: f64,
    wall_time: f64,
    steps: usize,
) -> Summary {
    let case = &loaded.case;
    let mut extra = std::collections::BTreeMap::new();
    if !loaded.overrides.is_empty() {
        // Provenance: the `--set` overrides (or a study's axis values) this run was made with.
        extra.insert("overrides".to_string(), serde_json::json!(loaded.overrides));
    }
    Summary {
        case: case.case.name.clone(),
        model: case.case.model.as_str().into(),
        analysis: case.case.analysis.as_str().into(),
        status,
        message,
        simulated_time_s: simulated_time,
        wall_time_s: wall_time,
        steps,
        swim: None,
        statics: None,
        extra,
        timings_s: Default::default(),
    }
}

/// The default output folder of a case: `runs/<case name>` under `base`.
pub fn default_output_dir(base: &Path, case_name: &str) -> PathBuf {
    base.join("runs").join(case_name)
}

/// Runs the lumped swim of `case` in memory (no result file) and returns its swim metrics:
/// for studies and tests that sweep parameters.
pub fn lumped_swim_metrics(
    case: &crate::case::Case,
) -> Result<crate::output::metrics::SwimMetrics, crate::time::SimulationError> {
    let model = LumpedModel::new(case.lumped_params()).map_err(|source| {
        crate::time::SimulationError::Step {
            time: 0.0,
            steps: 0,
            source,
        }
    })?;
    let mut history = Vec::with_capacity((case.time.end / case.time.step) as usize + 2);
    let mut sim = Simulation::new(model, case.time.end);
    sim.add_callback("nan_check", Schedule::EveryStep, nan_check());
    sim.add_callback("record", Schedule::EveryStep, |m: &LumpedModel, _| {
        history.push(m.step_record());
        Ok(Flow::Continue)
    });
    sim.run()?;
    drop(sim);
    Ok(swim_metrics(
        &history,
        case.actuation.revolution_period(),
        case.nozzle.area_times_diameter(),
    ))
}

#[cfg(test)]
mod run_tests {
    use super::*;

    fn shortened(rel: &str, end: f64) -> LoadedCase {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel);
        let mut loaded = crate::case::load(&path).expect("bundled cases are valid");
        loaded.case.time.end = end;
        loaded
    }

    #[test]
    fn a_case_runs_in_memory_with_its_series_and_the_same_metrics_as_the_study_path() {
        // 6 s: three cycles of 1.67 s, the third one in the last half.
        let loaded = shortened("cases/serchi2013/test1.toml", 6.0);
        let (summary, rec) = run_case_in_memory(&loaded).unwrap();
        assert_eq!(summary.status, Status::Completed);
        assert_eq!(rec.status, Some(Status::Completed));
        assert_eq!(
            rec.summary.as_ref().map(Summary::to_json),
            Some(summary.to_json())
        );
        // Samples every output.interval (10 ms) from t = 0 to the end, every channel filled.
        assert_eq!(rec.time.len(), 601);
        for s in &rec.series {
            assert_eq!(
                s.values.len(),
                s.channel.width * rec.time.len(),
                "{}",
                s.channel.path
            );
        }
        let x = rec.scalar("body/position").unwrap();
        let swim = summary.swim.unwrap();
        assert_eq!(x[x.len() - 1], swim.final_position_m);
        assert!(!rec.snapshots.is_empty() && rec.reference_outline.is_some());
        // The study path has no output callback, so its steps do not land on output times: the
        // last bits differ, nothing more.
        let study = lumped_swim_metrics(&loaded.case).unwrap().mean_speed;
        let rel = (study - swim.mean_speed_m_per_s).abs() / study.abs();
        assert!(rel < 1e-12, "{study} against {}", swim.mean_speed_m_per_s);
    }

    #[test]
    fn a_static_sweep_streams_its_points_as_series() {
        let loaded = shortened("cases/verification/ring-static-sweep.toml", 0.0);
        let (summary, rec) = run_case_in_memory(&loaded).unwrap();
        assert_eq!(summary.status, Status::Completed, "{}", summary.message);
        // One sample per sweep point, its "time" the point index.
        let expected: Vec<f64> = (0..=14).map(f64::from).collect();
        assert_eq!(rec.time, expected);
        let c = rec.series("static/contraction").unwrap();
        assert_eq!(c.channel.units, "m");
        assert_eq!(c.values[14], 0.028);
        assert_eq!(rec.series("static/cable_tension").unwrap().channel.width, 4);
        assert_eq!(rec.snapshots.len(), 1);
        assert_eq!(summary.simulated_time_s, 0.0);
    }

    /// A ring swim's summary reports both frames' energy balance errors as their largest over
    /// the run after the first 0.1 s (at least every sampled value there, and the final one),
    /// and free inflation's summary and series carry them too.
    #[test]
    fn ring_summaries_report_the_largest_energy_balance_errors_of_both_frames() {
        let mut swim = shortened("cases/serchi2013/test1-ring.toml", 0.6);
        swim.case.wall.elements = 16;
        let (summary, rec) = run_case_in_memory(&swim).unwrap();
        assert_eq!(summary.status, Status::Completed, "{}", summary.message);
        let s = summary.swim.as_ref().unwrap();
        let keys = [
            ("energy/balance_error", s.energy_balance_error.unwrap()),
            (
                "energy/balance_error_ground",
                s.energy_balance_error_ground.unwrap(),
            ),
        ];
        for (path, reported) in keys {
            let values = rec.scalar(path).unwrap();
            let sampled = rec
                .time
                .iter()
                .zip(values)
                .filter(|(t, _)| **t > 0.1)
                .fold(0.0_f64, |m, (_, v)| m.max(*v));
            let last = values[values.len() - 1];
            println!("{path}: summary {reported:.3e}, sampled max {sampled:.3e}, final {last:.3e}");
            assert!(
                reported >= sampled && reported >= last && sampled > 0.0,
                "{path}"
            );
            assert!(reported < 1e-2, "{path}: {reported:.3e}");
        }
        let json = summary.to_json();
        assert!(json["energy_balance_error_ground"].is_number());

        let free = own_level_cases().pop().unwrap().1;
        let (summary, rec) = run_case_in_memory(&free).unwrap();
        assert_eq!(summary.status, Status::Completed, "{}", summary.message);
        for key in ["energy_balance_error", "energy_balance_error_ground"] {
            let e = summary.extra[key].as_f64().unwrap();
            println!("free inflation {key}: {e:.3e}");
            assert!(e > 0.0 && e < 1e-2, "{key}: {e}");
        }
        // Its time series: the release and the refill are in them.
        let expelled = rec.scalar("chamber/expelled_volume").unwrap();
        let peak = expelled.iter().fold(0.0_f64, |m, v| m.max(*v));
        assert!(peak > 50e-6, "peak expelled {peak:.3e}");
        assert!(expelled[expelled.len() - 1] < 0.05 * peak);
        assert!(rec.time.len() > 20);
        for path in ["body/velocity", "valve/flow_rate", "energy/kinetic_ground"] {
            assert!(rec.scalar(path).is_some(), "free inflation lacks {path}");
        }
    }

    /// Every bundled case with a mass balance (the swims, the prescribed volume, free
    /// inflation), shortened to 3 s (free inflation as it is): the volume ledger closes to
    /// round-off, ≤ 1e-12 of the largest expelled volume.
    #[test]
    fn every_bundled_case_balances_its_mass_to_round_off() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases");
        let mut paths = Vec::new();
        let mut stack = vec![root];
        while let Some(dir) = stack.pop() {
            for entry in std::fs::read_dir(dir).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    // Study files (`softjet sweep`) are not cases.
                    if !path.ends_with("studies") {
                        stack.push(path);
                    }
                } else if path.extension().is_some_and(|e| e == "toml") {
                    paths.push(path);
                }
            }
        }
        paths.sort();
        let mut checked = 0;
        for path in paths {
            let mut loaded = crate::case::load(&path).unwrap();
            let analysis = loaded.case.case.analysis;
            if !matches!(
                analysis,
                AnalysisKind::Swim | AnalysisKind::PrescribedVolume | AnalysisKind::FreeInflation
            ) {
                continue;
            }
            if analysis != AnalysisKind::FreeInflation {
                loaded.case.time.end = loaded.case.time.end.min(3.0);
            }
            let (summary, _) = run_case_in_memory(&loaded).unwrap();
            let name = path.display();
            assert_eq!(
                summary.status,
                Status::Completed,
                "{name}: {}",
                summary.message
            );
            let (mass, constraint) = match &summary.swim {
                Some(s) => (s.mass_balance_error, s.volume_constraint_error),
                None => (
                    summary.extra["mass_balance_error"].as_f64().unwrap(),
                    summary.extra["volume_constraint_error"].as_f64(),
                ),
            };
            println!("{name}: mass balance {mass:.2e}, volume constraint {constraint:?}");
            assert!(mass <= 1e-12, "{name}: mass balance error {mass:.3e}");
            checked += 1;
        }
        assert!(checked >= 20, "{checked} cases");
    }

    /// The bundled cases of the four analyses that keep their own time levels, shortened.
    fn own_level_cases() -> Vec<(&'static str, LoadedCase)> {
        let dynamic = shortened("cases/verification/ring-dynamic-release.toml", 0.3);
        let prescribed = shortened("cases/examples/prescribed-volume-test1.toml", 3.0);
        let static_sweep = shortened("cases/verification/ring-static-sweep.toml", 0.0);
        let free = crate::case::load(
            &Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../cases/verification/ring-free-inflation.toml"),
        )
        .unwrap();
        vec![
            ("static", static_sweep),
            ("dynamic-wall", dynamic),
            ("prescribed-volume", prescribed),
            ("free-inflation", free),
        ]
    }

    /// Every series holds a whole row per sample, at increasing times.
    fn assert_whole_rows(name: &str, rec: &MemoryRecorder) {
        assert!(rec.time.windows(2).all(|w| w[0] < w[1]), "{name}: times");
        for s in &rec.series {
            assert_eq!(
                s.values.len(),
                s.channel.width * rec.time.len(),
                "{name}: {}",
                s.channel.path
            );
        }
    }

    /// `loaded` run in memory, interrupted (as by Ctrl-C) once the progress reaches `at`.
    fn interrupted_at(loaded: &LoadedCase, at: f64) -> (Summary, MemoryRecorder) {
        let flag = AtomicBool::new(false);
        let mut rec = MemoryRecorder::new();
        let control = RunControl {
            interrupt: Some(&flag),
            progress: Some(Box::new(|t, _| {
                if t >= at {
                    flag.store(true, Ordering::Relaxed);
                }
            })),
            ..RunControl::default()
        };
        let summary = run_case_with(loaded, &mut rec, control).unwrap();
        (summary, rec)
    }

    /// Static sweep, dynamic wall, prescribed volume and free inflation run through the driver:
    /// interrupted half-way, each keeps the samples it took, the very rows of the whole run (the
    /// last one is the state at the interruption), and says so in its status.
    #[test]
    fn an_interrupted_analysis_keeps_the_rows_of_the_whole_run_so_far() {
        for (name, loaded) in own_level_cases() {
            let (whole, full) = run_case_in_memory(&loaded).unwrap();
            assert_eq!(whole.status, Status::Completed, "{name}: {}", whole.message);
            assert_whole_rows(name, &full);
            let at = 0.4 * full.time[full.time.len() - 1];
            let (summary, rec) = interrupted_at(&loaded, at);
            assert_eq!(summary.status, Status::Interrupted, "{name}");
            assert_eq!(rec.status, Some(Status::Interrupted), "{name}");
            assert_eq!(summary.message, "interrupted by the user", "{name}");
            assert_whole_rows(name, &rec);
            let n = rec.time.len();
            assert!(n >= 2 && n < full.time.len(), "{name}: {n} rows");
            assert!(rec.time[n - 1] >= at, "{name}");
            assert_eq!(rec.time[..n - 1], full.time[..n - 1], "{name}");
            for (s, f) in rec.series.iter().zip(&full.series) {
                let k = s.channel.width * (n - 1);
                assert_eq!(s.values[..k], f.values[..k], "{name}: {}", s.channel.path);
            }
        }
    }

    /// A run that fails mid-way keeps its samples so far and says `failed` with the error.
    #[test]
    fn a_failed_analysis_keeps_its_rows_so_far() {
        // The wall pulled 60 mm in: it touches itself a quarter of a second in.
        let mut dynamic = shortened("cases/verification/ring-dynamic-release.toml", 0.4);
        dynamic.case.dynamic_wall.contraction = Some(0.06);
        // 50 ms after release is far too short for 99 % recovery.
        let mut free = own_level_cases().pop().unwrap().1;
        free.case.time.end = 0.05;
        for (name, loaded, error) in [
            ("dynamic-wall", dynamic, "touches itself"),
            ("free-inflation", free, "99 % recovery not reached"),
        ] {
            let (summary, rec) = run_case_in_memory(&loaded).unwrap();
            assert_eq!(summary.status, Status::Failed, "{name}");
            assert_eq!(rec.status, Some(Status::Failed), "{name}");
            assert!(
                summary.message.contains(error),
                "{name}: {}",
                summary.message
            );
            assert_whole_rows(name, &rec);
            assert!(rec.time.len() > 10, "{name}: {} rows", rec.time.len());
            assert!(rec.time[rec.time.len() - 1] > 0.2, "{name}");
        }
        // The static analysis solves the case's own load at setup: no sweep point is computed
        // when that fails.
        let mut statics = shortened("cases/verification/ring-static-sweep.toml", 0.0);
        statics.case.static_analysis.contraction = Some(0.034);
        let (summary, rec) = run_case_in_memory(&statics).unwrap();
        assert_eq!(summary.status, Status::Failed);
        assert!(
            summary.message.starts_with("static solver: "),
            "{}",
            summary.message
        );
        assert!(rec.time.is_empty() && rec.summary.is_some());
    }

    /// The in-memory recorder and the HDF5 result file get the same rows.
    #[cfg(feature = "hdf5")]
    #[test]
    fn the_memory_recorder_gets_the_rows_of_the_result_file() {
        for (name, loaded) in own_level_cases() {
            let dir =
                std::env::temp_dir().join(format!("softjet-stream-{name}-{}", std::process::id()));
            let never = AtomicBool::new(false);
            let options = RunOptions {
                output_dir: dir.clone(),
                git_commit: "test".into(),
                interrupt: &never,
                progress: None,
            };
            let report = run_case(&loaded, options).unwrap();
            let (_, rec) = run_case_in_memory(&loaded).unwrap();
            let file = hdf5::File::open(&report.result_path).unwrap();
            let time: Vec<f64> = file.dataset("time").unwrap().read_raw().unwrap();
            assert_eq!(time, rec.time, "{name}");
            assert!(!rec.series.is_empty(), "{name}");
            for s in &rec.series {
                let ds = file.dataset(s.channel.path).unwrap();
                let values: Vec<f64> = if s.channel.flag {
                    let flags: Vec<u8> = ds.read_raw().unwrap();
                    flags.into_iter().map(f64::from).collect()
                } else {
                    ds.read_raw().unwrap()
                };
                assert_eq!(values, s.values, "{name}: {}", s.channel.path);
            }
            let snapshots: Vec<f64> = file
                .dataset("wall/snapshot_time")
                .map(|d| d.read_raw().unwrap())
                .unwrap_or_default();
            let times: Vec<f64> = rec.snapshots.iter().map(|(t, _)| *t).collect();
            assert_eq!(snapshots, times, "{name}");
            std::fs::remove_dir_all(&dir).unwrap();
        }
    }
}
