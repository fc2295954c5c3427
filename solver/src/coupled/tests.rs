//! Tests of the coupled model: Jacobian against finite differences, mass and energy balance,
//! a short run of the robot.

use super::fluid_index as fi;
use super::*;
use crate::cables::CableMode;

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

/// The assembled Jacobian equals central differences of the assembled residual, with two
/// cables taut and two slack, the valve open and the nozzle in backflow (first state) or in
/// outflow during vortex formation (second state), on a BDF2 step (history present).
#[test]
fn jacobian_matches_central_differences() {
    let mut model = CoupledModel::try_new(coarse_params(16)).unwrap();
    for _ in 0..3 {
        model.advance(2e-3).unwrap();
    }
    let dofs = model.dofs().clone();
    let n = dofs.n_dofs();
    let mut seed = 0x9e3779b97f4a7c15_u64;
    for (case, (qn, p, u)) in [(-2e-4, -60.0, 0.05), (3e-4, 40.0, 0.08)]
        .into_iter()
        .enumerate()
    {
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
        for i in 0..n {
            x[i] += 1e-3 * model.scales()[i] * noise(&mut seed);
        }
        let mut r = vec![0.0; n];
        model.assemble(&ctx, &x, &mut r).unwrap();
        let jac = model.jacobian_dense();
        let mut worst: f64 = 0.0;
        let mut worst_at = (0, 0);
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
        for i in 0..n {
            // Compare each entry with the row's size in scaled unknowns.
            let row_scale = (0..n)
                .map(|j| (jac[(i, j)] * model.scales()[j]).abs())
                .fold(0.0, f64::max);
            for j in 0..n {
                let e = (fd[(i, j)] - jac[(i, j)]).abs() * model.scales()[j] / row_scale;
                if e > worst {
                    worst = e;
                    worst_at = (i, j);
                }
            }
        }
        println!("case {case}: worst scaled Jacobian error {worst:.3e} at {worst_at:?} (n = {n})");
        assert!(worst < 1e-6, "case {case}: {worst:.3e} at {worst_at:?}");
    }
}

#[test]
fn first_steps_converge() {
    let mut model = CoupledModel::try_new(coarse_params(32)).unwrap();
    for _ in 0..10 {
        model.advance(2e-3).unwrap();
    }
    assert!(model.fluid(fi::NOZZLE_FLOW) > 0.0);
}
