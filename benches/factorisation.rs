//! LU factorisation of the assembled dynamic-wall step tangent (unsymmetric: viscosity and
//! cable constraints): faer sparse LU with the symbolic analysis done once and only the numeric
//! factorisation timed (`Lu::try_new_with_symbolic`, what the solvers do every Newton
//! iteration), the bordered band LU (`structure::bordered`, border = node 0 and the four cable
//! tensions, what `SparseAssembler::use_bordered_band` does), sparse LU with the symbolic
//! analysis every time, and faer's dense LU with
//! partial pivoting of the same matrix (up to 512 elements; 1024 would take seconds per
//! sample). faer runs with its default global parallelism (rayon over the available cores).
//!
//! `cargo bench --bench factorisation`; in the test suite (`cargo test`) each bench runs once.

mod common;

use common::{StepSystem, RING_SIZES};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode};
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::SparseColMat;
use softjet_solver::assembly::SparseAssembler;
use softjet_solver::linalg::{ring_border, BorderedBandLu};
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

/// Panics unless the bordered band LU solves like the sparse LU (so that the bench times a
/// correct factorisation).
fn check_against_sparse_lu(lu: &mut BorderedBandLu, matrix: &SparseColMat<usize, f64>) {
    let n = matrix.nrows();
    let rhs: Vec<f64> = (0..n).map(|i| 1.0 + (i % 7) as f64).collect();
    lu.factorise(matrix.as_ref()).expect("non-singular");
    let mut x = rhs.clone();
    lu.solve_in_place(&mut x).expect("finite solution");
    let sparse = Lu::try_new_with_symbolic(
        SymbolicLu::try_new(matrix.symbolic()).expect("symbolic LU"),
        matrix.as_ref(),
    )
    .expect("non-singular");
    let mut expected = rhs;
    sparse.solve_in_place(faer::MatMut::from_column_major_slice_mut(
        &mut expected,
        n,
        1,
    ));
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let difference: Vec<f64> = x.iter().zip(&expected).map(|(a, b)| a - b).collect();
    let error = norm(&difference) / norm(&expected);
    assert!(
        error < 1e-8,
        "bordered band LU differs from the sparse LU by {error:e}"
    );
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

    let mut group = c.benchmark_group("factorisation/bordered_band");
    for (n, matrix) in &matrices {
        // A ring of n elements has n nodes; the unknowns after the wall are the tensions.
        let border = ring_border(*n, matrix.nrows());
        let mut lu = BorderedBandLu::try_new(matrix.symbolic(), &border).expect("banded wall");
        check_against_sparse_lu(&mut lu, matrix);
        group.bench_with_input(BenchmarkId::from_parameter(n), matrix, |b, matrix| {
            b.iter(|| {
                lu.factorise(black_box(matrix.as_ref()))
                    .expect("non-singular");
                black_box(&lu);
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
