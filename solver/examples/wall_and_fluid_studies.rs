//! The ring-versus-lumped and prescribed-volume studies of docs/validation.md, printed as
//! Markdown tables: `cargo run --release -p softjet-solver --example wall_and_fluid_studies`.
//!
//! 1. Static contraction sweep of the robot's ring (c = 0 .. 28 mm, 4 cables, 64 and 128
//!    elements) next to the lumped model's arc-of-circle cross-section (both travel readings).
//! 2. Prescribed-volume runs driven by the lumped model's V_e(t) for Table II tests 1, 2, 5, 6:
//!    over-pressure benefit per pulse and the valve/nozzle split of the refill.

use softjet_solver::analyses::prescribed_runs;
use softjet_solver::analyses::{contraction_sweep, StaticParams};
use softjet_solver::case::{self, Case, LoadedCase};
use softjet_solver::lumped::lobes::LobeGeometry;
use std::f64::consts::PI;
use std::path::Path;

fn load(rel: &str) -> LoadedCase {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel);
    case::load(&path).expect("bundled cases are valid")
}

fn ring_sweep(case: &Case, elements: usize, contractions: &[f64]) -> Vec<(f64, f64)> {
    let mut c = case.clone();
    c.wall.elements = elements;
    let (ring, cables) = c.ring_model().expect("mesh");
    contraction_sweep(&ring, &cables, contractions, StaticParams::default())
        .expect("the sweep converges")
        .iter()
        .map(|s| (s.enclosed_area, s.reference_area))
        .collect()
}

fn main() {
    let ring_case = load("cases/verification/ring-static-sweep.toml").case;
    let lumped_case = load("cases/serchi2013/test1.toml").case;
    let contractions: Vec<f64> = (0..=14).map(|k| 0.002 * k as f64).collect();
    let coarse = ring_sweep(&ring_case, 64, &contractions);
    let fine = ring_sweep(&ring_case, 128, &contractions);
    let lobes = LobeGeometry::new(
        lumped_case.body.outer_radius,
        &lumped_case.wall.attachment_angles_rad(),
        [0.0, 0.0],
    );
    let a0 = lobes.reference_area();
    let w = ring_case.wall.effective_width;
    let cs = lumped_case.lumped.volume_coefficient;
    println!("### Cross-section area versus cable contraction (4 cables, centred fairlead)\n");
    println!("| c (mm) | ring A/A0, 64 el. | ring A/A0, 128 el. | lumped A_s/A_0, travel c/2 | lumped A_s/A_0, travel c | ring w_eff ΔA (ml) | lumped Cs c ΔA, c/2 (ml) |");
    println!("|---|---|---|---|---|---|---|");
    for (k, &c) in contractions.iter().enumerate() {
        let half = lobes.shape(0.5 * c).unwrap().area;
        let full = lobes.shape(c).unwrap().area;
        let (a, r) = fine[k];
        println!(
            "| {:.0} | {:.4} | {:.4} | {:.4} | {:.4} | {:.2} | {:.2} |",
            1e3 * c,
            coarse[k].0 / coarse[k].1,
            a / r,
            half / a0,
            full / a0,
            1e6 * w * (r - a),
            1e6 * cs * c * (a0 - half),
        );
    }

    println!("\n### Prescribed volume = the lumped model's V_e(t), 20 s (12 pulses)\n");
    println!("| test | nozzle L x D (mm) | w (rad/s) | jet impulse per pulse (mN s) | over-pressure impulse per pulse (mN s) | over-pressure / jet | refill through valve | refill through nozzle | mean speed (mm/s) | peak chamber pressure (Pa) | min chamber pressure (Pa) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for test in [1, 2, 5, 6] {
        let mut loaded = load(&format!(
            "cases/examples/prescribed-volume-test{}.toml",
            if test % 2 == 1 { test } else { test - 1 }
        ));
        if test % 2 == 0 {
            // The same nozzle at the higher rate.
            loaded.case.actuation.angular_velocity = Some(5.32);
            loaded.case.actuation.rate_reading = None;
            loaded.case.actuation.pulsation_label_hz = Some(2.66);
            loaded.case.prescribed_volume.period = Some(2.0 * PI / 5.32);
        }
        let res = prescribed_runs::solve(&loaded)
            .unwrap()
            .expect("the run converges");
        // Whole pulses only: drop the last, cut by the end of the run.
        let pulses = &res.pulses[..res.pulses.len().saturating_sub(1)];
        let n = pulses.len() as f64;
        let jet: f64 = pulses.iter().map(|p| p.jet_impulse).sum::<f64>() / n;
        let over: f64 = pulses.iter().map(|p| p.overpressure_impulse).sum::<f64>() / n;
        let valve: f64 = pulses.iter().map(|p| p.refill_valve).sum::<f64>();
        let nozzle: f64 = pulses.iter().map(|p| p.refill_nozzle).sum::<f64>();
        let s = &res.series;
        let half = s.time.len() / 2;
        let mean_speed = (s.position[s.time.len() - 1] - s.position[half])
            / (s.time[s.time.len() - 1] - s.time[half]);
        let pmax = s
            .chamber_pressure
            .iter()
            .cloned()
            .fold(f64::NEG_INFINITY, f64::max);
        let pmin = s
            .chamber_pressure
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min);
        let c = &loaded.case;
        println!(
            "| {test} | {:.0} x {:.0} | {} | {:.3} | {:.4} | {:.2} % | {:.1} % | {:.1} % | {:.1} | {:.0} | {:.0} |",
            1e3 * c.nozzle.length,
            1e3 * c.nozzle.diameter,
            c.actuation.angular_velocity(),
            1e3 * jet,
            1e3 * over,
            100.0 * over / jet,
            100.0 * valve / (valve + nozzle),
            100.0 * nozzle / (valve + nozzle),
            1e3 * mean_speed,
            pmax,
            pmin
        );
    }
}
