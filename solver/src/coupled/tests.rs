//! Tests of the coupled model: Jacobian against finite differences, mass and energy balance,
//! a short run of the robot.

use super::fluid_index as fi;
use super::step::StepContext;
use super::*;
use crate::cables::CableMode;
use crate::fluid::vortex::PulseState;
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

/// The state of one Jacobian check (see [`set_branch`]): nozzle flow `qn` (m³/s), chamber
/// pressure `p` (Pa), valve opening `opening`, body speed `u` (m/s), and the formation time
/// t* = (S − S_start)/D of the pulse under way (`None`: no pulse, S = 0.1 m).
#[derive(Clone, Copy)]
struct Branch {
    name: &'static str,
    qn: f64,
    p: f64,
    opening: f64,
    u: f64,
    formation_time: Option<f64>,
}

/// Puts `model` in the state of `branch`: cables 1, 3 taut (T = 0.2, 0.1 N) and 2, 4 slack.
fn set_branch(model: &mut CoupledModel, b: &Branch) {
    let dofs = model.dofs().clone();
    let diameter = model.nozzle.diameter();
    let state = model.state_mut();
    state.taut = vec![true, false, true, false];
    let x = &mut state.unknowns;
    x[dofs.cables.start] = 0.2;
    x[dofs.cables.start + 2] = 0.1;
    let f = |k| dofs.fluid_dof(k);
    x[f(fi::PRESSURE)] = b.p;
    x[f(fi::NOZZLE_FLOW)] = b.qn;
    x[f(fi::VALVE_FLOW)] = 2e-4;
    x[f(fi::OPENING)] = b.opening;
    x[f(fi::OVERPRESSURE)] = 3.0;
    x[f(fi::VELOCITY)] = b.u;
    match b.formation_time {
        Some(t_star) => {
            state.pulse = PulseState {
                in_pulse: true,
                stroke_at_start: 0.05,
                start_time: 0.0,
                count: 1,
            };
            x[f(fi::STROKE)] = 0.05 + t_star * diameter;
        }
        None => x[f(fi::STROKE)] = 0.1,
    }
    if !dofs.rod.is_empty() {
        x[dofs.rod.start + rod_index::ANGLE] = 1.3;
        x[dofs.rod.start + rod_index::SPEED] = 4.0;
    }
}

/// The named blocks of the coupled unknowns (and of the equations, in the same ranges):
/// the DofMap's wall, cable, rod, added-mass and contact ranges, and the fluid range split
/// into chamber (V_c, p_c), nozzle (Q_n, p_o, S), valve (Q_v, y_v), body (x_b, U) and the
/// volume counters (W_n, W_v). Empty blocks are left out.
fn named_blocks(dofs: &DofMap) -> Vec<(&'static str, Vec<usize>)> {
    let f = |ks: &[usize]| ks.iter().map(|&k| dofs.fluid_dof(k)).collect::<Vec<_>>();
    let blocks = vec![
        ("wall", dofs.wall.clone().collect()),
        ("cables", dofs.cables.clone().collect()),
        ("chamber", f(&[fi::VOLUME, fi::PRESSURE])),
        (
            "nozzle",
            f(&[fi::NOZZLE_FLOW, fi::OVERPRESSURE, fi::STROKE]),
        ),
        ("valve", f(&[fi::VALVE_FLOW, fi::OPENING])),
        ("body", f(&[fi::POSITION, fi::VELOCITY])),
        ("counters", f(&[fi::NOZZLE_VOLUME, fi::VALVE_VOLUME])),
        ("rod", dofs.rod.clone().collect()),
        ("added mass", dofs.added_mass.clone().collect()),
        ("contacts", dofs.contacts.clone().collect()),
    ];
    let covered: usize = blocks.iter().map(|(_, b)| b.len()).sum();
    assert_eq!(covered, dofs.n_dofs(), "the blocks cover every unknown");
    blocks.into_iter().filter(|(_, b)| !b.is_empty()).collect()
}

