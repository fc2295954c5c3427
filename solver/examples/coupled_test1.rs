//! Table II test 1 (Nozzle-1, w = 3.76 rad/s) with the coupled model: runs for a given
//! simulated time and prints the summary numbers.
//!
//! ```text
//! cargo run --release -p softjet-solver --example coupled_test1 -- \
//!     [END_TIME_S] [STEP_S] [N_ELEMENTS] [W_RAD_PER_S] [OPTIONS]
//! ```
//! Defaults: 40 s, 2 ms, 64 elements, 3.76 rad/s (test 1; 5.32 for test 2). Options:
//! - `--motor`: the DC gearmotor instead of the prescribed rod;
//! - `--nozzle L,D`: nozzle length and diameter, m (e.g. `0.060,0.020` for Nozzle-3);
//! - `--rtol X`: local error control with tolerance X (STEP_S becomes the largest step);
//! - `--full-newton`: a fresh Jacobian every iteration (default: simplified Newton);
//! - `--refactor-ratio X`, `--newton-tol X`: the integrator's settings of those names;
//! - `--faer-seq`: sequential faer (no threads).

use softjet_solver::coupled::{fluid_index as fi, CoupledModel, CoupledParams};
use softjet_solver::time::Model;
use std::time::Instant;

/// Positional numbers and `--name [value]` options.
struct Args {
    positional: Vec<f64>,
    options: Vec<(String, Option<String>)>,
}

impl Args {
    fn parse() -> Args {
        const WITH_VALUE: [&str; 4] = ["--nozzle", "--rtol", "--refactor-ratio", "--newton-tol"];
        const FLAGS: [&str; 3] = ["--motor", "--full-newton", "--faer-seq"];
        let mut it = std::env::args().skip(1);
        let (mut positional, mut options) = (Vec::new(), Vec::new());
        while let Some(a) = it.next() {
            if WITH_VALUE.contains(&a.as_str()) {
                let v = it.next().unwrap_or_else(|| panic!("{a} needs a value"));
                options.push((a, Some(v)));
            } else if FLAGS.contains(&a.as_str()) {
                options.push((a, None));
            } else {
                positional.push(a.parse().unwrap_or_else(|_| panic!("unknown argument {a}")));
            }
        }
        Args {
            positional,
            options,
        }
    }

    fn arg(&self, i: usize, default: f64) -> f64 {
        self.positional.get(i).copied().unwrap_or(default)
    }

    fn flag(&self, name: &str) -> bool {
        self.options.iter().any(|(n, _)| n == name)
    }

    fn value(&self, name: &str) -> Option<&str> {
        self.options
            .iter()
            .find(|(n, _)| n == name)
            .and_then(|(_, v)| v.as_deref())
    }

    fn number(&self, name: &str) -> Option<f64> {
        self.value(name).map(|v| {
            v.parse()
                .unwrap_or_else(|_| panic!("{name}: not a number: {v}"))
        })
    }
}

