//! Metrics of a run read from its result file (definitions: docs/physics.md §3).
//!
//! Cycles are rod revolutions: cycle k runs from the time the rod angle reaches 2πk to the time
//! it reaches 2π(k+1), located by linear interpolation between samples (so a motor whose speed
//! varies is followed); without `/rod/angle`, from the period 2π/w of the case's
//! `actuation.angular_velocity`, from t = 0. The averaging window is, as in the summary, the whole
//! cycles that start at or after half the stored time (else the plain last half).
//!
//! Signals are samples at the output times; integrals use the trapezoid rule on them, exact for
//! piecewise-linear signals, with partial intervals at window ends. The headline swim numbers
//! (mean speed, stroke ratio, ...) come from the solver's own [`swim_metrics`], fed with the
//! stored samples, so that `post` and `run` agree by construction.

use crate::result::RunResult;
use softjet_solver::output::metrics::{swim_metrics, SwimMetrics};
use softjet_solver::time::StepRecord;
use std::collections::BTreeMap;
use std::f64::consts::{PI, TAU};

/// Standard gravity, m/s², for the cost of transport.
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// The value of a sampled signal at `t`, linear between samples, held beyond the ends.
pub fn interpolate(time: &[f64], values: &[f64], t: f64) -> f64 {
    assert_eq!(time.len(), values.len(), "one value per sample");
    assert!(!time.is_empty(), "interpolating an empty signal");
    let i = time.partition_point(|&s| s < t);
    if i == 0 {
        return values[0];
    }
    if i >= time.len() {
        return values[time.len() - 1];
    }
    let (t0, t1) = (time[i - 1], time[i]);
    if t1 == t0 {
        return values[i];
    }
    values[i - 1] + (t - t0) / (t1 - t0) * (values[i] - values[i - 1])
}

/// ∫ f dt over [a, b] of the piecewise-linear interpolant of the samples (trapezoid rule).
pub fn integrate(time: &[f64], values: &[f64], a: f64, b: f64) -> f64 {
    integrate_with(time, values, a, b, |v| v)
}

/// ∫ g(f) dt over [a, b], with g applied to the samples before the trapezoid rule.
pub fn integrate_with(time: &[f64], values: &[f64], a: f64, b: f64, g: impl Fn(f64) -> f64) -> f64 {
    assert_eq!(time.len(), values.len(), "one value per sample");
    if b <= a || time.len() < 2 {
        return 0.0;
    }
    let mut sum = 0.0;
    for i in 1..time.len() {
        let (t0, t1) = (time[i - 1].max(a), time[i].min(b));
        if t1 <= t0 {
            continue;
        }
        let f0 = g(interpolate(&time[i - 1..=i], &values[i - 1..=i], t0));
        let f1 = g(interpolate(&time[i - 1..=i], &values[i - 1..=i], t1));
        sum += 0.5 * (f0 + f1) * (t1 - t0);
    }
    sum
}

/// The time average of a signal over [a, b].
pub fn cycle_average(time: &[f64], values: &[f64], a: f64, b: f64) -> f64 {
    integrate(time, values, a, b) / (b - a)
}

/// Cycle boundaries from the rod angle: the times at which it reaches whole multiples of 2π
/// (the first boundary is the first sample when the angle starts at a multiple).
pub fn cycle_boundaries_from_angle(time: &[f64], angle: &[f64]) -> Vec<f64> {
    assert_eq!(time.len(), angle.len(), "one angle per sample");
    let mut out = Vec::new();
    if time.is_empty() {
        return out;
    }
    let mut k = (angle[0] / TAU - 1e-9).ceil();
    if (angle[0] - k * TAU).abs() < 1e-9 {
        out.push(time[0]);
        k += 1.0;
    }
    for i in 1..time.len() {
        while angle[i] >= k * TAU - 1e-12 && angle[i - 1] < k * TAU {
            let s = (k * TAU - angle[i - 1]) / (angle[i] - angle[i - 1]);
            out.push(time[i - 1] + s * (time[i] - time[i - 1]));
            k += 1.0;
        }
    }
    out
}

/// Cycle boundaries k·period from t = 0 up to `end`.
pub fn cycle_boundaries_from_period(period: f64, end: f64) -> Vec<f64> {
    assert!(period > 0.0, "a cycle period must be positive");
    let n = (end / period + 1e-9).floor() as usize;
    (0..=n).map(|k| k as f64 * period).collect()
}

