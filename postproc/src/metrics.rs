//! Metrics of a run read from its result file (definitions: docs/physics.md §2-3).
//!
//! The swim metrics have one implementation, the solver's
//! [`softjet_solver::output::metrics`]: its cycles (k·P from t = 0, P from
//! [`softjet_solver::analyses::swim_cycle_period`] of the stored case), its averaging window and
//! its [`swim_metrics`]. Every swim number the run's summary holds (`/summary`, computed by the
//! solver on every time step) is taken from it, so that `report.md` and `summary.json` agree to
//! the last digit; the rest (and everything, for a result without a summary) is [`swim_metrics`]
//! on the stored samples. Recomputing on the samples would not agree: they are every
//! `output.interval` (10 ms) where the steps are 2 ms, and sampling misses the short thrust pulses
//! (test1-ring at the paper rate, now `paper-rate/test1-ring`: mean thrust 13.97 mN on the
//! samples, 14.09 mN on every step).
//!
//! What the summary does not hold is computed here from the samples, over the same cycles and
//! window: per-cycle values, the impulse of every force under `/body`, slack fraction, jet
//! power, efficiency, cost of transport. Integrals use the trapezoid rule on the samples, exact
//! for piecewise-linear signals, with partial intervals at window ends.

use crate::result::RunResult;
use softjet_solver::output::metrics::{
    averaging_window, completed_cycles, expelled_volume_range, position_at, swim_metrics,
    SwimMetrics,
};
use softjet_solver::output::StepRecord;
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

/// Cycle boundaries k·period from t = 0 up to `end` (the solver's cycles).
pub fn cycle_boundaries_from_period(period: f64, end: f64) -> Vec<f64> {
    assert!(period > 0.0, "a cycle period must be positive");
    let n = completed_cycles(end, period);
    (0..=n).map(|k| k as f64 * period).collect()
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

/// Where the headline swim numbers of a [`RunMetrics`] came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SwimSource {
    /// The run's summary (the solver's metrics on every step).
    Summary,
    /// The solver's metrics on the stored samples (the result has no swim summary).
    Samples,
}

impl SwimSource {
    /// As the report says it.
    pub fn describe(self) -> &'static str {
        match self {
            SwimSource::Summary => "the run's summary (every time step)",
            SwimSource::Samples => "the stored samples (the result has no swim summary)",
        }
    }
}

/// Metrics of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunMetrics {
    /// The swim metrics: the summary's where it has them, else the solver's [`swim_metrics`]
    /// on the stored samples.
    pub swim: SwimMetrics,
    /// Where `swim`'s headline numbers came from.
    pub swim_source: SwimSource,
    /// The cycle period P, s.
    pub period: f64,
    /// Every whole cycle of the run.
    pub cycles: Vec<CycleMetrics>,
    /// The averaging window, s (= `swim.window`).
    pub window: (f64, f64),
    /// Cycles in the window.
    pub window_cycles: std::ops::Range<usize>,
    /// Mean over the window's cycles of each force's impulse per cycle, N s.
    pub impulse_per_cycle_n_s: BTreeMap<String, f64>,
    /// Time fraction with at least one slack cable over the window.
    pub slack_fraction: Option<f64>,
    /// Refill through the valve per cycle over the window, m³ (`swim`'s, where the result has
    /// a valve).
    pub refill_valve_per_cycle_m3: Option<f64>,
    /// Refill backwards through the nozzle per cycle over the window, m³ (`swim`'s, where the
    /// result has a nozzle flow).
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

/// The cycle period of a stored run: the solver's rule on the stored (resolved) case, else
/// 2π/w from `actuation.angular_velocity`.
pub fn cycle_period(r: &RunResult) -> Option<f64> {
    let case = toml::to_string(&r.case)
        .ok()
        .and_then(|text| softjet_solver::case::parse_str(&text).ok());
    match case {
        Some(c) => Some(softjet_solver::analyses::swim_cycle_period(&c)),
        None => r
            .case_f64("actuation.angular_velocity")
            .filter(|&w| w > 0.0)
            .map(|w| TAU / w),
    }
}

/// A number of the summary: `Some(NaN)` where it was stored as NaN (JSON null), `None` where
/// the summary lacks the key.
fn summary_number(r: &RunResult, key: &str) -> Option<f64> {
    r.summary.get(key).map(|v| v.as_f64().unwrap_or(f64::NAN))
}

