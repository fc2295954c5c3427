//! Consistency and closed-form verification of the ring (see docs/validation.md §2).

// Kernels index B[k][a], C[i][j] as in the formulas; iterators would hide the algebra.
#![allow(clippy::needless_range_loop)]

use super::*;
use crate::assembly::{assemble_residual_into, total_energy};
use crate::assembly::{ElementKernel, KernelError, SparseAssembler};
use crate::cables::{Cable, CableKernel, CableMode};
use crate::common::Lcg;
use crate::structure::constraints::NodalForce;
use crate::structure::*;
use softjet_mesh::{ring_mesh, RingMeshParams};
use std::f64::consts::PI;

pub(crate) fn linear_material(youngs_modulus: f64, poisson_ratio: f64) -> WallMaterial {
    WallMaterial {
        model: MaterialModel::LinearElastic {
            youngs_modulus,
            poisson_ratio,
        },
        density: 1070.0,
        viscosity: 0.0,
    }
}

pub(crate) fn ring(
    mid_radius: f64,
    thickness: f64,
    attachments: &[f64],
    n_elements: usize,
    material: WallMaterial,
) -> RingModel {
    let mesh = ring_mesh(&RingMeshParams {
        mid_radius,
        attachment_angles_rad: attachments.to_vec(),
        n_elements,
    })
    .unwrap();
    RingModel::new(mesh, material, WallSection::new(thickness, 1.0))
}

/// The robot: R_o = 40 mm, h = 5 mm, 4 cables at 45°, 135°, ...
pub(crate) fn robot_ring(n_elements: usize, material: WallMaterial) -> RingModel {
    let angles: Vec<f64> = (0..4).map(|k| PI / 4.0 + k as f64 * PI / 2.0).collect();
    ring(0.040 - 0.0025, 0.005, &angles, n_elements, material)
}

/// A perturbed state: reference plus random displacements of relative size `amplitude`.
fn perturbed(model: &RingModel, amplitude: f64, seed: u64) -> Vec<f64> {
    let mut rng = Lcg::new(seed);
    let r = model.mesh.mid_radius;
    let mut q = model.reference_state();
    for i in 0..model.n_nodes() {
        q[3 * i] += amplitude * r * rng.next();
        q[3 * i + 1] += amplitude * r * rng.next();
        q[3 * i + 2] += 5.0 * amplitude * rng.next();
    }
    q
}

/// Checks force = ∇energy (if `potential`) and tangent = ∂force/∂state by central
/// differences, block by block (`assembly::testing`): ring translations, ring rotations and
/// each extra unknown are unit classes of their own. Returns (force, tangent) errors.
fn finite_difference_check(
    kernels: &[&dyn ElementKernel],
    state: &[f64],
    (steps, n_ring): (Vec<f64>, usize),
    potential: bool,
) -> (f64, f64) {
    let classes = ring_classes(state.len(), n_ring);
    let check =
        crate::assembly::testing::check_kernels(kernels, state, &steps, &classes, potential);
    (check.force_error, check.tangent_error)
}

/// Unit classes of a state of `n` unknowns whose first `n_ring` are ring nodes (x, y, θ):
/// 0 translations, 1 rotations, 2.. one per extra unknown.
fn ring_classes(n: usize, n_ring: usize) -> Vec<usize> {
    (0..n)
        .map(|k| {
            if k >= n_ring {
                2 + k - n_ring
            } else {
                usize::from(k % 3 == 2)
            }
        })
        .collect()
}

fn ring_steps(model: &RingModel, extra: usize) -> Vec<f64> {
    let r = model.mesh.mid_radius;
    let mut steps: Vec<f64> = (0..model.n_dofs())
        .map(|k| if k % 3 == 2 { 1e-6 } else { 1e-6 * r })
        .collect();
    steps.extend(std::iter::repeat_n(1e-6, extra));
    steps
}

#[test]
fn beam_force_and_tangent_match_finite_differences_for_both_materials() {
    for material in [linear_material(48e3, 0.49), WallMaterial::ecoflex_00_30()] {
        let model = robot_ring(12, material);
        let q = perturbed(&model, 0.05, 7);
        let wall = WallKernel::elastic(&model);
        let (fe, ke) =
            finite_difference_check(&[&wall], &q, (ring_steps(&model, 0), model.n_dofs()), true);
        println!(
            "{:?}: force error {fe:.2e}, tangent error {ke:.2e}",
            material.model
        );
        // Block-relative (bending block on its own): measured 8e-10 (force) and 1.1e-9 (tangent);
        // a 0.1 % error in the bending stiffness gives about 5e-4.
        assert!(fe < 1e-8 && ke < 1e-8, "force {fe:e} tangent {ke:e}");
    }
}

/// A large deformation: the ring pressed into an oval of semi-axes 1.25 R and 0.7 R, with
/// rotations and node noise on top (membrane stretch from 0.8 to 1.1, curvatures 0.5 to 3
/// times the reference).
fn oval(model: &RingModel, seed: u64) -> Vec<f64> {
    let r = model.mesh.mid_radius;
    let mut rng = Lcg::new(seed);
    let mut q = model.reference_state();
    for (i, a) in model.mesh.node_angles_rad.iter().enumerate() {
        q[3 * i] = 1.25 * r * a.cos() + 0.01 * r * rng.next();
        q[3 * i + 1] = 0.7 * r * a.sin() + 0.01 * r * rng.next();
        q[3 * i + 2] = 0.3 * (2.0 * a).sin() + 0.05 * rng.next();
    }
    q
}

/// The beam check at a large deformation ([`oval`]), both materials.
#[test]
fn beam_tangent_matches_finite_differences_at_a_large_deformation() {
    for material in [linear_material(48e3, 0.49), WallMaterial::ecoflex_00_30()] {
        let model = robot_ring(16, material);
        let q = oval(&model, 21);
        let wall = WallKernel::elastic(&model);
        let (fe, ke) =
            finite_difference_check(&[&wall], &q, (ring_steps(&model, 0), model.n_dofs()), true);
        println!(
            "{:?}, oval: force error {fe:.2e}, tangent error {ke:.2e}",
            material.model
        );
        assert!(fe < 1e-8 && ke < 1e-8, "force {fe:e} tangent {ke:e}");
    }
}

/// The beam check is sharp: with the bending block of the assembled tangent (rotation rows
/// and columns) scaled by 1.001, or the membrane block (translations), the error is 1e-3 of
/// the block, five decades above the 1e-8 the beam test asserts.
#[test]
fn the_beam_check_rejects_a_block_scaled_by_1_001() {
    for material in [linear_material(48e3, 0.49), WallMaterial::ecoflex_00_30()] {
        let model = robot_ring(12, material);
        let n = model.n_dofs();
        let wall = WallKernel::elastic(&model);
        for q in [perturbed(&model, 0.05, 7), oval(&model, 21)] {
            let classes = ring_classes(n, n);
            let steps = ring_steps(&model, 0);
            for (name, rotation) in [("bending", true), ("membrane", false)] {
                let check = crate::assembly::testing::check_kernels_with_scaled_tangent(
                    &[&wall],
                    &q,
                    &steps,
                    &classes,
                    false,
                    |i, j| {
                        if (i % 3 == 2) == rotation && (j % 3 == 2) == rotation {
                            1.001
                        } else {
                            1.0
                        }
                    },
                );
                println!("{name} block scaled by 1.001: {:.2e}", check.tangent_error);
                assert!(check.tangent_error > 9e-4, "{check:?}");
            }
        }
    }
}

#[test]
fn viscous_wall_force_and_tangent_match_finite_differences() {
    let model = robot_ring(10, WallMaterial::ecoflex_00_30());
    let q = perturbed(&model, 0.05, 11);
    let mut rng = Lcg::new(3);
    let wall = WallKernel {
        ring: &model,
        viscous: Some(std::borrow::Cow::Owned(beam::ViscousVelocity {
            velocity_offset: (0..model.n_dofs()).map(|_| 0.1 * rng.next()).collect(),
            state_offset: perturbed(&model, 0.03, 5),
            rate: 400.0,
        })),
    };
    let (_, ke) =
        finite_difference_check(&[&wall], &q, (ring_steps(&model, 0), model.n_dofs()), false);
    println!("viscous tangent error {ke:.2e}");
    // Measured 2.5e-10.
    assert!(ke < 3e-9, "tangent {ke:e}");
}

#[test]
fn area_gradient_hessian_and_pressure_tangent_match_finite_differences() {
    let model = robot_ring(9, WallMaterial::ecoflex_00_30());
    let q = perturbed(&model, 0.08, 13);
    for kernel in [
        SurfaceAreaKernel::inner_area(&model),
        SurfaceAreaKernel::chamber_pressure(&model, 350.0),
        SurfaceAreaKernel {
            node_trig: None,
            ring: &model,
            offset: -0.002,
            scale: 1.0,
        },
    ] {
        let (fe, ke) = finite_difference_check(
            &[&kernel],
            &q,
            (ring_steps(&model, 0), model.n_dofs()),
            true,
        );
        println!(
            "area offset {}: gradient {fe:.2e}, hessian {ke:.2e}",
            kernel.offset
        );
        // The gradient from energy differences is at the round-off floor eps·A/h ≈ 1e-8 of
        // the rotation class; the Hessian from force differences at 1e-9.
        assert!(fe < 1e-7 && ke < 1e-8, "gradient {fe:e} hessian {ke:e}");
    }
    // The kernel's area equals the shoelace area of the surface polygon.
    let area = total_energy(&[&SurfaceAreaKernel::inner_area(&model)], &q).unwrap();
    let polygon = ring::polygon_area(&model.surface_points(&q, 0.0025));
    assert!((area - polygon).abs() < 1e-15);
}