/// Unit classes of the coupled unknowns: wall translations (m), wall rotations (rad), cable
/// tensions, contact forces and added-mass amplitudes one class each, every fluid, body and
/// rod unknown a class of its own. Each class lies inside one named block.
fn unit_classes(dofs: &DofMap) -> Vec<usize> {
    let mut classes = vec![0; dofs.n_dofs()];
    for k in dofs.wall.clone() {
        classes[k] = usize::from((k - dofs.wall.start) % 3 == 2);
    }
    let mut next = 2;
    for range in [
        dofs.cables.clone(),
        dofs.added_mass.clone(),
        dofs.contacts.clone(),
    ] {
        range.for_each(|k| classes[k] = next);
        next += 1;
    }
    for k in dofs.fluid.clone().chain(dofs.rod.clone()) {
        classes[k] = next;
        next += 1;
    }
    classes
}

/// Result of one check of the coupled Jacobian: the worst error of every (row block,
/// column block) pair of [`named_blocks`] that holds a non-zero entry.
struct JacobianCheck {
    blocks: Vec<&'static str>,
    /// (row block, column block, worst error, worst (row, column)).
    errors: Vec<(usize, usize, f64, (usize, usize))>,
}

impl JacobianCheck {
    fn worst(&self) -> f64 {
        self.errors.iter().map(|e| e.2).fold(0.0, f64::max)
    }
    fn describe(&self) -> String {
        let mut s = String::new();
        for &(r, c, e, at) in &self.errors {
            s += &format!("{}/{} {e:.1e} at {at:?}; ", self.blocks[r], self.blocks[c]);
        }
        s
    }
}

/// The Jacobian the Newton assembly makes at `x` (the assembler's sparse matrix, densified)
/// and central differences of the residual (Newton's residual-only path) at `x`, steps 1e-6
/// of each unknown's scale.
fn assembled_and_differenced(
    model: &mut CoupledModel,
    ctx: &StepContext,
    x: &[f64],
) -> (nalgebra::DMatrix<f64>, nalgebra::DMatrix<f64>) {
    let n = x.len();
    let mut r = vec![0.0; n];
    model.assemble(ctx, x, &mut r).unwrap();
    let jac = model.jacobian_dense();
    let (mut rp, mut rm) = (vec![0.0; n], vec![0.0; n]);
    let mut fd = nalgebra::DMatrix::<f64>::zeros(n, n);
    for j in 0..n {
        let h = 1e-6 * model.scales()[j];
        let mut xp = x.to_vec();
        xp[j] += h;
        model.residual(ctx, &xp, &mut rp).unwrap();
        let mut xm = x.to_vec();
        xm[j] -= h;
        model.residual(ctx, &xm, &mut rm).unwrap();
        for i in 0..n {
            fd[(i, j)] = (rp[i] - rm[i]) / (2.0 * h);
        }
    }
    (jac, fd)
}

/// Compares the Jacobian `jac` with the differences `fd` block by block: an entry's error is
/// |FD − J| relative to the largest |J| of its (row class, column class) block
/// ([`unit_classes`]), so that every block is measured against its own size, whatever its
/// units (a relative error of whole rows would let the stiff translation entries hide the
/// bending block). A block whose entries are all below [`ROW_FLOOR`] of their row's largest
/// entry in scaled unknowns (`scales`) is measured against that floor instead: such entries
/// (the valve's closed-branch slope e^{−100}, say) are below the round-off of the differences,
/// and a 0.1 % error in them moves a Newton update by less than 1e-9. A non-zero difference
/// where `jac` has a whole class block of zeros is an infinite error.
fn compare_blocks(
    dofs: &DofMap,
    scales: &[f64],
    jac: &nalgebra::DMatrix<f64>,
    fd: &nalgebra::DMatrix<f64>,
) -> JacobianCheck {
    let n = dofs.n_dofs();
    let row_scale: Vec<f64> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| (jac[(i, j)] * scales[j]).abs())
                .fold(0.0, f64::max)
        })
        .collect();
    let named = named_blocks(dofs);
    let classes = unit_classes(dofs);
    let n_classes = classes.iter().max().unwrap() + 1;
    let mut class_scale = vec![0.0_f64; n_classes * n_classes];
    for i in 0..n {
        for j in 0..n {
            let b = classes[i] * n_classes + classes[j];
            class_scale[b] = class_scale[b].max(jac[(i, j)].abs());
        }
    }
    let mut block_of = vec![0; n];
    for (b, (_, ks)) in named.iter().enumerate() {
        ks.iter().for_each(|&k| block_of[k] = b);
    }
    let nb = named.len();
    let mut worst = vec![(-1.0_f64, (0, 0)); nb * nb];
    let mut nonzero = vec![false; nb * nb];
    for i in 0..n {
        for j in 0..n {
            let slot = block_of[i] * nb + block_of[j];
            nonzero[slot] |= jac[(i, j)] != 0.0 || fd[(i, j)] != 0.0;
            let scale = class_scale[classes[i] * n_classes + classes[j]]
                .max(ROW_FLOOR * row_scale[i] / scales[j]);
            let error = if scale > 0.0 {
                (fd[(i, j)] - jac[(i, j)]).abs() / scale
            } else if fd[(i, j)] != 0.0 {
                f64::INFINITY
            } else {
                0.0
            };
            if error > worst[slot].0 {
                worst[slot] = (error, (i, j));
            }
        }
    }
    let mut errors = Vec::new();
    for rb in 0..nb {
        for cb in 0..nb {
            if nonzero[rb * nb + cb] {
                let (e, at) = worst[rb * nb + cb];
                errors.push((rb, cb, e, at));
            }
        }
    }
    JacobianCheck {
        blocks: named.iter().map(|(name, _)| *name).collect(),
        errors,
    }
}

