//! Stand-ins for "one coupled step" until the monolithic coupled solver lands: one Newton
//! iteration of the dynamic-wall step system (assembly + numeric LU with the symbolic analysis
//! reused + solve), and one whole implicit dynamic-wall time step with cables
//! (`DynamicWallSolver::run_from` over one Δt = 1 ms from a mid-pull state: Newton to
//! convergence with the cable active set, plus the run's per-step bookkeeping: initial
//! acceleration, energy ledger and samples; the self-contact check is off).
//!
//! `cargo bench --bench wall_step`; in the test suite (`cargo test`) each bench runs once.

mod common;

use common::{robot_cables, robot_ring, StepSystem, RING_SIZES, TIME_STEP};
use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion};
use softjet_solver::analyses::{DynamicLoads, DynamicParams, DynamicWallSolver, WallState};
use softjet_solver::assembly::SparseAssembler;
use std::hint::black_box;

/// Contraction programme of the dynamic step: a smooth pull to 10 mm in 0.2 s.
fn contraction(t: f64) -> f64 {
    let s = (t / 0.2).clamp(0.0, 1.0);
    0.010 * s * s * (3.0 - 2.0 * s)
}

/// Chamber pressure of the dynamic step (Pa).
fn chamber_pressure(_t: f64) -> f64 {
    200.0
}

/// Time at which the timed step starts (s): 50 steps into the pull (c ≈ 1.6 mm, wall moving).
const START_TIME: f64 = 0.05;

fn newton_iteration(c: &mut Criterion) {
    let mut group = c.benchmark_group("wall_step/newton_iteration");
    for n in RING_SIZES {
        let system = StepSystem::new(n);
        let mut residual = vec![0.0; system.n_unknowns()];
        let mut delta = vec![0.0; system.n_unknowns()];
        system.with_kernels(|kernels| {
            let mut assembler = SparseAssembler::new(system.n_unknowns(), kernels);
            // The first solve computes the symbolic LU; the solvers reuse it afterwards.
            assembler
                .assemble(kernels, &system.unknowns, &mut residual)
                .expect("valid state");
            delta.copy_from_slice(&residual);
            assembler.solve_in_place(&mut delta).expect("non-singular");
            group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
                b.iter(|| {
                    assembler
                        .assemble(kernels, black_box(&system.unknowns), &mut residual)
                        .expect("valid state");
                    for (d, r) in delta.iter_mut().zip(&residual) {
                        *d = -r;
                    }
                    assembler.solve_in_place(&mut delta).expect("non-singular");
                    black_box(&delta);
                })
            });
        });
    }
    group.finish();
}

fn dynamic_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("wall_step/dynamic_wall_step");
    group.sample_size(20);
    for n in RING_SIZES {
        let ring = robot_ring(n);
        let warm_up = DynamicLoads {
            cables: robot_cables(&ring),
            contraction: &contraction,
            chamber_pressure: &chamber_pressure,
            tensions: None,
        };
        let params = DynamicParams {
            time_step: TIME_STEP,
            end_time: START_TIME,
            check_self_contact: false,
            ..Default::default()
        };
        let mut start = DynamicWallSolver::try_new(&ring, &warm_up, params)
            .and_then(|mut solver| solver.run())
            .expect("the warm-up pull converges")
            .final_state;
        // `run_from` counts its steps from t = 0, so the timed step runs on a clock shifted by
        // the start time.
        start.time = 0.0;
        let shifted_contraction = |t: f64| contraction(START_TIME + t);
        let loads = DynamicLoads {
            cables: robot_cables(&ring),
            contraction: &shifted_contraction,
            chamber_pressure: &chamber_pressure,
            tensions: None,
        };
        let one_step = DynamicParams {
            end_time: TIME_STEP,
            ..params
        };
        let mut solver = DynamicWallSolver::try_new(&ring, &loads, one_step).expect("valid");
        let probe = solver.run_from(start.clone()).expect("the step converges");
        eprintln!(
            "wall_step/dynamic_wall_step/{n}: {} Newton iterations, {} active-set changes",
            probe.info.newton_iterations, probe.info.active_set_changes
        );
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter_batched(
                || start.clone(),
                |state: WallState| black_box(solver.run_from(state).expect("the step converges")),
                BatchSize::SmallInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, newton_iteration, dynamic_step);
criterion_main!(benches);