#[test]
fn cable_terms_match_finite_differences() {
    let model = robot_ring(8, WallMaterial::ecoflex_00_30());
    let q = perturbed(&model, 0.05, 17);
    let cables: Vec<Cable> = model
        .mesh
        .attachment_nodes
        .iter()
        .map(|&a| Cable::taut_at_reference(a, model.mesh.nodes[a], [0.002, -0.001]))
        .collect();
    let mut state = q.clone();
    // Every tension non-zero, the slack cable's too: at T = 0 its energy −½ c T² and its force
    // −c T would pass with any sign or factor.
    state.extend_from_slice(&[0.3, -0.2, 0.7, 0.5]);
    let kernel = CableKernel {
        cables: &cables,
        contraction: 0.004,
        modes: vec![
            CableMode::Taut,
            CableMode::Slack,
            CableMode::PrescribedTension(0.4),
            CableMode::Taut,
        ],
        tension_offset: model.n_dofs(),
    };
    let (fe, ke) = finite_difference_check(
        &[&kernel],
        &state,
        (ring_steps(&model, 4), model.n_dofs()),
        true,
    );
    println!("cables: force {fe:.2e}, tangent {ke:.2e}");
    // Measured 1.1e-9 (force) and 1.1e-10 (tangent).
    assert!(fe < 1e-8 && ke < 1e-9, "force {fe:e} tangent {ke:e}");
    // Gauge multipliers and dead loads on the same footing.
    let mut state = q.clone();
    state.extend_from_slice(&[0.2, -0.4, 0.9]);
    let gauge = constraints::GaugeKernel {
        ring: &model,
        active: [true, false, true],
        centre: [0.001, 0.0],
        multiplier_offset: model.n_dofs(),
    };
    let forces = [NodalForce {
        node: 3,
        force: [0.3, -0.2],
    }];
    let dead = constraints::NodalForceKernel {
        forces: &forces,
        factor: 0.7,
    };
    let (fe, ke) = finite_difference_check(
        &[&gauge, &dead],
        &state,
        (ring_steps(&model, 3), model.n_dofs()),
        true,
    );
    println!("gauge and dead loads: force {fe:.2e}, tangent {ke:.2e}");
    // Measured 1.8e-8 (force: energy differences of a dead load) and 7e-11 (tangent).
    assert!(fe < 2e-7 && ke < 1e-9, "force {fe:e} tangent {ke:e}");
}

#[test]
fn rigid_motions_produce_no_internal_force() {
    for material in [linear_material(48e3, 0.49), WallMaterial::ecoflex_00_30()] {
        let model = robot_ring(16, material);
        let wall = WallKernel::elastic(&model);
        let reference = model.reference_state();
        let rotation = 1.3_f64;
        let (s, c) = rotation.sin_cos();
        let mut q = reference.clone();
        for i in 0..model.n_nodes() {
            let (x, y) = (reference[3 * i], reference[3 * i + 1]);
            q[3 * i] = c * x - s * y + 0.011;
            q[3 * i + 1] = s * x + c * y - 0.027;
            q[3 * i + 2] = rotation;
        }
        let mut force = vec![0.0; model.n_dofs()];
        assemble_residual_into(&[&wall], &q, &mut force).unwrap();
        let max = force.iter().fold(0.0f64, |m, f| m.max(f.abs()));
        let energy = total_energy(&[&wall], &q).unwrap();
        // Scale: the force of a 1 % strain in one element.
        let scale = model.section_law.small_strain_stiffness()[0] * 0.01;
        println!(
            "{:?}: max force {max:.2e} N (scale {scale:.2e}), energy {energy:.2e}",
            material.model
        );
        assert!(max < 1e-12 * scale && energy.abs() < 1e-16);
    }
}

/// Inward radial point loads `p` at the nodes of the given angles.
fn radial_loads(model: &RingModel, p: f64) -> Vec<NodalForce> {
    model
        .mesh
        .attachment_nodes
        .iter()
        .map(|&node| {
            let x = model.mesh.nodes[node];
            let r = x[0].hypot(x[1]);
            NodalForce {
                node,
                force: [-p * x[0] / r, -p * x[1] / r],
            }
        })
        .collect()
}

/// Closed form of the inward displacement at a load for N equal inward loads (bending only)
/// and the extension + shear correction, both per P.
fn n_load_closed_forms(n_loads: usize, r: f64, ea: f64, gas: f64, ei: f64) -> (f64, f64) {
    let a = PI / n_loads as f64;
    let (s, c) = a.sin_cos();
    let bending = r.powi(3) / (4.0 * ei) * ((a + s * c) / (s * s) - 2.0 / a);
    let correction = r / (4.0 * s * s) * ((a + s * c) / ea + (a - s * c) / gas);
    (bending, correction)
}

struct LoadCaseResult {
    /// Inward displacement at a load / P.
    inward: f64,
    /// Outward displacement midway / P.
    outward: f64,
    /// Bending moment at a load (extrapolated to the node) / (P R).
    moment: f64,
    iterations: usize,
    gauge: f64,
}

fn n_load_case(
    n_loads: usize,
    n_elements: usize,
    thickness: f64,
    material: WallMaterial,
) -> LoadCaseResult {
    let r = 0.0375;
    let angles: Vec<f64> = (0..n_loads)
        .map(|k| 2.0 * PI * k as f64 / n_loads as f64)
        .collect();
    let model = ring(r, thickness, &angles, n_elements, material);
    let ei = model.section_law.small_strain_stiffness()[2];
    // Small load: displacements ~1e-6 R so geometric nonlinearity is below 1e-5 relative.
    let p = 1e-5 * ei / (r * r);
    let loads = StaticLoads {
        nodal_forces: radial_loads(&model, p),
        ..Default::default()
    };
    let params = StaticParams {
        initial_steps: 1,
        max_step: 1.0,
        ..Default::default()
    };
    let solution = solve_static(&model, &loads, params).unwrap();
    let node = model.mesh.attachment_nodes[0];
    let radial = |i: usize| {
        let x0 = model.mesh.nodes[i];
        let q = &solution.state;
        ((q[3 * i] - x0[0]) * x0[0] + (q[3 * i + 1] - x0[1]) * x0[1]) / r
    };
    let midway = model.midway_nodes()[0];
    // Moment at the load node: linear extrapolation from the midpoints of the two elements
    // after it (the moment is smooth between loads), O(L²).
    let wall = WallKernel::elastic(&model);
    let m1 = wall.section_state(node, &solution.state).unwrap().1[2];
    let m2 = wall.section_state(node + 1, &solution.state).unwrap().1[2];
    LoadCaseResult {
        inward: -radial(node) / p,
        outward: radial(midway) / p,
        moment: (1.5 * m1 - 0.5 * m2) / (p * r),
        iterations: solution.info.newton_iterations,
        gauge: solution.info.max_gauge_reaction / p,
    }
}

fn observed_order(errors: &[f64]) -> f64 {
    let k = errors.len();
    (errors[k - 2] / errors[k - 1]).log2()
}

#[test]
fn thin_ring_two_opposed_loads_match_closed_form_with_second_order_convergence() {
    let r = 0.0375;
    let h = r / 100.0;
    let material = linear_material(48e3, 0.49);
    let section = WallSection::new(h, 1.0);
    let [ea, gas, ei] = section::small_strain_section_stiffness(&material, &section);
    let (bending, correction) = n_load_closed_forms(2, r, ea, gas, ei);
    let shortening_bending = 2.0 * bending;
    let shortening_exact = 2.0 * (bending + correction);
    // π/4 − 2/π = 0.148778 (Roark 0.1488); the 0.14868 quoted in the design is 0.07 % low.
    assert!((shortening_bending * ei / r.powi(3) - (PI / 4.0 - 2.0 / PI)).abs() < 1e-12);
    let mut errors = Vec::new();
    let mut last = None;
    for n in [16, 32, 64, 128, 256] {
        let result = n_load_case(2, n, h, material);
        let shortening = 2.0 * result.inward;
        let growth = 2.0 * result.outward;
        let error = (shortening / shortening_exact - 1.0).abs();
        println!(
            "n {n:4}: shortening {:.6} PR³/EI (thin {:.5}), growth {:.6} PR³/EI (thin 0.13662), \
             error vs Castigliano {error:.3e}, newton {}, gauge reaction {:.1e} P",
            shortening * ei / r.powi(3),
            0.14868,
            growth * ei / r.powi(3),
            result.iterations,
            result.gauge
        );
        assert!(result.gauge < 1e-6);
        errors.push(error);
        last = Some((shortening, growth));
    }
    let order = observed_order(&errors);
    println!("observed order {order:.3}");
    assert!((1.8..2.3).contains(&order), "order {order}");
    let (shortening, growth) = last.unwrap();
    let thin_shortening = shortening * ei / r.powi(3);
    let thin_growth = growth * ei / r.powi(3);
    assert!(
        (thin_shortening / 0.14868 - 1.0).abs() < 5e-3,
        "{thin_shortening}"
    );
    assert!((thin_growth / 0.13662 - 1.0).abs() < 5e-3, "{thin_growth}");
    assert!(errors[4] < 1e-3, "{}", errors[4]);
}

#[test]
fn thin_ring_four_loads_match_closed_form_with_second_order_convergence() {
    let r = 0.0375;
    let h = r / 100.0;
    let material = linear_material(48e3, 0.49);
    let section = WallSection::new(h, 1.0);
    let [ea, gas, ei] = section::small_strain_section_stiffness(&material, &section);
    let (bending, correction) = n_load_closed_forms(4, r, ea, gas, ei);
    assert!((bending * ei / r.powi(3) - 0.00608).abs() < 5e-6);
    let exact = bending + correction;
    let mut displacement_errors = Vec::new();
    let mut moment_errors = Vec::new();
    let moment_exact = -0.5 * (4.0 / PI - 1.0);
    let mut last = None;
    for n in [16, 32, 64, 128, 256] {
        let result = n_load_case(4, n, h, material);
        let error = (result.inward / exact - 1.0).abs();
        let moment_error = (result.moment / moment_exact - 1.0).abs();
        println!(
            "n {n:4}: inward {:.7} PR³/EI (thin 0.00608, with N and Q {:.7}), error {error:.3e}; \
             moment {:.6} PR (exact {moment_exact:.6}), error {moment_error:.3e}",
            result.inward * ei / r.powi(3),
            exact * ei / r.powi(3),
            result.moment
        );
        displacement_errors.push(error);
        moment_errors.push(moment_error);
        last = Some(result);
    }
    let order = observed_order(&displacement_errors);
    let moment_order = observed_order(&moment_errors);
    println!("observed orders: displacement {order:.3}, moment {moment_order:.3}");
    assert!((1.8..2.3).contains(&order), "order {order}");
    assert!(moment_order > 1.8, "moment order {moment_order}");
    let last = last.unwrap();
    let thin = last.inward * ei / r.powi(3);
    assert!((thin / 0.00608 - 1.0).abs() < 5e-3, "{thin}");
    assert!(
        (last.moment / -0.1366 - 1.0).abs() < 5e-3,
        "{}",
        last.moment
    );
}

