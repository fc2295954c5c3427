//! Global assembly of the dynamic-wall step system (wall, pressure, cables, inertia): the
//! pattern built once, and the values refilled serially or with rayon (bitwise the same
//! values; see `SparseAssembler::assemble_parallel`).
//!
//! `cargo bench --bench assembly`; in the test suite (`cargo test`) each bench runs once.

mod common;

use common::{StepSystem, RING_SIZES};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use softjet_solver::assembly::SparseAssembler;
use std::hint::black_box;

fn pattern(c: &mut Criterion) {
    let mut group = c.benchmark_group("assembly/pattern_once");
    for n in RING_SIZES {
        let system = StepSystem::new(n);
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                system.with_kernels(|kernels| {
                    black_box(SparseAssembler::new(system.n_unknowns(), kernels))
                })
            })
        });
    }
    group.finish();
}

fn refill(c: &mut Criterion) {
    for (name, parallel) in [("serial", false), ("rayon", true)] {
        let mut group = c.benchmark_group(format!("assembly/{name}"));
        for n in RING_SIZES {
            let system = StepSystem::new(n);
            let mut assembler =
                system.with_kernels(|kernels| SparseAssembler::new(system.n_unknowns(), kernels));
            let mut residual = vec![0.0; system.n_unknowns()];
            system.with_kernels(|kernels| {
                group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
                    b.iter(|| {
                        let state = black_box(&system.unknowns);
                        if parallel {
                            assembler.assemble_parallel(kernels, state, &mut residual)
                        } else {
                            assembler.assemble(kernels, state, &mut residual)
                        }
                        .expect("valid state");
                        black_box(&residual);
                    })
                });
            });
        }
        group.finish();
    }
}

criterion_group!(benches, pattern, refill);
criterion_main!(benches);