/// The averaging window: whole cycles starting at or after half the end time, else the last
/// half. Returns the window and the indices of the cycles in it.
pub fn averaging_window(
    boundaries: &[f64],
    start: f64,
    end: f64,
) -> ((f64, f64), std::ops::Range<usize>) {
    let half = start + 0.5 * (end - start);
    let n_cycles = boundaries.len().saturating_sub(1);
    let first = (0..n_cycles).find(|&k| boundaries[k] >= half - 1e-9);
    match first {
        Some(k) => ((boundaries[k], boundaries[n_cycles]), k..n_cycles),
        None => ((half, end), 0..0),
    }
}

/// Metrics of one cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct CycleMetrics {
    /// Cycle number (0 = the first rod revolution).
    pub index: usize,
    /// Start and end, s.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
    /// (x(end) − x(start)) / duration, m/s.
    pub mean_speed_m_per_s: f64,
    /// ∫ F dt over the cycle of every force under `/body` (units N), by dataset name, N s.
    pub impulse_n_s: BTreeMap<String, f64>,
    /// max − min of the expelled volume within the cycle, m³.
    pub expelled_volume_m3: f64,
    /// expelled_volume / (A_n D_n).
    pub stroke_ratio: f64,
    /// Water in through the valve, ∫ max(Q_v, 0) dt, m³ (None without `/valve/flow_rate`).
    pub refill_valve_m3: Option<f64>,
    /// Water in backwards through the nozzle, ∫ max(−Q_n, 0) dt, m³.
    pub refill_nozzle_m3: Option<f64>,
    /// Fraction of the cycle's time with at least one slack cable (None without `/cables/taut`).
    pub slack_fraction: Option<f64>,
}

/// Metrics of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunMetrics {
    /// The solver's swim metrics on the stored samples.
    pub swim: SwimMetrics,
    /// Every whole cycle of the run.
    pub cycles: Vec<CycleMetrics>,
    /// The averaging window, s.
    pub window: (f64, f64),
    /// Cycles in the window.
    pub window_cycles: std::ops::Range<usize>,
    /// Where the cycle boundaries came from ("rod angle" or "case period").
    pub cycle_source: &'static str,
    /// Mean over the window's cycles of each force's impulse per cycle, N s.
    pub impulse_per_cycle_n_s: BTreeMap<String, f64>,
    /// Mean thrust over the window, N.
    pub mean_thrust_n: f64,
    /// Time fraction with at least one slack cable over the window.
    pub slack_fraction: Option<f64>,
    /// Refill through the valve per cycle (window mean), m³.
    pub refill_valve_per_cycle_m3: Option<f64>,
    /// Refill backwards through the nozzle per cycle (window mean), m³.
    pub refill_nozzle_per_cycle_m3: Option<f64>,
    /// Mean kinetic-energy flux of the jet (body frame) over the window, W.
    pub jet_power_w: Option<f64>,
    /// Mean thrust × mean speed, W.
    pub thrust_power_w: f64,
    /// Froude-type propulsive efficiency T̄ Ū / P̄_jet.
    pub propulsive_efficiency: Option<f64>,
    /// Mean input (motor) power over the window, W.
    pub input_power_w: Option<f64>,
    /// Input energy / (M g distance) over the window (None without `/energy/motor_work`).
    pub cost_of_transport: Option<f64>,
    /// Jet energy / (M g distance): the hydrodynamic part, available without a motor model.
    pub jet_cost_of_transport: Option<f64>,
}

/// Why metrics could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricsError {
    /// A dataset every swim metric needs is absent.
    #[error("the result has no {0} (needed for swim metrics)")]
    Missing(&'static str),
    /// Fewer than two samples.
    #[error("the result has {0} samples; metrics need at least two")]
    TooShort(usize),
}