#[test]
fn robot_ring_four_loads_against_thin_and_corrected_forms() {
    let r = 0.0375;
    let h = 0.005;
    let material = linear_material(48e3, 0.49);
    let section = WallSection::new(h, 1.0);
    let [ea, gas, ei] = section::small_strain_section_stiffness(&material, &section);
    let (bending, correction) = n_load_closed_forms(4, r, ea, gas, ei);
    // Richardson extrapolation of the O(L²) discretisation error from 128 and 256 elements.
    let extrapolated = |material: WallMaterial| {
        let coarse = n_load_case(4, 128, h, material).inward;
        let fine = n_load_case(4, 256, h, material).inward;
        (fine, (4.0 * fine - coarse) / 3.0)
    };
    let (fine, fe) = extrapolated(material);
    println!(
        "robot ring h/R = {:.4}, linear straight-section law: FE(256) {fine:.6e} m/N, \
         extrapolated {fe:.6e}; thin {bending:.6e} (FE/thin {:.4}); corrected {:.6e} \
         (FE/corrected {:.5}); correction/bending {:.4}",
        h / r,
        fe / bending,
        bending + correction,
        fe / (bending + correction),
        correction / bending
    );
    // The straight-section Reissner beam is exactly the model behind the corrected form.
    // docs/validation.md §2.3: FE/corrected 1.00000 (to 5e-7), FE/thin 1.3203; asserted
    // within 10x of the stated digits.
    assert!((fe / (bending + correction) - 1.0).abs() < 5e-6);
    assert!(
        (fe / bending - 1.3203).abs() < 5e-4,
        "FE/thin {}",
        fe / bending
    );
    // The neo-Hookean section integrates the fibres of the curved wall (reference length
    // 1 − zκ₀): the curved-beam (Winkler) section couples N and M. Compare at small strain with
    // E' = 4μ, G = μ.
    let neo = WallMaterial::ecoflex_00_30();
    let [ea, gas, ei] = section::small_strain_section_stiffness(&neo, &section);
    let (bending, correction) = n_load_closed_forms(4, r, ea, gas, ei);
    let (_, fe_curved) = extrapolated(neo);
    let curved_ratio = fe_curved / (bending + correction);
    println!(
        "neo-Hookean curved section, small load: extrapolated {fe_curved:.6e} m/N, corrected \
         straight-section form {:.6e}, ratio {curved_ratio:.5}",
        bending + correction
    );
    // The curved section is softer in this load case: −0.33 % (docs/validation.md §2.3,
    // 0.99669); the sign asserted, the value within 10x of its stated digits.
    assert!(curved_ratio < 1.0 - 1e-3, "curved/straight {curved_ratio}");
    assert!(
        (curved_ratio - 0.99669).abs() < 5e-5,
        "curved/straight {curved_ratio}"
    );
}

pub(crate) fn robot_cables(model: &RingModel, fairlead: [f64; 2]) -> Vec<Cable> {
    model
        .mesh
        .attachment_nodes
        .iter()
        .map(|&a| Cable::taut_at_reference(a, model.mesh.nodes[a], fairlead))
        .collect()
}

/// The contraction sweep table of docs/validation.md §2:
/// `cargo test -p softjet-solver --lib --release robot_contraction_sweep_table -- --ignored --nocapture`
#[test]
#[ignore = "prints the validation table (about a second)"]
fn robot_contraction_sweep_table() {
    for n in [64, 128, 256] {
        let model = robot_ring(n, WallMaterial::ecoflex_00_30());
        let cables = robot_cables(&model, [0.0, 0.0]);
        let s =
            contraction_sweep(&model, &cables, &[0.014, 0.028], StaticParams::default()).unwrap();
        println!(
            "{n} elements: A(14 mm) = {:.3} mm², A(28 mm) = {:.3} mm², A₀ = {:.3} mm², \
             T(28 mm) = {:.5} N/m",
            s[0].enclosed_area * 1e6,
            s[1].enclosed_area * 1e6,
            s[1].reference_area * 1e6,
            s[1].cables[0].tension
        );
    }
    let model = robot_ring(128, WallMaterial::ecoflex_00_30());
    let cables = robot_cables(&model, [0.0, 0.0]);
    let contractions: Vec<f64> = (0..=14).map(|k| 0.002 * k as f64).collect();
    let result = contraction_sweep(&model, &cables, &contractions, StaticParams::default());
    println!("| c (mm) | A_inner (mm²) | A/A₀ | attachment inward (mm) | midway outward (mm) | T (mN, per mm width) | Newton its |");
    println!("|---|---|---|---|---|---|---|");
    match result {
        Ok(solutions) => print_rows(&contractions, &solutions),
        Err(e) => println!("sweep stopped: {e}"),
    }
}

fn print_rows(contractions: &[f64], solutions: &[StaticSolution]) {
    for (c, s) in contractions.iter().zip(solutions) {
        println!(
            "| {:.1} | {:.1} | {:.4} | {:.3} | {:.3} | {:.4} | {} |",
            c * 1e3,
            s.enclosed_area * 1e6,
            s.enclosed_area / s.reference_area,
            s.attachment_inward_displacement[0] * 1e3,
            s.midway_outward_displacement[0] * 1e3,
            s.cables[0].tension * 1e3 * 1e-3,
            s.info.newton_iterations
        );
    }
}

/// Critical follower pressure / (3EI/R³) on the thin ring (h/R = 0.01) with `n` elements,
/// for the pressure on the mid-surface and on the inner surface.
fn buckling_ratios(n: usize) -> [f64; 2] {
    buckling_ratios_for_thickness(n, 0.01)
}

fn buckling_ratios_for_thickness(n: usize, thickness_ratio: f64) -> [f64; 2] {
    let r = 0.0375;
    let model = ring(r, r * thickness_ratio, &[], n, linear_material(48e3, 0.49));
    let ei = model.section_law.small_strain_stiffness()[2];
    let q_cr = 3.0 * ei / r.powi(3);
    let mut out = [0.0; 2];
    for (k, offset) in [0.0, 0.5 * model.section.thickness].into_iter().enumerate() {
        let info = modal::buckling_pressure(
            &model,
            modal::BucklingParams {
                stable_pressure: 0.0,
                unstable_pressure: 2.0 * q_cr,
                relative_tolerance: 1e-6,
                max_bisections: 60,
                surface_offset: offset,
            },
        )
        .unwrap();
        out[k] = info.critical_pressure / q_cr;
        println!(
            "n {n}, pressure on z = {offset:.2e} m: p_cr = {:.6e} Pa, 3EI/R³ = {q_cr:.6e} Pa, \
             ratio {:.5} ({} bisections)",
            info.critical_pressure, out[k], info.bisections
        );
    }
    out
}

#[test]
fn follower_pressure_buckling_matches_three_ei_over_r_cubed() {
    // The Cholesky stability test used by the bisection agrees with the sign of the smallest
    // eigenvalue of the rigid-mode-shifted tangent on both sides of the critical pressure.
    let r = 0.0375;
    let model = ring(r, r / 100.0, &[], 32, linear_material(48e3, 0.49));
    let q_cr = 3.0 * model.section_law.small_strain_stiffness()[2] / r.powi(3);
    for (factor, stable) in [(0.95, true), (1.1, false)] {
        let eigenvalue = modal::smallest_stability_eigenvalue(&model, factor * q_cr, 0.0).unwrap();
        let cholesky = modal::is_stable(&model, factor * q_cr, 0.0).unwrap();
        println!(
            "p = {factor} q_cr: smallest eigenvalue {eigenvalue:.3e}, Cholesky stable {cholesky}"
        );
        assert_eq!(cholesky, stable);
        assert_eq!(eigenvalue > 0.0, stable);
    }
    let coarse = buckling_ratios(32);
    let fine = buckling_ratios(64);
    for k in 0..2 {
        assert!((fine[k] - 1.0).abs() < 0.02, "ratio {}", fine[k]);
        let reduction = (coarse[k] - 1.0) / (fine[k] - 1.0);
        println!("error reduction 32 -> 64 elements: {reduction:.3}");
        assert!(reduction > 2.5, "reduction {reduction}");
    }
}

/// Three-mesh study of the buckling pressure and its thickness scaling (dense eigenproblems,
/// about half a minute):
/// `cargo test -p softjet-solver --lib buckling_mesh_study -- --ignored --nocapture`
#[test]
#[ignore = "mesh and thickness study for docs/validation.md §2 (dense 384 x 384 eigenproblems)"]
fn buckling_mesh_study() {
    let ratios: Vec<[f64; 2]> = [64, 128, 256].into_iter().map(buckling_ratios).collect();
    for k in 0..2 {
        let (d1, d2) = (ratios[0][k] - ratios[1][k], ratios[1][k] - ratios[2][k]);
        let order = (d1 / d2).log2();
        let limit = ratios[2][k] - d2 / (2f64.powf(order) - 1.0);
        println!("surface {k}: three-mesh order {order:.3}, extrapolated ratio {limit:.5}");
    }
    // How the extrapolated (order-2 Richardson, 128/256) mid-surface residue scales with h/R.
    for thickness_ratio in [0.005, 0.01, 0.02] {
        let coarse = buckling_ratios_for_thickness(128, thickness_ratio)[0];
        let fine = buckling_ratios_for_thickness(256, thickness_ratio)[0];
        let limit = fine + (fine - coarse) / 3.0;
        println!(
            "h/R {thickness_ratio}: extrapolated ratio {limit:.5}, residue / (h/R) {:.3}",
            (limit - 1.0) / thickness_ratio
        );
    }
}

