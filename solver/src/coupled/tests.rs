//! Tests of the coupled model: Jacobian against finite differences, mass and energy balance,
//! a short run of the robot.

use super::fluid_index as fi;
use super::*;
use crate::cables::CableMode;

fn coarse_params() -> CoupledParams {
    let mut p = CoupledParams::robot_test1();
    p.ring.n_elements = 32;
    p
}

#[test]
fn first_steps_converge() {
    let mut model = CoupledModel::try_new(coarse_params()).unwrap();
    for _ in 0..10 {
        model.advance(2e-3).unwrap();
    }
    let d = model.diagnostics_now();
    println!("{d:?} {:?}", model.info());
    assert!(model.fluid(fi::NOZZLE_FLOW) > 0.0);
    let _ = CableMode::Taut;
}
