//! Element kernels: the Reissner wall element's force and tangent, per element and over a
//! whole ring (gather and kernel evaluation, no scatter into the global matrix).
//!
//! `cargo bench --bench element`; in the test suite (`cargo test`) each bench runs once.
//! Inputs: the dynamic-wall step system of `common` (neo-Hookean section with 8 thickness
//! points, Kelvin-Voigt viscosity).

mod common;

use common::{StepSystem, RING_SIZES, TIME_STEP};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use softjet_solver::assembly::ElementKernel;
use std::hint::black_box;

fn single_element(c: &mut Criterion) {
    let system = StepSystem::new(64);
    let wall = system.wall_kernel(0.5 / (0.25 * TIME_STEP));
    let element = 5;
    let mut dofs = [0; 6];
    wall.local_dofs_into(element, &mut dofs);
    let local: Vec<f64> = dofs.iter().map(|&d| system.unknowns[d]).collect();
    let mut force = [0.0; 6];
    let mut stiffness = [0.0; 36];
    let mut group = c.benchmark_group("element");
    group.bench_function("wall_force", |b| {
        b.iter(|| {
            wall.internal_force_into(element, black_box(&local), &mut force)
                .expect("valid state");
            black_box(&force);
        })
    });
    group.bench_function("wall_force_and_tangent", |b| {
        b.iter(|| {
            wall.force_and_stiffness_into(element, black_box(&local), &mut force, &mut stiffness)
                .expect("valid state");
            black_box((&force, &stiffness));
        })
    });
    group.finish();
}

fn whole_ring(c: &mut Criterion) {
    let mut group = c.benchmark_group("element/ring_force_and_tangent");
    for n in RING_SIZES {
        let system = StepSystem::new(n);
        let wall = system.wall_kernel(0.5 / (0.25 * TIME_STEP));
        let state = &system.unknowns;
        let mut dofs = [0; 6];
        let mut local = [0.0; 6];
        let mut force = vec![0.0; 6 * n];
        let mut stiffness = vec![0.0; 36 * n];
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, &n| {
            b.iter(|| {
                for e in 0..n {
                    wall.local_dofs_into(e, &mut dofs);
                    for (l, &d) in local.iter_mut().zip(&dofs) {
                        *l = state[d];
                    }
                    wall.force_and_stiffness_into(
                        e,
                        &local,
                        &mut force[6 * e..6 * e + 6],
                        &mut stiffness[36 * e..36 * e + 36],
                    )
                    .expect("valid state");
                }
                black_box((&force, &stiffness));
            })
        });
    }
    group.finish();
}

criterion_group!(benches, single_element, whole_ring);
criterion_main!(benches);