#[test]
fn thin_ring_n2_frequency_matches_inextensional_formula() {
    let r = 0.0375;
    let h = 0.02 * r;
    let mut errors = Vec::new();
    for n in [32, 64, 128] {
        let model = ring(r, h, &[], n, linear_material(48e3, 0.49));
        let ei = model.section_law.small_strain_stiffness()[2];
        let m = model.material.density * h * model.section.width;
        let omega_formula = 2.0 * 3.0 / 5f64.sqrt() * (ei / (m * r.powi(4))).sqrt();
        let values = modal::squared_natural_frequencies(&model, &model.reference_state()).unwrap();
        let rigid_scale = values[5];
        // Three rigid modes, then the degenerate n = 2 pair.
        assert!(values[..3].iter().all(|v| v.abs() < 1e-8 * rigid_scale));
        let omega = values[3].sqrt();
        let omega_pair = values[4].sqrt();
        let error = omega / omega_formula - 1.0;
        println!(
            "n {n:4}: ω₂ = {omega:.6} rad/s (pair {omega_pair:.6}), formula {omega_formula:.6}, \
             relative error {error:.3e}"
        );
        assert!((omega_pair / omega - 1.0).abs() < 1e-8);
        errors.push(error.abs());
    }
    println!("observed order {:.3}", observed_order(&errors));
    assert!(errors[2] < 0.01, "{}", errors[2]);
}

/// Squared frequency ratio in water over vacuum of the thin ring's inextensional mode n
/// (docs/physics.md §4.9): Rayleigh's quotient with u_r = a cos nθ, u_θ = −(a/n) sin nθ, the
/// wall's kinetic energy ½ ρ_s h w π R_m (1 + 1/n²) ȧ² and the water's
/// ½ ρ π w (R_o² + R_i²)/n ȧ² give ω²/ω_vac² = 1/(1 + ρ (R_o² + R_i²) n / (ρ_s h R_m (n² + 1))),
/// which for R_o = R_i = R is 1/(1 + 2ρR n/(ρ_s h (n² + 1))).
fn in_water_ratio(rho: f64, rho_s: f64, r_m: f64, h: f64, n: usize) -> f64 {
    let (r_o, r_i) = (r_m + 0.5 * h, r_m - 0.5 * h);
    let n = n as f64;
    1.0 / (1.0 + rho * (r_o * r_o + r_i * r_i) * n / (rho_s * h * r_m * (n * n + 1.0)))
}

/// `ω²` of the first mode whose radial displacement is mostly Fourier mode `n`, one per
/// `n` in `1..=max_n` (0 where none is found): modes in water are not in the vacuum order
/// once the added mass is truncated.
fn squared_frequencies_by_mode(
    ring: &RingModel,
    modes: &[(f64, Vec<f64>)],
    max_n: usize,
) -> Vec<f64> {
    let probe = AddedMass::try_new(ring, 1.0, (ring.n_elements() - 1) / 2).unwrap();
    let mut out = vec![0.0; max_n + 1];
    for (w2, shape) in modes {
        let mut amplitudes = vec![0.0; probe.n_amplitudes()];
        probe.project_into(shape, &mut amplitudes);
        let power: Vec<f64> = amplitudes
            .chunks(2)
            .map(|p| p[0] * p[0] + p[1] * p[1])
            .collect();
        let total: f64 = power.iter().sum();
        let (k, p) =
            power.iter().enumerate().fold(
                (0, 0.0),
                |best, (k, &p)| if p > best.1 { (k, p) } else { best },
            );
        let n = k + 1;
        if p > 0.9 * total && n <= max_n && out[n] == 0.0 {
            out[n] = *w2;
        }
    }
    out
}

/// In-water frequencies of a thin ring (h = 0.02 R) for n = 2, 3, 4: the finite-element ring
/// with the modal added mass against the Rayleigh formula of [`in_water_ratio`], both as the
/// ratio to the ring's own vacuum frequency and as the absolute frequency from the closed-form
/// vacuum frequency ω_n = n(n²−1)/√(n²+1) √(EI/(m R⁴)); within 1 % at 128 elements.
#[test]
fn thin_ring_in_water_frequencies_match_the_added_mass_formula() {
    let r = 0.0375;
    let h = 0.02 * r;
    let rho = 1000.0;
    let model = ring(r, h, &[], 128, linear_material(48e3, 0.49));
    let ei = model.section_law.small_strain_stiffness()[2];
    let m = model.material.density * h * model.section.width;
    let added_mass = AddedMass::try_new(&model, rho, 8).unwrap();
    let q0 = model.reference_state();
    let vacuum_modes = modal::natural_modes(&model, &q0).unwrap();
    let water_modes = modal::natural_modes_in_water(&model, &q0, &added_mass).unwrap();
    let scale = vacuum_modes[5].0;
    assert!(
        water_modes[..3].iter().all(|m| m.0.abs() < 1e-8 * scale),
        "rigid modes stay at 0"
    );
    let vacuum = squared_frequencies_by_mode(&model, &vacuum_modes, 4);
    let water = squared_frequencies_by_mode(&model, &water_modes, 4);
    for n in 2..=4usize {
        // The degenerate pair's partner: the next mode in water.
        let k = water_modes.iter().position(|m| m.0 == water[n]).unwrap();
        // Equal to the dense eigensolver's round-off, which is relative to the largest ω².
        let split = (water_modes[k + 1].0 - water[n]).abs() / water_modes.last().unwrap().0;
        println!("n {n}: pair split {split:.3e} of the largest ω²");
        assert!(split < 1e-13, "n {n}: a degenerate pair");
        let k = n;
        let ratio = water[k] / vacuum[k];
        let formula = in_water_ratio(rho, model.material.density, r, h, n);
        let nf = n as f64;
        let vacuum_closed =
            nf * (nf * nf - 1.0) / (nf * nf + 1.0).sqrt() * (ei / (m * r.powi(4))).sqrt();
        let water_closed = vacuum_closed * formula.sqrt();
        let omega = water[k].sqrt();
        println!(
            "n {n}: ω_vac {:.5} rad/s (closed form {vacuum_closed:.5}), ω_water {omega:.5} \
             (formula {water_closed:.5}); ω²/ω²_vac {ratio:.6} (formula {formula:.6}), the issue's \
             1/(1 + 2ρR/(n ρ_s h)) {:.6}",
            vacuum[k].sqrt(),
            1.0 / (1.0 + 2.0 * rho * r / (nf * model.material.density * h))
        );
        assert!(
            (ratio / formula - 1.0).abs() < 0.01,
            "n {n}: ratio {ratio} vs {formula}"
        );
        assert!(
            (omega / water_closed - 1.0).abs() < 0.01,
            "n {n}: {omega} vs {water_closed}"
        );
    }
}

/// Frequencies of the robot's ring (R_o = 40 mm, h = 5 mm, 64 elements) for modes n = 2..8:
/// vacuum, in water with N = 4, 8, 16 added-mass modes, and the thin-ring formula applied to the
/// ring's own vacuum frequency (docs/validation.md §2.9).
#[test]
#[ignore = "table for docs/validation.md §2.9"]
fn robot_ring_in_water_frequency_table() {
    let model = robot_ring(64, WallMaterial::ecoflex_00_30());
    let q0 = model.reference_state();
    let vacuum =
        squared_frequencies_by_mode(&model, &modal::natural_modes(&model, &q0).unwrap(), 8);
    let waters: Vec<Vec<f64>> = [4, 8, 16]
        .iter()
        .map(|&modes| {
            let am = AddedMass::try_new(&model, 1000.0, modes).unwrap();
            let in_water = modal::natural_modes_in_water(&model, &q0, &am).unwrap();
            squared_frequencies_by_mode(&model, &in_water, 8)
        })
        .collect();
    println!("| n | vacuum (Hz) | water N=4 | N=8 | N=16 | formula (Hz) |");
    for k in 2..=8usize {
        let n = k;
        let f = |w2: f64| w2.sqrt() / (2.0 * PI);
        let formula = f(vacuum[k] * in_water_ratio(1000.0, 1070.0, 0.0375, 0.005, n));
        println!(
            "| {n} | {:.3} | {:.3} | {:.3} | {:.3} | {formula:.3} |",
            f(vacuum[k]),
            f(waters[0][k]),
            f(waters[1][k]),
            f(waters[2][k])
        );
    }
}

/// A(28 mm) of the robot's contraction on 64, 128 and 256 elements converges at second
/// order; its Richardson extrapolation over the inner circle πR_i² (R_i = 35 mm, exact)
/// is the converged A/A₀ = 0.1917 (737.7 mm², docs/validation.md §2.6) that the regular tests
/// and the CLI's static case compare with.
#[test]
fn full_contraction_area_converges_at_second_order() {
    let areas: Vec<f64> = [64, 128, 256]
        .iter()
        .map(|&n| {
            let model = robot_ring(n, WallMaterial::ecoflex_00_30());
            let cables = robot_cables(&model, [0.0, 0.0]);
            let s = contraction_sweep(&model, &cables, &[0.014, 0.028], StaticParams::default())
                .unwrap();
            s[1].enclosed_area
        })
        .collect();
    let order = ((areas[0] - areas[1]) / (areas[1] - areas[2])).log2();
    let converged = areas[2] - (areas[1] - areas[2]) / (2f64.powf(order) - 1.0);
    let exact_reference = PI * 0.035 * 0.035;
    let ratio = converged / exact_reference;
    println!(
        "A(28 mm) = {:.2?} mm² on 64/128/256 elements: order {order:.2}, extrapolated          {:.2} mm², A∞/πR_i² = {ratio:.5}",
        areas.iter().map(|a| a * 1e6).collect::<Vec<_>>(),
        converged * 1e6
    );
    assert!((order - 2.0).abs() < 0.1, "order {order}");
    // 737.7 mm² to its stated digit.
    assert!((converged * 1e6 - 737.7).abs() < 0.5, "{converged}");
    assert!((ratio - 0.19168).abs() < 1e-4, "{ratio}");
}

