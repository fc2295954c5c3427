//! Tests of the coupled model: Jacobian against finite differences, mass and energy balance,
//! a short run of the robot.

use super::fluid_index as fi;
use super::*;
use crate::cables::CableMode;
use crate::time::newton::NewtonError;

/// The robot on `n_elements` ring elements, with as many added-mass modes as the default
/// allows on that ring (at most (n_elements − 1)/2).
fn coarse_params(n_elements: usize) -> CoupledParams {
    let mut p = CoupledParams::robot_test1();
    p.ring.n_elements = n_elements;
    p
}

/// Deterministic pseudo-random numbers in [−1, 1) (xorshift).
fn noise(seed: &mut u64) -> f64 {
    *seed ^= *seed << 13;
    *seed ^= *seed >> 7;
    *seed ^= *seed << 17;
    (*seed >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// Sets up cables 1, 3 taut and 2, 4 slack, the valve half open, nozzle flow `qn`, chamber
/// pressure `p`, body speed `u`, then returns the worst difference between the assembled
/// Jacobian and central differences of the assembled residual at a perturbed state on a BDF2
/// step, relative to the row's size in scaled unknowns.
fn worst_jacobian_error(model: &mut CoupledModel, qn: f64, p: f64, u: f64, seed: &mut u64) -> f64 {
    let dofs = model.dofs().clone();
    let n = dofs.n_dofs();
    {
        let state = model.state_mut();
        state.taut = vec![true, false, true, false];
        let x = &mut state.unknowns;
        x[dofs.cables.start] = 0.2;
        x[dofs.cables.start + 2] = 0.1;
        let f = |k| dofs.fluid_dof(k);
        x[f(fi::PRESSURE)] = p;
        x[f(fi::NOZZLE_FLOW)] = qn;
        x[f(fi::VALVE_FLOW)] = 2e-4;
        x[f(fi::OPENING)] = 0.5;
        x[f(fi::OVERPRESSURE)] = 3.0;
        x[f(fi::STROKE)] = 0.1;
        x[f(fi::VELOCITY)] = u;
        if !dofs.rod.is_empty() {
            x[dofs.rod.start + rod_index::ANGLE] = 1.3;
            x[dofs.rod.start + rod_index::SPEED] = 4.0;
        }
    }
    let ctx = model.context(1.5e-3);
    assert_eq!(
        ctx.modes,
        vec![
            CableMode::Taut,
            CableMode::Slack,
            CableMode::Taut,
            CableMode::Slack
        ]
    );
    let mut x = model.state().unknowns.clone();
    for (xi, s) in x.iter_mut().zip(model.scales()) {
        *xi += 1e-3 * s * noise(seed);
    }
    let mut r = vec![0.0; n];
    model.assemble(&ctx, &x, &mut r).unwrap();
    let jac = model.jacobian_dense();
    // The nozzle row's body-frame term −ρ L_col dU/dt reaches the body velocity through its
    // BDF rate: the entry is there, and the comparison below covers it.
    let (row, col) = (
        dofs.fluid_dof(fi::NOZZLE_FLOW),
        dofs.fluid_dof(fi::VELOCITY),
    );
    assert!(jac[(row, col)] < 0.0, "∂r_n/∂U = {}", jac[(row, col)]);
    let (mut rp, mut rm) = (vec![0.0; n], vec![0.0; n]);
    let mut fd = nalgebra::DMatrix::<f64>::zeros(n, n);
    for j in 0..n {
        let h = 1e-6 * model.scales()[j];
        let mut xp = x.clone();
        xp[j] += h;
        model.assemble(&ctx, &xp, &mut rp).unwrap();
        let mut xm = x.clone();
        xm[j] -= h;
        model.assemble(&ctx, &xm, &mut rm).unwrap();
        for i in 0..n {
            fd[(i, j)] = (rp[i] - rm[i]) / (2.0 * h);
        }
    }
    let mut worst: f64 = 0.0;
    for i in 0..n {
        let row_scale = (0..n)
            .map(|j| (jac[(i, j)] * model.scales()[j]).abs())
            .fold(0.0, f64::max);
        for j in 0..n {
            worst = worst.max((fd[(i, j)] - jac[(i, j)]).abs() * model.scales()[j] / row_scale);
        }
    }
    worst
}

/// The assembled Jacobian equals central differences of the residual, with two cables taut
/// and two slack, the valve open and the nozzle in backflow (first state) or in outflow during
/// ring formation (second), for the prescribed rod and (third) with the DC gearmotor; the
/// water's added mass is on (the default 4 modes) except in the fourth, without it.
#[test]
fn jacobian_matches_central_differences() {
    let mut seed = 0x9e3779b97f4a7c15_u64;
    // The water's added mass on, 4 modes (off by default until it works with contact).
    let with_water = |n: usize| {
        let mut p = coarse_params(n);
        p.added_mass = Some(AddedMassParams { modes: 4 });
        p
    };
    let mut prescribed = CoupledModel::try_new(with_water(16)).unwrap();
    assert_eq!(prescribed.dofs().added_mass.len(), 8);
    let mut p = with_water(16);
    p.motor = Some(MotorParams::default());
    let mut motor = CoupledModel::try_new(p).unwrap();
    let mut p = coarse_params(16);
    p.added_mass = None;
    let mut vacuum = CoupledModel::try_new(p).unwrap();
    for model in [&mut prescribed, &mut motor, &mut vacuum] {
        for _ in 0..3 {
            model.advance(2e-3).unwrap();
        }
    }
    let cases = [
        ("prescribed, backflow", &mut prescribed, -2e-4, -60.0, 0.05),
        ("motor, outflow", &mut motor, 3e-4, 40.0, 0.08),
        ("no added mass, outflow", &mut vacuum, 3e-4, 40.0, 0.08),
    ];
    for (name, model, qn, p, u) in cases {
        let worst = worst_jacobian_error(model, qn, p, u, &mut seed);
        println!("{name}: worst scaled Jacobian error {worst:.3e}");
        assert!(worst < 1e-6, "{name}: {worst:.3e}");
    }
    let worst = worst_jacobian_error(&mut prescribed, 3e-4, 40.0, 0.08, &mut seed);
    println!("prescribed, outflow: worst scaled Jacobian error {worst:.3e}");
    assert!(worst < 1e-6);
}

/// With the DC gearmotor (3 V line: 85 rpm unloaded, 0.110 N m stall) the rod spins up, runs
/// below its no-load speed under the cable load, the cables pull and the body swims.
#[test]
fn motor_drives_the_rod_under_cable_load() {
    let mut p = coarse_params(32);
    p.motor = Some(MotorParams::default());
    p.integrator.time_step = 4e-3;
    let omega0 = MotorParams::default().no_load_speed;
    let model = run(p, 1.2);
    let (angle, speed) = model.rod_now();
    let d = model.diagnostics_now();
    let info = model.info();
    println!(
        "α {angle:.3} rad, ω {speed:.3} rad/s (ω0 {omega0:.3}), torque {:.4} N m, x {:.4} m, \
         max expelled {:.2} ml, energy balance {:.3e}",
        d.rod_torque,
        model.fluid(fi::POSITION),
        info.max_expelled_volume * 1e6,
        d.relative_energy_balance_error
    );
    assert!(
        speed > 0.3 * omega0 && speed < omega0,
        "loaded speed {speed}"
    );
    assert!(
        angle > 0.5 * omega0 && angle < 1.2 * omega0,
        "angle {angle}"
    );
    assert!(info.max_expelled_volume > 50e-6);
    assert!(model.fluid(fi::POSITION) > 0.0);
    assert!(d.relative_energy_balance_error < 1e-2);
}

#[test]
fn first_steps_converge() {
    let mut model = CoupledModel::try_new(coarse_params(32)).unwrap();
    for _ in 0..10 {
        model.advance(2e-3).unwrap();
    }
    assert!(model.fluid(fi::NOZZLE_FLOW) > 0.0);
}

/// Runs `params` to `end_time` with steps of the integrator's size.
fn run(params: CoupledParams, end_time: f64) -> CoupledModel {
    let h = params.integrator.time_step;
    let mut model = CoupledModel::try_new(params).unwrap();
    let n = (end_time / h).round() as usize;
    for k in 1..=n {
        let dt = k as f64 * h - model.state().time;
        model.advance(dt).unwrap();
    }
    model
}

/// (V_c − V_c0) − (W_v − W_n) vanishes to round-off: every linear row of the system holds
/// after each Newton iteration and one BDF formula serves all unknowns; V_c − w A(q), a
/// nonlinear row, holds to Newton's tolerance.
#[test]
fn mass_balance_holds_to_round_off() {
    let model = run(coarse_params(32), 0.3);
    let info = model.info();
    println!(
        "max expelled {:.3e} m^3, mass balance error {:.3e}, volume constraint {:.3e}",
        info.max_expelled_volume,
        info.max_relative_mass_balance_error,
        info.max_relative_volume_constraint_error
    );
    assert!(
        info.max_expelled_volume > 3e-5,
        "the contraction expels water"
    );
    assert!(info.max_relative_mass_balance_error < 1e-12);
    // The constraint is Newton's: its tolerance, not round-off.
    assert!(info.max_relative_volume_constraint_error < 1e-9);
}

/// Motor work = wall kinetic + elastic + column kinetic + wall and fluid dissipation + jet
/// energy, to the integrator's error, which falls at second order with the step (with the
/// rod's spin-up; an impulsive start leaves an O(h) residue).
///
/// With the water's added mass (default) and without it, to the same tolerance; with it the
/// wall's kinetic energy includes the water's ½ q̇ᵀ M_a q̇.
#[test]
fn energy_balance_closes_and_converges() {
    energy_balance_closes_and_converges_with(true);
    energy_balance_closes_and_converges_with(false);
}

fn energy_balance_closes_and_converges_with(added_mass: bool) {
    let mut errors = Vec::new();
    for h in [2e-3, 1e-3] {
        let mut p = coarse_params(32);
        if !added_mass {
            p.added_mass = None;
        }
        p.integrator.time_step = h;
        let model = run(p, 0.4);
        let d = model.diagnostics_now();
        let e = model.state().energy;
        println!(
            "added mass {added_mass}, h {h}: motor work {:.4e} J, balance {:.3e} J, relative \
             {:.3e}; kinetic {:.3e}, \
             elastic {:.3e}, dissipated {:.3e}, jet {:.3e}",
            e.motor_work,
            d.energy_balance,
            d.relative_energy_balance_error,
            d.wall_kinetic + d.column_kinetic,
            d.elastic,
            e.wall_dissipated + e.fluid_dissipated,
            e.jet_energy
        );
        assert!(e.motor_work > 0.0 && e.jet_energy > 0.0);
        errors.push(d.relative_energy_balance_error);
    }
    assert!(
        errors[1] < 2e-3,
        "relative energy balance error {:.3e}",
        errors[1]
    );
    assert!(
        errors[1] < 0.7 * errors[0],
        "error falls with the step: {errors:?}"
    );
}

/// The ground-frame ledger (docs/physics.md §6.5): motor + over-pressure + backflow work =
/// Δ(wall, column, body, chamber water and added-mass kinetic energy + elastic energy) +
/// dissipations + the jet's ground-frame energy flux + drag work + ram dissipation + leakage +
/// added-mass variation, to the integrator's error, which falls at second order over the
/// first pull (no cable impact yet). Each term that only the ground frame has is far larger
/// than the residue, so a wrong sign in any one of them breaks the balance: shown for the
/// drag work, the body's kinetic energy and the jet flux's frame change.
#[test]
fn ground_frame_energy_balance_closes_and_converges() {
    let mut errors = Vec::new();
    let mut last = None;
    for h in [2e-3, 1e-3, 5e-4] {
        let mut p = coarse_params(32);
        p.integrator.time_step = h;
        let model = run(p, 1.5);
        let d = model.diagnostics_now().clone();
        let e = model.state().energy;
        println!(
            "h {h}: body frame {:.3e}, ground frame {:.3e} (balance {:.3e} J); motor {:.4e} J, \
             frame work {:.3e}, body kinetic {:.3e}, column cross {:.3e}, drag {:.3e}, ram \
             {:.3e}, jet {:.4e} / ground {:.4e}, over-pressure work {:.3e}, added-mass \
             variation {:.3e}, U {:.4} m/s",
            d.relative_energy_balance_error,
            d.relative_energy_balance_error_ground,
            d.energy_balance_ground,
            e.motor_work,
            e.frame_work,
            d.body_kinetic,
            d.column_cross_kinetic,
            e.drag_work,
            e.ram_dissipated,
            e.jet_energy,
            e.jet_energy_ground,
            e.overpressure_work,
            e.added_mass_variation_energy,
            model.fluid(fi::VELOCITY)
        );
        errors.push(d.relative_energy_balance_error_ground);
        last = Some((d, e));
    }
    let orders: Vec<f64> = errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    let shown: Vec<String> = errors.iter().map(|e| format!("{e:.3e}")).collect();
    println!("ground-frame errors {shown:?}, observed orders {orders:.2?}");
    assert!(errors[2] < 1e-4, "ground-frame balance {:.3e}", errors[2]);
    assert!(
        orders.iter().all(|&o| o > 1.6),
        "second order expected: {orders:?}"
    );
    let (d, e) = last.unwrap();
    let scale = e.motor_work.abs() + e.overpressure_work.abs() + e.backflow_work.abs();
    let residue = d.energy_balance_ground.abs();
    for (name, term) in [
        ("drag work", e.drag_work),
        ("body kinetic energy", d.body_kinetic),
        ("jet flux frame change", e.jet_energy_ground - e.jet_energy),
        ("ram dissipation", e.ram_dissipated),
        ("over-pressure work", e.overpressure_work),
    ] {
        // The balance with this term's sign flipped is off by 2|term|.
        let flipped = (residue - 2.0 * term.abs()).abs() / scale;
        println!("{name}: {term:.3e} J; with its sign flipped the balance is {flipped:.3e}");
        assert!(
            term.abs() > 20.0 * residue,
            "{name} {term:.3e} J does not stand out of the residue {residue:.3e} J"
        );
    }
}

/// The summary's maxima: `max_relative_energy_balance_error{,_ground}` bound every step's
/// relative error after the first 0.1 s.
#[test]
fn energy_balance_maxima_are_over_the_run() {
    let mut p = coarse_params(16);
    p.integrator.time_step = 4e-3;
    let h = p.integrator.time_step;
    let mut model = CoupledModel::try_new(p).unwrap();
    let (mut body, mut ground) = (0.0_f64, 0.0_f64);
    // Past the first rod turn (1.67 s), where the cables re-engage with an impact loss.
    let n = (1.9 / h).round() as usize;
    for k in 1..=n {
        model.advance(k as f64 * h - model.state().time).unwrap();
        if model.state().time > 0.1 {
            let d = model.diagnostics_now();
            body = body.max(d.relative_energy_balance_error);
            ground = ground.max(d.relative_energy_balance_error_ground);
        }
    }
    let info = model.info();
    let d = model.diagnostics_now();
    println!(
        "max body {:.3e} (final {:.3e}), max ground {:.3e} (final {:.3e})",
        info.max_relative_energy_balance_error,
        d.relative_energy_balance_error,
        info.max_relative_energy_balance_error_ground,
        d.relative_energy_balance_error_ground
    );
    assert!(body > 0.0 && ground > 0.0);
    // ≥: `advance` may split a driver step at events, whose levels the loop does not see.
    assert!(info.max_relative_energy_balance_error >= body);
    assert!(info.max_relative_energy_balance_error_ground >= ground);
    assert!(info.max_relative_energy_balance_error < 1.5 * body);
    assert!(info.max_relative_energy_balance_error_ground < 1.5 * ground);
}

/// A short swim of the robot (test 1): at the end of the release (rod angle near 2π, where the
/// rod pays out cable fastest) the wall no longer keeps up and every cable goes slack (paper
/// Fig. 6b); the next pull re-tightens them; the refill opens the valve and draws water back through the nozzle; the body moves
/// forward.
#[test]
fn robot_cables_slacken_and_retighten_valve_opens_body_swims() {
    let mut p = coarse_params(32);
    p.integrator.time_step = 4e-3;
    let period = std::f64::consts::TAU / p.rod.angular_velocity;
    let h = p.integrator.time_step;
    let mut model = CoupledModel::try_new(p).unwrap();
    let n_cables = 4;
    let mut slack_at = vec![None; n_cables];
    let mut retaut_at = vec![None; n_cables];
    let (mut max_opening, mut min_flow, mut max_expelled) = (0.0_f64, 0.0_f64, 0.0_f64);
    let n = (1.3 * period / h).round() as usize;
    for k in 1..=n {
        model.advance(k as f64 * h - model.state().time).unwrap();
        let t = model.state().time;
        for i in 0..n_cables {
            let taut = model.state().taut[i];
            let alpha = model.rod_angle(t);
            if !taut && slack_at[i].is_none() {
                slack_at[i] = Some(alpha);
            }
            if taut && slack_at[i].is_some() && retaut_at[i].is_none() {
                retaut_at[i] = Some(alpha);
            }
        }
        max_opening = max_opening.max(model.fluid(fi::OPENING));
        min_flow = min_flow.min(model.fluid(fi::NOZZLE_FLOW));
        max_expelled = max_expelled.max(model.reference_volume() - model.fluid(fi::VOLUME));
    }
    let x = model.fluid(fi::POSITION);
    let info = model.info();
    println!(
        "slack at rod angle {slack_at:?}, re-taut at {retaut_at:?} rad; max opening {max_opening:.3}, \
         min nozzle flow {min_flow:.3e}, max expelled {:.2} ml, x {x:.4} m, U {:.4} m/s, {info:?}",
        max_expelled * 1e6,
        model.fluid(fi::VELOCITY)
    );
    let tau = std::f64::consts::TAU;
    for i in 0..n_cables {
        let s = slack_at[i].expect("every cable goes slack");
        assert!(
            s > 0.5 * tau && s <= tau,
            "cable {i} slack at rod angle {s} rad, not in the release (π, 2π]"
        );
        let r = retaut_at[i].expect("every cable re-tightens");
        assert!(
            r > tau,
            "cable {i} re-tightens at rod angle {r} rad, on the next pull"
        );
    }
    assert!(
        max_opening > 0.1,
        "valve opens during refill: {max_opening}"
    );
    assert!(min_flow < 0.0, "backflow through the nozzle during refill");
    assert!(
        (90e-6..110e-6).contains(&max_expelled),
        "full stroke expels ≈ 100 ml: {max_expelled}"
    );
    assert!(x > 0.01, "body moved forward: {x} m");
}

/// The model runs under the time-loop driver, lands on output times, and every sample has
/// exactly as many values as its channels declare (what the HDF5 writer relies on).
#[test]
fn model_runs_under_the_driver_with_consistent_channels() {
    use crate::time::{nan_check, Model, Schedule, Simulation};
    let model = CoupledModel::try_new(coarse_params(16)).unwrap();
    let width: usize = model.channels().iter().map(|c| c.width).sum();
    let mut samples = Vec::new();
    let mut sim = Simulation::new(model, 0.05);
    sim.add_callback("nan_check", Schedule::EveryStep, nan_check());
    sim.add_callback(
        "output",
        Schedule::TimeInterval(0.0125),
        |m: &CoupledModel, _| {
            let mut out = Vec::new();
            m.record_into(&mut out);
            samples.push((m.time(), out));
            Ok(crate::time::Flow::Continue)
        },
    );
    let info = sim.run().unwrap();
    drop(sim);
    assert_eq!(
        info.steps, 28,
        "4 output intervals of 12.5 ms, 7 steps (≤ 2 ms) each"
    );
    assert_eq!(samples.len(), 5);
    for (k, (t, out)) in samples.iter().enumerate() {
        assert!((t - 0.0125 * k as f64).abs() < 1e-12, "sample at {t} s");
        assert_eq!(out.len(), width);
    }
    let paths: Vec<&str> = CoupledModel::try_new(coarse_params(16))
        .unwrap()
        .channels()
        .iter()
        .map(|c| c.path)
        .collect();
    for required in [
        "body/position",
        "body/velocity",
        "body/acceleration",
        "body/thrust",
        "body/drag",
        "chamber/volume",
        "chamber/pressure",
        "chamber/expelled_volume",
        "nozzle/velocity",
        "nozzle/flow_rate",
        "nozzle/overpressure",
        "nozzle/formation_time",
        "valve/opening",
        "valve/flow_rate",
        "cables/contraction",
        "cables/tension",
        "cables/taut",
        "rod/angle",
        "rod/angular_velocity",
        "rod/torque",
        "energy/kinetic",
        "energy/elastic",
        "energy/dissipated",
        "energy/jet",
        "energy/motor_work",
        "energy/balance_error",
        "energy/kinetic_ground",
        "energy/jet_ground",
        "energy/drag_work",
        "energy/balance_error_ground",
    ] {
        assert!(paths.contains(&required), "missing channel {required}");
    }
}

/// When cutting the step does not help, the model reports a typed error with the time, the
/// last step size, the number of cuts and the reason (the CLI maps it to exit code 3).
#[test]
fn failure_after_step_cuts_is_a_typed_error() {
    let mut p = coarse_params(16);
    p.integrator.max_newton_iterations = 1;
    p.integrator.max_step_cuts = 2;
    let mut model = CoupledModel::try_new(p).unwrap();
    let err = model.advance(2e-3).unwrap_err();
    println!("{err}");
    match err {
        CoupledError::NoConvergence {
            time,
            time_step,
            cuts,
            ref reason,
        } => {
            assert_eq!(time, 0.0);
            assert_eq!(cuts, 2);
            assert!((time_step - 0.5e-3).abs() < 1e-15);
            // One iteration allowed: Newton stops unconverged, with its numbers.
            assert!(
                matches!(
                    reason,
                    StepFailure::Newton(NewtonError::NoConvergence { iterations: 1, .. })
                ),
                "{reason}"
            );
        }
        other => panic!("unexpected error {other:?}"),
    }
    assert!(CoupledModel::try_new({
        let mut p = coarse_params(16);
        p.ring.width = -1.0;
        p
    })
    .is_err());
}

/// Local error control: over the first pull and release (1 s) the adaptive run takes fewer
/// steps than the fixed 2 ms run, rejects some, and lands within 1 % of its position and
/// expelled volume.
#[test]
fn error_control_adapts_the_step_and_keeps_the_answer() {
    let fixed = run(coarse_params(32), 1.0);
    let mut p = coarse_params(32);
    p.integrator.time_step = 0.02;
    p.integrator.error_tolerance = Some(1e-4);
    let adaptive = run(p, 1.0);
    let (a, f) = (adaptive.info(), fixed.info());
    let (xa, xf) = (adaptive.fluid(fi::POSITION), fixed.fluid(fi::POSITION));
    println!(
        "adaptive: {} steps ({} rejected), x {xa:.5} m, max expelled {:.3} ml; fixed: {} steps, \
         x {xf:.5} m, {:.3} ml",
        a.steps,
        a.rejected_steps,
        a.max_expelled_volume * 1e6,
        f.steps,
        f.max_expelled_volume * 1e6
    );
    assert!(a.steps < f.steps && a.rejected_steps > 0);
    assert!((xa - xf).abs() < 0.01 * xf);
    assert!((a.max_expelled_volume - f.max_expelled_volume).abs() < 0.01 * f.max_expelled_volume);
    assert!(a.max_relative_mass_balance_error < 1e-9);
}

/// Event location puts a step end on the valve's cracking pressure: the first opening time
/// converges at second order in h (it is located on the BDF2 solution), while without event
/// location it is only known to within a step. And with location the step ending on it has
/// Δp within the event tolerance of the cracking pressure.
#[test]
fn events_are_located_on_the_valve_opening() {
    let first_opening = |h: f64, locate: bool| {
        let mut p = coarse_params(32);
        p.integrator.time_step = h;
        p.integrator.event_location = locate;
        let model = run(p, 0.7);
        let located = model
            .located_events()
            .iter()
            .find(|(_, k)| *k == EventKind::ValveCracking)
            .map(|(t, _)| *t);
        (located, model)
    };
    let mut times = Vec::new();
    // (At 4 ms the cracking falls in the first 5 % of a step, which location leaves to the
    // full step by design: docs/physics.md §6.8.)
    for h in [2e-3, 1e-3, 5e-4] {
        let (t, model) = first_opening(h, true);
        let t = t.expect("the valve cracks open before 0.7 s");
        println!(
            "h {h}: valve cracks at {t:.7} s; {} events located",
            model.located_events().len()
        );
        times.push(t);
    }
    let (d1, d2) = ((times[0] - times[1]).abs(), (times[1] - times[2]).abs());
    let order = (d1 / d2).log2();
    println!("differences {d1:.3e} {d2:.3e} s, order {order:.2}");
    // Without location the opening is only known to within a step (1e-3 s here).
    assert!(d2 < 1e-4, "opening time moves by {d2:.3e} s from 2 to 1 ms");
    assert!(order > 1.5, "observed order {order:.2}");
    let (none, _) = first_opening(2e-3, false);
    assert!(none.is_none(), "no events are located when location is off");
}

/// Newton's residual-only assemblies (each kernel's `internal_force_into`) give the residual
/// of the full residual-and-Jacobian assembly, bit for bit up to summation order, at a state
/// with taut and slack cables, an open valve and outflow.
#[test]
fn residual_only_assembly_equals_the_full_one() {
    let mut model = CoupledModel::try_new(coarse_params(16)).unwrap();
    let mut seed = 7;
    let _ = worst_jacobian_error(&mut model, 1e-4, 150.0, 0.05, &mut seed);
    let ctx = model.context(1.5e-3);
    let mut x = model.state().unknowns.clone();
    for (xi, s) in x.iter_mut().zip(model.scales()) {
        *xi += 1e-3 * s * noise(&mut seed);
    }
    let n = x.len();
    let (mut full, mut alone) = (vec![0.0; n], vec![0.0; n]);
    model.assemble(&ctx, &x, &mut full).unwrap();
    model.residual(&ctx, &x, &mut alone).unwrap();
    let largest = full.iter().fold(0.0f64, |m, r| m.max(r.abs()));
    for i in 0..n {
        let tol = 1e-12 * full[i].abs().max(1e-9 * largest);
        assert!(
            (full[i] - alone[i]).abs() <= tol,
            "row {i}: full {:.6e}, residual-only {:.6e}",
            full[i],
            alone[i]
        );
    }
}

/// Table II test 6 (Nozzle-3 at 2π f = 16.7 rad/s) until the wall has touched itself or the
/// core a few times during the refills (within 8 s), then 0.5 s on. Contact forces never pull,
/// nothing penetrates beyond the tolerance, and the energy balance, with the contact impacts
/// booked, stays below 1e-2 (as without contact: 4.9e-3 at 2 ms over 2 s).
///
/// Not asserted: that the balance improves with the step. The contact history moves with h
/// (when and where the wall first touches), so the 2 and 1 ms runs compare different histories:
/// measured 1.6e-3 and 2.5e-3 here, and 1.8e-3 and 1.2e-3 on an earlier build.
#[test]
fn dynamic_contact_at_the_real_rate_keeps_the_wall_apart_and_the_energy_balanced() {
    let mut errors = Vec::new();
    for h in [2e-3, 1e-3] {
        let mut p = coarse_params(64);
        p.rod.angular_velocity = std::f64::consts::TAU * 2.66;
        p.nozzle.length = 0.06;
        p.nozzle.diameter = 0.02;
        p.integrator.time_step = h;
        let mut model = CoupledModel::try_new(p).unwrap();
        let mut end = 8.0;
        while model.state().time < end - 1e-9 {
            model.advance(h).unwrap();
            if model.info().contact_touches >= 3 && end == 8.0 {
                end = model.state().time + 0.5;
            }
        }
        let info = model.info();
        let d = model.diagnostics_now();
        println!(
            "h {h}: touches {}, contact time {:.3} s, peak force {:.3e} N, penetration {:.2e} m, \
             energy balance {:.3e} (max {:.3e})",
            info.contact_touches,
            info.contact_time,
            info.peak_contact_force,
            info.max_penetration,
            d.relative_energy_balance_error,
            info.max_relative_energy_balance_error
        );
        let cp = model.params().contact;
        assert!(info.contact_touches > 0 && info.contact_time > 0.0);
        assert!(info.max_penetration <= cp.penetration_tolerance);
        let forces = &model.state().unknowns[model.dofs().contacts.clone()];
        assert!(forces
            .iter()
            .zip(&model.state().contact.active)
            .all(|(f, &a)| !a || *f >= 0.0));
        assert!(
            info.max_relative_energy_balance_error < 1e-2,
            "energy balance {:.3e}",
            info.max_relative_energy_balance_error
        );
        errors.push(info.max_relative_energy_balance_error);
    }
    println!("largest balance errors {errors:?} (not asserted to fall: the histories differ)");
}
