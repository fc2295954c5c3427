//! The ring model's static, wall-only dynamic and free-inflation analyses, from a case to a
//! result file, each a [`Model`] run by the one driver ([`super::drive`]) and streamed into the
//! recorder as it goes.
//!
//! Static: one solve at `static.contraction` (or `static.cable_tensions`), optionally a sweep of
//! `static.sweep_points` contractions from 0 continued one from the other, stored under
//! `/static` point by point; the case's solution is the one wall snapshot. Dynamic wall: the
//! cable programme of `[dynamic_wall]`, stored as time series at `output.interval` and
//! snapshots at `output.snapshot_interval`. Free inflation: the coupled model's datasets and
//! outlines until 99 % recovery.

use super::dynamic_wall::{DynamicLoads, DynamicParams, DynamicRun, DynamicWallSolver};
use super::free_inflation::FreeInflation;
use super::statics::{solve_static, ContractionSweep, StaticLoads, StaticParams, StaticSolution};
use super::{drive, failed_at_setup, RunControl, RunError, Sampling};
use crate::cables::rod;
use crate::case::{LoadedCase, WallProgramme};
use crate::output::{Channel, StepRecord};
use crate::output::{Recorder, StaticSummary, Summary};
use crate::structure::RingModel;
use crate::time::{Model, StepError};
use serde_json::json;
use std::time::Instant;

/// The wall outline stored in `/wall`: the ring's nodes on the mid-surface.
fn mid_surface(ring: &RingModel, q: &[f64]) -> Vec<[f64; 2]> {
    (0..ring.n_nodes())
        .map(|i| ring.node_position(q, i))
        .collect()
}

/// The static analysis as a driver model. The case's own load case is solved at setup (the
/// summary's keys and the one wall snapshot); the optional contraction sweep is a
/// continuation, one driver step per sweep point: its "time" is the point index k
/// (0 ..= `sweep_points`, point 0 also solved at setup), its samples the point's contraction,
/// area, expelled volume, tensions and attachment displacements under `/static`.
struct StaticRun<'a> {
    ring: &'a RingModel,
    /// The case's load case.
    solution: StaticSolution,
    /// The sweep and its latest point.
    sweep: Option<(ContractionSweep<'a>, StaticSolution)>,
    width: f64,
    /// What made the last step fail, as the summary's message.
    failure: Option<String>,
}

impl StaticRun<'_> {
    fn finished(&self) -> bool {
        self.sweep
            .as_ref()
            .is_none_or(|(s, _)| s.n_solved() == s.n_points())
    }
}

impl Model for StaticRun<'_> {
    fn time(&self) -> f64 {
        self.sweep
            .as_ref()
            .map_or(0.0, |(s, _)| (s.n_solved() - 1) as f64)
    }
    fn max_step(&self) -> f64 {
        1.0
    }
    fn step(&mut self, dt: f64) -> Result<(), StepError> {
        super::assert_own_level("a static sweep", dt, self.max_step());
        let (sweep, latest) = self.sweep.as_mut().expect("a sweep step needs a sweep");
        let k = sweep.n_solved();
        match sweep.solve_next() {
            Ok(solution) => {
                *latest = solution;
                Ok(())
            }
            Err(e) => {
                let message = format!(
                    "sweep failed at point {k} of {} (contraction {} m): {e}",
                    sweep.n_points() - 1,
                    sweep.contraction(k)
                );
                self.failure = Some(message.clone());
                Err(StepError { message })
            }
        }
    }
    fn channels(&self) -> Vec<Channel> {
        let n = self.solution.cables.len();
        match self.sweep {
            None => Vec::new(),
            Some(_) => vec![
                Channel::new(
                    "static/contraction",
                    "m",
                    1,
                    "cable contraction of each sweep point",
                ),
                Channel::new(
                    "static/enclosed_area",
                    "m^2",
                    1,
                    "inner-surface area of the cross-section",
                ),
                Channel::new("static/expelled_volume", "m^3", 1, "w_eff (A_0 - A)"),
                Channel::new("static/cable_tension", "N", n, "tension of each cable"),
                Channel::new(
                    "static/attachment_inward_displacement",
                    "m",
                    n,
                    "inward radial displacement of each attachment",
                ),
            ],
        }
    }
    fn record_into(&self, out: &mut Vec<f64>) {
        if let Some((sweep, s)) = &self.sweep {
            out.extend_from_slice(&[
                sweep.contraction(sweep.n_solved() - 1),
                s.enclosed_area,
                self.width * (s.reference_area - s.enclosed_area),
            ]);
            out.extend(s.cables.iter().map(|c| c.tension));
            out.extend_from_slice(&s.attachment_inward_displacement);
        }
    }
    fn step_record(&self) -> StepRecord {
        StepRecord::default()
    }
    fn outline_into(&self, out: &mut Vec<[f64; 2]>) {
        out.extend(mid_surface(self.ring, &self.solution.state));
    }
}