/// Tolerance of the block-relative Jacobian error (measured at most 6.7e-6 over the states of
/// `jacobian_matches_central_differences_block_by_block_on_every_branch`, the differences'
/// round-off): a 0.1 % error in any block gives 1e-3.
const JACOBIAN_TOLERANCE: f64 = 3e-5;

/// Entries below this fraction of their row's largest (in scaled unknowns) are measured
/// against it ([`compare_blocks`]).
const ROW_FLOOR: f64 = 1e-6;

/// A step context at the model's state for a 1.5 ms BDF2 step, and a state perturbed from it
/// by 1e-3 of each unknown's scale (so that no entry is checked at a symmetric point only).
fn perturbed_step(model: &CoupledModel, seed: &mut u64) -> (StepContext, Vec<f64>) {
    let ctx = model.context(1.5e-3);
    let mut x = model.state().unknowns.clone();
    for (xi, s) in x.iter_mut().zip(model.scales()) {
        *xi += 1e-3 * s * noise(seed);
    }
    (ctx, x)
}

/// The branches of the fluid and body rows: backflow with the valve opening and fully open,
/// outflow with the valve shut while the leading ring forms, at its pinch-off (the formation
/// window's steepest point) and after it.
const BRANCHES: [Branch; 5] = [
    Branch {
        name: "backflow, valve opening",
        qn: -2e-4,
        p: -60.0,
        opening: 0.5,
        u: 0.05,
        formation_time: None,
    },
    Branch {
        name: "backflow, valve full open",
        qn: -3e-4,
        p: -250.0,
        opening: 1.0,
        u: 0.05,
        formation_time: None,
    },
    Branch {
        name: "outflow, valve shut, ring forming (t* = 2)",
        qn: 3e-4,
        p: 40.0,
        opening: 0.0,
        u: 0.08,
        formation_time: Some(2.0),
    },
    Branch {
        name: "outflow, at pinch-off (t* = 4)",
        qn: 3e-4,
        p: 40.0,
        opening: 0.0,
        u: 0.08,
        formation_time: Some(4.0),
    },
    Branch {
        name: "outflow, after pinch-off (t* = 6)",
        qn: 3e-4,
        p: 40.0,
        opening: 0.05,
        u: 0.08,
        formation_time: Some(6.0),
    },
];

