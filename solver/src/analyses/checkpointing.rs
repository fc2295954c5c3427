//! Checkpoints of a run and resuming from them (`softjet run CASE --resume RUN`).
//!
//! The driver ([`super::drive`]) writes `RUN/checkpoint.bin` at the first step at or after
//! every multiple of `output.checkpoint_interval` of simulated time (the checkpoint does not
//! shorten any step, so a run's results do not depend on it) and when the run is interrupted;
//! a completed run removes it, a failed one keeps the last one before the failure. The payload
//! (exact binary, `output::checkpoint`):
//!
//! ```text
//! section "run":   the resolved case (TOML) · steps taken · samples and wall snapshots
//!                  recorded · per-step records logged
//! section <model>: the model's complete state (its `Checkpoint` impl)
//! ```
//!
//! The per-step records that the swim metrics need (one per step, 40 000 in a 40 s lumped
//! swim) go to `RUN/checkpoint.steps` instead, appended at each checkpoint (7 f64 bits per
//! record, [`STEP_LOG_FILE`]), so that a checkpoint costs what happened since the last one, not
//! the whole run so far; the checkpoint names how many of them it covers.
//!
//! Before a checkpoint is written the recorder is flushed, so the result file holds at least
//! the rows the checkpoint counts. Resuming restores the model, keeps the first `rows`
//! samples and `snapshot_rows` snapshots of the earlier result and drops the rest (they are
//! computed again, identically), and continues the driver at the checkpoint's step count with
//! every schedule where it was: the resumed run's datasets equal the uninterrupted run's bit
//! for bit (`tests/durability.rs`). A checkpoint written for another case (any resolved
//! value differs) is refused.

use super::RunError;
#[cfg(feature = "hdf5")]
use super::{RunOptions, RunReport};
use crate::case::LoadedCase;
use crate::output::checkpoint::{self, CheckpointError, StateReader, StateWriter};
use crate::output::StepRecord;
use crate::time::Model;
use std::path::{Path, PathBuf};

/// The per-step records of a run's checkpoints, in its folder.
pub const STEP_LOG_FILE: &str = "checkpoint.steps";
const RECORD_BYTES: usize = 7 * 8;

/// The append-only log of per-step records beside the checkpoint.
#[derive(Debug)]
pub struct StepLog {
    path: PathBuf,
    /// Records in the file.
    written: usize,
}

impl StepLog {
    /// A fresh log in `dir` (an earlier one is removed).
    pub fn fresh(dir: &Path) -> Result<Self, CheckpointError> {
        let path = dir.join(STEP_LOG_FILE);
        remove_if_present(&path)?;
        Ok(StepLog { path, written: 0 })
    }

    /// The log of a resumed run: its first `n` records are the checkpoint's, read back; any
    /// after them (logged after the checkpoint) are dropped.
    pub fn resume(dir: &Path, n: usize) -> Result<(Self, Vec<StepRecord>), CheckpointError> {
        let path = dir.join(STEP_LOG_FILE);
        let io = |source| CheckpointError::Io {
            path: path.clone(),
            source,
        };
        let bytes = std::fs::read(&path).map_err(io)?;
        if bytes.len() < n * RECORD_BYTES {
            return Err(CheckpointError::Corrupt {
                path: path.clone(),
                reason: format!(
                    "holds {} step records, the checkpoint counts {n}",
                    bytes.len() / RECORD_BYTES
                ),
            });
        }
        let records = bytes[..n * RECORD_BYTES]
            .chunks_exact(RECORD_BYTES)
            .map(|b| {
                let x: Vec<f64> = b
                    .chunks_exact(8)
                    .map(|w| f64::from_bits(u64::from_le_bytes(w.try_into().expect("8 bytes"))))
                    .collect();
                StepRecord {
                    time: x[0],
                    position: x[1],
                    velocity: x[2],
                    thrust: x[3],
                    expelled_volume: x[4],
                    nozzle_flow_rate: x[5],
                    inflow_rate: x[6],
                }
            })
            .collect();
        let file = std::fs::OpenOptions::new()
            .write(true)
            .open(&path)
            .map_err(io)?;
        file.set_len((n * RECORD_BYTES) as u64).map_err(io)?;
        Ok((StepLog { path, written: n }, records))
    }

