//! The time loop: a short driver over a [`Model`] with callbacks on schedules.
//!
//! `Simulation::run` reads as its stages: call every callback due at the start, then repeat
//! {choose the step so that it lands exactly on the next scheduled time or the stop time, step
//! the model, call the callbacks that are due}. Stop time, NaN check, progress, output writers
//! and interruption are all callbacks (after Oceananigans.jl's `Simulation`), so the loop itself
//! knows nothing of them.

use crate::output::{Channel, Checkpoint, StepRecord};
use std::time::Instant;

/// A model that the driver can advance.
pub trait Model {
    /// Current time, s.
    fn time(&self) -> f64;
    /// Largest step the model wants next, s.
    fn max_step(&self) -> f64;
    /// Advances by `dt` (s), which the driver has already shortened to land on a scheduled
    /// time, or by less when the model's error control takes a shorter step; the driver then
    /// steps again towards the same time.
    fn step(&mut self, dt: f64) -> Result<(), StepError>;
    /// The time-series datasets this model writes, in [`Model::record_into`] order.
    fn channels(&self) -> Vec<Channel>;
    /// Appends the current sample, channel after channel (flags as 0.0 / 1.0).
    fn record_into(&self, out: &mut Vec<f64>);
    /// What the swim metrics need of the current state.
    fn step_record(&self) -> StepRecord;
    /// The wall outline in the cross-section now, if the model has one, m.
    fn outline_into(&self, _out: &mut Vec<[f64; 2]>) {}
    /// The reference surface mesh of a model whose wall is a surface (the shell; its fields
    /// are channels), stored once at the start of the run.
    fn surface_mesh(&self) -> Option<crate::output::SurfaceMesh> {
        None
    }
    /// Wall time the model spent in its own stages so far (e.g. assembly, factorisation,
    /// solve), s; the driver adds the time of the step as a whole and of each callback.
    fn stage_times(&self) -> Vec<(&'static str, f64)> {
        Vec::new()
    }
    /// The solver's counters so far (e.g. Newton iterations, factorisations, rejected steps),
    /// for the summary's `solver` object.
    fn solver_counts(&self) -> Vec<(&'static str, u64)> {
        Vec::new()
    }
    /// The model's complete state for a checkpoint (`None`: the model cannot be resumed).
    fn checkpoint(&self) -> Option<&dyn Checkpoint> {
        None
    }
    /// The same, to restore a checkpoint into.
    fn checkpoint_mut(&mut self) -> Option<&mut dyn Checkpoint> {
        None
    }
}

/// A model step that failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct StepError {
    /// What failed, with the numbers that diagnose it.
    pub message: String,
}

/// When a callback is called.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Schedule {
    /// After every step (and at the start).
    EveryStep,
    /// At t = 0, Δ, 2Δ, ...: steps are shortened to land on these times exactly.
    TimeInterval(f64),
}

/// What a callback tells the driver.
#[derive(Debug, Clone, PartialEq)]
pub enum Flow {
    /// Go on.
    Continue,
    /// Stop now: the run ends as [`Outcome::Interrupted`] with this reason.
    Interrupt(String),
    /// The model is done (a sweep's last point, a stop condition such as full recovery): the
    /// run ends now as [`Outcome::Completed`], after the other callbacks due at this time. It
    /// wins over an [`Flow::Interrupt`] at the same time, since nothing is left to interrupt.
    Stop,
}

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum SimulationError {
    /// The model could not take a step.
    #[error("solver failure at t = {time:.6} s after {steps} steps: {source}")]
    Step {
        /// Time at the start of the failed step, s.
        time: f64,
        /// Steps completed.
        steps: usize,
        /// The model's error.
        source: StepError,
    },
    /// A state value became NaN or infinite.
    #[error("non-finite value in `{channel}` at t = {time:.6} s after {steps} steps")]
    NonFinite {
        /// The offending dataset.
        channel: String,
        /// Time, s.
        time: f64,
        /// Steps completed.
        steps: usize,
    },
    /// A callback (output, usually) failed.
    #[error("{0}")]
    Callback(String),
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Reached the stop time, or a callback said the model is done ([`Flow::Stop`]).
    Completed,
    /// A callback stopped it (Ctrl-C, a stop condition); the reason.
    Interrupted(String),
}

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
pub struct RunInfo {
    /// How it ended.
    pub outcome: Outcome,
    /// Steps taken.
    pub steps: usize,
    /// Simulated time reached, s.
    pub simulated_time: f64,
    /// Wall time of the loop, s.
    pub wall_time: f64,
    /// Where the wall time went, s: `step` (the model's steps as a whole), the model's own
    /// stages (`step/<stage>`), and each callback by name.
    pub timings: Vec<(String, f64)>,
}