/// The robot with the water's added mass (4 modes), with the prescribed rod or the DC
/// gearmotor, and without added mass, each after three 2 ms steps (a BDF2 history).
fn jacobian_models() -> Vec<(&'static str, CoupledModel)> {
    let with_water = |n: usize| {
        let mut p = coarse_params(n);
        p.added_mass = Some(AddedMassParams { modes: 4 });
        p
    };
    let mut motor = with_water(16);
    motor.motor = Some(MotorParams::default());
    let mut vacuum = coarse_params(16);
    vacuum.added_mass = None;
    let mut models = vec![
        (
            "prescribed rod",
            CoupledModel::try_new(with_water(16)).unwrap(),
        ),
        ("motor", CoupledModel::try_new(motor).unwrap()),
        ("no added mass", CoupledModel::try_new(vacuum).unwrap()),
    ];
    assert_eq!(models[0].1.dofs().added_mass.len(), 8);
    for (_, model) in &mut models {
        for _ in 0..3 {
            model.advance(2e-3).unwrap();
        }
    }
    models
}

/// The robot's ring squashed into an ellipse (semi-axes 36 and 4.5 mm, large deformation)
/// against a 1 mm core, with contact pairs tracked out to 10 mm: wall-on-core and
/// wall-on-wall pairs, two of every three active, with non-zero forces.
fn squashed_model_in_contact() -> CoupledModel {
    let mut p = coarse_params(32);
    p.contact.core_radius = Some(0.001);
    p.contact.detection_distance = 0.01;
    let mut model = CoupledModel::try_new(p).unwrap();
    for _ in 0..3 {
        model.advance(2e-3).unwrap();
    }
    let angles = model.ring().mesh.node_angles_rad.clone();
    {
        let q = &mut model.state_mut().unknowns;
        for (i, a) in angles.iter().enumerate() {
            q[3 * i] = 0.036 * a.cos();
            q[3 * i + 1] = 0.0045 * a.sin();
            q[3 * i + 2] = 0.05 * (i as f64).sin();
        }
    }
    model.refresh_contacts().unwrap();
    let set = &model.state().contact;
    let core = set
        .pairs
        .iter()
        .filter(|p| matches!(p.target, crate::structure::contact::Target::Core))
        .count();
    let surface = set.len() - core;
    assert!(
        core >= 4 && surface >= 4,
        "{core} core and {surface} surface pairs"
    );
    let contacts = model.dofs().contacts.clone();
    let state = model.state_mut();
    state.contact.active = (0..contacts.len()).map(|k| k % 3 != 2).collect();
    for (k, i) in contacts.enumerate() {
        state.unknowns[i] = 0.3 + 0.1 * k as f64;
    }
    model
}

/// The wall pairs' compliance is a spring, `g + ε λ ≥ 0`: the step's contact rows do not depend
/// on the forces the step starts from. On the step's increment, `g + ε (λ − λ_n) ≥ 0`, each
/// step ended at `g = −ε Δλ`, and the contact forces' work over the steps summed to
/// `≈ ε Σ Δλ² > 0` (test5-ring with the water's added mass at 25.66-25.695 s: 1.8e-2 J;
/// docs/physics.md §4.10).
#[test]
fn the_contact_rows_do_not_depend_on_the_forces_the_step_starts_with() {
    let mut model = squashed_model_in_contact();
    let ctx = model.context(1e-4);
    let x = model.state().unknowns.clone();
    let contacts = model.dofs().contacts.clone();
    let surface_active = (model.state().contact.pairs.iter())
        .zip(&model.state().contact.active)
        .filter(|(p, &a)| a && !matches!(p.target, crate::structure::contact::Target::Core))
        .count();
    assert!(surface_active >= 2, "{surface_active} active wall pairs");
    let mut before = vec![0.0; x.len()];
    model.residual(&ctx, &x, &mut before).unwrap();
    for i in contacts.clone() {
        model.state_mut().unknowns[i] += 5.0;
    }
    let mut after = vec![0.0; x.len()];
    model.residual(&ctx, &x, &mut after).unwrap();
    for i in contacts {
        assert_eq!(before[i], after[i], "row {i}");
    }
}

