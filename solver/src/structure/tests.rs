//! Consistency and closed-form verification of the ring (see docs/validation-ring.md).

// Kernels index B[k][a], C[i][j] as in the formulas; iterators would hide the algebra.
#![allow(clippy::needless_range_loop)]

use super::assembly::{assemble_dense_tangent, assemble_residual_into, total_energy};
use super::*;
use crate::cables::{Cable, CableKernel, CableMode};
use crate::structure::constraints::NodalForce;
use softjet_mesh::{ring_mesh, RingMeshParams};
use std::f64::consts::PI;

/// Deterministic pseudo-random numbers in [−1, 1) (64-bit LCG, fixed seed).
pub(crate) struct Lcg(u64);

impl Lcg {
    pub(crate) fn new(seed: u64) -> Self {
        Self(seed)
    }
    pub(crate) fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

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
/// differences; returns the largest relative errors (force, tangent).
fn finite_difference_check(
    kernels: &[&dyn ElementKernel],
    state: &[f64],
    steps: &[f64],
    potential: bool,
) -> (f64, f64) {
    let n = state.len();
    let mut force = vec![0.0; n];
    assemble_residual_into(kernels, state, &mut force).unwrap();
    let tangent = assemble_dense_tangent(kernels, state).unwrap();
    let force_scale = force.iter().fold(0.0f64, |m, f| m.max(f.abs()));
    let tangent_scale = tangent.iter().fold(0.0f64, |m, f| m.max(f.abs()));
    let (mut force_error, mut tangent_error) = (0.0f64, 0.0f64);
    let mut fp = vec![0.0; n];
    let mut fm = vec![0.0; n];
    for j in 0..n {
        let mut plus = state.to_vec();
        let mut minus = state.to_vec();
        plus[j] += steps[j];
        minus[j] -= steps[j];
        if potential {
            let ep = total_energy(kernels, &plus).unwrap();
            let em = total_energy(kernels, &minus).unwrap();
            let fd = (ep - em) / (2.0 * steps[j]);
            force_error = force_error.max((fd - force[j]).abs() / force_scale);
        }
        assemble_residual_into(kernels, &plus, &mut fp).unwrap();
        assemble_residual_into(kernels, &minus, &mut fm).unwrap();
        for i in 0..n {
            let fd = (fp[i] - fm[i]) / (2.0 * steps[j]);
            tangent_error = tangent_error.max((fd - tangent[(i, j)]).abs() / tangent_scale);
        }
    }
    (force_error, tangent_error)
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
        let (fe, ke) = finite_difference_check(&[&wall], &q, &ring_steps(&model, 0), true);
        println!(
            "{:?}: force error {fe:.2e}, tangent error {ke:.2e}",
            material.model
        );
        assert!(fe < 1e-7 && ke < 1e-7, "force {fe:e} tangent {ke:e}");
    }
}

#[test]
fn viscous_wall_force_and_tangent_match_finite_differences() {
    let model = robot_ring(10, WallMaterial::ecoflex_00_30());
    let q = perturbed(&model, 0.05, 11);
    let mut rng = Lcg::new(3);
    let wall = WallKernel {
        ring: &model,
        viscous: Some(beam::ViscousVelocity {
            velocity_offset: (0..model.n_dofs()).map(|_| 0.1 * rng.next()).collect(),
            state_offset: perturbed(&model, 0.03, 5),
            rate: 400.0,
        }),
    };
    let (_, ke) = finite_difference_check(&[&wall], &q, &ring_steps(&model, 0), false);
    println!("viscous tangent error {ke:.2e}");
    assert!(ke < 1e-7, "tangent {ke:e}");
}

#[test]
fn area_gradient_hessian_and_pressure_tangent_match_finite_differences() {
    let model = robot_ring(9, WallMaterial::ecoflex_00_30());
    let q = perturbed(&model, 0.08, 13);
    for kernel in [
        SurfaceAreaKernel::inner_area(&model),
        SurfaceAreaKernel::chamber_pressure(&model, 350.0),
        SurfaceAreaKernel {
            ring: &model,
            offset: -0.002,
            scale: 1.0,
        },
    ] {
        let (fe, ke) = finite_difference_check(&[&kernel], &q, &ring_steps(&model, 0), true);
        println!(
            "area offset {}: gradient {fe:.2e}, hessian {ke:.2e}",
            kernel.offset
        );
        assert!(fe < 1e-8 && ke < 1e-8, "gradient {fe:e} hessian {ke:e}");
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
    state.extend_from_slice(&[0.3, 0.0, 0.7, 0.0]);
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
    let (fe, ke) = finite_difference_check(&[&kernel], &state, &ring_steps(&model, 4), true);
    println!("cables: force {fe:.2e}, tangent {ke:.2e}");
    assert!(fe < 1e-8 && ke < 1e-8, "force {fe:e} tangent {ke:e}");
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
    assert!((fe / (bending + correction) - 1.0).abs() < 1e-4);
    assert!(fe / bending > 1.30 && fe / bending < 1.34);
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
    assert!((curved_ratio - 1.0).abs() > 1e-3 && (curved_ratio - 1.0).abs() < 0.05);
}
