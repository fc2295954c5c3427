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

/// V_e at full contraction c = 2l from the paper's geometry (eqs. 9-12) written out for the
/// symmetric case, independently of `lumped::lobes`: four attachments on the circle of radius
/// R = 40 mm, each moved a distance d towards the centred fairlead; each lobe keeps its arc
/// a = πR/2 over the chord m = √2 (R − d) and is an arc of circle of angle β with
/// sinc(β/2) = m/a (solved here by bisection); A_s = 2 (R − d)² + 4 · ½ (a/β)² (β − sin β)
/// and V_e = Cs c (π R² − A_s), Cs = 3.
fn expelled_volume_closed_form(d: f64) -> f64 {
    let (r, l, cs) = (0.040, 0.014, 3.0);
    let a = std::f64::consts::FRAC_PI_2 * r;
    let m = std::f64::consts::SQRT_2 * (r - d);
    let (mut lo, mut hi) = (1e-9, std::f64::consts::PI);
    for _ in 0..200 {
        let x = 0.5 * (lo + hi);
        if x.sin() / x > m / a {
            lo = x;
        } else {
            hi = x;
        }
    }
    let beta = lo + hi;
    let rho = a / beta;
    let area = 2.0 * (r - d).powi(2) + 2.0 * rho * rho * (beta - beta.sin());
    cs * 2.0 * l * (std::f64::consts::PI * r * r - area)
}

/// Half travel (d = c/2) gives the paper's 100 ml (98.838 ml), full travel (d = c) 233.52 ml,
/// both against [`expelled_volume_closed_form`]. The run samples the rod every 1 ms, so its
/// largest c falls short of 2l by at most (w Δt)²/8 relative (4e-7; V_e ~ c³ near the top:
/// 1.3e-6 relative, 1.3e-4 ml).
#[test]
fn half_travel_reproduces_the_papers_100_ml_and_full_travel_does_not() {
    let (half, full) = (
        expelled_volume_closed_form(0.014),
        expelled_volume_closed_form(0.028),
    );
    let m = lumped_swim_metrics(&{
        let mut c = load(1);
        c.time.end = 5.0;
        c
    })
    .unwrap();
    println!(
        "half travel: {:.5} ml (closed form {:.5} ml)",
        m.max_expelled_volume * 1e6,
        half * 1e6
    );
    assert!(
        (m.max_expelled_volume - half).abs() < 1e-5 * half,
        "{} against {half}",
        m.max_expelled_volume
    );
    let mut c = load(1);
    c.time.end = 5.0;
    c.lumped.attachment_travel = case::AttachmentTravel::Full;
    let m = lumped_swim_metrics(&c).unwrap();
    println!(
        "full travel: {:.5} ml (closed form {:.5} ml)",
        m.max_expelled_volume * 1e6,
        full * 1e6
    );
    assert!(
        (m.max_expelled_volume - full).abs() < 1e-5 * full,
        "{} against {full}",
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