/// `swim` with every value the summary holds replaced by the summary's.
fn with_summary(mut swim: SwimMetrics, r: &RunResult) -> (SwimMetrics, SwimSource) {
    let Some(mean_speed) = summary_number(r, "mean_speed_m_per_s") else {
        return (swim, SwimSource::Samples);
    };
    swim.mean_speed = mean_speed;
    let set = |x: &mut f64, key: &str| {
        if let Some(v) = summary_number(r, key) {
            *x = v;
        }
    };
    set(&mut swim.final_position, "final_position_m");
    set(
        &mut swim.expelled_volume_per_cycle,
        "expelled_volume_per_cycle_m3",
    );
    set(&mut swim.max_expelled_volume, "max_expelled_volume_m3");
    set(&mut swim.stroke_ratio, "stroke_ratio");
    set(&mut swim.peak_thrust, "peak_thrust_n");
    set(&mut swim.mean_thrust, "mean_thrust_n");
    set(&mut swim.mass_balance_error, "mass_balance_error");
    set(
        &mut swim.refill_valve_per_cycle,
        "refill_valve_per_cycle_m3",
    );
    set(
        &mut swim.refill_nozzle_per_cycle,
        "refill_nozzle_per_cycle_m3",
    );
    if let Some(c) = r.summary.get("cycles").and_then(|v| v.as_u64()) {
        swim.cycles = c as usize;
    }
    if let Some([a, b]) = r
        .summary
        .get("averaging_window_s")
        .and_then(|v| v.as_array())
        .and_then(|w| <&[_; 2]>::try_from(w.as_slice()).ok())
    {
        swim.window = (
            a.as_f64().unwrap_or(f64::NAN),
            b.as_f64().unwrap_or(f64::NAN),
        );
    }
    (swim, SwimSource::Summary)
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
    let t_end = t[t.len() - 1];

    // The samples as the solver's per-step records, for its metrics.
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
    // Without a period (no case), the whole stored run is one cycle.
    let period = cycle_period(r).unwrap_or(t_end).max(f64::MIN_POSITIVE);
    let boundaries = cycle_boundaries_from_period(period, t_end);
    let (_, window_cycles) = averaging_window(t_end, period);
    let (swim, swim_source) = with_summary(swim_metrics(&history, period, a_d), r);
    let window = swim.window;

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
        let v = expelled_volume_range(&history, a, b).unwrap_or(f64::NAN);
        cycles.push(CycleMetrics {
            index: k,
            start_s: a,
            end_s: b,
            mean_speed_m_per_s: (position_at(&history, b) - position_at(&history, a)) / (b - a),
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
    let distance = swim.mean_speed * duration;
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
    let thrust_power = swim.mean_thrust * swim.mean_speed;
    let has_summary = |key: &str| r.summary.contains_key(key);
    Ok(RunMetrics {
        window,
        window_cycles: window_cycles.clone(),
        period,
        impulse_per_cycle_n_s,
        slack_fraction: any_slack.as_ref().map(|s| held_fraction(t, s, ta, tb)),
        refill_valve_per_cycle_m3: (valve_flow.is_some()
            || has_summary("refill_valve_per_cycle_m3"))
        .then_some(swim.refill_valve_per_cycle),
        refill_nozzle_per_cycle_m3: (nozzle_flow.is_some()
            || has_summary("refill_nozzle_per_cycle_m3"))
        .then_some(swim.refill_nozzle_per_cycle),
        jet_power_w: jet_energy.map(|e| e / duration),
        thrust_power_w: thrust_power,
        propulsive_efficiency: jet_energy
            .filter(|&e| e > 0.0)
            .map(|e| thrust_power / (e / duration)),
        input_power_w: input_energy.map(|e| e / duration),
        cost_of_transport: cot(input_energy),
        jet_cost_of_transport: cot(jet_energy),
        cycles,
        swim,
        swim_source,
    })
}

fn short_name(path: &str) -> String {
    path.rsplit('/').next().unwrap_or(path).to_string()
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
    fn held_fraction_weights_each_flag_by_its_interval() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let slack = [0.0, 1.0, 0.0, 0.0, 1.0];
        assert!((held_fraction(&t, &slack, 0.0, 4.0) - 0.5).abs() < 1e-15);
        assert!((held_fraction(&t, &slack, 0.5, 1.5) - 0.5).abs() < 1e-15);
    }
}
