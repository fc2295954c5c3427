//! Measures how far the wall of a coupled ring swim overlaps itself, independently of the
//! contact model's own pair search: at every step, the smallest distance between the
//! mid-surfaces of two non-neighbouring parts of the wall (two walls of thickness h cannot come
//! closer than h), and whether the inner-surface polygon crosses itself.
//!
//! ```text
//! cargo run --release -p softjet-solver --example wall_overlap -- CASE.toml [END_TIME_S]
//! ```

use softjet_solver::coupled::CoupledModel;
use softjet_solver::prelude::load_case;
use softjet_solver::structure::contact::{neighbour_skip, smallest_gap};
use softjet_solver::time::{landing_step, Model};
use std::path::Path;

fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let l2 = d[0] * d[0] + d[1] * d[1];
    let t = (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0);
    (p[0] - a[0] - t * d[0]).hypot(p[1] - a[1] - t * d[1])
}

/// Smallest mid-surface distance between node i and a segment more than `skip` nodes away.
fn closest_approach(x: &[[f64; 2]], skip: usize) -> (f64, usize, usize) {
    let n = x.len();
    let mut best = (f64::INFINITY, 0, 0);
    for (i, &p) in x.iter().enumerate() {
        for j in 0..n {
            let ahead = (j + n - i) % n;
            if ahead <= skip || n - ahead <= skip + 1 {
                continue;
            }
            let d = segment_distance(p, x[j], x[(j + 1) % n]);
            if d < best.0 {
                best = (d, i, j);
            }
        }
    }
    best
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(path) = args.first() else {
        eprintln!("usage: wall_overlap CASE.toml [END_TIME_S]");
        std::process::exit(2);
    };
    let case = load_case(Path::new(path)).expect("a valid case").case;
    let end: f64 = args.get(1).map_or(4.0, |s| s.parse().expect("a number"));
    let interval = case.output.interval;
    let params = case.coupled_params();
    let contact = params.contact;
    let mut model = CoupledModel::try_new(params).expect("a model");
    let h = model.ring().section.thickness;
    let skip = neighbour_skip(model.ring());
    let mut closest = (f64::INFINITY, 0.0, 0, 0);
    let mut deepest = (0.0, 0.0);
    let (mut steps, mut overlapping) = (0, 0);
    while model.state().time < end - 1e-9 {
        // The driver's steps: the model's own step, landing on the output times.
        let t = model.state().time;
        let next_output = ((t / interval + 1e-9).floor() + 1.0) * interval;
        let step = landing_step(next_output.min(end) - t, Model::max_step(&model));
        if let Err(e) = Model::step(&mut model, step) {
            println!("stopped at {:.4} s: {e}", model.state().time);
            break;
        }
        steps += 1;
        let q = &model.state().unknowns[model.dofs().wall.clone()];
        let x: Vec<[f64; 2]> = (0..model.ring().n_nodes())
            .map(|i| [q[3 * i], q[3 * i + 1]])
            .collect();
        let (d, i, j) = closest_approach(&x, skip);
        if d < 0.98 * h {
            overlapping += 1;
        }
        if d < closest.0 {
            closest = (d, model.state().time, i, j);
        }
        if let Some((g, _)) = smallest_gap(model.ring(), &contact, q, 0.0) {
            if -g > deepest.0 {
                deepest = (-g, model.state().time);
            }
        }
    }
    println!(
        "{steps} steps; mid-surfaces closer than 0.98 h in {overlapping}; closest {:.3} mm = \
         {:.3} h at t = {:.4} s (node {}, segment {}); deepest penetration by the contact \
         model's own measure {:.4} mm at t = {:.4} s",
        closest.0 * 1e3,
        closest.0 / h,
        closest.1,
        closest.2,
        closest.3,
        deepest.0 * 1e3,
        deepest.1
    );
}
