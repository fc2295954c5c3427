//! The monolithic coupled model (docs/physics.md §6): one time step and a whole short run.
//!
//! `coupled/step/N`: one step of the robot's test 1 (ring of N elements, h = 2 ms), timed along
//! the trajectory: the model keeps advancing from iteration to iteration, so the median is over
//! steps in every phase of the pull and the release (cables taut and slack, valve open and shut).
//! It starts 0.1 s into the run, past the spin-up, and starts again there every 20 s simulated. `coupled/short_run/64`: 0.1 s from rest
//! (50 steps) including the set-up (pattern and symbolic factorisation). Deterministic inputs.
//!
//! `cargo bench --bench coupled`; in the test suite it runs once.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use softjet_solver::coupled::{CoupledModel, CoupledParams};
use softjet_solver::time::Model;
use std::hint::black_box;
use std::time::{Duration, Instant};

/// The robot of test 1 with the ring the benches have always timed (cables at 45°, 135°, ...;
/// w_eff = 1e-4/(0.8075 π 0.035²)), so that figures stay comparable across sessions. The
/// library's default ring now follows the case defaults (cables from 0°, w_eff = 0.032 m); with
/// it the 256-element model stops converging at t = 5.03 s (docs/performance.md).
fn params(n_elements: usize) -> CoupledParams {
    let mut p = CoupledParams::robot_test1();
    p.ring.n_elements = n_elements;
    p.ring.attachment_angles = (0..4)
        .map(|k| 0.25 * std::f64::consts::PI * (1 + 2 * k) as f64)
        .collect();
    p.ring.width = 1e-4 / (0.8075 * std::f64::consts::PI * 0.035 * 0.035);
    p
}

/// The trajectory is restarted (outside the timing) after this much simulated time (s): a
/// measurement of several seconds would otherwise take the model far beyond the bundled 40 s
/// swim, and at 32 elements it stops converging at t = 41.9 s (the coupled model's limit at
/// that mesh, not the bench's concern).
const RESTART_TIME: f64 = 20.0;

/// The robot model advanced past the spin-up, to t = 0.1 s.
fn started(p: &CoupledParams) -> CoupledModel {
    let h = p.integrator.time_step;
    let mut model = CoupledModel::try_new(p.clone()).expect("robot model");
    while model.time() < 0.1 {
        model.step(h).expect("steps converge");
    }
    model
}

fn coupled_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("coupled/step");
    group.sample_size(20);
    for n in [32, 64, 128, 256, 512] {
        let p = params(n);
        let h = p.integrator.time_step;
        let mut model = started(&p);
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter_custom(|iterations| {
                let mut elapsed = Duration::ZERO;
                for _ in 0..iterations {
                    if model.time() > RESTART_TIME {
                        model = started(&p); // untimed
                    }
                    let start = Instant::now();
                    model.step(black_box(h)).expect("steps converge");
                    elapsed += start.elapsed();
                }
                elapsed
            })
        });
    }
    group.finish();
}

fn coupled_short_run(c: &mut Criterion) {
    let mut group = c.benchmark_group("coupled/short_run");
    group.sample_size(10);
    group.bench_function("64", |b| {
        b.iter(|| {
            let p = params(64);
            let h = p.integrator.time_step;
            let mut model = CoupledModel::try_new(p).expect("robot model");
            while model.time() < 0.1 - 1e-12 {
                model.step(h).expect("steps converge");
            }
            black_box(model.time())
        })
    });
    group.finish();
}

criterion_group!(benches, coupled_step, coupled_short_run);
criterion_main!(benches);