/// A callback: called with the model and the number of steps taken so far.
pub type CallbackFn<'a, M> = Box<dyn FnMut(&M, usize) -> Result<Flow, SimulationError> + 'a>;

struct Entry<'a, M> {
    name: &'static str,
    schedule: Schedule,
    next_time: f64,
    call: CallbackFn<'a, M>,
    seconds: f64,
}

/// The driver: a model, a stop time and callbacks.
pub struct Simulation<'a, M: Model> {
    /// The model advanced.
    pub model: M,
    /// End of the run, s.
    pub stop_time: f64,
    callbacks: Vec<Entry<'a, M>>,
    step_seconds: f64,
    /// Steps already taken by the run this one continues ([`Simulation::resume_after`]).
    resumed_after: Option<usize>,
}

/// Relative slack for landing on a scheduled time instead of taking a sliver step after it.
pub const LANDING_SLACK: f64 = 1e-9;

impl<'a, M: Model> Simulation<'a, M> {
    /// A simulation of `model` up to `stop_time`, with no callbacks yet.
    pub fn new(model: M, stop_time: f64) -> Self {
        Simulation {
            model,
            stop_time,
            callbacks: Vec::new(),
            step_seconds: 0.0,
            resumed_after: None,
        }
    }

    /// Adds a callback named `name` (its wall time is reported under that name) on `schedule`.
    pub fn add_callback(
        &mut self,
        name: &'static str,
        schedule: Schedule,
        call: impl FnMut(&M, usize) -> Result<Flow, SimulationError> + 'a,
    ) {
        if let Schedule::TimeInterval(dt) = schedule {
            assert!(
                dt > 0.0,
                "a time-interval schedule needs a positive interval"
            );
        }
        let next_time = self.model.time();
        self.callbacks.push(Entry {
            name,
            schedule,
            next_time,
            call: Box::new(call),
            seconds: 0.0,
        });
    }

    /// Makes [`Simulation::run`] continue a run that took `steps` steps and was checkpointed
    /// at the model's current (restored) time: the callbacks due at that time were called
    /// before the checkpoint, so none is called at the start, and each time-interval schedule
    /// resumes at its next multiple after that time, as it would have in the run continued.
    pub fn resume_after(&mut self, steps: usize) {
        self.resumed_after = Some(steps);
    }

    /// Runs to the stop time (or until a callback interrupts or stops it, or the model fails).
    pub fn run(&mut self) -> Result<RunInfo, SimulationError> {
        let start = Instant::now();
        let mut steps = 0;
        if let Some(taken) = self.resumed_after.take() {
            steps = taken;
            let t = self.model.time();
            for e in &mut self.callbacks {
                if let Schedule::TimeInterval(dt) = e.schedule {
                    // The formula of `call_due`, so that the times are the same to the bit.
                    e.next_time = ((t / dt + LANDING_SLACK).floor() + 1.0) * dt;
                }
            }
        } else if let Some(outcome) = self.call_due(steps, true, &mut Instant::now())? {
            return Ok(self.info(outcome, steps, start));
        }
        // One clock reading per stage boundary (the end of one stage is the start of the
        // next): a reading costs tens of nanoseconds, a third of a lumped step.
        let mut clock = Instant::now();
        while self.model.time() < self.stop_time * (1.0 - LANDING_SLACK) {
            let dt = self.next_step();
            let time = self.model.time();
            self.model
                .step(dt)
                .map_err(|source| SimulationError::Step {
                    time,
                    steps,
                    source,
                })?;
            let now = Instant::now();
            self.step_seconds += now.duration_since(clock).as_secs_f64();
            clock = now;
            steps += 1;
            if let Some(outcome) = self.call_due(steps, false, &mut clock)? {
                return Ok(self.info(outcome, steps, start));
            }
        }
        Ok(self.info(Outcome::Completed, steps, start))
    }

    fn info(&self, outcome: Outcome, steps: usize, start: Instant) -> RunInfo {
        let mut timings = vec![("step".to_string(), self.step_seconds)];
        for (stage, seconds) in self.model.stage_times() {
            timings.push((format!("step/{stage}"), seconds));
        }
        for e in &self.callbacks {
            match timings.iter_mut().find(|(n, _)| n == e.name) {
                Some((_, s)) => *s += e.seconds,
                None => timings.push((e.name.to_string(), e.seconds)),
            }
        }
        RunInfo {
            outcome,
            steps,
            simulated_time: self.model.time(),
            wall_time: start.elapsed().as_secs_f64(),
            timings,
        }
    }