/// `ring.static`: one solve (and an optional sweep, streamed point by point).
pub(super) fn run_static(
    loaded: &LoadedCase,
    recorder: &mut dyn Recorder,
    control: RunControl<'_>,
) -> Result<Summary, RunError> {
    let case = &loaded.case;
    let s = &case.static_analysis;
    let (ring, cables) = case
        .ring_model()
        .map_err(|e| RunError::Setup(e.to_string()))?;
    let reference = mid_surface(&ring, &ring.reference_state());
    let contact = case.contact_params();
    let loads = StaticLoads {
        cables: cables.clone(),
        contraction: s.contraction.unwrap_or(0.0),
        cable_tensions: s.cable_tensions.clone(),
        chamber_pressure: s.chamber_pressure.unwrap_or(0.0),
        contact: contact.enabled().then_some(contact),
        ..Default::default()
    };
    let params = StaticParams::default();
    let points = s.sweep_points.unwrap_or(0);
    let start = Instant::now();
    let solution = match solve_static(&ring, &loads, params) {
        Ok(solution) => solution,
        Err(e) => {
            let message = format!("static solver: {e}");
            return failed_at_setup(loaded, recorder, Some(&reference), message, |s| {
                s.extra.insert("sweep_points".into(), json!(points));
            });
        }
    };
    let sweep = if points > 0 && s.cable_tensions.is_none() {
        let c_end = s.contraction.unwrap_or(0.0);
        let contractions = (0..=points)
            .map(|k| c_end * k as f64 / points as f64)
            .collect();
        let mut sweep =
            ContractionSweep::new(&ring, &cables, contractions, params).with_contact(loads.contact);
        match sweep.solve_next() {
            Ok(first) => Some((sweep, first)),
            Err(e) => {
                let message = format!("sweep failed at point 0 (contraction 0 m): {e}");
                return failed_at_setup(loaded, recorder, Some(&reference), message, |s| {
                    s.extra.insert("sweep_points".into(), json!(points));
                });
            }
        }
    } else {
        None
    };
    let setup_s = start.elapsed().as_secs_f64();
    let width = case.wall.effective_width;
    let model = StaticRun {
        ring: &ring,
        solution,
        sweep,
        width,
        failure: None,
    };
    let sampling = Sampling::OwnLevels {
        end: points as f64,
        interval: None,
        snapshot_every: 0,
    };
    drive(
        loaded,
        model,
        Some(&reference),
        recorder,
        control,
        sampling,
        StaticRun::finished,
        |m, _, summary| {
            let sol = &m.solution;
            summary.statics = Some(StaticSummary {
                enclosed_area_m2: sol.enclosed_area,
                reference_area_m2: sol.reference_area,
                expelled_volume_m3: width * (sol.reference_area - sol.enclosed_area),
                attachment_inward_displacement_m: sol.attachment_inward_displacement.clone(),
                midway_outward_displacement_m: sol.midway_outward_displacement.clone(),
                cable_tension_n: sol.cables.iter().map(|c| c.tension).collect(),
                newton_iterations: sol.info.newton_iterations,
            });
            // A static analysis has no simulated time; its step count is the case's solve's
            // Newton iterations (the sweep's points are the driver's steps).
            summary.simulated_time_s = 0.0;
            summary.steps = sol.info.newton_iterations;
            summary.wall_time_s += setup_s;
            if let Some(failure) = &m.failure {
                summary.message = failure.clone();
            }
            summary.extra.insert("sweep_points".into(), json!(points));
        },
    )
}