#[test]
fn robot_contraction_to_28_mm_is_symmetric_monotone_and_invariant() {
    let contractions = [0.0, 0.007, 0.014, 0.021, 0.028];
    let solve = |attachments: &[f64]| {
        let model = ring(
            0.0375,
            0.005,
            attachments,
            64,
            WallMaterial::ecoflex_00_30(),
        );
        let cables = robot_cables(&model, [0.0, 0.0]);
        contraction_sweep(&model, &cables, &contractions, StaticParams::default()).unwrap()
    };
    let base: Vec<f64> = (0..4).map(|k| PI / 4.0 + k as f64 * PI / 2.0).collect();
    let solutions = solve(&base);
    let mut previous_area = f64::INFINITY;
    for (c, s) in contractions.iter().zip(&solutions) {
        assert!(s.enclosed_area < previous_area);
        previous_area = s.enclosed_area;
        let t0 = s.cables[0].tension;
        for cable in &s.cables {
            assert!(cable.taut && cable.gap.abs() < 1e-12);
            assert!(
                (cable.tension - t0).abs() <= 1e-8 * t0.abs() + 1e-12,
                "c {c}: tensions {:?}",
                s.cables.iter().map(|c| c.tension).collect::<Vec<_>>()
            );
        }
        for u in &s.attachment_inward_displacement {
            assert!((u - c).abs() < 1e-10, "inward {u} vs contraction {c}");
        }
    }
    let last = solutions.last().unwrap();
    println!(
        "c = 28 mm: A/A₀ = {:.4}, T = {:.4} N per m width",
        last.enclosed_area / last.reference_area,
        last.cables[0].tension
    );
    // Far past linear: the area drops to about a fifth. Against the converged value
    // (`full_contraction_area_converges_at_second_order`: A∞(28 mm)/πR_i² = 0.1917), 64
    // elements sit above it by their second-order discretisation error, 16/3 (A₁₂₈ − A₂₅₆)/A₀
    // = 0.0028, and A₀ (64) falls short of πR_i² by 0.16 %: 0.0032 in all (docs/validation.md
    // §2.6). Asserted to 10 % of that offset.
    let ratio = last.enclosed_area / last.reference_area;
    assert!(
        (ratio - 0.19168 - 0.0032).abs() < 3e-4,
        "A/A₀ at 28 mm, 64 elements: {ratio}"
    );
    // Rotating the whole ring (cables at 0°, 90°, ...) and renumbering the cables.
    let rotated: Vec<f64> = base.iter().map(|a| a + 0.3).collect();
    let renumbered = [base[2], base[0], base[3], base[1]];
    for other in [solve(&rotated), solve(&renumbered)] {
        let s = other.last().unwrap();
        assert!((s.enclosed_area / last.enclosed_area - 1.0).abs() < 1e-9);
        assert!((s.cables[1].tension / last.cables[1].tension - 1.0).abs() < 1e-8);
    }
}

#[test]
fn cables_that_would_have_to_push_are_released() {
    // Cables at 0°, 90°, 180°, 270° with an off-centre fairlead; cables 0 and 2 are 20 mm
    // longer, so after a 10 mm contraction they are 10 mm longer than the attachment's
    // reference distance. Starting from all taut, they would have to push the ovalised wall
    // outwards (T < 0): the active set releases them and leaves a positive gap.
    let model = ring(
        0.0375,
        0.005,
        &[0.0, PI / 2.0, PI, 1.5 * PI],
        64,
        WallMaterial::ecoflex_00_30(),
    );
    let mut cables = robot_cables(&model, [0.002, -0.001]);
    cables[0].rest_length += 0.02;
    cables[2].rest_length += 0.02;
    let loads = StaticLoads {
        cables,
        contraction: 0.01,
        ..Default::default()
    };
    let solution = solve_static(&model, &loads, StaticParams::default()).unwrap();
    for (i, c) in solution.cables.iter().enumerate() {
        println!(
            "cable {i}: T {:.4e} N, gap {:.4e} m, taut {}",
            c.tension, c.gap, c.taut
        );
        assert!(c.tension >= 0.0 && c.gap >= -1e-12 && c.tension * c.gap.abs() < 1e-12);
    }
    assert!(!solution.cables[0].taut && solution.cables[0].gap > 1e-4);
    assert!(!solution.cables[2].taut && solution.cables[2].gap > 1e-4);
    assert!(solution.cables[1].taut && solution.cables[3].taut);
    assert!(solution.cables[1].tension > 0.0);
    assert!(solution.info.active_set_changes >= 1);
}

#[test]
fn two_cables_pulled_to_the_centre_report_self_contact() {
    // Opposed cables at 0° and 180°: the inner surfaces meet at the fairlead when
    // c > R_m − h/2 = 35 mm; the solver must stop with a typed error, not overlap.
    let model = ring(0.0375, 0.005, &[0.0, PI], 64, WallMaterial::ecoflex_00_30());
    let loads = StaticLoads {
        cables: robot_cables(&model, [0.0, 0.0]),
        contraction: 0.0365,
        ..Default::default()
    };
    let error = solve_static(&model, &loads, StaticParams::default()).unwrap_err();
    println!("{error}");
    assert!(matches!(error, StaticError::SelfContact { .. }), "{error}");
}

#[test]
fn undamped_free_vibration_keeps_energy_to_second_order_over_100_periods() {
    let mut material = WallMaterial::ecoflex_00_30();
    material.viscosity = 0.0;
    let model = robot_ring(32, material);
    let modes = modal::natural_modes(&model, &model.reference_state()).unwrap();
    let (omega2, shape) = &modes[3];
    let period = 2.0 * PI / omega2.sqrt();
    // Velocity along the n = 2 mode, amplitude giving about 10 % of R radial motion.
    let scale = 0.1 * model.mesh.mid_radius * omega2.sqrt()
        / shape.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let (mut drifts, mut end_drifts) = (Vec::new(), Vec::new());
    for steps_per_period in [20usize, 40] {
        let no_contraction = |_t: f64| 0.0;
        let no_pressure = |_t: f64| 0.0;
        let loads = dynamic_wall::DynamicLoads {
            cables: Vec::new(),
            contraction: &no_contraction,
            chamber_pressure: &no_pressure,
            tensions: None,
        };
        let params = dynamic_wall::DynamicParams {
            time_step: period / steps_per_period as f64,
            end_time: 100.0 * period,
            check_self_contact: false,
            // The trapezoidal rule, whose energy conservation this verifies.
            spectral_radius: 1.0,
            // Full Newton: the chord iteration's error (about θ times the tolerance per step,
            // systematic) would add to the integrator's (2.3e-6 against 1.4e-6 at 20 steps
            // per period), which is what this measures.
            simplified_newton: false,
            ..Default::default()
        };
        let mut solver = dynamic_wall::DynamicWallSolver::try_new(&model, &loads, params).unwrap();
        let initial = dynamic_wall::WallState {
            time: 0.0,
            position: model.reference_state(),
            velocity: shape.iter().map(|v| v * scale).collect(),
            acceleration: vec![0.0; model.n_dofs()],
            aux_acceleration: vec![0.0; model.n_dofs()],
        };
        let result = solver.run_from(initial).unwrap();
        let e0 = result.samples[0].kinetic_energy + result.samples[0].elastic_energy;
        let deviation = result
            .samples
            .iter()
            .map(|s| (s.kinetic_energy + s.elastic_energy - e0).abs() / e0)
            .fold(0.0, f64::max);
        let last = result.samples.last().unwrap();
        let final_drift = (last.kinetic_energy + last.elastic_energy - e0).abs() / e0;
        let max_elastic = result
            .samples
            .iter()
            .map(|s| s.elastic_energy)
            .fold(0.0, f64::max);
        println!(
            "{steps_per_period} steps/period (T = {period:.4} s, {} steps): max |ΔE|/E₀ = \
             {deviation:.3e}, at the end {final_drift:.3e}, max elastic/E₀ {:.3}, mean Newton \
             {:.2}",
            result.info.steps,
            max_elastic / e0,
            result.info.newton_iterations as f64 / result.info.steps as f64
        );
        // The motion really is large: the energy swaps between kinetic and elastic.
        assert!(max_elastic / e0 > 0.9);
        drifts.push(deviation);
        end_drifts.push(final_drift);
    }
    let order = (drifts[0] / drifts[1]).log2();
    println!("observed order of the energy error {order:.3}");
    // docs/validation.md §2.8: 1.39e-6 and 3.33e-7 over the run, 1.8e-7 and 4.4e-8 at the
    // end, order 2.06; asserted within 10x, the order to ±0.15.
    assert!(drifts[0] < 1.4e-5 && drifts[1] < 3.3e-6, "{drifts:?}");
    assert!(
        end_drifts[0] < 1.8e-6 && end_drifts[1] < 4.4e-7,
        "{end_drifts:?}"
    );
    // No drift: the error at the end is below the largest excursion of the run.
    assert!(end_drifts.iter().zip(&drifts).all(|(e, d)| e < d));
    assert!((1.9..2.2).contains(&order), "order {order}");
}