    /// The model, releasing the callbacks (and what they borrow).
    pub fn into_model(self) -> M {
        self.model
    }

    /// Wall time so far by stage, as [`RunInfo::timings`] (for a run that failed).
    pub fn timings(&self) -> Vec<(String, f64)> {
        self.info(Outcome::Completed, 0, Instant::now()).timings
    }

    /// The model's step towards the next scheduled time or the stop time ([`landing_step`]:
    /// no sliver step, which an implicit model with a step-size ratio limit would pay for with
    /// many small steps).
    fn next_step(&self) -> f64 {
        let t = self.model.time();
        let mut target = self.stop_time;
        for e in &self.callbacks {
            if let Schedule::TimeInterval(_) = e.schedule {
                target = target.min(e.next_time);
            }
        }
        landing_step(target - t, self.model.max_step())
    }

    /// Calls the callbacks due now; `Some` when one of them ends the run. `clock` is the
    /// reading at which the first callback's stage starts, and is left at the last one's end.
    fn call_due(
        &mut self,
        steps: usize,
        first: bool,
        clock: &mut Instant,
    ) -> Result<Option<Outcome>, SimulationError> {
        let t = self.model.time();
        let mut interrupt = None;
        let mut stop = false;
        for e in &mut self.callbacks {
            let due = match e.schedule {
                Schedule::EveryStep => true,
                Schedule::TimeInterval(dt) => {
                    let due = first || t >= e.next_time - LANDING_SLACK * dt;
                    if due {
                        // Count in whole intervals so that long runs do not drift.
                        let k = (t / dt + LANDING_SLACK).floor() + 1.0;
                        e.next_time = k * dt;
                    }
                    due
                }
            };
            if due {
                let flow = (e.call)(&self.model, steps);
                let now = Instant::now();
                e.seconds += now.duration_since(*clock).as_secs_f64();
                *clock = now;
                match flow? {
                    Flow::Continue => {}
                    Flow::Interrupt(reason) => {
                        interrupt.get_or_insert(reason);
                    }
                    Flow::Stop => stop = true,
                }
            }
        }
        Ok(if stop {
            Some(Outcome::Completed)
        } else {
            interrupt.map(Outcome::Interrupted)
        })
    }
}

/// The next step towards a time `gap` ahead with steps of at most `step`: the whole gap when
/// it is within a step (stretched onto it when just longer), half of it when it is between one
/// and two steps (so that no sliver step is left), else `step`.
pub fn landing_step(gap: f64, step: f64) -> f64 {
    if gap <= step * (1.0 + LANDING_SLACK) {
        gap
    } else if gap < 2.0 * step {
        0.5 * gap
    } else {
        step
    }
}

