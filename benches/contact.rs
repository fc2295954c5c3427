//! The contact scan (`structure::contact::scan`): every pair of the wall with itself and with
//! the core whose gap is below the detection distance h/2, on the robot's ring at a four-lobe
//! state clear of contact, the scan a swim runs whenever the wall has moved too far from the
//! last state certified clear.
//!
//! `cargo bench --bench contact`; in the test suite (`cargo test`) each bench runs once. Guards
//! the binned segment boxes of session 11 (docs/performance.md): with the sorted sweep before
//! them the scan grew as N² (each node met its own surface's 2h/L neighbours and every box in
//! a vertical strip across the ring).

mod common;

use common::{deformed_state, robot_ring, RING_SIZES};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use softjet_solver::structure::contact::scan;
use softjet_solver::structure::ContactParams;
use std::hint::black_box;

fn scans(c: &mut Criterion) {
    let mut group = c.benchmark_group("contact/scan");
    for n in RING_SIZES {
        let ring = robot_ring(n);
        let q = deformed_state(&ring, 3);
        let params = ContactParams::default();
        let max_gap = 0.5 * ring.section.thickness;
        assert!(
            scan(&ring, &params, &q, max_gap).is_empty(),
            "the bench state is clear of contact"
        );
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| black_box(scan(&ring, &params, black_box(&q), max_gap)))
        });
    }
    group.finish();
}

criterion_group!(benches, scans);
criterion_main!(benches);
