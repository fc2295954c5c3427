//! The lumped model's full 40 s swim of Table II test 1 (target: under 50 ms).
//! Measured figures and what bounds them: docs/performance.md.
//!
//! `cargo bench --bench lumped`; in the test suite (`cargo test`) it runs once.

use criterion::{criterion_group, criterion_main, Criterion};
use softjet_solver::analyses::lumped_swim_metrics;
use softjet_solver::case;
use std::hint::black_box;
use std::path::Path;

fn lumped_40s(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/serchi2013/test1.toml");
    let case = case::load(&path).expect("bundled case").case;
    let mut group = c.benchmark_group("lumped");
    group.sample_size(20);
    group.bench_function("test1_40s_swim", |b| {
        b.iter(|| lumped_swim_metrics(black_box(&case)).expect("runs"))
    });
    group.finish();
}

criterion_group!(benches, lumped_40s);
criterion_main!(benches);
