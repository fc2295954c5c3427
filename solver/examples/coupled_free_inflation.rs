//! Free inflation of the robot with the coupled model: contract to the full stroke, let the
//! cables go, report the time to 95 % and 99 % recovery of the expelled volume.
//!
//! ```text
//! cargo run --release -p softjet-solver --example coupled_free_inflation -- [STEP_S] [N_ELEMENTS]
//! ```
//! Defaults: 2 ms, 64 elements.

use softjet_solver::analyses::free_inflation::free_inflation;
use softjet_solver::coupled::CoupledParams;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |i: usize, default: f64| {
        args.get(i)
            .map(|s| s.parse::<f64>().expect("numeric argument"))
            .unwrap_or(default)
    };
    let mut params = CoupledParams::robot_test1();
    params.integrator.time_step = arg(1, 2e-3);
    params.ring.n_elements = arg(2, 64.0) as usize;
    let (h, n) = (params.integrator.time_step, params.ring.n_elements);
    let start = Instant::now();
    match free_inflation(params, 5.0) {
        Ok(info) => println!(
            "free inflation, h = {h} s, {n} elements: expelled {:.2} ml at release t = {:.4} s; \
             95 % recovery {:.4} s, 99 % {:.4} s after release; {} steps, {:.2} s wall",
            info.max_expelled_volume_m3 * 1e6,
            info.release_time_s,
            info.inflation_time_s,
            info.inflation_time_99_s,
            info.steps,
            start.elapsed().as_secs_f64()
        ),
        Err(e) => {
            eprintln!("failed: {e}");
            std::process::exit(3);
        }
    }
}
