//! Swim metrics over the per-step history of a run (the summary keys of docs/case-format.md):
//! the one implementation, used for the summary (on every step) and by `softjet post` (on the
//! stored samples, for results without a summary, and for the per-cycle table).
//!
//! Cycles are rod revolutions, of period P = 2π/w (`analyses::swim_cycle_period`), starting at
//! t = 0. "The last half of the run" is the whole cycles that start at or after half the
//! simulated time; when there is none, the plain last half ([`averaging_window`]). The mean
//! speed over that window is the exact cycle average (x(t_b) − x(t_a))/(t_b − t_a), with
//! positions interpolated linearly between steps ([`position_at`]). Integrals over the window
//! (thrust, refill) are Σ f(t_i) (t_i − t_{i−1}) over the steps that end inside it: a record
//! holds the step's value at its end, which for the implicit steppers is the value over the step.

use super::channels::StepRecord;

/// Swim metrics of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct SwimMetrics {
    /// Cycle-averaged speed over the last half, m/s.
    pub mean_speed: f64,
    /// Position at the end, m.
    pub final_position: f64,
    /// Completed rod revolutions.
    pub cycles: usize,
    /// Mean over the last-half cycles of (max − min) expelled volume in a cycle, m³.
    pub expelled_volume_per_cycle: f64,
    /// Largest expelled volume of the run, m³.
    pub max_expelled_volume: f64,
    /// expelled_volume_per_cycle / (A_n D_n).
    pub stroke_ratio: f64,
    /// Largest thrust of the run, N.
    pub peak_thrust: f64,
    /// Time-averaged thrust over the last-half window, N.
    pub mean_thrust: f64,
    /// |∫(Q_n − Q_in) dt − ΔV_e| / max V_e: how well the flows account for the volume change.
    pub mass_balance_error: f64,
    /// The averaging window [t_a, t_b], s.
    pub window: (f64, f64),
    /// Refill through the valve over the window, per cycle, m³ (∫ max(Q_in, 0) dt).
    pub refill_valve_per_cycle: f64,
    /// Refill back through the nozzle over the window, per cycle, m³ (∫ max(−Q_n, 0) dt).
    pub refill_nozzle_per_cycle: f64,
}

/// Computes the swim metrics. `history[0]` is the initial state; `period` is the rod
/// revolution; `nozzle_area_times_diameter` is A_n D_n (m³).
pub fn swim_metrics(
    history: &[StepRecord],
    period: f64,
    nozzle_area_times_diameter: f64,
) -> SwimMetrics {
    assert!(history.len() >= 2, "swim metrics need at least one step");
    let end = history.last().map(|r| r.time).unwrap_or(0.0);
    let cycles = completed_cycles(end, period);
    let (window, cycle_range) = averaging_window(end, period);
    let (ta, tb) = window;
    let mean_speed = (position_at(history, tb) - position_at(history, ta)) / (tb - ta);

    let mut per_cycle = Vec::new();
    for k in cycle_range {
        let (c0, c1) = (k as f64 * period, (k + 1) as f64 * period);
        if let Some(v) = expelled_volume_range(history, c0, c1) {
            per_cycle.push(v);
        }
    }
    let expelled_volume_per_cycle = if per_cycle.is_empty() {
        f64::NAN
    } else {
        per_cycle.iter().sum::<f64>() / per_cycle.len() as f64
    };

    let mut impulse = 0.0;
    let mut peak_thrust = f64::NEG_INFINITY;
    let mut max_expelled_volume = f64::NEG_INFINITY;
    let mut net_outflow = 0.0;
    let (mut refill_valve, mut refill_nozzle) = (0.0, 0.0);
    for w in history.windows(2) {
        let (a, b) = (w[0], w[1]);
        let dt = b.time - a.time;
        if b.time > ta + 1e-12 && b.time <= tb + 1e-12 {
            impulse += b.thrust * dt;
            refill_valve += b.inflow_rate.max(0.0) * dt;
            refill_nozzle += (-b.nozzle_flow_rate).max(0.0) * dt;
        }
        peak_thrust = peak_thrust.max(b.thrust);
        net_outflow += (b.nozzle_flow_rate - b.inflow_rate) * dt;
    }
    for r in history {
        max_expelled_volume = max_expelled_volume.max(r.expelled_volume);
    }
    let first_record = history[0];
    let last = history[history.len() - 1];
    let change = last.expelled_volume - first_record.expelled_volume;
    let scale = max_expelled_volume.abs().max(f64::MIN_POSITIVE);
    SwimMetrics {
        mean_speed,
        final_position: last.position,
        cycles,
        expelled_volume_per_cycle,
        max_expelled_volume,
        stroke_ratio: expelled_volume_per_cycle / nozzle_area_times_diameter,
        peak_thrust,
        mean_thrust: impulse / (tb - ta),
        mass_balance_error: (net_outflow - change).abs() / scale,
        window,
        refill_valve_per_cycle: refill_valve * period / (tb - ta),
        refill_nozzle_per_cycle: refill_nozzle * period / (tb - ta),
    }
}