/// A NaN/infinity check over a model's sample: the standard [`Schedule::EveryStep`] callback.
pub fn nan_check<M: Model>() -> impl FnMut(&M, usize) -> Result<Flow, SimulationError> {
    let mut buf = Vec::new();
    let mut channels: Option<Vec<Channel>> = None;
    move |model: &M, steps| {
        buf.clear();
        model.record_into(&mut buf);
        if let Some(i) = buf.iter().position(|v| !v.is_finite()) {
            let channels = channels.get_or_insert_with(|| model.channels());
            let mut offset = 0;
            let name = channels
                .iter()
                .find(|c| {
                    offset += c.width;
                    i < offset
                })
                .map(|c| c.path.to_string())
                .unwrap_or_default();
            return Err(SimulationError::NonFinite {
                channel: name,
                time: model.time(),
                steps,
            });
        }
        Ok(Flow::Continue)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// dx/dt = 1 with a fixed step: just counts.
    struct Clock {
        t: f64,
        dt: f64,
    }

    impl Model for Clock {
        fn time(&self) -> f64 {
            self.t
        }
        fn max_step(&self) -> f64 {
            self.dt
        }
        fn step(&mut self, dt: f64) -> Result<(), StepError> {
            self.t += dt;
            Ok(())
        }
        fn channels(&self) -> Vec<Channel> {
            vec![]
        }
        fn record_into(&self, out: &mut Vec<f64>) {
            out.push(self.t);
        }
        fn step_record(&self) -> StepRecord {
            StepRecord::default()
        }
    }

    #[test]
    fn steps_land_exactly_on_output_times_and_the_end() {
        let mut times = Vec::new();
        let mut sim = Simulation::new(Clock { t: 0.0, dt: 0.03 }, 1.0);
        sim.add_callback("sample", Schedule::TimeInterval(0.1), |m: &Clock, _| {
            times.push(m.t);
            Ok(Flow::Continue)
        });
        let info = sim.run().unwrap();
        assert_eq!(info.outcome, Outcome::Completed);
        assert!((sim.model.t - 1.0).abs() < 1e-15);
        drop(sim);
        assert_eq!(times.len(), 11);
        for (k, t) in times.iter().enumerate() {
            assert!((t - 0.1 * k as f64).abs() < 1e-14, "sample {k} at {t}");
        }
    }

    /// A step that does not divide the output interval: no step shorter than half the
    /// model's step is ever taken, and the samples still land exactly.
    #[test]
    fn no_sliver_steps_before_a_scheduled_time() {
        struct Recorder {
            clock: Clock,
            steps: Vec<f64>,
        }
        impl Model for Recorder {
            fn time(&self) -> f64 {
                self.clock.t
            }
            fn max_step(&self) -> f64 {
                self.clock.dt
            }
            fn step(&mut self, dt: f64) -> Result<(), StepError> {
                self.steps.push(dt);
                self.clock.step(dt)
            }
            fn channels(&self) -> Vec<Channel> {
                vec![]
            }
            fn record_into(&self, _out: &mut Vec<f64>) {}
            fn step_record(&self) -> StepRecord {
                StepRecord::default()
            }
        }
        let model = Recorder {
            clock: Clock { t: 0.0, dt: 0.0299 },
            steps: Vec::new(),
        };
        let mut times = Vec::new();
        let mut sim = Simulation::new(model, 1.0);
        sim.add_callback("sample", Schedule::TimeInterval(0.1), |m: &Recorder, _| {
            times.push(m.clock.t);
            Ok(Flow::Continue)
        });
        sim.run().unwrap();
        let model = sim.into_model();
        let shortest = model.steps.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(shortest >= 0.5 * 0.0299 - 1e-15, "shortest step {shortest}");
        assert_eq!(times.len(), 11);
        for (k, t) in times.iter().enumerate() {
            assert!((t - 0.1 * k as f64).abs() < 1e-14, "sample {k} at {t}");
        }
    }

    #[test]
    fn a_callback_can_interrupt() {
        let mut sim = Simulation::new(Clock { t: 0.0, dt: 0.01 }, 1.0);
        sim.add_callback("stop", Schedule::EveryStep, |m: &Clock, _| {
            Ok(if m.t > 0.5 {
                Flow::Interrupt("enough".into())
            } else {
                Flow::Continue
            })
        });
        let info = sim.run().unwrap();
        assert_eq!(info.outcome, Outcome::Interrupted("enough".into()));
        assert!(info.simulated_time > 0.5 && info.simulated_time < 0.52);
    }

    /// A model that is done before the stop time ends the run as completed, after the step
    /// that finished it, with every callback due then still called.
    #[test]
    fn a_callback_can_stop_a_run_as_completed() {
        let mut last_sample = 0.0;
        let mut sim = Simulation::new(Clock { t: 0.0, dt: 0.01 }, f64::INFINITY);
        sim.add_callback("done", Schedule::EveryStep, |m: &Clock, _| {
            Ok(if m.t >= 0.25 - 1e-12 {
                Flow::Stop
            } else {
                Flow::Continue
            })
        });
        sim.add_callback("user", Schedule::EveryStep, |m: &Clock, _| {
            last_sample = m.t;
            Ok(if m.t >= 0.25 - 1e-12 {
                Flow::Interrupt("Ctrl-C".into())
            } else {
                Flow::Continue
            })
        });
        let info = sim.run().unwrap();
        drop(sim);
        assert_eq!(info.outcome, Outcome::Completed);
        assert_eq!(info.steps, 25);
        assert!((info.simulated_time - 0.25).abs() < 1e-12);
        assert_eq!(last_sample, info.simulated_time);

        // Done at the start: no step at all.
        let mut sim = Simulation::new(Clock { t: 0.0, dt: 0.01 }, 1.0);
        sim.add_callback("done", Schedule::EveryStep, |_: &Clock, _| Ok(Flow::Stop));
        let info = sim.run().unwrap();
        assert_eq!((info.outcome, info.steps), (Outcome::Completed, 0));
    }
}
