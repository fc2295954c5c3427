//! The monolithic coupled model (docs/physics.md §6): one time step and a whole short run.
//!
//! `coupled/step/N`: one step of the robot's test 1 (ring of N elements, h = 2 ms), timed along
//! the trajectory: the model keeps advancing from iteration to iteration, so the median is over
//! steps in every phase of the pull and the release (cables taut and slack, valve open and shut).
//! It starts 0.1 s into the run, past the spin-up. `coupled/short_run/64`: 0.1 s from rest
//! (50 steps) including the set-up (pattern and symbolic factorisation). Deterministic inputs.
//!
//! `cargo bench --bench coupled`; in the test suite it runs once.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use softjet_solver::coupled::{CoupledModel, CoupledParams};
use softjet_solver::time::Model;
use std::hint::black_box;

fn params(n_elements: usize) -> CoupledParams {
    let mut p = CoupledParams::robot_test1();
    p.ring.n_elements = n_elements;
    p
}

fn coupled_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("coupled/step");
    group.sample_size(20);
    for n in [32, 64, 128, 256, 512] {
        let p = params(n);
        let h = p.integrator.time_step;
        let mut model = CoupledModel::try_new(p).expect("robot model");
        while model.time() < 0.1 {
            model.step(h).expect("steps converge");
        }
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| model.step(black_box(h)).expect("steps converge"))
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
