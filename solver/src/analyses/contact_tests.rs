//! Verification of wall contact in the static solver (docs/validation.md §2.10): opposed
//! cables squeezing the ring onto the rigid core, the small-load limit, and the mesh
//! convergence of the contact force.

use super::wall_tests::{ring, robot_cables};
use super::*;
use crate::structure::contact::ContactParams;
use crate::structure::*;
use std::f64::consts::PI;

/// The core of the squeeze tests (m): the tips reach it after 25 mm of travel.
const CORE: f64 = 0.010;

fn with_core(h: f64) -> ContactParams {
    ContactParams {
        core_radius: Some(CORE),
        ..ContactParams::for_thickness(h)
    }
}

/// Two opposed cables (0° and 180°, centred fairlead) with prescribed tension T squeeze the
/// ring (per unit width) onto the rigid core; beyond the touch the core carries the pull and
/// the wall wraps round it.
fn squeezed(n_elements: usize, tension: f64, contact: Option<ContactParams>) -> StaticSolution {
    let model = ring(
        0.0375,
        0.005,
        &[0.0, PI],
        n_elements,
        WallMaterial::ecoflex_00_30(),
    );
    let loads = StaticLoads {
        cables: robot_cables(&model, [0.0, 0.0]),
        cable_tensions: Some(vec![tension; 2]),
        contact,
        ..Default::default()
    };
    let params = StaticParams {
        check_self_contact: false,
        ..StaticParams::default()
    };
    solve_static(&model, &loads, params).unwrap_or_else(|e| panic!("T = {tension} N: {e}"))
}

#[test]
fn opposed_cables_squeeze_the_ring_onto_the_core_and_the_contact_arc_grows() {
    let h = 0.005;
    let params = with_core(h);
    let model = ring(0.0375, h, &[0.0, PI], 64, WallMaterial::ecoflex_00_30());
    let n = model.n_nodes();
    let mut previous = (0.0, 0);
    let mut carried = Vec::new();
    for tension in [1.0, 2.0, 2.5, 3.0, 3.5, 4.0, 5.0, 6.0] {
        let s = squeezed(64, tension, Some(params));
        let travel = s.attachment_inward_displacement[0];
        let total: f64 = s.contacts.iter().map(|c| c.1).sum();
        println!(
            "T = {tension:.2} N: attachment travel {:.3} mm, {} contacts, Σ force {total:.4} N",
            1e3 * travel,
            s.contacts.len()
        );
        // Contact forces never pull; nothing penetrates beyond the tolerance (both sides).
        assert!(s.contacts.iter().all(|c| c.1 >= 0.0), "{:?}", s.contacts);
        if let Some((g, _)) = contact::smallest_gap(&model, &params, &s.state, 0.0) {
            assert!(-g <= params.penetration_tolerance, "penetration {g}");
        }
        // Mirror symmetry about the cables' axis (y → −y): node i and node N − i.
        for i in 1..n / 2 {
            let (a, b) = (
                model.node_position(&s.state, i),
                model.node_position(&s.state, n - i),
            );
            assert!(
                (a[0] - b[0]).abs() < 1e-8 && (a[1] + b[1]).abs() < 1e-8,
                "node {i}"
            );
        }
        // The pull squeezes monotonically, the arc in contact grows, and the core stops the
        // tips: their inner surface stays on or outside it.
        assert!(
            travel >= previous.0 - 1e-12,
            "travel {travel} after {}",
            previous.0
        );
        assert!(s.contacts.len() >= previous.1, "contact arc shrank");
        assert!(travel <= 0.0375 - 0.5 * h - CORE + params.penetration_tolerance);
        previous = (travel, s.contacts.len());
        if !s.contacts.is_empty() {
            carried.push((tension, total));
        }
    }
    assert!(previous.1 >= 2, "the wall touches the core");
    // Once the tips rest on the core the wall no longer moves, so every further newton of
    // pull goes into the core: Σ contact force rises by 2 ΔT (two cables), to round-off.
    for w in carried.windows(2) {
        let (rise, pull) = (w[1].1 - w[0].1, 2.0 * (w[1].0 - w[0].0));
        assert!(
            (rise - pull).abs() < 1e-9,
            "Σ force rose {rise} for 2ΔT = {pull}"
        );
    }
}