/// The assembled Jacobian of the coupled step equals central differences of its residual,
/// block by block (wall, cables, chamber, nozzle, valve, body, counters, rod, added mass,
/// contacts; each unit class against its own size), at states covering every branch: two
/// cables taut and two slack; backflow with the valve opening and full open, outflow with it
/// shut before, at and after the vortex ring's pinch-off; the prescribed rod and the DC
/// gearmotor, with and without the water's added mass; and the ring squashed into an ellipse
/// with wall-on-core and wall-on-wall contact pairs, active and inactive. A 0.1 % error in any
/// block gives 1e-3 (`the_jacobian_check_rejects_any_block_scaled_by_1_001`).
#[test]
fn jacobian_matches_central_differences_block_by_block_on_every_branch() {
    let mut seed = 0x9e3779b97f4a7c15_u64;
    let mut worst_overall: f64 = 0.0;
    for (name, mut model) in jacobian_models() {
        for branch in &BRANCHES {
            set_branch(&mut model, branch);
            let (ctx, x) = perturbed_step(&model, &mut seed);
            assert_eq!(
                ctx.modes,
                vec![
                    CableMode::Taut,
                    CableMode::Slack,
                    CableMode::Taut,
                    CableMode::Slack
                ]
            );
            let (jac, fd) = assembled_and_differenced(&mut model, &ctx, &x);
            // The nozzle row's body-frame term −ρ L_col dU/dt reaches the body velocity
            // through its BDF rate: the entry is there, and the comparison covers it.
            let dofs = model.dofs();
            let (row, col) = (
                dofs.fluid_dof(fi::NOZZLE_FLOW),
                dofs.fluid_dof(fi::VELOCITY),
            );
            assert!(jac[(row, col)] < 0.0, "∂r_n/∂U = {}", jac[(row, col)]);
            let check = compare_blocks(dofs, model.scales(), &jac, &fd);
            println!("{name}, {}: worst {:.1e}", branch.name, check.worst());
            assert!(
                check.worst() < JACOBIAN_TOLERANCE,
                "{name}, {}: {}",
                branch.name,
                check.describe()
            );
            worst_overall = worst_overall.max(check.worst());
        }
    }
    let mut model = squashed_model_in_contact();
    for branch in [&BRANCHES[0], &BRANCHES[3]] {
        set_branch(&mut model, branch);
        let (mut ctx, x) = perturbed_step(&model, &mut seed);
        ctx.modes = vec![
            CableMode::Taut,
            CableMode::Slack,
            CableMode::Taut,
            CableMode::Slack,
        ];
        let (jac, fd) = assembled_and_differenced(&mut model, &ctx, &x);
        let check = compare_blocks(model.dofs(), model.scales(), &jac, &fd);
        println!(
            "squashed, in contact, {}: worst {:.1e}",
            branch.name,
            check.worst()
        );
        assert!(
            check.worst() < JACOBIAN_TOLERANCE,
            "squashed, {}: {}",
            branch.name,
            check.describe()
        );
        worst_overall = worst_overall.max(check.worst());
    }
    println!("worst block-relative Jacobian error over all states {worst_overall:.1e}");
}

/// The checker above is sharp: the Jacobian with any one non-zero (row block, column block)
/// pair of the named blocks scaled by 1.001, or with only the wall's bending block (rotation
/// rows and columns) so scaled, fails its tolerance, at a state with taut and slack cables,
/// the valve opening, backflow, the gearmotor and the water's added mass, and at the squashed
/// state in contact.
#[test]
fn the_jacobian_check_rejects_any_block_scaled_by_1_001() {
    let mut seed = 11_u64;
    let mut models = jacobian_models();
    let (_, motor) = &mut models[1];
    set_branch(motor, &BRANCHES[0]);
    let mut squashed = squashed_model_in_contact();
    set_branch(&mut squashed, &BRANCHES[3]);
    for model in [motor, &mut squashed] {
        let (ctx, x) = perturbed_step(model, &mut seed);
        let (jac, fd) = assembled_and_differenced(model, &ctx, &x);
        let dofs = model.dofs().clone();
        let named = named_blocks(&dofs);
        let exact = compare_blocks(&dofs, model.scales(), &jac, &fd);
        assert!(exact.worst() < JACOBIAN_TOLERANCE, "{}", exact.describe());
        let mut smallest: f64 = f64::INFINITY;
        for &(rb, cb, _, _) in &exact.errors {
            let mut wrong = jac.clone();
            for &i in &named[rb].1 {
                for &j in &named[cb].1 {
                    wrong[(i, j)] *= 1.001;
                }
            }
            if wrong == jac {
                // Only the differences are non-zero here (a structural zero of `jac` that
                // `compare_blocks` already rejects); nothing to scale.
                continue;
            }
            let check = compare_blocks(&dofs, model.scales(), &wrong, &fd);
            smallest = smallest.min(check.worst());
            assert!(
                check.worst() > 20.0 * JACOBIAN_TOLERANCE,
                "{}/{} scaled by 1.001 passes: {:.1e}",
                exact.blocks[rb],
                exact.blocks[cb],
                check.worst()
            );
        }
        let mut bending = jac.clone();
        let w0 = dofs.wall.start;
        let rotations: Vec<usize> = dofs.wall.clone().filter(|k| (k - w0) % 3 == 2).collect();
        for &i in &rotations {
            for &j in &rotations {
                bending[(i, j)] *= 1.001;
            }
        }
        let check = compare_blocks(&dofs, model.scales(), &bending, &fd);
        println!(
            "{} block pairs, each scaled by 1.001: smallest worst error {smallest:.2e}; \
             bending block scaled: {:.2e}",
            exact.errors.len(),
            check.worst()
        );
        assert!(check.worst() > 20.0 * JACOBIAN_TOLERANCE);
    }
}