/// Computes the metrics of a swim run.
pub fn run_metrics(r: &RunResult) -> Result<RunMetrics, MetricsError> {
    let t = &r.time;
    if t.len() < 2 {
        return Err(MetricsError::TooShort(t.len()));
    }
    let position = r
        .scalar("body/position")
        .ok_or(MetricsError::Missing("/body/position"))?;
    let zeros = vec![0.0; t.len()];
    let thrust = r.scalar("body/thrust").unwrap_or(&zeros);
    let expelled: Vec<f64> = match (
        r.scalar("chamber/expelled_volume"),
        r.scalar("chamber/volume"),
    ) {
        (Some(v), _) => v.to_vec(),
        (None, Some(v)) => v.iter().map(|&x| v[0] - x).collect(),
        (None, None) => zeros.clone(),
    };
    let nozzle_flow = r.scalar("nozzle/flow_rate");
    let valve_flow = r.scalar("valve/flow_rate");
    let diameter = r.case_f64("nozzle.diameter").unwrap_or(f64::NAN);
    let a_d = 0.25 * PI * diameter * diameter * diameter;
    let (t0, t_end) = (t[0], t[t.len() - 1]);

    let (boundaries, cycle_source) = match (
        r.scalar("rod/angle"),
        r.case_f64("actuation.angular_velocity"),
    ) {
        (Some(angle), _) => (cycle_boundaries_from_angle(t, angle), "rod angle"),
        (None, Some(w)) if w > 0.0 => (cycle_boundaries_from_period(TAU / w, t_end), "case period"),
        _ => (vec![t0, t_end], "whole run"),
    };
    let (window, window_cycles) = averaging_window(&boundaries, t0, t_end);

    // The solver's metrics on the samples (its cycles start at 0 with the case's period).
    let history: Vec<StepRecord> = (0..t.len())
        .map(|i| StepRecord {
            time: t[i],
            position: position[i],
            velocity: r.scalar("body/velocity").map_or(0.0, |v| v[i]),
            thrust: thrust[i],
            expelled_volume: expelled[i],
            nozzle_flow_rate: nozzle_flow.map_or(0.0, |q| q[i]),
            inflow_rate: valve_flow.map_or(0.0, |q| q[i]),
        })
        .collect();
    let period = match boundaries.len() {
        0 | 1 => t_end - t0,
        n => (boundaries[n - 1] - boundaries[0]) / (n - 1) as f64,
    };
    let swim = swim_metrics(&history, period.max(f64::MIN_POSITIVE), a_d);

    let forces: Vec<&crate::result::Series> = r
        .series
        .values()
        .filter(|s| s.path.starts_with("body/") && s.units == "N" && s.width == 1)
        .collect();
    let taut = r.series.get("cables/taut");
    let any_slack: Option<Vec<f64>> = taut.map(|s| {
        s.values
            .chunks_exact(s.width.max(1))
            .map(|row| f64::from(u8::from(row.contains(&0.0))))
            .collect()
    });

    let mut cycles = Vec::new();
    for k in 0..boundaries.len().saturating_sub(1) {
        let (a, b) = (boundaries[k], boundaries[k + 1]);
        let impulse_n_s = forces
            .iter()
            .map(|s| (short_name(&s.path), integrate(t, &s.values, a, b)))
            .collect();
        let v = range_within(t, &expelled, a, b);
        cycles.push(CycleMetrics {
            index: k,
            start_s: a,
            end_s: b,
            mean_speed_m_per_s: (interpolate(t, position, b) - interpolate(t, position, a))
                / (b - a),
            impulse_n_s,
            expelled_volume_m3: v,
            stroke_ratio: v / a_d,
            refill_valve_m3: valve_flow.map(|q| integrate_with(t, q, a, b, |x| x.max(0.0))),
            refill_nozzle_m3: nozzle_flow.map(|q| integrate_with(t, q, a, b, |x| (-x).max(0.0))),
            slack_fraction: any_slack.as_ref().map(|s| held_fraction(t, s, a, b)),
        });
    }

    let in_window = &cycles[window_cycles.clone()];
    let mean_of = |f: &dyn Fn(&CycleMetrics) -> Option<f64>| -> Option<f64> {
        let xs: Vec<f64> = in_window.iter().filter_map(f).collect();
        (!xs.is_empty()).then(|| xs.iter().sum::<f64>() / xs.len() as f64)
    };
    let impulse_per_cycle_n_s = forces
        .iter()
        .filter_map(|s| {
            let name = short_name(&s.path);
            mean_of(&|c| c.impulse_n_s.get(&name).copied()).map(|x| (name, x))
        })
        .collect();
    let (ta, tb) = window;
    let duration = tb - ta;
    let distance = interpolate(t, position, tb) - interpolate(t, position, ta);
    let mean_speed = distance / duration;
    let mean_thrust = cycle_average(t, thrust, ta, tb);
    let rho = r.case_f64("fluid.density").unwrap_or(1000.0);
    let mass = r.case_f64("body.mass");
    let jet_energy = match (
        r.scalar("energy/jet"),
        nozzle_flow,
        r.scalar("nozzle/velocity"),
    ) {
        (Some(e), _, _) => Some(interpolate(t, e, tb) - interpolate(t, e, ta)),
        (None, Some(q), Some(u)) => {
            // ½ ρ Q u² of the outflow; backflow is not jet.
            let p: Vec<f64> = q
                .iter()
                .zip(u)
                .map(|(&q, &u)| 0.5 * rho * q.max(0.0) * u * u)
                .collect();
            Some(integrate(t, &p, ta, tb))
        }
        _ => None,
    };
    let input_energy = r
        .scalar("energy/motor_work")
        .map(|e| interpolate(t, e, tb) - interpolate(t, e, ta));
    let weight_distance = mass.map(|m| m * STANDARD_GRAVITY * distance);
    let cot = |e: Option<f64>| match (e, weight_distance) {
        (Some(e), Some(wd)) if wd > 0.0 => Some(e / wd),
        _ => None,
    };
    let thrust_power = mean_thrust * mean_speed;
    Ok(RunMetrics {
        swim,
        window,
        window_cycles: window_cycles.clone(),
        cycle_source,
        impulse_per_cycle_n_s,
        mean_thrust_n: mean_thrust,
        slack_fraction: any_slack.as_ref().map(|s| held_fraction(t, s, ta, tb)),
        refill_valve_per_cycle_m3: mean_of(&|c| c.refill_valve_m3),
        refill_nozzle_per_cycle_m3: mean_of(&|c| c.refill_nozzle_m3),
        jet_power_w: jet_energy.map(|e| e / duration),
        thrust_power_w: thrust_power,
        propulsive_efficiency: jet_energy
            .filter(|&e| e > 0.0)
            .map(|e| thrust_power / (e / duration)),
        input_power_w: input_energy.map(|e| e / duration),
        cost_of_transport: cot(input_energy),
        jet_cost_of_transport: cot(jet_energy),
        cycles,
    })
}