/// Whole cycles of period `period` completed by `end`.
pub fn completed_cycles(end: f64, period: f64) -> usize {
    (end / period + 1e-9).floor() as usize
}

/// The averaging window of a run that ends at `end`: the whole cycles k·P..(k+1)·P that start at
/// or after `end`/2, else the plain last half; with the indices of the cycles in it.
pub fn averaging_window(end: f64, period: f64) -> ((f64, f64), std::ops::Range<usize>) {
    let cycles = completed_cycles(end, period);
    let first = (0.5 * end / period - 1e-9).ceil() as usize;
    if cycles > first {
        (
            (first as f64 * period, cycles as f64 * period),
            first..cycles,
        )
    } else {
        ((0.5 * end, end), 0..0)
    }
}

/// max − min of the expelled volume over the records in [c0, c1]; `None` without records.
pub fn expelled_volume_range(history: &[StepRecord], c0: f64, c1: f64) -> Option<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for r in history
        .iter()
        .filter(|r| r.time >= c0 - 1e-12 && r.time <= c1 + 1e-12)
    {
        lo = lo.min(r.expelled_volume);
        hi = hi.max(r.expelled_volume);
    }
    (hi >= lo).then_some(hi - lo)
}

/// Position at time `t`, interpolated linearly between steps (held beyond the ends).
pub fn position_at(history: &[StepRecord], t: f64) -> f64 {
    let i = history.partition_point(|r| r.time < t);
    if i == 0 {
        return history[0].position;
    }
    if i >= history.len() {
        return history[history.len() - 1].position;
    }
    let (a, b) = (history[i - 1], history[i]);
    if b.time == a.time {
        return b.position;
    }
    let s = (t - a.time) / (b.time - a.time);
    a.position + s * (b.position - a.position)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// x = U t + A sin(2π t/P): cycle average exactly U; V_e a cosine stroke of amplitude V.
    fn synthetic(u: f64, period: f64, end: f64, dt: f64) -> Vec<StepRecord> {
        let n = (end / dt).round() as usize;
        let v = 1e-4;
        (0..=n)
            .map(|i| {
                let t = i as f64 * dt;
                let w = 2.0 * PI / period;
                StepRecord {
                    time: t,
                    position: u * t + 0.01 * (w * t).sin(),
                    velocity: u + 0.01 * w * (w * t).cos(),
                    thrust: 1.0 + (w * t).sin(),
                    expelled_volume: 0.5 * v * (1.0 - (w * t).cos()),
                    nozzle_flow_rate: 0.5 * v * w * (w * t).sin(),
                    inflow_rate: 0.0,
                }
            })
            .collect()
    }

    #[test]
    fn window_is_the_whole_cycles_of_the_second_half() {
        // 40 s at 1.67 s: 23 cycles; the first starting at or after 20 s is cycle 12.
        let (w, cycles) = averaging_window(40.0, 1.67);
        assert_eq!(cycles, 12..23);
        assert!((w.0 - 12.0 * 1.67).abs() < 1e-12 && (w.1 - 23.0 * 1.67).abs() < 1e-12);
        // Shorter than two cycles: no whole cycle starts in the second half.
        assert_eq!(averaging_window(3.0, 2.0), ((1.5, 3.0), 0..0));
    }

    #[test]
    fn cycle_average_of_a_sinusoid_is_its_mean() {
        let h = synthetic(0.03, 1.67, 40.0, 1e-3);
        let m = swim_metrics(&h, 1.67, 2.12e-5);
        assert_eq!(m.cycles, 23);
        assert!((m.mean_speed - 0.03).abs() < 1e-9, "{}", m.mean_speed);
        assert!((m.mean_thrust - 1.0).abs() < 1e-3, "{}", m.mean_thrust);
        assert!((m.expelled_volume_per_cycle - 1e-4).abs() < 1e-10);
        assert!((m.stroke_ratio - 1e-4 / 2.12e-5).abs() < 1e-5);
        // Sampling misses the crest of 1 + sin by at most (w dt)²/2 = 7.1e-6.
        assert!((m.peak_thrust - 2.0).abs() < 7.2e-6, "{}", m.peak_thrust);
        // The rate is the exact derivative, so the trapezoid-free sum errs at O(dt).
        assert!(m.mass_balance_error < 1e-2);
    }
}