/// The dynamic-wall analysis as a driver model: the integrator, its run and the sums over
/// every step's sample that the summary reports. Its own time levels: `max_step` is the step
/// to [`DynamicWallSolver::next_time`].
struct DynamicWallRun<'a> {
    solver: DynamicWallSolver<'a>,
    run: DynamicRun,
    width: f64,
    /// Inner area at rest (m², per slice).
    a0: f64,
    max_expelled: f64,
    /// Samples with a slack cable, and all samples.
    slack_samples: usize,
    samples: usize,
}

impl DynamicWallRun<'_> {
    fn count_sample(&mut self) {
        let s = &self.run.sample;
        self.max_expelled = self
            .max_expelled
            .max(self.width * (self.a0 - s.enclosed_area));
        // At rest a cable is taut with zero tension and zero gap; slack means a gap.
        if s.gaps.iter().any(|&g| g > 1e-9) {
            self.slack_samples += 1;
        }
        self.samples += 1;
    }
}

impl Model for DynamicWallRun<'_> {
    fn time(&self) -> f64 {
        self.run.state.time
    }
    fn max_step(&self) -> f64 {
        self.solver.next_time(&self.run) - self.run.state.time
    }
    fn step(&mut self, dt: f64) -> Result<(), StepError> {
        super::assert_own_level("the dynamic-wall integrator", dt, self.max_step());
        self.solver.step(&mut self.run).map_err(|e| StepError {
            message: format!("dynamic-wall solver: {e}"),
        })?;
        self.count_sample();
        Ok(())
    }
    fn channels(&self) -> Vec<Channel> {
        let n = self.run.sample.tensions.len();
        let ch = |path, units, width, flag, description| Channel {
            flag,
            ..Channel::new(path, units, width, description)
        };
        vec![
            ch(
                "chamber/volume_change",
                "m^3",
                1,
                false,
                "w_eff (A - A_0): chamber volume change of the slice",
            ),
            ch(
                "chamber/expelled_volume",
                "m^3",
                1,
                false,
                "w_eff (A_0 - A)",
            ),
            ch(
                "chamber/pressure",
                "Pa",
                1,
                false,
                "prescribed uniform chamber pressure",
            ),
            ch(
                "cables/contraction",
                "m",
                1,
                false,
                "prescribed cable contraction c(t)",
            ),
            ch("cables/tension", "N", n, false, "cable tensions"),
            ch("cables/gap", "m", n, false, "cable slack L - |x - O|"),
            ch(
                "cables/taut",
                "1",
                n,
                true,
                "cable in the taut (active) set",
            ),
            ch(
                "energy/kinetic",
                "J",
                1,
                false,
                "kinetic energy of the wall slice",
            ),
            ch(
                "energy/elastic",
                "J",
                1,
                false,
                "elastic energy of the wall slice",
            ),
            ch(
                "energy/dissipated",
                "J",
                1,
                false,
                "energy dissipated by Kelvin-Voigt damping so far",
            ),
            ch(
                "energy/algorithmic_dissipation",
                "J",
                1,
                false,
                "energy dissipated by the generalised-alpha integrator so far (0 for the \
                 trapezoidal rule, dynamic_wall.spectral_radius = 1)",
            ),
            ch(
                "energy/cable_work",
                "J",
                1,
                false,
                "work done by the cables on the wall so far",
            ),
            ch(
                "energy/pressure_work",
                "J",
                1,
                false,
                "work done by the chamber pressure so far",
            ),
        ]
    }
    fn record_into(&self, out: &mut Vec<f64>) {
        let s = &self.run.sample;
        let (width, a0) = (self.width, self.a0);
        out.extend_from_slice(&[
            width * (s.enclosed_area - a0),
            width * (a0 - s.enclosed_area),
            s.chamber_pressure,
            s.contraction,
        ]);
        out.extend_from_slice(&s.tensions);
        out.extend_from_slice(&s.gaps);
        out.extend(s.taut.iter().map(|&t| if t { 1.0 } else { 0.0 }));
        out.extend_from_slice(&[
            s.kinetic_energy,
            s.elastic_energy,
            s.dissipated_energy,
            s.algorithmic_dissipation,
            s.cable_work,
            s.pressure_work,
        ]);
    }
    fn step_record(&self) -> StepRecord {
        StepRecord::default()
    }
    fn outline_into(&self, out: &mut Vec<[f64; 2]>) {
        out.extend(self.solver.snapshot(&self.run.state).nodes);
    }
}