fn short_name(path: &str) -> String {
    path.rsplit('/').next().unwrap_or(path).to_string()
}

/// max − min of the signal over [a, b] (samples inside plus the interpolated ends).
fn range_within(time: &[f64], values: &[f64], a: f64, b: f64) -> f64 {
    let mut lo = interpolate(time, values, a).min(interpolate(time, values, b));
    let mut hi = interpolate(time, values, a).max(interpolate(time, values, b));
    for (&t, &v) in time.iter().zip(values) {
        if t > a && t < b {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    hi - lo
}

/// Fraction of [a, b] during which a 0/1 flag is 1, each sample holding over the interval that
/// ends at it (the state over the step that produced it).
pub fn held_fraction(time: &[f64], flag: &[f64], a: f64, b: f64) -> f64 {
    assert_eq!(time.len(), flag.len(), "one flag per sample");
    let mut on = 0.0;
    for i in 1..time.len() {
        let (t0, t1) = (time[i - 1].max(a), time[i].min(b));
        if t1 > t0 && flag[i] != 0.0 {
            on += t1 - t0;
        }
    }
    on / (b - a)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn samples(end: f64, dt: f64) -> Vec<f64> {
        let n = (end / dt).round() as usize;
        (0..=n).map(|i| i as f64 * dt).collect()
    }

    #[test]
    fn cycle_average_of_a_pure_sinusoid_is_its_offset() {
        // u = U + A sin(2π t / P): over any whole cycle the average is U, to the trapezoid
        // rule's error, which vanishes for a whole period of a sampled sinusoid.
        let (u, amp, period) = (0.05, 0.02, 1.67);
        let t = samples(20.0, 1e-2);
        let v: Vec<f64> = t
            .iter()
            .map(|&t| u + amp * (TAU * t / period).sin())
            .collect();
        for k in 0..10 {
            let (a, b) = (k as f64 * period, (k + 1) as f64 * period);
            let m = cycle_average(&t, &v, a, b);
            assert!((m - u).abs() < 1e-6, "cycle {k}: {m}");
        }
        // Over half a cycle it is not: U + 2A/π.
        let half = cycle_average(&t, &v, 0.0, 0.5 * period);
        assert!((half - (u + 2.0 * amp / PI)).abs() < 1e-4, "{half}");
    }

    #[test]
    fn impulse_of_a_half_sine_pulse_is_two_a_tau_over_pi() {
        // F = A sin(π t/τ) for 0 < t < τ, zero for the rest of the cycle: I = 2 A τ / π.
        let (amp, tau, period) = (0.3, 0.8, 1.67);
        let t = samples(5.0 * period, 1e-3);
        let f: Vec<f64> = t
            .iter()
            .map(|&t| {
                let s = t % period;
                if s < tau {
                    amp * (PI * s / tau).sin()
                } else {
                    0.0
                }
            })
            .collect();
        let expected = 2.0 * amp * tau / PI;
        for k in 0..5 {
            let i = integrate(&t, &f, k as f64 * period, (k + 1) as f64 * period);
            assert!(
                (i - expected).abs() < 1e-6 * expected + 1e-6,
                "{i} vs {expected}"
            );
        }
    }

    #[test]
    fn integrate_is_exact_for_piecewise_linear_data_and_partial_intervals() {
        let t = [0.0, 1.0, 2.0];
        let f = [0.0, 2.0, 0.0];
        assert!((integrate(&t, &f, 0.0, 2.0) - 2.0).abs() < 1e-15);
        // ∫_0.5^1.5 of the hat: 2 × (trapezoid 1..2 over 0.5) = 2 × 0.5 × (1 + 2) / 2 = 1.5.
        assert!((integrate(&t, &f, 0.5, 1.5) - 1.5).abs() < 1e-15);
        // g is applied to the samples: max(f, 0) of (−1, 1, −1) is the hat (0, 1, 0), area 1.
        let clamped = integrate_with(&t, &[-1.0, 1.0, -1.0], 0.0, 2.0, |x| x.max(0.0));
        assert!((clamped - 1.0).abs() < 1e-15, "{clamped}");
    }

    #[test]
    fn cycles_follow_the_rod_angle_even_when_the_rod_speed_varies() {
        // α = w t for 10 s, then twice as fast: boundaries at 2π k / w, then closer.
        let w = 3.76;
        let t = samples(14.0, 1e-3);
        let angle: Vec<f64> = t
            .iter()
            .map(|&t| {
                if t < 10.0 {
                    w * t
                } else {
                    10.0 * w + 2.0 * w * (t - 10.0)
                }
            })
            .collect();
        let b = cycle_boundaries_from_angle(&t, &angle);
        let period = TAU / w;
        assert_eq!(b[0], 0.0);
        for (k, &tb) in b.iter().enumerate().take(5) {
            assert!((tb - k as f64 * period).abs() < 1e-9, "{k}: {tb}");
        }
        let last = b.len() - 1;
        assert!((b[last] - b[last - 1] - 0.5 * period).abs() < 1e-9);
        // Same as the period rule where the speed is constant.
        let p = cycle_boundaries_from_period(period, 9.0);
        for (x, y) in p.iter().zip(&b) {
            assert!((x - y).abs() < 1e-9);
        }
    }

    #[test]
    fn window_is_the_whole_cycles_of_the_second_half() {
        let b = cycle_boundaries_from_period(1.67, 40.0);
        let (w, cycles) = averaging_window(&b, 0.0, 40.0);
        // 40 s at 1.67 s: 23 cycles; the first starting at or after 20 s is cycle 12.
        assert_eq!(cycles, 12..23);
        assert!((w.0 - 12.0 * 1.67).abs() < 1e-12 && (w.1 - 23.0 * 1.67).abs() < 1e-12);
        let (w, cycles) = averaging_window(&[0.0, 30.0], 0.0, 10.0);
        assert_eq!((w, cycles), ((5.0, 10.0), 0..0));
    }

    #[test]
    fn held_fraction_weights_each_flag_by_its_interval() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let slack = [0.0, 1.0, 0.0, 0.0, 1.0];
        assert!((held_fraction(&t, &slack, 0.0, 4.0) - 0.5).abs() < 1e-15);
        assert!((held_fraction(&t, &slack, 0.5, 1.5) - 0.5).abs() < 1e-15);
    }
}
