//! The lumped-model studies of docs/validation.md, printed as Markdown tables:
//! `cargo run --release -p softjet-solver --example lumped_studies`.
//!
//! 1. The six Table II cases as published (mean speed, volume per cycle, stroke ratio).
//! 2. Time-step convergence of test 1's mean speed (dt, dt/2, dt/4, dt/8) with observed orders.
//! 3. The readings the paper leaves open: attachment travel (c or c/2), the recovery law's
//!    shape and clock, for tests 1 and 2 (Nozzle-1 at both rates).

use softjet_solver::analyses::lumped_swim_metrics;
use softjet_solver::case::{self, AttachmentTravel, Case, RecoveryClock, RecoveryShape};
use std::path::Path;

fn load(test: usize) -> Case {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let path = root.join(format!("cases/serchi2013/test{test}.toml"));
    case::load(&path).expect("bundled cases are valid").case
}

fn main() {
    println!("### Table II cases, lumped model as published\n");
    println!("| test | nozzle L x D (mm) | w (rad/s) | mean speed (mm/s) | V_e per cycle (ml) | max V_e (ml) | stroke ratio | mean thrust (mN) |");
    println!("|---|---|---|---|---|---|---|---|");
    for test in 1..=6 {
        let c = load(test);
        let m = lumped_swim_metrics(&c).expect("published cases run");
        println!(
            "| {test} | {:.0} x {:.0} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.3} |",
            1e3 * c.nozzle.length,
            1e3 * c.nozzle.diameter,
            c.actuation.angular_velocity(),
            1e3 * m.mean_speed,
            1e6 * m.expelled_volume_per_cycle,
            1e6 * m.max_expelled_volume,
            m.stroke_ratio,
            1e3 * m.mean_thrust
        );
    }

    println!("\n### Time-step convergence, test 1 (40 s)\n");
    println!("| dt (s) | mean speed (mm/s) | difference to next finer | observed order |");
    println!("|---|---|---|---|");
    let steps = [1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5];
    let speeds: Vec<f64> = steps
        .iter()
        .map(|&dt| {
            let mut c = load(1);
            c.time.step = dt;
            c.output.interval = 0.01;
            lumped_swim_metrics(&c).unwrap().mean_speed
        })
        .collect();
    for i in 0..steps.len() {
        let diff = (i + 1 < steps.len()).then(|| speeds[i] - speeds[i + 1]);
        let order = (i + 2 < steps.len()).then(|| {
            ((speeds[i] - speeds[i + 1]) / (speeds[i + 1] - speeds[i + 2]))
                .abs()
                .log2()
        });
        println!(
            "| {:.3e} | {:.5} | {} | {} |",
            steps[i],
            1e3 * speeds[i],
            diff.map_or("".into(), |d| format!("{:.2e}", 1e3 * d)),
            order.map_or("".into(), |p| format!("{p:.2}"))
        );
    }

    println!("\n### Readings of the paper, Nozzle-1 at both rates\n");
    println!("| travel | recovery shape | clock | test 1 speed (mm/s) | test 2 speed (mm/s) | test 1 V_e/cycle (ml) | test 2 V_e/cycle (ml) | slower rate faster? |");
    println!("|---|---|---|---|---|---|---|---|");
    for travel in [AttachmentTravel::Half, AttachmentTravel::Full] {
        for shape in [RecoveryShape::Decelerating, RecoveryShape::Accelerating] {
            for clock in [RecoveryClock::State, RecoveryClock::Release] {
                let run = |test| {
                    let mut c = load(test);
                    c.lumped.attachment_travel = travel;
                    c.lumped.recovery_shape = shape;
                    c.lumped.recovery_clock = clock;
                    lumped_swim_metrics(&c).unwrap()
                };
                let (a, b) = (run(1), run(2));
                println!(
                    "| {travel:?} | {shape:?} | {clock:?} | {:.2} | {:.2} | {:.2} | {:.2} | {} |",
                    1e3 * a.mean_speed,
                    1e3 * b.mean_speed,
                    1e6 * a.expelled_volume_per_cycle,
                    1e6 * b.expelled_volume_per_cycle,
                    if a.mean_speed > b.mean_speed {
                        "yes"
                    } else {
                        "no"
                    }
                );
            }
        }
    }
}