#[test]
fn below_the_touch_contact_changes_nothing() {
    // The small-load limit: before anything touches, the solution with contact is the
    // solution without it, bit for bit (the no-contact ring is verified against the closed
    // forms in wall_tests).
    let with = squeezed(32, 1.0, Some(with_core(0.005)));
    let without = squeezed(32, 1.0, None);
    assert!(with.contacts.is_empty());
    assert_eq!(with.state, without.state);
}

/// Mesh convergence of the contact force on the core: Σλ at T = 4 N for 32 to 256 elements,
/// with the observed order of the successive differences.
#[test]
fn the_contact_force_on_the_core_converges_with_the_mesh() {
    let sums: Vec<f64> = [32, 64, 128, 256]
        .iter()
        .map(|&n| {
            let s = squeezed(n, 4.0, Some(with_core(0.005)));
            assert!(!s.contacts.is_empty(), "{n} elements: no contact");
            s.contacts.iter().map(|c| c.1).sum()
        })
        .collect();
    let d: Vec<f64> = sums.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    let orders: Vec<f64> = d.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    let extrapolated = sums[3] + d[2] / 3.0;
    println!(
        "Σλ {sums:?}, differences {d:?}, observed orders {orders:?}, Richardson {extrapolated}"
    );
    // Second order, as the element's strains (measured 2.02 and 2.01).
    assert!(orders.iter().all(|o| (1.8..2.2).contains(o)), "{orders:?}");
    // The 256-element force within 0.1 % of the extrapolated one (measured 0.066 %).
    assert!((sums[3] / extrapolated - 1.0).abs() < 1e-3);
}

/// The penetration-growth control of the error-controlled swim
/// (`ContactParams::penetration_growth`, docs/physics.md §4.10), on the bundled test 2 at
/// 2π f with the water's added mass, to 7 s (its first contacts are at 3.2 s; the first steps
/// the control retakes are between 6 and 7 s). Measured independently of the model's own
/// bookkeeping: after every accepted step, the fresh penetration of the state
/// (`contact::smallest_gap`), against the state before. With the control no step deepens it
/// by more than the bound, except a step at the shortest length; with the bound lifted some
/// step does, as the held geometry lets a pair end a step on its held line with a deeper fresh
/// gap.
#[test]
fn error_controlled_steps_do_not_deepen_the_penetration_beyond_the_growth_bound() {
    use crate::coupled::{AddedMassParams, CoupledModel};
    use crate::structure::contact::smallest_gap;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/serchi2013/test2-ring.toml");
    let loaded = crate::case::load(&path).expect("a bundled case");
    let mut params = loaded.case.coupled_params();
    params.added_mass = Some(AddedMassParams::default());
    let bound = params.contact.penetration_growth;
    let floor = params.integrator.min_time_step;
    let run = |growth: f64| {
        let mut p = params.clone();
        p.contact.penetration_growth = growth;
        let mut model = CoupledModel::try_new(p).expect("valid parameters");
        let fresh = |m: &CoupledModel| {
            let q = &m.state().unknowns[m.dofs().wall.clone()];
            smallest_gap(m.ring(), &m.params().contact, q, 0.0).map_or(0.0, |(g, _)| (-g).max(0.0))
        };
        let (mut before, mut deepened, mut deepest) = (0.0, 0, 0.0_f64);
        while model.state().time < 7.0 - 1e-9 {
            let t0 = model.state().time;
            model
                .advance_at_most((7.0 - t0).min(loaded.case.time.step))
                .expect("the step");
            let now = fresh(&model);
            let step = model.state().time - t0;
            if now > before + bound * (1.0 + 1e-9) && step > floor * (1.0 + 1e-6) {
                deepened += 1;
            }
            deepest = deepest.max(now);
            before = now;
        }
        let info = model.info();
        println!(
            "growth {growth:.1e} m: {deepened} steps deepened the penetration by more than \
             {bound:.1e} m, deepest {deepest:.2e} m, {} retakes, {} touches",
            info.penetration_retakes, info.contact_touches
        );
        (deepened, info.penetration_retakes)
    };
    let (deepened, retakes) = run(bound);
    assert_eq!(deepened, 0);
    assert!(retakes > 0, "the run exercises the control");
    let (deepened, retakes) = run(f64::INFINITY);
    assert!(deepened > 0 && retakes == 0);
}