#[test]
fn fast_release_slackens_the_cables_and_the_next_pull_retightens_them() {
    let model = robot_ring(48, WallMaterial::ecoflex_00_30());
    let cables = robot_cables(&model, [0.0, 0.0]);
    // Pull to 10 mm in 0.3 s, hold, release in 20 ms at 0.5 s (much faster than the wall's
    // ~0.3 s n = 2 period), wait, pull again from 0.8 s.
    let programme = |t: f64| {
        let ramp = |t: f64, t0: f64, duration: f64| ((t - t0) / duration).clamp(0.0, 1.0);
        let smooth = |s: f64| s * s * (3.0 - 2.0 * s);
        0.010 * (smooth(ramp(t, 0.0, 0.3)) - smooth(ramp(t, 0.5, 0.02)) + smooth(ramp(t, 0.8, 0.3)))
    };
    let no_pressure = |_t: f64| 0.0;
    let loads = dynamic_wall::DynamicLoads {
        cables,
        contraction: &programme,
        chamber_pressure: &no_pressure,
        tensions: None,
    };
    let params = dynamic_wall::DynamicParams {
        time_step: 1e-3,
        end_time: 1.1,
        snapshot_every: 100,
        ..Default::default()
    };
    let result = dynamic_wall::run_dynamic_wall(&model, &loads, params).unwrap();
    let at = |t: f64| {
        result
            .samples
            .iter()
            .min_by(|a, b| (a.time - t).abs().total_cmp(&(b.time - t).abs()))
            .unwrap()
    };
    for t in [0.2, 0.45, 0.51, 0.55, 0.7, 0.9, 1.05] {
        let s = at(t);
        println!(
            "t {:.3} s: c {:.2} mm, A/A₀ {:.4}, T {:.4} N/m, gap {:.3} mm, taut {:?}",
            s.time,
            s.contraction * 1e3,
            s.enclosed_area / result.samples[0].enclosed_area,
            s.tensions[0],
            s.gaps[0] * 1e3,
            s.taut
        );
    }
    let first_slack = result
        .samples
        .iter()
        .find(|s| s.time > 0.45 && !s.taut[0])
        .unwrap();
    let retaut = result
        .samples
        .iter()
        .find(|s| s.time > first_slack.time && s.taut[0])
        .unwrap();
    println!(
        "first slack at {:.3} s, taut again at {:.3} s; halved steps {}, active-set changes {}, \
         energy balance error {:.2e}, snapshots {}",
        first_slack.time,
        retaut.time,
        result.info.halved_steps,
        result.info.active_set_changes,
        result.info.max_relative_energy_balance_error,
        result.snapshots.len()
    );
    assert!(at(0.2).taut.iter().all(|&t| t) && at(0.2).tensions[0] > 0.0);
    assert!(at(0.45).taut.iter().all(|&t| t));
    assert!(
        (0.5..0.52).contains(&first_slack.time),
        "{}",
        first_slack.time
    );
    assert!(at(0.55).taut.iter().all(|&t| !t) && at(0.55).gaps[0] > 1e-4);
    // The wall springs back past its reference shape and is caught by the cables (c = 0 there),
    // so cables re-engage briefly before the second pull.
    assert!(retaut.time > first_slack.time);
    let pulling_again = result
        .samples
        .iter()
        .find(|s| s.time > 0.8 && s.taut.iter().all(|&t| t) && s.tensions[0] > 1e-3)
        .unwrap();
    println!(
        "all taut and pulling again from {:.3} s",
        pulling_again.time
    );
    assert!(pulling_again.time < 0.85);
    for t in [0.9, 1.05] {
        assert!(at(t).taut.iter().all(|&t| t) && at(t).tensions.iter().all(|&x| x > 1.0));
    }
    // Complementarity at every sample.
    for s in &result.samples {
        for i in 0..4 {
            assert!(s.tensions[i] >= 0.0 && s.gaps[i] >= -1e-9);
            assert!(!s.taut[i] || s.gaps[i].abs() < 1e-9);
        }
    }
    assert!(result.info.max_relative_energy_balance_error < 2e-3);
    assert_eq!(result.snapshots.len(), 12);
}

#[test]
fn prescribed_small_cable_tensions_act_as_radial_point_loads() {
    // Four cables to the centre with equal prescribed tension on the thin ring: the same
    // inward displacement as four dead radial loads (the directions differ by O(u/R)).
    let r = 0.0375;
    let h = r / 100.0;
    let material = linear_material(48e3, 0.49);
    let angles: Vec<f64> = (0..4).map(|k| PI / 2.0 * k as f64).collect();
    let model = ring(r, h, &angles, 128, material);
    let ei = model.section_law.small_strain_stiffness()[2];
    let p = 1e-5 * ei / (r * r);
    let loads = StaticLoads {
        cables: robot_cables(&model, [0.0, 0.0]),
        cable_tensions: Some(vec![p; 4]),
        ..Default::default()
    };
    let solution = solve_static(&model, &loads, StaticParams::default()).unwrap();
    let dead = n_load_case(4, 128, h, material).inward;
    let cable = solution.attachment_inward_displacement[0] / p;
    println!("prescribed tension: {cable:.6e} m/N, dead radial loads {dead:.6e} m/N");
    assert!((cable / dead - 1.0).abs() < 1e-4);
    assert!(solution
        .cables
        .iter()
        .all(|c| (c.tension - p).abs() < 1e-12 * p));
}

#[test]
fn damped_wall_under_a_pressure_pulse_closes_its_energy_balance() {
    let model = robot_ring(32, WallMaterial::ecoflex_00_30());
    let pulse = |t: f64| {
        if t < 0.05 {
            200.0 * (PI * t / 0.05).sin()
        } else {
            0.0
        }
    };
    let no_contraction = |_t: f64| 0.0;
    let loads = dynamic_wall::DynamicLoads {
        cables: Vec::new(),
        contraction: &no_contraction,
        chamber_pressure: &pulse,
        tensions: None,
    };
    let params = dynamic_wall::DynamicParams {
        time_step: 1e-3,
        end_time: 0.4,
        ..Default::default()
    };
    let result = dynamic_wall::run_dynamic_wall(&model, &loads, params).unwrap();
    let last = result.samples.last().unwrap();
    let peak_area = result
        .samples
        .iter()
        .map(|s| s.enclosed_area)
        .fold(0.0, f64::max);
    println!(
        "pressure work {:.4e} J, dissipated {:.4e} J, final K+U {:.3e} J, peak A/A₀ {:.4}, \
         balance error {:.2e}",
        last.pressure_work,
        last.dissipated_energy,
        last.kinetic_energy + last.elastic_energy,
        peak_area / result.samples[0].enclosed_area,
        result.info.max_relative_energy_balance_error
    );
    assert!(last.pressure_work > 0.0 && peak_area > result.samples[0].enclosed_area);
    assert!(last.dissipated_energy > 0.5 * last.pressure_work);
    assert!(result.info.max_relative_energy_balance_error < 2e-3);
}

/// Timing of assembly vs factorisation (the rayon decision in docs/physics.md §4.7):
/// `cargo test -p softjet-solver --lib --release assembly_vs_solve_timing -- --ignored --nocapture`
#[test]
#[ignore = "timing, not a check"]
fn assembly_vs_solve_timing() {
    for n in [64, 256, 1024] {
        let model = robot_ring(n, WallMaterial::ecoflex_00_30());
        let wall = WallKernel::elastic(&model);
        let pressure = SurfaceAreaKernel::chamber_pressure(&model, 100.0);
        let kernels: [&dyn ElementKernel; 2] = [&wall, &pressure];
        let mut assembler = SparseAssembler::new(model.n_dofs(), &kernels);
        // A mildly deformed state (node noise well below the element length). The tangent has
        // the rigid-mode pivots; only the cost is of interest here.
        let q = perturbed(&model, 0.05 / n as f64, 1);
        let mut residual = vec![0.0; model.n_dofs()];
        let repeats = 200;
        let start = std::time::Instant::now();
        for _ in 0..repeats {
            assembler.assemble(&kernels, &q, &mut residual).unwrap();
        }
        let assemble = start.elapsed().as_secs_f64() / repeats as f64;
        let start = std::time::Instant::now();
        for _ in 0..repeats {
            let mut rhs = residual.clone();
            let _ = assembler.solve_in_place(&mut rhs);
        }
        let solve = start.elapsed().as_secs_f64() / repeats as f64;
        println!(
            "{n} elements: assemble {:.1} µs, factorise + solve {:.1} µs ({} nonzeros)",
            assemble * 1e6,
            solve * 1e6,
            assembler.nnz()
        );
    }
}

#[test]
fn impossible_contraction_fails_with_a_typed_error_instead_of_hanging() {
    // Cables shortened by more than their length: no equilibrium exists past c = R_m.
    let model = robot_ring(32, WallMaterial::ecoflex_00_30());
    let loads = StaticLoads {
        cables: robot_cables(&model, [0.0, 0.0]),
        contraction: 0.045,
        ..Default::default()
    };
    let params = StaticParams {
        check_self_contact: false,
        ..Default::default()
    };
    let start = std::time::Instant::now();
    let error = solve_static(&model, &loads, params).unwrap_err();
    println!("{error} (after {:.2} s)", start.elapsed().as_secs_f64());
    match error {
        StaticError::NoConvergence {
            converged_load_factor,
            ..
        } => {
            // It gets to within a few tenths of a millimetre of pulling the wall onto the
            // fairlead (c = R_m = 37.5 mm).
            let reached = converged_load_factor * 0.045;
            assert!((0.035..0.0375).contains(&reached), "reached {reached}");
        }
        other => panic!("expected NoConvergence, got {other}"),
    }
    // Without the check, an overlapping shape is flagged on the solution.
    let loads_32 = StaticLoads {
        contraction: 0.034,
        ..loads.clone()
    };
    let flagged = solve_static(&model, &loads_32, params).unwrap();
    println!(
        "c = 34 mm without the check: self_contact {:?}",
        flagged.self_contact
    );
    assert!(flagged.self_contact.is_some());
    // With the contact check on, the same run stops at the contact instead.
    let error = solve_static(&model, &loads, StaticParams::default()).unwrap_err();
    println!("{error}");
    // The continuation stops at the touch (measured at load factor 0.975, c = 35.6 mm), not
    // by failing to converge.
    assert!(
        matches!(error, StaticError::SelfContact { .. }),
        "expected SelfContact, got {error}"
    );
}

#[test]
fn dynamic_run_that_cannot_follow_reports_where_it_stopped() {
    let model = robot_ring(32, WallMaterial::ecoflex_00_30());
    let programme = |t: f64| 0.5 * t; // 50 mm in 0.1 s: past the fairlead
    let no_pressure = |_t: f64| 0.0;
    let loads = dynamic_wall::DynamicLoads {
        cables: robot_cables(&model, [0.0, 0.0]),
        contraction: &programme,
        chamber_pressure: &no_pressure,
        tensions: None,
    };
    let params = dynamic_wall::DynamicParams {
        time_step: 1e-3,
        end_time: 0.1,
        ..Default::default()
    };
    let error = dynamic_wall::run_dynamic_wall(&model, &loads, params).unwrap_err();
    println!("{error}");
    let time = match error {
        dynamic_wall::DynamicError::SelfContact { time, .. } => time,
        dynamic_wall::DynamicError::NoConvergence { time, .. } => time,
        other => panic!("unexpected {other}"),
    };
    assert!(time > 0.05 && time < 0.076, "stopped at {time}");
}

