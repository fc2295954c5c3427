//! LU factorisation of the assembled dynamic-wall step tangent (unsymmetric: viscosity and
//! cable constraints): faer sparse LU with the symbolic analysis done once and only the numeric
//! factorisation timed (`Lu::try_new_with_symbolic`, what the solvers do every Newton
//! iteration), sparse LU with the symbolic analysis every time, and faer's dense LU with
//! partial pivoting of the same matrix (up to 512 elements; 1024 would take seconds per
//! sample). faer runs with its default global parallelism (rayon over the available cores).
//!
//! `cargo bench --bench factorisation`; in the test suite (`cargo test`) each bench runs once.

mod common;

use common::{StepSystem, RING_SIZES};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode};
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::SparseColMat;
use softjet_solver::structure::SparseAssembler;
use std::hint::black_box;

/// Largest ring whose tangent is also factorised densely.
const DENSE_MAX_ELEMENTS: usize = 512;

/// The assembled tangent of the step system on `n` elements.
fn tangent(n: usize) -> SparseColMat<usize, f64> {
    let system = StepSystem::new(n);
    system.with_kernels(|kernels| {
        let mut assembler = SparseAssembler::new(system.n_unknowns(), kernels);
        let mut residual = vec![0.0; system.n_unknowns()];
        assembler
            .assemble(kernels, &system.unknowns, &mut residual)
            .expect("valid state");
        let matrix = assembler.matrix();
        let pattern = matrix.symbolic().to_owned().expect("copy of the pattern");
        SparseColMat::new(pattern, matrix.val().to_vec())
    })
}

fn factorisations(c: &mut Criterion) {
    let matrices: Vec<(usize, SparseColMat<usize, f64>)> =
        RING_SIZES.iter().map(|&n| (n, tangent(n))).collect();

    let mut group = c.benchmark_group("factorisation/sparse_lu_symbolic_reused");
    for (n, matrix) in &matrices {
        let symbolic = SymbolicLu::try_new(matrix.symbolic()).expect("symbolic LU");
        group.bench_with_input(BenchmarkId::from_parameter(n), matrix, |b, matrix| {
            b.iter(|| {
                black_box(
                    Lu::try_new_with_symbolic(symbolic.clone(), black_box(matrix.as_ref()))
                        .expect("non-singular"),
                )
            })
        });
    }
    group.finish();

    let mut group = c.benchmark_group("factorisation/sparse_lu_symbolic_each_time");
    for (n, matrix) in &matrices {
        group.bench_with_input(BenchmarkId::from_parameter(n), matrix, |b, matrix| {
            b.iter(|| {
                let matrix = black_box(matrix.as_ref());
                let symbolic = SymbolicLu::try_new(matrix.symbolic()).expect("symbolic LU");
                black_box(Lu::try_new_with_symbolic(symbolic, matrix).expect("non-singular"))
            })
        });
    }
    group.finish();

    let mut group = c.benchmark_group("factorisation/dense_lu");
    group.sample_size(10);
    group.sampling_mode(SamplingMode::Flat);
    for (n, matrix) in matrices.iter().filter(|(n, _)| *n <= DENSE_MAX_ELEMENTS) {
        let dense = matrix.to_dense();
        group.bench_with_input(BenchmarkId::from_parameter(n), &dense, |b, dense| {
            b.iter(|| black_box(black_box(dense).partial_piv_lu()))
        });
    }
    group.finish();
}

criterion_group!(benches, factorisations);
criterion_main!(benches);