/// `ring.dynamic-wall`: the wall alone under the cable programme.
pub(super) fn run_dynamic_wall(
    loaded: &LoadedCase,
    recorder: &mut dyn Recorder,
    control: RunControl<'_>,
) -> Result<Summary, RunError> {
    let case = &loaded.case;
    let d = &case.dynamic_wall;
    let (ring, cables) = case
        .ring_model()
        .map_err(|e| RunError::Setup(e.to_string()))?;
    let width = case.wall.effective_width;
    let rod_length = case.actuation.rod_length;
    let w = case.actuation.angular_velocity();
    let (c_max, t_pull, t_hold, t_release) = (
        d.contraction.unwrap_or(2.0 * rod_length),
        d.pull_time.unwrap_or(0.5),
        d.hold_time.unwrap_or(0.0),
        d.release_time.unwrap_or(0.01),
    );
    let programme = d.programme.unwrap_or(WallProgramme::PullRelease);
    let period = d.period;
    let contraction = move |t: f64| match programme {
        WallProgramme::Tensions => 0.0,
        WallProgramme::Rod => rod::contraction(rod_length, w * t),
        WallProgramme::PullRelease => {
            let t = period.map_or(t, |p| t.rem_euclid(p));
            if t <= t_pull {
                c_max * t / t_pull
            } else if t <= t_pull + t_hold {
                c_max
            } else {
                c_max * (1.0 - (t - t_pull - t_hold) / t_release).max(0.0)
            }
        }
    };
    let pressure = d.chamber_pressure.unwrap_or(0.0);
    let chamber_pressure = move |_t: f64| pressure;
    let prescribed = d.cable_tensions.clone().unwrap_or_default();
    let tensions = move |_t: f64| prescribed.clone();
    let loads = DynamicLoads {
        cables,
        contraction: &contraction,
        chamber_pressure: &chamber_pressure,
        tensions: (programme == WallProgramme::Tensions)
            .then_some(&tensions as &dyn Fn(f64) -> Vec<f64>),
    };
    let step = case.time.step;
    let snapshot_every = (case.output.snapshot_interval / step).round().max(1.0) as usize;
    let defaults = DynamicParams::default();
    let params = DynamicParams {
        time_step: step,
        end_time: case.time.end,
        snapshot_every,
        spectral_radius: (case.dynamic_wall.spectral_radius).unwrap_or(defaults.spectral_radius),
        ..defaults
    };
    let reference = mid_surface(&ring, &ring.reference_state());
    let started = DynamicWallSolver::try_new(&ring, &loads, params).and_then(|solver| {
        let run = solver.start(solver.rest_state())?;
        Ok((solver, run))
    });
    let (solver, run) = match started {
        Ok(started) => started,
        Err(e) => {
            let message = format!("dynamic-wall solver: {e}");
            return failed_at_setup(loaded, recorder, Some(&reference), message, |_| {});
        }
    };
    let mut model = DynamicWallRun {
        solver,
        run,
        width,
        a0: crate::structure::area::inner_area(&ring, &ring.reference_state()),
        max_expelled: 0.0,
        slack_samples: 0,
        samples: 0,
    };
    model.count_sample();
    let sampling = Sampling::OwnLevels {
        end: case.time.end,
        interval: Some(case.output.interval),
        snapshot_every,
    };
    drive(
        loaded,
        model,
        Some(&reference),
        recorder,
        control,
        sampling,
        |m: &DynamicWallRun| m.run.finished(),
        |m, _, summary| {
            let info = &m.run.info;
            summary.steps = info.steps;
            let extra = &mut summary.extra;
            extra.insert("max_expelled_volume_m3".into(), json!(m.max_expelled));
            extra.insert(
                "slack_time_fraction".into(),
                json!(m.slack_samples as f64 / m.samples.max(1) as f64),
            );
            extra.insert(
                "energy_balance_error".into(),
                json!(info.max_relative_energy_balance_error),
            );
            extra.insert("newton_iterations".into(), json!(info.newton_iterations));
            extra.insert("halved_steps".into(), json!(info.halved_steps));
        },
    )
}