#[test]
fn small_contraction_tension_matches_the_four_load_flexibility() {
    // At c -> 0 the taut cables are four inward radial loads T: T = c / (δ/P) with δ/P the
    // 4-load flexibility verified against the closed forms above (same mesh, same law).
    let material = WallMaterial::ecoflex_00_30();
    let flexibility = n_load_case(4, 128, 0.005, material).inward;
    let model = robot_ring(128, material);
    let mut deviations = Vec::new();
    for contraction in [1e-6, 1e-7] {
        let loads = StaticLoads {
            cables: robot_cables(&model, [0.0, 0.0]),
            contraction,
            ..Default::default()
        };
        let solution = solve_static(&model, &loads, StaticParams::default()).unwrap();
        let ratio = solution.cables[0].tension * flexibility / contraction;
        println!(
            "c = {contraction:.0e} m: T = {:.6e} N/m, c/(δ/P) = {:.6e} N/m, ratio {ratio:.7}",
            solution.cables[0].tension,
            contraction / flexibility
        );
        deviations.push(ratio - 1.0);
    }
    // The deviation is the geometric/material nonlinearity: linear in c, so 10x smaller.
    let scaling = deviations[0] / deviations[1];
    println!("deviation scaling for 10x smaller c: {scaling:.3}");
    assert!(deviations[1].abs() < 2e-5, "{}", deviations[1]);
    assert!((8.0..12.0).contains(&scaling), "{scaling}");
}

#[test]
fn runs_are_bitwise_deterministic() {
    let model = robot_ring(24, WallMaterial::ecoflex_00_30());
    let programme = |t: f64| 0.02 * (t / 0.05).min(1.0);
    let no_pressure = |_t: f64| 0.0;
    let run = || {
        let loads = dynamic_wall::DynamicLoads {
            cables: robot_cables(&model, [0.001, 0.0]),
            contraction: &programme,
            chamber_pressure: &no_pressure,
            tensions: None,
        };
        let params = dynamic_wall::DynamicParams {
            time_step: 2e-3,
            end_time: 0.06,
            ..Default::default()
        };
        dynamic_wall::run_dynamic_wall(&model, &loads, params).unwrap()
    };
    let (a, b) = (run(), run());
    assert_eq!(a.samples, b.samples);
    assert_eq!(a.final_state, b.final_state);
}

#[test]
fn parallel_assembly_is_bitwise_the_serial_one() {
    let model = robot_ring(200, WallMaterial::ecoflex_00_30());
    let cables = robot_cables(&model, [0.001, 0.0]);
    let n_ring = model.n_dofs();
    let mut rng = Lcg::new(7);
    let velocity: Vec<f64> = (0..n_ring).map(|_| 0.01 * rng.next()).collect();
    let wall = WallKernel {
        ring: &model,
        viscous: Some(std::borrow::Cow::Owned(beam::ViscousVelocity {
            velocity_offset: velocity,
            state_offset: model.reference_state(),
            rate: 2000.0,
        })),
    };
    let pressure = SurfaceAreaKernel::chamber_pressure(&model, 150.0);
    let cable_kernel = CableKernel {
        cables: &cables,
        contraction: 0.002,
        modes: vec![CableMode::Taut; cables.len()],
        tension_offset: n_ring,
    };
    let kernels: [&dyn ElementKernel; 3] = [&wall, &pressure, &cable_kernel];
    let n_total = n_ring + cables.len();
    let mut x = perturbed(&model, 0.2 / 200.0, 3);
    x.extend((0..cables.len()).map(|i| 0.1 + 0.01 * i as f64));
    let mut serial = SparseAssembler::new(n_total, &kernels);
    let mut parallel = SparseAssembler::new(n_total, &kernels);
    let (mut r_serial, mut r_parallel) = (vec![0.0; n_total], vec![0.0; n_total]);
    // Twice, so that the parallel scratch is reused.
    for _ in 0..2 {
        serial.assemble(&kernels, &x, &mut r_serial).unwrap();
        parallel
            .assemble_parallel(&kernels, &x, &mut r_parallel)
            .unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&r_serial), bits(&r_parallel));
        assert_eq!(
            bits(serial.matrix().val()),
            bits(parallel.matrix().val()),
            "tangent values differ"
        );
    }
    // A state folded at two elements: both paths report the first one.
    for node in [41, 151] {
        x[3 * node] = x[3 * (node - 1)];
        x[3 * node + 1] = x[3 * (node - 1) + 1];
    }
    let e_serial = serial.assemble(&kernels, &x, &mut r_serial).unwrap_err();
    let e_parallel = parallel
        .assemble_parallel(&kernels, &x, &mut r_parallel)
        .unwrap_err();
    assert_eq!(e_serial, e_parallel);
    assert!(
        matches!(
            e_serial,
            KernelError::NonPositiveStretch { element: 40, .. }
        ),
        "{e_serial:?}"
    );
}

#[test]
fn a_dynamic_run_continued_from_its_own_state_lands_on_the_same_time_levels() {
    // Continuing from the state at 0.2 s must take the steps 0.201, 0.202, ... (not steps
    // counted from t = 0, which made the first step negative) and end where one run ends.
    let model = robot_ring(24, WallMaterial::ecoflex_00_30());
    let cables = robot_cables(&model, [0.0, 0.0]);
    let programme = |t: f64| 0.010 * (t / 0.3).min(1.0);
    let no_pressure = |_t: f64| 0.0;
    let loads = dynamic_wall::DynamicLoads {
        cables,
        contraction: &programme,
        chamber_pressure: &no_pressure,
        tensions: None,
    };
    let params = |end_time| dynamic_wall::DynamicParams {
        time_step: 1e-3,
        end_time,
        ..Default::default()
    };
    let whole = dynamic_wall::run_dynamic_wall(&model, &loads, params(0.4)).unwrap();
    assert_eq!(whole.info.steps, 400);
    let first = dynamic_wall::run_dynamic_wall(&model, &loads, params(0.2)).unwrap();
    let rest = dynamic_wall::DynamicWallSolver::try_new(&model, &loads, params(0.4))
        .unwrap()
        .run_from(first.final_state.clone())
        .unwrap();
    assert_eq!(rest.info.steps, 200);
    let t: Vec<f64> = rest.samples.iter().map(|s| s.time).collect();
    assert!((t[1] - 0.201).abs() < 1e-12, "first step ends at {}", t[1]);
    assert!(t.windows(2).all(|w| w[1] > w[0]), "time goes forward");
    assert!((t[t.len() - 1] - whole.samples[whole.samples.len() - 1].time).abs() < 1e-12);
    // Not asserted: the continued run's answer. `WallState` holds no cable tensions or active
    // set, so `run_from` restarts the cables slack-free at zero tension and recomputes the
    // acceleration; a faithful restart needs the multipliers in the state (docs/physics.md §4.6).
}

/// The sort-and-sweep self-intersection test finds the same first pair as the test of all
/// pairs: on circles (none), on rough and on strongly squeezed four-lobe outlines (some cross
/// themselves), and on figure-eights.
#[test]
fn sweep_self_intersection_matches_all_pairs() {
    use crate::structure::ring::{
        first_self_intersection, first_self_intersection_all_pairs, first_self_intersection_reusing,
    };
    let mut rng = Lcg::new(11);
    let mut crossing = 0;
    let mut cases = 0;
    // One order carried through every outline, as the coupled model carries it from step to
    // step: stale, of another length, or far out of order (the fallback to a full sort).
    let mut order = Vec::new();
    for n in [8, 16, 64, 256] {
        for amplitude in [0.0, 0.05, 0.6, 1.2, 2.5] {
            for _ in 0..6 {
                let points: Vec<[f64; 2]> = (0..n)
                    .map(|k| {
                        let t = 2.0 * PI * k as f64 / n as f64;
                        let r = 1.0 - amplitude * (2.0 * t).cos().powi(2)
                            + 0.2 * amplitude * rng.next();
                        [r * t.cos(), r * t.sin()]
                    })
                    .collect();
                let reference = first_self_intersection_all_pairs(&points);
                assert_eq!(
                    first_self_intersection(&points),
                    reference,
                    "n {n}, amplitude {amplitude}"
                );
                assert_eq!(
                    first_self_intersection_reusing(&points, &mut order),
                    reference,
                    "n {n}, amplitude {amplitude}, reused order"
                );
                // Slightly moved (the kept order nearly right), and with the kept order
                // rotated by one (the leftmost edge has to travel the whole way back).
                let moved: Vec<[f64; 2]> = points
                    .iter()
                    .map(|p| [p[0] + 1e-3 * rng.next(), p[1]])
                    .collect();
                for rotate in [false, true] {
                    if rotate {
                        order.rotate_left(1);
                    }
                    assert_eq!(
                        first_self_intersection_reusing(&moved, &mut order),
                        first_self_intersection_all_pairs(&moved),
                        "n {n}, amplitude {amplitude}, moved"
                    );
                    let left = |i: usize| moved[i][0].min(moved[(i + 1) % n][0]);
                    assert!(
                        order
                            .windows(2)
                            .all(|w| (left(w[0]), w[0]) < (left(w[1]), w[1])),
                        "the kept order is the sweep's"
                    );
                }
                crossing += reference.is_some() as usize;
                cases += 1;
            }
        }
        let eight: Vec<[f64; 2]> = (0..n)
            .map(|k| {
                let t = 2.0 * PI * k as f64 / n as f64 + 0.1;
                [t.sin(), (2.0 * t).sin()]
            })
            .collect();
        let reference = first_self_intersection_all_pairs(&eight);
        assert!(reference.is_some(), "a figure-eight crosses itself");
        assert_eq!(first_self_intersection(&eight), reference);
    }
    println!("{crossing} of {cases} random outlines cross themselves");
    assert!(
        crossing > cases / 4 && crossing < cases,
        "{crossing} of {cases}"
    );
}

/// The element tangent skips the exact zeros of the textbook sum `L Σ_i (σ_i H_i + Σ_j B_i C_ij
/// B_j)` (structure::beam): every entry must stay bitwise that sum, at the reference, a
/// perturbed state and a large deformation, for both materials.
#[test]
fn beam_tangent_is_bitwise_the_textbook_sum() {
    use crate::structure::beam::element_strains;
    for material in [linear_material(48e3, 0.49), WallMaterial::ecoflex_00_30()] {
        let model = robot_ring(16, material);
        let wall = WallKernel::elastic(&model);
        for q in [
            model.reference_state(),
            perturbed(&model, 0.05, 3),
            oval(&model, 5),
        ] {
            for (e, g) in model.elements.iter().enumerate() {
                let [i, j] = model.mesh.elements[e];
                let local: Vec<f64> = [3 * i, 3 * i + 1, 3 * i + 2, 3 * j, 3 * j + 1, 3 * j + 2]
                    .iter()
                    .map(|&k| q[k])
                    .collect();
                let kin = element_strains(g.length, g.chord_angle, &local);
                let response = model.section_law.evaluate(kin.strain).unwrap();
                let (sigma, c) = (response.stress, response.tangent);
                let mut textbook = [0.0; 36];
                for a in 0..6 {
                    for b in 0..6 {
                        let mut value = 0.0;
                        for k in 0..3 {
                            value += sigma[k] * kin.h[k][a][b];
                            for l in 0..3 {
                                value += kin.b[k][a] * c[k][l] * kin.b[l][b];
                            }
                        }
                        textbook[a * 6 + b] = g.length * value;
                    }
                }
                let (mut force, mut stiffness) = ([0.0; 6], [0.0; 36]);
                wall.force_and_stiffness_into(e, &local, &mut force, &mut stiffness)
                    .unwrap();
                for (k, (x, y)) in stiffness.iter().zip(&textbook).enumerate() {
                    assert_eq!(
                        x.to_bits(),
                        y.to_bits(),
                        "element {e} entry {k}: {x:e} vs {y:e}"
                    );
                }
            }
        }
    }
}

