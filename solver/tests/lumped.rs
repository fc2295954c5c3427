//! The lumped model end to end: convergence in the time step, the paper's volume, and the
//! physical regressions docs/validation.md reports.

use softjet_solver::analyses::lumped_swim_metrics;
use softjet_solver::case::{self, Case};
use std::path::Path;

fn load(test: usize) -> Case {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../cases/serchi2013/test{test}.toml"));
    case::load(&path).unwrap().case
}

#[test]
fn explicit_euler_converges_at_first_order_in_the_time_step() {
    let speeds: Vec<f64> = [2e-3, 1e-3, 5e-4, 2.5e-4]
        .iter()
        .map(|&dt| {
            let mut c = load(1);
            c.time.end = 12.0;
            c.time.step = dt;
            c.output.interval = 0.01;
            lumped_swim_metrics(&c).unwrap().mean_speed
        })
        .collect();
    for i in 0..2 {
        let order = ((speeds[i] - speeds[i + 1]) / (speeds[i + 1] - speeds[i + 2]))
            .abs()
            .log2();
        println!("dt/{}: observed order {order:.3}", 1 << i);
        assert!((order - 1.0).abs() < 0.15, "observed order {order}");
    }
}

#[test]
fn half_travel_reproduces_the_papers_100_ml_and_full_travel_does_not() {
    let m = lumped_swim_metrics(&{
        let mut c = load(1);
        c.time.end = 5.0;
        c
    })
    .unwrap();
    assert!(
        (m.max_expelled_volume * 1e6 - 98.84).abs() < 0.01,
        "{}",
        m.max_expelled_volume
    );
    let mut c = load(1);
    c.time.end = 5.0;
    c.lumped.attachment_travel = case::AttachmentTravel::Full;
    let m = lumped_swim_metrics(&c).unwrap();
    assert!(
        (m.max_expelled_volume * 1e6 - 233.5).abs() < 0.1,
        "{}",
        m.max_expelled_volume
    );
}

#[test]
fn jetted_volume_accounts_for_the_expelled_volume_to_round_off() {
    let m = lumped_swim_metrics(&load(2)).unwrap();
    assert!(m.mass_balance_error < 1e-11, "{}", m.mass_balance_error);
}

#[test]
fn the_model_as_published_swims_faster_at_the_higher_rate() {
    // A finding, not a target (docs/validation.md): the recovery completes 0.08 s after the
    // fast rate's release half-turn, and V_e ~ c³ near rest, so the fast rate loses only
    // 0.3 % of its stroke while pulsing 41 % more often with a faster jet.
    let slow = lumped_swim_metrics(&load(1)).unwrap();
    let fast = lumped_swim_metrics(&load(2)).unwrap();
    assert!(fast.mean_speed > 1.3 * slow.mean_speed);
    let loss = 1.0 - fast.expelled_volume_per_cycle / slow.expelled_volume_per_cycle;
    assert!(loss > 0.0 && loss < 0.01, "stroke loss {loss}");
}