    /// Appends the records of `history` not yet in the file; returns how many the file holds.
    pub fn sync(&mut self, history: &[StepRecord]) -> Result<usize, CheckpointError> {
        use std::io::Write;
        let io = |source| CheckpointError::Io {
            path: self.path.clone(),
            source,
        };
        let mut bytes = Vec::with_capacity((history.len() - self.written) * RECORD_BYTES);
        for r in &history[self.written..] {
            for x in record_fields(r) {
                bytes.extend_from_slice(&x.to_bits().to_le_bytes());
            }
        }
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&self.path)
            .map_err(io)?;
        file.write_all(&bytes).map_err(io)?;
        self.written = history.len();
        Ok(self.written)
    }
}

fn remove_if_present(path: &Path) -> Result<(), CheckpointError> {
    match std::fs::remove_file(path) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(source) => Err(CheckpointError::Io {
            path: path.to_path_buf(),
            source,
        }),
    }
}

/// Where and how often a run writes its checkpoints.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckpointPlan {
    /// The run folder (`checkpoint.bin` goes there).
    pub dir: PathBuf,
    /// Simulated time between checkpoints, s.
    pub interval: f64,
}

/// The driver's position in a run at a checkpoint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunPoint {
    /// Steps taken.
    pub steps: usize,
    /// Samples recorded.
    pub rows: usize,
    /// Wall snapshots recorded.
    pub snapshot_rows: usize,
}

/// A checkpoint read back: the driver's position and the per-step records.
#[derive(Debug)]
pub struct Restored {
    /// Steps taken.
    pub steps: usize,
    /// Samples recorded.
    pub rows: usize,
    /// Wall snapshots recorded.
    pub snapshot_rows: usize,
    /// The per-step records of the swim metrics up to the checkpoint.
    pub history: Vec<StepRecord>,
    /// Their log, to append to.
    pub log: StepLog,
}

/// The first checkpoint time after `time` (whole multiples of `interval`, as the driver's
/// schedules count).
pub fn next_checkpoint_time(time: f64, interval: f64) -> f64 {
    ((time / interval + 1e-9).floor() + 1.0) * interval
}

fn record_fields(r: &StepRecord) -> [f64; 7] {
    [
        r.time,
        r.position,
        r.velocity,
        r.thrust,
        r.expelled_volume,
        r.nozzle_flow_rate,
        r.inflow_rate,
    ]
}

/// Writes the checkpoint of `model` at `point` into `plan.dir`, atomically, after the
/// records of `history` not yet logged.
pub fn write<M: Model + ?Sized>(
    plan: &CheckpointPlan,
    loaded: &LoadedCase,
    point: RunPoint,
    history: &[StepRecord],
    log: &mut StepLog,
    model: &M,
) -> Result<(), CheckpointError> {
    let state = model
        .checkpoint()
        .ok_or_else(|| CheckpointError::Unsupported("this model has no checkpoint".to_string()))?;
    let logged = log.sync(history)?;
    let mut w = StateWriter::new();
    w.section("run");
    w.str(&loaded.resolved_toml());
    w.usize(point.steps);
    w.usize(point.rows);
    w.usize(point.snapshot_rows);
    w.usize(logged);
    state.save(&mut w);
    checkpoint::write_checkpoint(&plan.dir, &w.into_bytes())?;
    Ok(())
}

/// Removes the checkpoint (and its step log) of the run folder `dir`, if any.
pub fn remove_checkpoint(dir: &Path) -> Result<(), CheckpointError> {
    remove_if_present(&dir.join(checkpoint::CHECKPOINT_FILE))?;
    remove_if_present(&dir.join(STEP_LOG_FILE))
}