/// Cables held at a fixed contraction (issue 17): the wall comes to rest and each cable's
/// tension must converge to the static one. The trapezoidal rule (ρ∞ = 1) cannot give that:
/// the multipliers of held constraints flip between two values from step to step (index-3
/// constraints, no damping of the Nyquist mode); the default generalised-α (ρ∞ = 0.9) damps
/// that mode by ρ∞ per step (time::newmark::GeneralisedAlpha).
#[test]
fn held_cables_converge_to_the_static_tension() {
    let model = robot_ring(32, WallMaterial::ecoflex_00_30());
    let cables = robot_cables(&model, [0.0, 0.0]);
    let contraction = 0.010;
    let statics = solve_static(
        &model,
        &StaticLoads {
            cables: cables.clone(),
            contraction,
            ..Default::default()
        },
        StaticParams::default(),
    )
    .unwrap();
    let ramp = move |t: f64| {
        let s = (t / 0.3).clamp(0.0, 1.0);
        contraction * s * s * (3.0 - 2.0 * s)
    };
    let no_pressure = |_t: f64| 0.0;
    let loads = dynamic_wall::DynamicLoads {
        cables,
        contraction: &ramp,
        chamber_pressure: &no_pressure,
        tensions: None,
    };
    let run = |spectral_radius: f64| {
        let params = dynamic_wall::DynamicParams {
            time_step: 2e-3,
            end_time: 3.0,
            spectral_radius,
            ..Default::default()
        };
        dynamic_wall::run_dynamic_wall(&model, &loads, params).unwrap()
    };
    for (rho, converges) in [(0.9, true), (1.0, false)] {
        let result = run(rho);
        let n = result.samples.len();
        let worst = |k: usize| {
            (0..4)
                .map(|i| {
                    let t = result.samples[k].tensions[i];
                    (t - statics.cables[i].tension).abs() / statics.cables[i].tension
                })
                .fold(0.0, f64::max)
        };
        let (last, before) = (worst(n - 1), worst(n - 2));
        println!(
            "rho {rho}: static T {:.6} N, last two steps' worst relative deviation {last:.2e}, \
             {before:.2e}; algorithmic dissipation {:.2e} J, balance error {:.2e}",
            statics.cables[0].tension,
            result.samples[n - 1].algorithmic_dissipation,
            result.info.max_relative_energy_balance_error
        );
        if converges {
            assert!(last < 1e-6 && before < 1e-6, "{last:e} {before:e}");
            assert!(result.samples[n - 1].algorithmic_dissipation > 0.0);
        } else {
            // The defect the default removes: measured 9.9e-3 off at both of the last two
            // steps (±, alternating), against 5e-13 with ρ∞ = 0.9.
            assert!(last.min(before) > 1e-3, "{last:e} {before:e}");
        }
        // The ledger closes with the integrator's own dissipation booked.
        assert!(result.info.max_relative_energy_balance_error < 2e-3);
    }
}

/// Prescribed cable tensions in the dynamic wall (issue 17): a step load of four inward
/// tensions on the damped ring; at rest the wall must be the static solution under the same
/// tensions, node for node.
/// A dynamic-wall run of `model` from rest with the same constant `tension` on every cable
/// from t = 0, no contraction and no chamber pressure.
fn run_with_prescribed_tensions(
    model: &RingModel,
    cables: Vec<Cable>,
    tension: f64,
    params: dynamic_wall::DynamicParams,
) -> dynamic_wall::DynamicResult {
    let n = cables.len();
    let tensions = move |_t: f64| vec![tension; n];
    let unused = |_t: f64| 0.0;
    let loads = dynamic_wall::DynamicLoads {
        cables,
        contraction: &unused,
        chamber_pressure: &unused,
        tensions: Some(&tensions),
    };
    dynamic_wall::run_dynamic_wall(model, &loads, params).unwrap()
}

#[test]
fn prescribed_tensions_bring_the_damped_wall_to_the_static_solution() {
    let mut material = WallMaterial::ecoflex_00_30();
    material.viscosity = 5000.0;
    let model = robot_ring(32, material);
    let cables = robot_cables(&model, [0.0, 0.0]);
    let tension = 0.5;
    let statics = solve_static(
        &model,
        &StaticLoads {
            cables: cables.clone(),
            cable_tensions: Some(vec![tension; 4]),
            ..Default::default()
        },
        StaticParams::default(),
    )
    .unwrap();
    let params = dynamic_wall::DynamicParams {
        time_step: 1e-2,
        end_time: 3.0,
        ..Default::default()
    };
    let result = run_with_prescribed_tensions(&model, cables, tension, params);
    let r = model.mesh.mid_radius;
    let q = &result.final_state.position;
    // The static solution is fixed up to a rigid motion by its gauge; the dynamic one starts
    // at rest and the loads are balanced, so it does not drift: compare directly.
    let worst = (0..model.n_nodes())
        .map(|i| {
            let (a, b) = (
                model.node_position(q, i),
                model.node_position(&statics.state, i),
            );
            (a[0] - b[0]).hypot(a[1] - b[1]) / r
        })
        .fold(0.0, f64::max);
    let last = result.samples.last().unwrap();
    println!(
        "prescribed {tension} N: worst node distance from the static solution {worst:.2e} R, \
         tensions {:?}, kinetic {:.2e} J, balance {:.2e}",
        last.tensions, last.kinetic_energy, result.info.max_relative_energy_balance_error
    );
    assert!(last.tensions.iter().all(|&t| t == tension));
    assert!(worst < 1e-6, "{worst:e}");
    assert!(result.info.max_relative_energy_balance_error < 2e-3);
}

/// Issue 17's damped-ring problem: the robot ring (linear straight-section law, the beam of
/// the closed form), four inward point loads from t = 0 (cable tensions to the centre),
/// η = 5000 Pa s, Δt = 10 ms, 3 s: the inward displacement under a load at the end against the
/// Castigliano form with extension and shear (docs/validation.md §2.8).
fn damped_ring_error(n_elements: usize, tension: f64, time_step: f64, rho: f64) -> (f64, f64) {
    let mut material = linear_material(48e3, 0.49);
    material.viscosity = 5000.0;
    let model = robot_ring(n_elements, material);
    let cables = robot_cables(&model, [0.0, 0.0]);
    let r = model.mesh.mid_radius;
    let [ea, gas, ei] = section::small_strain_section_stiffness(&material, &model.section);
    let (bending, correction) = n_load_closed_forms(4, r, ea, gas, ei);
    let params = dynamic_wall::DynamicParams {
        time_step,
        end_time: 3.0,
        spectral_radius: rho,
        ..Default::default()
    };
    let result = run_with_prescribed_tensions(&model, cables, tension, params);
    let node = model.mesh.attachment_nodes[0];
    let x0 = model.mesh.nodes[node];
    let x = model.node_position(&result.final_state.position, node);
    let inward = -((x[0] - x0[0]) * x0[0] + (x[1] - x0[1]) * x0[1]) / r;
    let closed = tension * (bending + correction);
    let last = result.samples.last().unwrap();
    (
        inward / closed - 1.0,
        last.kinetic_energy / last.elastic_energy,
    )
}

/// docs/validation.md §2.8: the discretisation error of the displacement under a load is
/// second order, 0.401 % at 128 elements, 0.354 % at 136 and 0.334 % at 140, the first count
/// within issue 17's 0.35 %. The bundled case's step (Δt = 100 ms with ρ∞ = 0.5) ends on the
/// rest state of Δt = 10 ms with the default ρ∞ = 0.9 to 1e-7 of the displacement; the load
/// (its 10 µN on a 32 mm slice) is deep in the linear range (the geometric nonlinearity shifts
/// the error by about 0.1 per N/m of load, 3e-5 here).
#[test]
fn the_damped_ring_comes_to_rest_on_the_closed_form_with_extension_and_shear() {
    // N per m of width: 10 µN on the 32 mm slice of cases/verification/ring-damped-point-loads.toml.
    let load = 1e-5 / 0.032;
    let default_rho = crate::time::newmark::DEFAULT_SPECTRAL_RADIUS;
    let runs: Vec<(usize, f64, f64, f64, f64)> =
        [(128, 0.1, 0.5), (140, 0.1, 0.5), (140, 1e-2, default_rho)]
            .into_iter()
            .map(|(n, dt, rho)| {
                let (error, kinetic) = damped_ring_error(n, load, dt, rho);
                println!(
                    "{n} elements, Δt {dt} s, ρ∞ {rho}: error {error:+.5e}, kinetic/elastic at 3 s \
                     {kinetic:.1e}"
                );
                (n, dt, rho, error, kinetic)
            })
            .collect();
    let (e128, e140, e140_fine) = (runs[0].3, runs[1].3, runs[2].3);
    let order = (e128 / e140).ln() / (140.0_f64 / 128.0).ln();
    println!("observed order {order:.3}");
    assert!((-4.03e-3..-3.98e-3).contains(&e128), "{e128}");
    assert!((-3.37e-3..-3.3e-3).contains(&e140), "{e140}");
    assert!(
        (e140 - e140_fine).abs() < 1e-7,
        "{e140} against {e140_fine}"
    );
    assert!((1.9..2.1).contains(&order), "order {order}");
    assert!(runs.iter().all(|r| r.4 < 1e-15), "not at rest: {runs:?}");
}
