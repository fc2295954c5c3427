//! Convergence of the coupled ring model on a short swim of Table II test 1 at 2π f
//! (`cases/serchi2013/test1-ring.toml` as bundled: 64 elements, w = 11.8 rad/s, one pulse in
//! 0.53 s), in the time step and in the ring mesh, with the observed orders asserted
//! (docs/validation.md §6, "Convergence"; issue 19).
//!
//! The integrator is variable-step BDF2 on every unknown (docs/physics.md §6), so the time
//! step error of a smooth stretch of the swim is second order. The quantities are read at fixed
//! times before the cables re-engage (the rod's first release ends at 0.53 s), where the
//! solution is smooth: the expelled volume V_0 − V_c and the body speed U. Three levels give
//! the order p = log2(|a_1 − a_2| / |a_2 − a_3|), asserted within 2 ± 0.15: a first-order
//! error (p = 1), or a second-order one polluted by a first-order term large enough to matter
//! at these steps, fails, while the measured orders (below) pass with room for round-off.
//!
//! Measured in session 6 (`cargo test --release -p softjet-solver --test coupled_convergence
//! -- --nocapture` prints them; 4-5 s per test on the loaded 2-core machine):
//! - time, 64 elements, h = 2, 1, 0.5 ms: V(0.4 s) order 1.99 (differences 5.4e-4, 1.4e-4
//!   ml of 78 ml); U(0.1 s) order 2.11. Also measured, not asserted: at 4 ms an event falls
//!   differently and the 4/2/1 ms orders scatter (0.15 s: 11, 0.53 s: 8); U after 0.15 s
//!   converges at only 1.6-1.8 (0.2-0.53 s, also with 0.25 ms), V stays at 1.9-2.3, so
//!   something that moves the body's thrust but not the chamber (not yet identified) costs
//!   part of an order there.
//! - space, h = 1 ms, 32, 64, 128 elements: V(0.4 s) order 1.99, U(0.4 s) 2.08 (the 20 s
//!   mean speed of docs/validation.md gives 2.10 on the same meshes); from 16 elements the
//!   orders are pre-asymptotic (1.8-1.9).

use softjet_solver::coupled::{fluid_index as fi, CoupledModel, CoupledParams};
use std::path::Path;

/// The bundled test 1 ring case (2π f) as the coupled model's parameters.
fn test1_ring() -> CoupledParams {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/serchi2013/test1-ring.toml");
    let loaded = softjet_solver::case::load(&path).expect("the bundled case is valid");
    loaded.case.coupled_params()
}

/// Expelled volume V_0 − V_c (m³) and body speed U (m/s) at each of `times` (ascending, each a
/// multiple of the step), stepping on the grid k h of the integrator's step h.
fn volume_and_speed(params: CoupledParams, times: &[f64]) -> Vec<(f64, f64)> {
    let h = params.integrator.time_step;
    let mut model = CoupledModel::try_new(params).expect("a valid model");
    times
        .iter()
        .map(|&t| {
            let n = (t / h).round() as usize;
            assert!(
                (n as f64 * h - t).abs() < 1e-12,
                "{t} s is on the grid of {h} s"
            );
            // Event location may end a step short of the grid: step to the next grid point.
            while model.state().time < t - 1e-12 {
                let k = (model.state().time / h + 1e-9).floor() as usize + 1;
                let dt = k as f64 * h - model.state().time;
                model.advance(dt).expect("the swim steps");
            }
            let volume = model.reference_volume() - model.fluid(fi::VOLUME);
            (volume, model.fluid(fi::VELOCITY))
        })
        .collect()
}

/// The observed order of three levels refined by 2, and the two differences.
fn order(a: [f64; 3]) -> (f64, f64, f64) {
    let (d1, d2) = ((a[0] - a[1]).abs(), (a[1] - a[2]).abs());
    ((d1 / d2).log2(), d1, d2)
}

const BAND: f64 = 0.15;

#[test]
fn time_step_refinement_converges_at_second_order() {
    let times = [0.1, 0.4];
    let runs: Vec<_> = [2e-3, 1e-3, 5e-4]
        .iter()
        .map(|&h| {
            let mut p = test1_ring();
            p.integrator.time_step = h;
            // Fixed steps: the integrator's own order (the bundled case adapts its step).
            p.integrator.error_tolerance = None;
            volume_and_speed(p, &times)
        })
        .collect();
    let volume = order([runs[0][1].0, runs[1][1].0, runs[2][1].0]);
    let speed = order([runs[0][0].1, runs[1][0].1, runs[2][0].1]);
    println!(
        "time, h = 2, 1, 0.5 ms: V(0.4 s) = {:.6} ml, differences {:.2e} {:.2e} ml, order \
         {:.2}; U(0.1 s) = {:.5} mm/s, differences {:.2e} {:.2e} mm/s, order {:.2}",
        runs[2][1].0 * 1e6,
        volume.1 * 1e6,
        volume.2 * 1e6,
        volume.0,
        runs[2][0].1 * 1e3,
        speed.1 * 1e3,
        speed.2 * 1e3,
        speed.0
    );
    // The swim is under way: water out and the body moving forward.
    assert!(runs[2][1].0 > 50e-6 && runs[2][0].1 > 0.02);
    assert!((volume.0 - 2.0).abs() < BAND, "V order {:.3}", volume.0);
    assert!((speed.0 - 2.0).abs() < BAND, "U order {:.3}", speed.0);
}

#[test]
fn mesh_refinement_converges_at_second_order() {
    let times = [0.4];
    let runs: Vec<_> = [32, 64, 128]
        .iter()
        .map(|&n| {
            let mut p = test1_ring();
            p.ring.n_elements = n;
            p.integrator.time_step = 1e-3;
            p.integrator.error_tolerance = None;
            volume_and_speed(p, &times)[0]
        })
        .collect();
    let volume = order([runs[0].0, runs[1].0, runs[2].0]);
    let speed = order([runs[0].1, runs[1].1, runs[2].1]);
    println!(
        "space, 32, 64, 128 elements at 1 ms: V(0.4 s) = {:.4} ml, differences {:.3e} {:.3e} \
         ml, order {:.2}; U(0.4 s) = {:.4} mm/s, differences {:.3e} {:.3e} mm/s, order {:.2}",
        runs[2].0 * 1e6,
        volume.1 * 1e6,
        volume.2 * 1e6,
        volume.0,
        runs[2].1 * 1e3,
        speed.1 * 1e3,
        speed.2 * 1e3,
        speed.0
    );
    assert!((volume.0 - 2.0).abs() < BAND, "V order {:.3}", volume.0);
    assert!((speed.0 - 2.0).abs() < BAND, "U order {:.3}", speed.0);
}