/// The first line where two texts differ (1-based) with both versions of it.
fn first_difference(a: &str, b: &str) -> (usize, String, String) {
    let (mut la, mut lb) = (a.lines(), b.lines());
    for n in 1.. {
        match (la.next(), lb.next()) {
            (Some(x), Some(y)) if x == y => continue,
            (None, None) => break,
            (x, y) => {
                return (
                    n,
                    x.unwrap_or("(end)").to_string(),
                    y.unwrap_or("(end)").to_string(),
                )
            }
        }
    }
    (0, String::new(), String::new())
}

/// Restores `model` from `payload` (the checkpoint of the run folder `dir`) after checking
/// that it was written for `loaded`'s case; returns the driver's position and records.
pub fn restore<M: Model + ?Sized>(
    loaded: &LoadedCase,
    dir: &Path,
    payload: &[u8],
    model: &mut M,
) -> Result<Restored, RunError> {
    let layout = |e: CheckpointError| RunError::Resume(e.to_string());
    let mut r = StateReader::new(payload);
    r.section("run").map_err(layout)?;
    let case = r.str().map_err(layout)?;
    let now = loaded.resolved_toml();
    if case != now {
        let (line, then, here) = first_difference(&case, &now);
        return Err(RunError::Resume(format!(
            "the checkpoint was written for another case (resolved case, line {line}: \
             checkpoint `{then}`, this case `{here}`); run the case the checkpoint was \
             written for, or start afresh without --resume"
        )));
    }
    let steps = r.usize().map_err(layout)?;
    let rows = r.usize().map_err(layout)?;
    let snapshot_rows = r.usize().map_err(layout)?;
    let logged = r.usize().map_err(layout)?;
    let target = model.checkpoint_mut().ok_or_else(|| {
        RunError::Resume(format!(
            "the {} analysis of the {} model has no checkpoints (swims have)",
            loaded.case.case.analysis.as_str(),
            loaded.case.case.model.as_str()
        ))
    })?;
    target.restore(&mut r).map_err(layout)?;
    if !r.at_end() {
        return Err(RunError::Resume(
            "the checkpoint holds more state than this model reads".to_string(),
        ));
    }
    let (log, history) = StepLog::resume(dir, logged).map_err(layout)?;
    Ok(Restored {
        steps,
        rows,
        snapshot_rows,
        history,
        log,
    })
}