/// `ring.free-inflation`: contract to the full stroke, let the cables go, time the recovery
/// (`analyses::free_inflation`), streaming the coupled model's datasets and wall outlines; the
/// run ends at 99 % recovery.
pub(super) fn run_free_inflation(
    loaded: &LoadedCase,
    recorder: &mut dyn Recorder,
    control: RunControl<'_>,
) -> Result<Summary, RunError> {
    let case = &loaded.case;
    let model = match FreeInflation::try_new(case.coupled_params(), case.time.end) {
        Ok(model) => model,
        Err(e) => {
            let message = format!("coupled solver: {e}");
            return failed_at_setup(loaded, recorder, None, message, |_| {});
        }
    };
    let mut reference = Vec::new();
    model.outline_into(&mut reference);
    let sampling = Sampling::OwnLevels {
        end: model.time_limit(),
        interval: Some(case.output.interval),
        snapshot_every: (case.output.snapshot_interval / case.time.step)
            .round()
            .max(1.0) as usize,
    };
    drive(
        loaded,
        model,
        Some(&reference),
        recorder,
        control,
        sampling,
        FreeInflation::recovered,
        |m, _, summary| {
            summary.steps = m.model().info().steps;
            if let Some(info) = m.info() {
                summary.simulated_time_s = info.release_time_s + info.inflation_time_99_s;
                let extra = &mut summary.extra;
                extra.insert("inflation_time_s".into(), json!(info.inflation_time_s));
                extra.insert(
                    "inflation_time_99_s".into(),
                    json!(info.inflation_time_99_s),
                );
                extra.insert(
                    "max_expelled_volume_m3".into(),
                    json!(info.max_expelled_volume_m3),
                );
                extra.insert("release_time_s".into(), json!(info.release_time_s));
            }
            let info = m.model().info();
            let extra = &mut summary.extra;
            extra.insert(
                "energy_balance_error".into(),
                json!(info.max_relative_energy_balance_error),
            );
            extra.insert(
                "energy_balance_error_ground".into(),
                json!(info.max_relative_energy_balance_error_ground),
            );
            extra.insert(
                "mass_balance_error".into(),
                json!(info.max_relative_mass_balance_error),
            );
            extra.insert(
                "volume_constraint_error".into(),
                json!(info.max_relative_volume_constraint_error),
            );
        },
    )
}
