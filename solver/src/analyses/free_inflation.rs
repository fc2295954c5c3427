//! Free inflation (ring model): contract to the full stroke at the rod's rate, let the cables
//! go at the rod's half turn, and time the recovery of the expelled volume (docs/physics.md
//! §6.6).

use crate::coupled::fluid_index as fi;
use crate::coupled::{CoupledError, CoupledModel, CoupledParams};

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
    pub steps: usize,
}

/// Free inflation: the rod contracts the cables to the full stroke (α from 0 to π at the
/// case's w, with its spin-up), the cables are then let go (c = 0, they go slack) and the wall
/// springs back against the water, refilling through valve and nozzle. Reports the time from
/// release to 95 % and 99 % recovery of the expelled volume (linear interpolation between
/// steps). Fails with `CoupledError::Invalid` if 99 % is not reached within `max_time` after
/// release.
pub fn free_inflation(
    mut params: CoupledParams,
    max_time: f64,
) -> Result<FreeInflationInfo, CoupledError> {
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
    let mut model = CoupledModel::try_new(params)?;
    let n_contract = (t_release / h).ceil() as usize;
    for k in 1..=n_contract {
        let t = (k as f64 * t_release / n_contract as f64).min(t_release);
        model.advance(t - model.state().time)?;
    }
    let expelled = |m: &CoupledModel| m.reference_volume() - m.fluid(fi::VOLUME);
    let v_max = expelled(&model);
    let (mut t95, mut t99) = (None, None);
    let mut previous = (model.state().time, v_max);
    while model.state().time < t_release + max_time && t99.is_none() {
        model.advance(h)?;
        let now = (model.state().time, expelled(&model));
        for (level, slot) in [(0.05, &mut t95), (0.01, &mut t99)] {
            let target = level * v_max;
            if slot.is_none() && now.1 <= target {
                let f = (previous.1 - target) / (previous.1 - now.1);
                *slot = Some(previous.0 + f * (now.0 - previous.0) - t_release);
            }
        }
        previous = now;
    }
    match (t95, t99) {
        (Some(a), Some(b)) => Ok(FreeInflationInfo {
            release_time_s: t_release,
            max_expelled_volume_m3: v_max,
            inflation_time_s: a,
            inflation_time_99_s: b,
            steps: model.info().steps,
        }),
        _ => Err(CoupledError::Invalid(format!(
            "free inflation: 99 % recovery not reached within {max_time} s after release \
             (expelled {:.3e} of {v_max:.3e} m³ left)",
            expelled(&model)
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Free inflation of the robot: contract to the full stroke, let go, time the recovery. The
    /// wall springs back in 0.2 s (95 %), far faster than the paper's empirical 0.67 s (the figure
    /// to compare with in docs/validation.md); 99 % takes longer than 95 %.
    #[test]
    fn free_inflation_recovers_the_expelled_volume() {
        let mut p = CoupledParams::robot_test1();
        p.ring.n_elements = 32;
        p.integrator.time_step = 2e-3;
        let info = free_inflation(p, 3.0).unwrap();
        println!("{info:?}");
        assert!((90e-6..110e-6).contains(&info.max_expelled_volume_m3));
        assert!(
            (0.15..0.3).contains(&info.inflation_time_s),
            "95 % recovery {} s (measured 0.199 s at 32 elements, 2 ms)",
            info.inflation_time_s
        );
        assert!(info.inflation_time_99_s > info.inflation_time_s);
    }
}
