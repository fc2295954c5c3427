//! Free inflation (ring model): contract to the full stroke at the rod's rate, let the cables
//! go at the rod's half turn, and time the recovery of the expelled volume (docs/physics.md
//! §6.6).

use crate::coupled::fluid_index as fi;
use crate::coupled::{CoupledError, CoupledModel, CoupledParams};
use crate::output::{Channel, StepRecord};
use crate::time::{Model, StepError};

/// Result of [`free_inflation`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeInflationInfo {
    /// Release time (s): when the rod reached the full stroke α = π.
    pub release_time_s: f64,
    /// Expelled volume at release (m³).
    pub max_expelled_volume_m3: f64,
    /// Release to 95 % recovery of the expelled volume (s).
    pub inflation_time_s: f64,
    /// Release to 99 % recovery (s).
    pub inflation_time_99_s: f64,
    /// The coupled model's accepted steps.
    pub steps: usize,
}

/// Free inflation: the rod contracts the cables to the full stroke (α from 0 to π at the
/// case's w, with its spin-up), the cables are then let go (c = 0, they go slack) and the wall
/// springs back against the water, refilling through valve and nozzle. Reports the time from
/// release to 95 % and 99 % recovery of the expelled volume (linear interpolation between
/// steps). Fails with `CoupledError::Invalid` if 99 % is not reached within `max_time` after
/// release. A thin loop over [`FreeInflation`].
pub fn free_inflation(
    params: CoupledParams,
    max_time: f64,
) -> Result<FreeInflationInfo, CoupledError> {
    let mut run = FreeInflation::try_new(params, max_time)?;
    while !run.recovered() {
        run.step()?;
    }
    Ok(run.info().expect("a recovered run has both recovery times"))
}

/// A free-inflation run in progress, one coupled step per [`FreeInflation::step`]: first
/// `ceil(t_release / Δt)` equal steps to the release, then steps of Δt until 99 % recovery.
pub struct FreeInflation {
    model: CoupledModel,
    release_time: f64,
    contraction_steps: usize,
    contraction_done: usize,
    time_step: f64,
    max_time: f64,
    /// Expelled volume at release (m³); `None` while contracting.
    max_expelled: Option<f64>,
    /// Release to 95 % and 99 % recovery (s), once reached.
    recovery: [Option<f64>; 2],
    /// (time, expelled volume) after the previous step.
    previous: (f64, f64),
}

impl FreeInflation {
    /// The coupled model of `params` at rest, its rod set to let go at the full stroke;
    /// `max_time` (s) after release the run fails if 99 % recovery is not reached.
    pub fn try_new(mut params: CoupledParams, max_time: f64) -> Result<Self, CoupledError> {
        let probe = CoupledModel::try_new(params.clone())?;
        // α(t) = π: invert the spin-up law by Newton on α(t) − π.
        let w = params.rod.angular_velocity;
        let mut t_release = std::f64::consts::PI / w + params.rod.spin_up_time;
        for _ in 0..50 {
            let f = probe.rod_angle(t_release) - std::f64::consts::PI;
            t_release -= f / probe.rod_speed(t_release);
        }
        params.rod.release_time = Some(t_release);
        let h = params.integrator.time_step;
        let model = CoupledModel::try_new(params)?;
        Ok(FreeInflation {
            model,
            release_time: t_release,
            contraction_steps: (t_release / h).ceil() as usize,
            contraction_done: 0,
            time_step: h,
            max_time,
            max_expelled: None,
            recovery: [None, None],
            previous: (0.0, 0.0),
        })
    }

    /// The coupled model now.
    pub fn model(&self) -> &CoupledModel {
        &self.model
    }

    /// When the cables are let go (s).
    pub fn release_time(&self) -> f64 {
        self.release_time
    }

    /// Latest time the run may reach before it fails (s).
    pub fn time_limit(&self) -> f64 {
        self.release_time + self.max_time
    }

    /// The time the next step ends on (s).
    pub fn next_time(&self) -> f64 {
        if self.contraction_done < self.contraction_steps {
            let k = self.contraction_done + 1;
            (k as f64 * self.release_time / self.contraction_steps as f64).min(self.release_time)
        } else {
            self.model.state().time + self.time_step
        }
    }

    /// Whether 99 % of the expelled volume has come back.
    pub fn recovered(&self) -> bool {
        self.recovery[1].is_some()
    }

    fn expelled(&self) -> f64 {
        self.model.reference_volume() - self.model.fluid(fi::VOLUME)
    }