/// Continues the run in `options.output_dir` from its checkpoint (`softjet run CASE --resume
/// RUN`): the case must be the one the checkpoint was written for. The result file and the
/// summary end as the uninterrupted run's would (the datasets bit for bit).
#[cfg(feature = "hdf5")]
pub fn resume_case(loaded: &LoadedCase, options: RunOptions<'_>) -> Result<RunReport, RunError> {
    use crate::case::AnalysisKind;
    let dir = &options.output_dir;
    if loaded.case.case.analysis != AnalysisKind::Swim {
        return Err(RunError::Resume(format!(
            "the {} analysis has no checkpoints (swims have); run it afresh",
            loaded.case.case.analysis.as_str()
        )));
    }
    let path = dir.join(checkpoint::CHECKPOINT_FILE);
    if !path.exists() {
        return Err(RunError::Resume(format!(
            "{} has no checkpoint ({} missing): nothing to continue",
            dir.display(),
            checkpoint::CHECKPOINT_FILE
        )));
    }
    let payload =
        checkpoint::read_checkpoint(&path).map_err(|e| RunError::Resume(e.to_string()))?;
    let mut recorder =
        crate::output::Hdf5Recorder::new(dir, super::run_meta(loaded, &options.git_commit));
    let control = super::RunControl {
        interrupt: Some(options.interrupt),
        progress: options.progress,
        checkpoints: Some(CheckpointPlan {
            dir: dir.clone(),
            interval: loaded.case.output.checkpoint_interval,
        }),
        resume: Some(payload),
    };
    let summary = super::run_case_with(loaded, &mut recorder, control)?;
    let result_path = recorder
        .result_path()
        .expect("every analysis finishes its recorder")
        .to_path_buf();
    Ok(RunReport {
        summary,
        result_path,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analyses::{run_case_in_memory, run_case_with, RunControl};
    use crate::output::{MemoryRecorder, Status};
    use std::sync::atomic::{AtomicBool, Ordering};

    fn shortened(rel: &str, end: f64, interval: f64) -> LoadedCase {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel);
        let mut loaded = crate::case::load(&path).expect("bundled cases are valid");
        loaded.case.time.end = end;
        loaded.case.output.checkpoint_interval = interval;
        loaded
    }

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("softjet-resume-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// Everything the two recorders hold is equal bit for bit.
    fn assert_same(name: &str, a: &MemoryRecorder, b: &MemoryRecorder) {
        assert_eq!(bits(&a.time), bits(&b.time), "{name}: /time");
        assert_eq!(a.series.len(), b.series.len());
        for (x, y) in a.series.iter().zip(&b.series) {
            assert_eq!(
                bits(&x.values),
                bits(&y.values),
                "{name}: {}",
                x.channel.path
            );
        }
        assert_eq!(a.snapshots.len(), b.snapshots.len(), "{name}: snapshots");
        for ((ta, na), (tb, nb)) in a.snapshots.iter().zip(&b.snapshots) {
            assert_eq!(ta.to_bits(), tb.to_bits(), "{name}: snapshot time");
            let flat = |n: &[[f64; 2]]| bits(&n.iter().flatten().copied().collect::<Vec<_>>());
            assert_eq!(flat(na), flat(nb), "{name}: snapshot at {ta}");
        }
    }

    /// Interrupted at `at` (the interruption checkpoint), then resumed in the same recorder:
    /// the series and the summary are the uninterrupted run's.
    fn resumed_equals_whole(name: &str, loaded: &LoadedCase, at: f64) {
        let (whole, full) = run_case_in_memory(loaded).unwrap();
        assert_eq!(whole.status, Status::Completed, "{name}: {}", whole.message);
        let dir = scratch(name);
        let plan = CheckpointPlan {
            dir: dir.clone(),
            interval: loaded.case.output.checkpoint_interval,
        };
        let flag = AtomicBool::new(false);
        let mut rec = MemoryRecorder::new();
        let control = RunControl {
            interrupt: Some(&flag),
            progress: Some(Box::new(|t, _| {
                if t >= at {
                    flag.store(true, Ordering::Relaxed);
                }
            })),
            checkpoints: Some(plan.clone()),
            resume: None,
        };
        let first = run_case_with(loaded, &mut rec, control).unwrap();
        let path = dir.join(checkpoint::CHECKPOINT_FILE);
        assert_eq!(first.status, Status::Interrupted, "{name}");
        let payload = checkpoint::read_checkpoint(&path).unwrap();
        let control = RunControl {
            checkpoints: Some(plan),
            resume: Some(payload),
            ..RunControl::default()
        };
        let summary = run_case_with(loaded, &mut rec, control).unwrap();
        assert_eq!(
            summary.status,
            Status::Completed,
            "{name}: {}",
            summary.message
        );
        assert_same(name, &full, &rec);
        let strip = |s: &crate::output::Summary| {
            let mut v = s.to_json();
            let o = v.as_object_mut().unwrap();
            o.remove("wall_time_s");
            o.remove("timings_s");
            v
        };
        assert_eq!(strip(&summary), strip(&whole), "{name}: summary");
        assert!(
            !path.exists(),
            "{name}: a completed run removes its checkpoint"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_lumped_swim_resumed_after_an_interruption_is_the_uninterrupted_one_bit_for_bit() {
        let loaded = shortened("cases/serchi2013/test1.toml", 5.0, 1.0);
        resumed_equals_whole("lumped", &loaded, 2.345);
    }

    #[test]
    fn a_ring_swim_resumed_after_an_interruption_is_the_uninterrupted_one_bit_for_bit() {
        let mut loaded = shortened("cases/serchi2013/test1-ring.toml", 0.5, 0.1);
        loaded.case.wall.elements = 16;
        resumed_equals_whole("ring", &loaded, 0.2345);
    }

    /// The periodic checkpoint of a run (not the interruption's): restored into a fresh
    /// recorder that holds the rows up to it, the run continues as the uninterrupted one.
    #[test]
    fn a_periodic_checkpoint_resumes_bit_for_bit() {
        let mut loaded = shortened("cases/serchi2013/test1-ring.toml", 0.5, 0.1);
        loaded.case.wall.elements = 16;
        let (_, full) = run_case_in_memory(&loaded).unwrap();
        // The checkpoint at 0.3 s, read while the run goes on (as a kill after it would leave
        // it).
        let dir = scratch("periodic");
        let path = dir.join(checkpoint::CHECKPOINT_FILE);
        let plan = CheckpointPlan {
            dir: dir.clone(),
            interval: 0.1,
        };
        let grabbed = std::cell::RefCell::new(None::<(Vec<u8>, Vec<u8>)>);
        let log = dir.join(STEP_LOG_FILE);
        let mut rec = MemoryRecorder::new();
        let control = RunControl {
            progress: Some(Box::new(|t, _| {
                if t > 0.33 && grabbed.borrow().is_none() {
                    let payload = checkpoint::read_checkpoint(&path).unwrap();
                    *grabbed.borrow_mut() = Some((payload, std::fs::read(&log).unwrap()));
                }
            })),
            checkpoints: Some(plan.clone()),
            ..RunControl::default()
        };
        run_case_with(&loaded, &mut rec, control).unwrap();
        let (payload, steps) = grabbed.into_inner().expect("a checkpoint by 0.33 s");
        // The completed run removed both; a kill would have left them.
        std::fs::write(&log, steps).unwrap();
        // The recorder a kill would leave: everything up to the checkpoint, more after it
        // (the resume drops the rows after the checkpoint).
        let control = RunControl {
            checkpoints: Some(plan),
            resume: Some(payload),
            ..RunControl::default()
        };
        rec.time.truncate(rec.time.len() - 3);
        for s in &mut rec.series {
            let w = s.channel.width;
            s.values.truncate(rec.time.len() * w);
        }
        let summary = run_case_with(&loaded, &mut rec, control).unwrap();
        assert_eq!(summary.status, Status::Completed, "{}", summary.message);
        assert_same("periodic", &full, &rec);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_checkpoint_of_another_case_is_refused_naming_the_line() {
        let loaded = shortened("cases/serchi2013/test1.toml", 2.0, 1.0);
        let dir = scratch("other-case");
        let plan = CheckpointPlan {
            dir: dir.clone(),
            interval: 1.0,
        };
        let flag = AtomicBool::new(false);
        let control = RunControl {
            interrupt: Some(&flag),
            progress: Some(Box::new(|t, _| flag.store(t > 1.5, Ordering::Relaxed))),
            checkpoints: Some(plan),
            resume: None,
        };
        run_case_with(&loaded, &mut MemoryRecorder::new(), control).unwrap();
        let payload = checkpoint::read_checkpoint(&dir.join(checkpoint::CHECKPOINT_FILE)).unwrap();
        let mut other = loaded.clone();
        other.case.nozzle.diameter = 0.031;
        let mut model = crate::lumped::LumpedModel::new(other.case.lumped_params()).unwrap();
        let e = restore(&other, &dir, &payload, &mut model)
            .unwrap_err()
            .to_string();
        assert!(e.contains("another case") && e.contains("diameter"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