/// With the DC gearmotor (3 V line: 85 rpm unloaded, 0.110 N m stall) the rod spins up, runs
/// below its no-load speed under the cable load, the cables pull and the body swims.
#[test]
fn motor_drives_the_rod_under_cable_load() {
    let mut p = coarse_params(32);
    p.motor = Some(MotorParams::default());
    p.integrator.time_step = 4e-3;
    let omega0 = MotorParams::default().no_load_speed;
    let p_initial_angle = p.rod.initial_angle;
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
    // The angle turned is the integral of ω: its mean rate over the 1.2 s lies between the
    // loaded speed's lower bound and the no-load speed (the rod spins up from rest).
    let turned = angle - p_initial_angle;
    let mean_speed = turned / 1.2;
    assert!(
        mean_speed > 0.3 * omega0 && mean_speed < omega0,
        "angle {angle} rad: mean speed {mean_speed} rad/s"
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
    for h in [2e-3, 1e-3, 5e-4] {
        let mut p = coarse_params(32);
        // (The robot's default is without added mass: it is switched on here explicitly.)
        p.added_mass = added_mass.then_some(AddedMassParams { modes: 4 });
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
    // docs/validation.md §2.9 (after session 7's integrator changes): 9.2e-6, 5.1e-6, 1.7e-6 at 2, 1, 0.5 ms with the
    // added mass, 1.6e-5, 5.0e-6, 1.4e-6 without (order 1.80); asserted within 3x, and an order of at least
    // 1.3 from 1 to 0.5 ms (1.56 measured; 2 to 1 ms is pre-asymptotic, 0.86, and 0.25 ms
    // continues at 1.79: second order in the limit).
    let order = (errors[1] / errors[2]).log2();
    println!("added mass {added_mass}: observed order {order:.2} (1 to 0.5 ms)");
    assert!(
        errors[0] < 3e-5 && errors[1] < 1.5e-5 && errors[2] < 5e-6,
        "relative energy balance errors {errors:?}"
    );
    assert!(
        errors[0] > errors[1] && order > 1.3,
        "error falls with the step: {errors:?}, order {order:.2}"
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
    set_branch(
        &mut model,
        &Branch {
            name: "outflow, chamber pressurised",
            qn: 1e-4,
            p: 150.0,
            opening: 0.5,
            u: 0.05,
            formation_time: None,
        },
    );
    let (ctx, x) = perturbed_step(&model, &mut seed);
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

/// Conservation that does not hold by construction: the chamber volume from the wall's
/// geometry, w A(q) of the ring's nodes, against the time integral (trapezoidal, over the
/// driver's steps) of the flows, the valve's evaluated from its orifice law at the step's
/// opening and chamber pressure (not the Q_v unknown) and the nozzle's Q_n from its momentum
/// row, over the pull, the release and the refill (valve open, backflow) of test 1 to 1.2 s.
/// The discrete balance the model keeps exactly is BDF2's; the trapezoidal integral of the
/// same flows differs from it at second order, so the defect must be small and fall at
/// second order with the step. A wrong sign or factor in the mass balance, the V_c row or the
/// valve law leaves a defect of the order of the volume itself.
#[test]
fn enclosed_volume_equals_the_integral_of_the_nozzle_and_valve_flows() {
    let mut defects = Vec::new();
    for h in [2e-3, 1e-3, 5e-4] {
        let mut p = coarse_params(32);
        p.integrator.time_step = h;
        let mut model = CoupledModel::try_new(p).unwrap();
        let width = model.params().ring.width;
        let volume = |m: &CoupledModel| {
            width
                * crate::structure::inner_area(m.ring(), &m.state().unknowns[m.dofs().wall.clone()])
        };
        let net_inflow = |m: &CoupledModel| {
            let (valve, _, _) = m.valve.flow(m.fluid(fi::OPENING), m.fluid(fi::PRESSURE));
            valve - m.fluid(fi::NOZZLE_FLOW)
        };
        let v0 = volume(&model);
        let (mut integral, mut defect, mut largest) = (0.0, 0.0_f64, 0.0_f64);
        let (mut t_prev, mut f_prev) = (0.0, net_inflow(&model));
        let (mut valve_in, mut backflow) = (0.0_f64, 0.0_f64);
        let n = (1.2 / h).round() as usize;
        for k in 1..=n {
            model.advance(k as f64 * h - model.state().time).unwrap();
            let (t, f) = (model.state().time, net_inflow(&model));
            integral += 0.5 * (f + f_prev) * (t - t_prev);
            (t_prev, f_prev) = (t, f);
            let change = volume(&model) - v0;
            defect = defect.max((change - integral).abs());
            largest = largest.max(change.abs());
            valve_in = valve_in.max(model.fluid(fi::VALVE_FLOW));
            backflow = backflow.min(model.fluid(fi::NOZZLE_FLOW));
        }
        println!(
            "h {h}: largest |ΔV| {:.3} ml, largest |ΔV − ∫(Q_v − Q_n) dt| {:.3e} ml ({:.2e} \
             relative); peak valve inflow {valve_in:.3e}, peak backflow {backflow:.3e} m³/s",
            largest * 1e6,
            defect * 1e6,
            defect / largest
        );
        assert!(largest > 90e-6, "the pull expels about 100 ml: {largest}");
        assert!(
            valve_in > 1e-5 && backflow < -1e-6,
            "the refill runs through both"
        );
        defects.push(defect / largest);
    }
    let orders: Vec<f64> = defects.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    println!("relative defects {defects:?}, orders {orders:.2?}");
    assert!(defects[2] < 1e-4, "{defects:?}");
    assert!(orders.iter().all(|&o| o > 1.7), "second order: {orders:?}");
}

/// A velocity jump (the cables re-engaging at about 0.471 s of test 6 at 2π f, the first
/// re-engagement, a located `CableTaut` event) restarts the integrator with two short
/// backward-Euler steps and is booked by Carnot's theorem (docs/physics.md §6.5). The booked
/// loss is the jump's, not the step's: with and without error control it agrees to 1e-4
/// (1.951e-4 J both). What the ledger then leaves over the re-engagement is the integrator's
/// error on the transient the impact starts: at the fixed 2 ms -2.8e-5 J (0.15 of the loss),
/// under the bundled cases' error control (3e-5) half that (-1.4e-5 J).
///
/// The window is the first re-engagement because it comes before the wall first touches
/// itself (1.52 s): the symmetric robot's cables are equivalent, and which one the event
/// locator names, and after the first contact the whole path, is decided by round-off. An
/// earlier version of this test watched the re-engagement at 1.55 s, just after a contact;
/// changing only the linear solver's pivoting moved the fixed-step run's engagement from
/// 1.5519 to 1.5498 s, with a contact released in the same step, and its booked loss from
/// 1.5e-4 to 1.1e-3 J (session 11).
#[test]
fn a_velocity_jump_restarts_with_short_backward_euler_steps_and_is_booked() {
    let run = |fraction: f64, error_tolerance: Option<f64>| {
        let mut p = coarse_params(32);
        p.integrator.error_tolerance = error_tolerance;
        p.rod.angular_velocity = std::f64::consts::TAU * 2.66;
        p.nozzle.length = 0.06;
        p.nozzle.diameter = 0.02;
        p.contact = crate::structure::contact::ContactParams::default();
        p.integrator.time_step = 2e-3;
        p.integrator.restart_step_fraction = fraction;
        let h = p.integrator.time_step;
        let mut model = CoupledModel::try_new(p).unwrap();
        let (mut before, mut impact_before) = (None, 0.0);
        while model.state().time < 0.54 - 1e-9 {
            if before.is_none() && model.state().time >= 0.42 - 1e-9 {
                before = Some(model.diagnostics_now().energy_balance_ground);
                impact_before = model.state().energy.impact_dissipated;
            }
            model.advance(h).unwrap();
        }
        let taut: Vec<_> = (model.events.iter())
            .filter(|(t, k)| *t > 0.42 && matches!(k, EventKind::CableTaut(_)))
            .collect();
        let d = model.diagnostics_now();
        let e = model.state().energy;
        let residue = d.energy_balance_ground - before.unwrap();
        let booked = e.impact_dissipated - impact_before;
        println!(
            "fraction {fraction}, error control {error_tolerance:?}: taut events {taut:?}, \
             ground residue over 0.42-0.54 s {residue:.3e} J, impact loss booked {booked:.3e} J"
        );
        (residue, booked, taut.len())
    };
    let (fixed, fixed_loss, fixed_events) = run(1.0 / 16.0, None);
    let (controlled, loss, events) = run(1.0 / 16.0, Some(3e-5));
    assert!(
        fixed_events >= 1 && events >= 1,
        "a located engagement in the window"
    );
    assert!(
        loss > 1e-4 && fixed_loss > 1e-4,
        "{loss:.3e} {fixed_loss:.3e}"
    );
    assert!(
        (loss / fixed_loss - 1.0).abs() < 1e-3,
        "{loss:.3e} {fixed_loss:.3e}"
    );
    assert!(
        controlled.abs() < 0.15 * loss,
        "{controlled:.3e} against {loss:.3e}"
    );
    assert!(
        fixed.abs() > 1.5 * controlled.abs(),
        "{fixed:.3e} against {controlled:.3e}"
    );
}

/// With the water's added mass, the cables that the active set engages inside a step just
/// after a rod turn (slack at the turn, taut again within a millisecond) move the whole wall
/// with its water. BDF2 across that jump with the estimate ½ ġᵀG⁻¹ġ missed most of the loss
/// (paper-rate test2-ring at 1.2024 s: 2.9e-5 J estimated, 1.5e-4 J lost); the step is now
/// taken again as a restart's backward-Euler step, which books it (docs/physics.md §6.5).
/// On this coarse 32-element ring the first rod turn's in-step engagement is mild: the
/// balance is 4.0e-4 with or without the restart, so the test asserts that the restart
/// happens and the ledger closes; the discriminating measurement is on the bundled cases
/// (paper-rate test2-ring with added mass: 9.1e-3 without, 5.6e-4 with).
#[test]
fn a_cable_engaged_inside_a_step_with_added_mass_is_booked_by_a_restart() {
    let mut p = coarse_params(32);
    p.added_mass = Some(AddedMassParams { modes: 4 });
    p.contact = crate::structure::contact::ContactParams::default();
    p.integrator.time_step = 2e-3;
    p.integrator.error_tolerance = Some(3e-5);
    let mut model = CoupledModel::try_new(p).unwrap();
    let rod_turn = std::f64::consts::TAU / model.params().rod.angular_velocity.abs();
    while model.state().time < rod_turn + 0.1 {
        model.advance_at_most(2e-3).unwrap();
    }
    let info = model.info();
    println!(
        "rod turn at {rod_turn:.3} s; in-step restarts {}, largest relative balance errors {:.3e} \
         (ground {:.3e})",
        info.in_step_restarts,
        info.max_relative_energy_balance_error,
        info.max_relative_energy_balance_error_ground
    );
    assert!(info.in_step_restarts >= 1, "an engagement inside a step");
    assert!(
        info.max_relative_energy_balance_error < 1e-3
            && info.max_relative_energy_balance_error_ground < 1e-3,
        "{info:?}"
    );
}