    /// One coupled step: towards the release, or of Δt after it, timing the recoveries.
    pub fn step(&mut self) -> Result<(), CoupledError> {
        assert!(
            !self.recovered(),
            "a free-inflation step after 99 % recovery"
        );
        if self.contraction_done < self.contraction_steps {
            let t = self.next_time();
            self.model.advance(t - self.model.state().time)?;
            self.contraction_done += 1;
            if self.contraction_done == self.contraction_steps {
                let v_max = self.expelled();
                self.max_expelled = Some(v_max);
                self.previous = (self.model.state().time, v_max);
            }
            return Ok(());
        }
        let v_max = self.max_expelled.expect("released after the contraction");
        if self.model.state().time >= self.time_limit() {
            return Err(CoupledError::Invalid(format!(
                "free inflation: 99 % recovery not reached within {} s after release \
                 (expelled {:.3e} of {v_max:.3e} m³ left)",
                self.max_time,
                self.expelled()
            )));
        }
        self.model.advance(self.time_step)?;
        let now = (self.model.state().time, self.expelled());
        let (previous, t_release) = (self.previous, self.release_time);
        for (level, slot) in [0.05, 0.01].into_iter().zip(&mut self.recovery) {
            let target = level * v_max;
            if slot.is_none() && now.1 <= target {
                let f = (previous.1 - target) / (previous.1 - now.1);
                *slot = Some(previous.0 + f * (now.0 - previous.0) - t_release);
            }
        }
        self.previous = now;
        Ok(())
    }

    /// The result, once recovered.
    pub fn info(&self) -> Option<FreeInflationInfo> {
        match (self.max_expelled, self.recovery) {
            (Some(v_max), [Some(a), Some(b)]) => Some(FreeInflationInfo {
                release_time_s: self.release_time,
                max_expelled_volume_m3: v_max,
                inflation_time_s: a,
                inflation_time_99_s: b,
                steps: self.model.info().steps,
            }),
            _ => None,
        }
    }
}

/// The run as a driver model: the coupled model's time, datasets, record and outline; its own
/// time levels (`max_step` is the step to [`FreeInflation::next_time`]). The solver counters
/// stay out of the summary, which keeps the keys it had.
impl Model for FreeInflation {
    fn time(&self) -> f64 {
        self.model.time()
    }
    fn max_step(&self) -> f64 {
        self.next_time() - self.model.time()
    }
    fn step(&mut self, dt: f64) -> Result<(), StepError> {
        super::assert_own_level("free inflation", dt, self.max_step());
        FreeInflation::step(self).map_err(|e| StepError {
            message: format!("coupled solver: {e}"),
        })
    }
    fn channels(&self) -> Vec<Channel> {
        self.model.channels()
    }
    fn record_into(&self, out: &mut Vec<f64>) {
        self.model.record_into(out)
    }
    fn step_record(&self) -> StepRecord {
        self.model.step_record()
    }
    fn outline_into(&self, out: &mut Vec<[f64; 2]>) {
        self.model.outline_into(out)
    }
    fn stage_times(&self) -> Vec<(&'static str, f64)> {
        self.model.stage_times()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Free inflation of the robot: contract to the full stroke, let go, time the recovery. The
    /// wall springs back in 0.2 s (95 %), far faster than the paper's empirical 0.67 s (the figure
    /// to compare with in docs/validation.md §6); 99 % takes longer than 95 %. At 32 elements and
    /// 2 ms, measured 0.1969 s (95 %) and 0.2077 s (99 %) with events located; asserted to 1 %
    /// (the spread over 32-128 elements and 1-4 ms is 0.197-0.213 s).
    #[test]
    fn free_inflation_recovers_the_expelled_volume() {
        let mut p = CoupledParams::robot_test1();
        p.ring.n_elements = 32;
        p.integrator.time_step = 2e-3;
        let info = free_inflation(p, 3.0).unwrap();
        println!("{info:?}");
        assert!((90e-6..110e-6).contains(&info.max_expelled_volume_m3));
        assert!(
            (info.inflation_time_s - 0.1969).abs() < 2e-3,
            "95 % recovery {} s (measured 0.1969 s at 32 elements, 2 ms)",
            info.inflation_time_s
        );
        assert!(
            (info.inflation_time_99_s - 0.2077).abs() < 2e-3,
            "99 % recovery {} s (measured 0.2077 s)",
            info.inflation_time_99_s
        );
    }
}