fn main() {
    let args = Args::parse();
    let end_time = args.arg(0, 40.0);
    if args.flag("--faer-seq") {
        faer::set_global_parallelism(faer::Par::Seq);
    }
    let mut params = CoupledParams::robot_test1();
    params.integrator.time_step = args.arg(1, 2e-3);
    params.ring.n_elements = args.arg(2, 64.0) as usize;
    params.rod.angular_velocity = args.arg(3, params.rod.angular_velocity);
    params.integrator.simplified_newton = !args.flag("--full-newton");
    if let Some(r) = args.number("--refactor-ratio") {
        params.integrator.refactor_ratio = r;
    }
    if let Some(spec) = args.value("--nozzle") {
        let v: Vec<f64> = spec
            .split(',')
            .map(|x| x.parse().expect("--nozzle LENGTH,DIAMETER"))
            .collect();
        assert_eq!(v.len(), 2, "--nozzle LENGTH,DIAMETER");
        params.nozzle.length = v[0];
        params.nozzle.diameter = v[1];
    }
    if args.flag("--motor") {
        params.motor = Some(softjet_solver::coupled::MotorParams::default());
    }
    if let Some(r) = args.number("--rtol") {
        params.integrator.error_tolerance = Some(r);
    }
    if let Some(t) = args.number("--newton-tol") {
        params.integrator.tolerance = t;
    }
    let h = params.integrator.time_step;
    let period = std::f64::consts::TAU / params.rod.angular_velocity;
    let mut model = CoupledModel::try_new(params).expect("valid parameters");

    let start = Instant::now();
    let n_steps = (end_time / h).round() as usize;
    // Per-cycle bookkeeping: position at each cycle start, max expelled volume per cycle.
    let mut cycle_start_position = vec![0.0];
    let mut cycle_max_expelled = vec![0.0_f64];
    let mut slack_seen = vec![false; 4];
    let mut retaut_after_slack = vec![false; 4];
    let mut slack_time = [0.0; 4];
    let mut max_opening: f64 = 0.0;
    let mut min_nozzle_flow: f64 = 0.0;
    for k in 1..=n_steps {
        let t_target = k as f64 * h;
        let dt = t_target - model.time();
        if dt <= 0.0 {
            continue;
        }
        if let Err(e) = model.step(dt) {
            eprintln!("failed: {e}");
            std::process::exit(3);
        }
        let cycle = (model.time() / period - 1e-9).floor() as usize;
        if cycle >= cycle_start_position.len() {
            cycle_start_position.push(model.fluid(fi::POSITION));
            cycle_max_expelled.push(0.0);
        }
        let expelled = model.reference_volume() - model.fluid(fi::VOLUME);
        let last = cycle_max_expelled.len() - 1;
        cycle_max_expelled[last] = cycle_max_expelled[last].max(expelled);
        for (i, &taut) in model.state().taut.iter().enumerate() {
            if !taut {
                slack_time[i] += dt;
                slack_seen[i] = true;
            } else if slack_seen[i] {
                retaut_after_slack[i] = true;
            }
        }
        max_opening = max_opening.max(model.fluid(fi::OPENING));
        min_nozzle_flow = min_nozzle_flow.min(model.fluid(fi::NOZZLE_FLOW));
    }
    let wall = start.elapsed().as_secs_f64();
    let info = model.info();
    let x_end = model.fluid(fi::POSITION);
    // Mean speed over the complete cycles of the last half of the run.
    let n_cycles = cycle_start_position.len() - 1;
    let first = n_cycles / 2;
    let mean_speed = if n_cycles > first && n_cycles >= 1 {
        (cycle_start_position[n_cycles] - cycle_start_position[first])
            / ((n_cycles - first) as f64 * period)
    } else {
        x_end / model.time()
    };
    let complete = &cycle_max_expelled[first.min(n_cycles.saturating_sub(1))..n_cycles.max(1)];
    let volume_per_cycle = complete.iter().sum::<f64>() / complete.len().max(1) as f64;
    println!(
        "coupled test1: {end_time} s, h = {h} s, {} elements",
        model.params().ring.n_elements
    );
    println!(
        "  wall time                 {wall:.3} s ({:.3} s per simulated s)",
        wall / end_time
    );
    println!(
        "  steps {} (cut {}), Newton iterations {} ({:.2} per step), active-set changes {}",
        info.steps,
        info.cut_steps,
        info.newton_iterations,
        info.newton_iterations as f64 / info.steps.max(1) as f64,
        info.active_set_changes
    );
    println!(
        "  assembly {:.3} s, factorisation {:.3} s ({} factorisations), solve {:.3} s",
        info.assembly_s, info.factorisation_s, info.factorisations, info.solve_s
    );
    println!(
        "  final position            {x_end:.4} m, final speed {:.4} m/s",
        model.fluid(fi::VELOCITY)
    );
    println!(
        "  mean speed (last half)    {mean_speed:.4} m/s over {} cycles",
        n_cycles - first
    );
    println!(
        "  max expelled per cycle    {:.2} ml (mean of last half), overall max {:.2} ml",
        volume_per_cycle * 1e6,
        info.max_expelled_volume * 1e6
    );
    println!(
        "  mass balance error        {:.3e} (relative to max expelled)",
        info.max_relative_mass_balance_error
    );
    println!(
        "  energy balance error      {:.3e} now, {:.3e} max after 0.1 s",
        model.diagnostics_now().relative_energy_balance_error,
        info.max_relative_energy_balance_error
    );
    println!(
        "  ... in the ground frame   {:.3e} now, {:.3e} max after 0.1 s",
        model.diagnostics_now().relative_energy_balance_error_ground,
        info.max_relative_energy_balance_error_ground
    );
    println!("  cables slack seen {slack_seen:?}, re-tightened {retaut_after_slack:?}");
    println!("  rejected steps (error control) {}", info.rejected_steps);
    println!(
        "  inner-surface crossing steps {} (first at {:?} s), contact touches {}, max \
         penetration {:.2e} m",
        info.inner_crossing_steps,
        info.first_inner_crossing_time,
        info.contact_touches,
        info.max_penetration
    );
    println!("  total slack time per cable {slack_time:.3?} s");
    println!(
        "  max valve opening {max_opening:.3}, min nozzle flow {:.3e} m^3/s",
        min_nozzle_flow
    );
}
