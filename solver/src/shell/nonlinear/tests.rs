//! The nonlinear element: linear limit, exact tangent (finite differences, per class), rigid
//! rotations free of strain, and the cantilever under end moment against the elastica.

use super::*;
use crate::assembly::testing::check_kernels;
use crate::assembly::{assemble_residual_into, total_energy};
use crate::shell::newton::ShellNewton;
use nalgebra::Rotation3;

fn material(nu: f64) -> ShellMaterial {
    ShellMaterial {
        young_modulus: 1.0e7,
        poisson_ratio: nu,
        shear_correction: 5.0 / 6.0,
    }
}

/// A 2 × 2 patch on a cylinder of radius 2 about y, slightly distorted.
fn patch() -> ShellStructure {
    let r = 2.0;
    let mut nodes = Vec::new();
    let mut normals = Vec::new();
    for i in 0..3 {
        for j in 0..3 {
            let psi = 0.25 * i as f64 + 0.03 * (i * j) as f64;
            let y = 0.3 * j as f64 + 0.02 * i as f64;
            nodes.push([r * f64::sin(psi), y, r * f64::cos(psi)]);
            normals.push([f64::sin(psi), 0.0, f64::cos(psi)]);
        }
    }
    let id = |i: usize, j: usize| 3 * i + j;
    let quads: Vec<[usize; 4]> = (0..2)
        .flat_map(|i| (0..2).map(move |j| [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]))
        .collect();
    ShellStructure::try_new(
        &nodes,
        &normals,
        &quads,
        0.05,
        material(0.3),
        [0.0, 1.0, 0.0],
    )
    .unwrap()
}

fn pseudo_random(n: usize, seed: u64) -> Vec<f64> {
    let mut state = seed;
    (0..n)
        .map(|_| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        })
        .collect()
}

#[test]
fn at_rest_the_tangent_is_the_linear_stiffness() {
    let s = patch();
    for element in 0..s.n_elements() {
        let g = s.geometry(element);
        let triads = s.element_nodes(element).map(|n| s.triad(n));
        let (energy, force, k) =
            element_response(&g, &triads, s.material(), &[0.0; ELEMENT_DOFS], true);
        let linear = g.stiffness(s.material());
        let scale = linear.abs().max();
        assert!(energy.abs() < 1e-20 && force.abs().max() < 1e-12 * scale);
        assert!(
            (k - linear).abs().max() < 1e-10 * scale,
            "{}",
            (k - linear).abs().max() / scale
        );
    }
}

#[test]
fn tangent_and_force_match_finite_differences() {
    let s = patch();
    let triads = NodalTriads::reference(&s);
    let kernel = NonlinearShellKernel {
        structure: &s,
        triads: &triads,
    };
    let n = NODE_DOFS * s.n_nodes();
    let classes: Vec<usize> = (0..n).map(|i| usize::from(i % NODE_DOFS >= 3)).collect();
    let steps = vec![1e-6; n];
    // Large rotations (up to about 1 rad) and, at node 0, a small one (the series branch).
    for (seed, rotation) in [(3, 1.5), (7, 0.8)] {
        let noise = pseudo_random(n, seed);
        let state: Vec<f64> = (0..n)
            .map(|i| {
                if i % NODE_DOFS < 3 {
                    0.05 * noise[i]
                } else if i < NODE_DOFS {
                    0.01 * noise[i]
                } else {
                    rotation * noise[i]
                }
            })
            .collect();
        let check = check_kernels(&[&kernel], &state, &steps, &classes, true);
        println!("seed {seed}: {check:?}");
        assert!(check.force_error < 1e-7, "{check:?}");
        assert!(check.tangent_error < 1e-7, "{check:?}");
    }
}

/// Folding the rotations into the triads changes the parametrisation, not the configuration:
/// the energy and every director are unchanged, and on the updated triads the force and
/// tangent are still the exact derivatives (finite differences), now about a rotated state.
#[test]
fn the_rotation_update_keeps_the_configuration_and_the_exact_tangent() {
    let s = patch();
    let n = NODE_DOFS * s.n_nodes();
    let noise = pseudo_random(n, 5);
    let mut state: Vec<f64> = (0..n)
        .map(|i| if i % NODE_DOFS < 3 { 0.05 } else { 2.0 } * noise[i])
        .collect();
    let mut triads = NodalTriads::reference(&s);
    let before = {
        let kernel = NonlinearShellKernel {
            structure: &s,
            triads: &triads,
        };
        total_energy(&[&kernel], &state).unwrap()
    };
    let directors: Vec<Vector3<f64>> = (0..s.n_nodes())
        .map(|a| triads.director(a, &state))
        .collect();
    let largest = triads.update(&mut state);
    assert!(largest > 0.5, "{largest}");
    assert!((0..n).all(|i| i % NODE_DOFS < 3 || state[i] == 0.0));
    for (a, d) in directors.iter().enumerate() {
        assert!((triads.director(a, &state) - d).norm() < 1e-14);
        let [v1, v2, vn] = triads.triad(a);
        let frame = nalgebra::Matrix3::from_columns(&[v1, v2, vn]);
        assert!((frame.transpose() * frame - nalgebra::Matrix3::identity()).norm() < 1e-14);
        assert!((frame.determinant() - 1.0).abs() < 1e-14);
    }
    let kernel = NonlinearShellKernel {
        structure: &s,
        triads: &triads,
    };
    let after = total_energy(&[&kernel], &state).unwrap();
    assert!(
        (after - before).abs() < 1e-12 * before,
        "{after} vs {before}"
    );
    let noise = pseudo_random(n, 9);
    let perturbed: Vec<f64> = (0..n).map(|i| state[i] + 0.3 * noise[i]).collect();
    let classes: Vec<usize> = (0..n).map(|i| usize::from(i % NODE_DOFS >= 3)).collect();
    let check = check_kernels(&[&kernel], &perturbed, &vec![1e-6; n], &classes, true);
    println!("updated triads: {check:?}");
    assert!(
        check.force_error < 1e-7 && check.tangent_error < 1e-7,
        "{check:?}"
    );
}

#[test]
fn a_finite_rigid_rotation_costs_no_energy() {
    let s = patch();
    let triads = NodalTriads::reference(&s);
    let kernel = NonlinearShellKernel {
        structure: &s,
        triads: &triads,
    };
    let rotation = Rotation3::from_scaled_axis(Vector3::new(0.7, -0.4, 0.9));
    let shift = Vector3::new(0.3, -0.2, 0.1);
    let mut state = vec![0.0; NODE_DOFS * s.n_nodes()];
    let mut strained = state.clone();
    for node in 0..s.n_nodes() {
        let [v1, v2, vn] = s.triad(node);
        let x = Vector3::from(s.node(node));
        let u = rotation * x - x + shift;
        // The in-plane rotation vector taking V_n to R V_n (what the director depends on).
        let target = rotation * vn;
        let axis = vn.cross(&target);
        let angle = axis.norm().atan2(vn.dot(&target));
        let theta = if axis.norm() > 0.0 {
            angle * axis.normalize()
        } else {
            Vector3::zeros()
        };
        let c = NODE_DOFS * node;
        for k in 0..3 {
            state[c + k] = u[k];
        }
        state[c + 3] = theta.dot(&v1);
        state[c + 4] = theta.dot(&v2);
        strained[c] = 0.01 * x[1];
    }
    let rigid = total_energy(&[&kernel], &state).unwrap();
    let reference = total_energy(&[&kernel], &strained).unwrap();
    assert!(rigid.abs() < 1e-12 * reference, "{rigid} vs {reference}");
    let mut force = vec![0.0; state.len()];
    assemble_residual_into(&[&kernel], &state, &mut force).unwrap();
    let mut reference_force = vec![0.0; state.len()];
    assemble_residual_into(&[&kernel], &strained, &mut reference_force).unwrap();
    let fmax = reference_force.iter().fold(0.0_f64, |m, f| m.max(f.abs()));
    assert!(force.iter().all(|f| f.abs() < 1e-9 * fmax));
}

/// A cantilever strip of `n` × 1 elements along x in the xy plane, clamped at x = 0.
fn strip(length: f64, width: f64, t: f64, e: f64, n: usize) -> ShellStructure {
    let mut nodes = Vec::new();
    for i in 0..=n {
        for j in 0..=1 {
            nodes.push([length * i as f64 / n as f64, width * j as f64, 0.0]);
        }
    }
    let normals = vec![[0.0, 0.0, 1.0]; nodes.len()];
    let quads: Vec<[usize; 4]> = (0..n)
        .map(|i| [2 * i, 2 * i + 2, 2 * i + 3, 2 * i + 1])
        .collect();
    let m = ShellMaterial {
        young_modulus: e,
        poisson_ratio: 0.0,
        shear_correction: 5.0 / 6.0,
    };
    let mut s = ShellStructure::try_new(&nodes, &normals, &quads, t, m, [1.0, 0.0, 0.0]).unwrap();
    for node in [0, 1] {
        for c in 0..3 {
            s.fix_translation(node, c);
        }
        s.fix_rotation_about(node, [1.0, 0.0, 0.0]).unwrap();
        s.fix_rotation_about(node, [0.0, 1.0, 0.0]).unwrap();
    }
    s
}

/// The inextensible elastica of a cantilever under a fixed-direction end load P:
/// `EI θ'' = −P cos θ`, `θ(0) = 0`, `θ'(L) = 0`, shot on `θ'(0)` (bisection, RK4 with 4000
/// steps); the tip's `(u, w)` (shortening negative, deflection along the load positive).
fn elastica_end_load(p_over_ei: f64, length: f64) -> (f64, f64) {
    let integrate = |kappa0: f64| {
        let n = 4000;
        let h = length / n as f64;
        let rhs = |y: [f64; 4]| [y[1], -p_over_ei * y[0].cos(), y[0].cos(), y[0].sin()];
        let mut y = [0.0, kappa0, 0.0, 0.0];
        for _ in 0..n {
            let k1 = rhs(y);
            let k2 = rhs(std::array::from_fn(|i| y[i] + 0.5 * h * k1[i]));
            let k3 = rhs(std::array::from_fn(|i| y[i] + 0.5 * h * k2[i]));
            let k4 = rhs(std::array::from_fn(|i| y[i] + h * k3[i]));
            y = std::array::from_fn(|i| {
                y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
        }
        y
    };
    // θ'(L) is positive for κ0 = P L/EI (the largest possible) and negative for κ0 = 0.
    let (mut lo, mut hi) = (0.0, p_over_ei * length);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if integrate(mid)[1] > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let y = integrate(0.5 * (lo + hi));
    (y[2] - length, y[3])
}

/// Cantilever under end shear (Sze, Liu & Lo 2004 §3.1: L = 10, b = 1, t = 0.1, E = 1.2e6,
/// ν = 0, P_max = 4, 16 × 1 elements) along the load path in ten increments, against the
/// elastica (which their tabulated reference follows to their plotting accuracy).
#[test]
fn cantilever_under_end_shear_follows_the_elastica() {
    let (length, width, t, e) = (10.0, 1.0, 0.1, 1.2e6);
    let s = strip(length, width, t, e, 16);
    let ei = e * width * t.powi(3) / 12.0;
    let mut newton = ShellNewton::default();
    let mut triads = NodalTriads::reference(&s);
    let n_dofs = NODE_DOFS * s.n_nodes();
    let tip = [32, 33];
    let mut state = vec![0.0; n_dofs];
    let mut worst = (0.0_f64, 0.0_f64);
    for step in 1..=10 {
        let p = 0.4 * step as f64;
        let mut load = vec![0.0; n_dofs];
        for &node in &tip {
            load[NODE_DOFS * node + 2] = -0.5 * p;
        }
        newton
            .solve(&s, &mut triads, &load, None, &mut state)
            .unwrap_or_else(|e| panic!("P = {p}: {e}"));
        let (u_exact, w_exact) = elastica_end_load(p / ei, length);
        let (u_tip, w_tip) = (state[NODE_DOFS * tip[0]], -state[NODE_DOFS * tip[0] + 2]);
        let (eu, ew) = ((u_tip / u_exact - 1.0).abs(), (w_tip / w_exact - 1.0).abs());
        println!(
            "P = {p:.1}: -u = {:.4} ({:.4}), w = {w_tip:.4} ({w_exact:.4}), errors {eu:.2e} {ew:.2e}",
            -u_tip, -u_exact
        );
        worst = (worst.0.max(eu), worst.1.max(ew));
    }
    assert!(worst.0 < 0.02 && worst.1 < 0.02, "{worst:?}");
}

/// The cantilever strip of Sze, Liu & Lo (2004) §3.2 (L = 12, b = 1, t = 0.1, E = 1.2e6,
/// ν = 0) on `n` × 1 elements under end moment, 20 equal increments to `M_max = 2π EI/L`
/// (the strip rolled into a full circle), by the sparse driver with the rotation update: the
/// largest tip error over the path relative to L against the elastica `u = L(sin φ/φ − 1)`,
/// `w = L(1 − cos φ)/φ`, `φ = ML/EI`, and the tip director at the end.
fn end_moment_path(n: usize) -> (f64, Vector3<f64>) {
    let (length, width, t, e) = (12.0, 1.0, 0.1, 1.2e6);
    let s = strip(length, width, t, e, n);
    let ei = e * width * t.powi(3) / 12.0;
    let m_max = 2.0 * std::f64::consts::PI * ei / length;
    let mut newton = ShellNewton::default();
    let mut triads = NodalTriads::reference(&s);
    let n_dofs = NODE_DOFS * s.n_nodes();
    // V_1 = e_x × e_z = −e_y, kept by every update (the rotation is about it): a rotation +ψ
    // about e_y is α = −ψ, so the moment's load on α is −M.
    let tip = [2 * n, 2 * n + 1];
    let mut state = vec![0.0; n_dofs];
    let mut worst = 0.0_f64;
    for step in 1..=20 {
        let moment = 0.05 * step as f64 * m_max;
        let mut load = vec![0.0; n_dofs];
        for &node in &tip {
            load[NODE_DOFS * node + 3] = -0.5 * moment;
        }
        let report = newton
            .solve(&s, &mut triads, &load, None, &mut state)
            .unwrap_or_else(|e| panic!("step {step}: {e}"));
        let phi = moment * length / ei;
        let (u_exact, w_exact) = (
            length * (phi.sin() / phi - 1.0),
            length * (1.0 - phi.cos()) / phi,
        );
        let u_tip = state[NODE_DOFS * tip[0]];
        let w_tip = -state[NODE_DOFS * tip[0] + 2];
        let error = ((u_tip - u_exact).abs().max((w_tip - w_exact).abs())) / length;
        println!(
            "{n} elements, M/Mmax = {:.2}: u = {u_tip:.5} ({u_exact:.5}), w = {w_tip:.5} \
             ({w_exact:.5}), error/L {error:.2e}, {} iterations",
            moment / m_max,
            report.iterations
        );
        worst = worst.max(error);
    }
    (worst, triads.director(tip[0], &state))
}

/// The end-moment cantilever along its whole path (the strip rolled into a full circle): on
/// Sze et al.'s 16 × 1 mesh and on 32 × 1, the worst error over the path falling at second
/// order, within 2 % of L on 32 × 1; the tip director back at the reference one after the
/// whole turn.
#[test]
fn cantilever_under_end_moment_rolls_into_a_full_circle() {
    let (coarse, _) = end_moment_path(16);
    let (fine, director) = end_moment_path(32);
    println!(
        "worst tip error / L: {coarse:.3e} (16 × 1), {fine:.3e} (32 × 1), ratio {:.2}",
        coarse / fine
    );
    assert!(fine < 0.02, "{fine}");
    assert!(coarse / fine > 3.0, "{coarse} vs {fine}");
    assert!(
        (director - Vector3::z()).norm() < 0.05,
        "tip director {director:?}"
    );
}

/// The neo-Hookean law: stress and tangent are the exact derivatives of the energy density
/// (central differences at a finite strain); at small strain it is the plane-stress law with
/// E = 3μ, ν = 0.5.
#[test]
fn neo_hookean_law_is_exact_and_reduces_to_plane_stress() {
    let mu = 16.0e3;
    let law = ShellLaw::NeoHookean { shear_modulus: mu };
    let m = ShellMaterial {
        young_modulus: 3.0 * mu,
        poisson_ratio: 0.5,
        shear_correction: 5.0 / 6.0,
    };
    let eps = SMatrix::<f64, 5, 1>::from_column_slice(&[0.4, -0.15, 0.3, 0.05, -0.08]);
    let (_, sigma, d) = law.evaluate(&m, &eps);
    let h = 1e-6;
    let (mut serr, mut derr) = (0.0_f64, 0.0_f64);
    for k in 0..5 {
        let (mut plus, mut minus) = (eps, eps);
        plus[k] += h;
        minus[k] -= h;
        let (wp, sp, _) = law.evaluate(&m, &plus);
        let (wm, sm, _) = law.evaluate(&m, &minus);
        serr = serr.max(((wp - wm) / (2.0 * h) - sigma[k]).abs());
        derr = derr.max(((sp - sm) / (2.0 * h) - d.column(k)).abs().max());
    }
    println!(
        "neo-Hookean law: stress error {:.1e}, tangent error {:.1e}",
        serr / mu,
        derr / mu
    );
    assert!(serr < 1e-8 * mu && derr < 1e-8 * mu);
    assert!((d - d.transpose()).abs().max() < 1e-12 * mu);
    let (_, _, d0) = law.evaluate(&m, &SMatrix::<f64, 5, 1>::zeros());
    assert!(
        (d0 - m.d_matrix()).abs().max() < 1e-12 * mu,
        "{d0} vs {}",
        m.d_matrix()
    );
    // det C ≤ 0: undefined, NaN.
    let folded = SMatrix::<f64, 5, 1>::from_column_slice(&[-0.6, 0.0, 0.0, 0.0, 0.0]);
    assert!(law.evaluate(&m, &folded).0.is_nan());
}

/// The neo-Hookean element: force and tangent exact (finite differences) at a large random
/// state; at rest its tangent is the linear element's with E = 3μ, ν = 0.5.
#[test]
fn neo_hookean_element_tangent_matches_finite_differences() {
    let mut s = patch();
    s.set_neo_hookean(1.0e5).unwrap();
    for element in 0..s.n_elements() {
        let g = s.geometry(element);
        let triads = s.element_nodes(element).map(|n| s.triad(n));
        let (_, _, k) = element_response_with_law(
            &g,
            &triads,
            s.material(),
            &s.law(),
            &[0.0; ELEMENT_DOFS],
            true,
        );
        let linear = g.stiffness(s.material());
        assert!((k - linear).abs().max() < 1e-10 * linear.abs().max());
    }
    let triads = NodalTriads::reference(&s);
    let kernel = NonlinearShellKernel {
        structure: &s,
        triads: &triads,
    };
    let n = NODE_DOFS * s.n_nodes();
    let noise = pseudo_random(n, 13);
    let state: Vec<f64> = (0..n)
        .map(|i| if i % NODE_DOFS < 3 { 0.1 } else { 1.0 } * noise[i])
        .collect();
    let classes: Vec<usize> = (0..n).map(|i| usize::from(i % NODE_DOFS >= 3)).collect();
    let check = check_kernels(&[&kernel], &state, &vec![1e-6; n], &classes, true);
    println!("neo-Hookean element: {check:?}");
    assert!(
        check.force_error < 1e-7 && check.tangent_error < 1e-7,
        "{check:?}"
    );
}

/// A neo-Hookean strip (4 × 1 elements, L = 4, b = 1, h = 0.1, μ = 16 kPa) stretched by an end
/// force to λ = 2 in ten increments of the nominal force `F = μ (λ − λ⁻²) b h` of uniaxial
/// plane stress with free lateral edges: tip displacement `(λ − 1) L` and width `b λ^(−1/2)`
/// at every increment (the state is uniform, so the element is exact).
#[test]
fn neo_hookean_strip_follows_uniaxial_tension() {
    let (length, width, t, mu) = (4.0, 1.0, 0.1, 16.0e3);
    // The strip's mesh without its clamp: only the axial translations (and one lateral) held
    // at the root; a membrane problem: no deflection, no rotation anywhere.
    let base = strip(length, width, t, 3.0 * mu, 4);
    let nodes: Vec<[f64; 3]> = (0..base.n_nodes()).map(|a| base.node(a)).collect();
    let quads: Vec<[usize; 4]> = (0..base.n_elements())
        .map(|e| base.element_nodes(e))
        .collect();
    let normals = vec![[0.0, 0.0, 1.0]; nodes.len()];
    let mut s = ShellStructure::try_new(
        &nodes,
        &normals,
        &quads,
        t,
        *base.material(),
        [1.0, 0.0, 0.0],
    )
    .unwrap();
    s.set_neo_hookean(mu).unwrap();
    for node in 0..s.n_nodes() {
        s.fix_translation(node, 2);
        s.fix_rotation_about(node, [1.0, 0.0, 0.0]).unwrap();
        s.fix_rotation_about(node, [0.0, 1.0, 0.0]).unwrap();
    }
    s.fix_translation(0, 0);
    s.fix_translation(1, 0);
    s.fix_translation(0, 1);
    let mut newton = ShellNewton::default();
    let mut triads = NodalTriads::reference(&s);
    let n_dofs = NODE_DOFS * s.n_nodes();
    let mut state = vec![0.0; n_dofs];
    let mut worst = 0.0_f64;
    for step in 1..=10 {
        let lambda = 1.0 + 0.1 * step as f64;
        let force = mu * (lambda - lambda.powi(-2)) * width * t;
        let mut load = vec![0.0; n_dofs];
        for node in [8, 9] {
            load[NODE_DOFS * node] = 0.5 * force;
        }
        newton
            .solve(&s, &mut triads, &load, None, &mut state)
            .unwrap_or_else(|e| panic!("λ = {lambda}: {e}"));
        let stretch = 1.0 + state[NODE_DOFS * 8] / length;
        let lateral = 1.0 + (state[NODE_DOFS * 9 + 1] - state[NODE_DOFS * 8 + 1]) / width;
        let errors = (
            (stretch / lambda - 1.0).abs(),
            (lateral * lambda.sqrt() - 1.0).abs(),
        );
        println!(
            "λ = {lambda:.1}: stretch {stretch:.6}, width ratio {lateral:.6}, errors {:.1e} {:.1e}",
            errors.0, errors.1
        );
        worst = worst.max(errors.0).max(errors.1);
    }
    assert!(worst < 1e-6, "{worst}");
}

/// The Gauss-Legendre rule of the thickness integration: n points integrate x^k exactly for
/// k ≤ 2n − 1 (and not x^{2n}), and reproduce the two-point rule ±1/√3.
#[test]
fn gauss_legendre_rules_integrate_their_polynomial_degree() {
    use crate::common::gauss_legendre;
    for n in 1..=16 {
        let rule = gauss_legendre(n);
        for k in 0..=2 * n {
            let exact = if k % 2 == 0 {
                2.0 / (k as f64 + 1.0)
            } else {
                0.0
            };
            let sum: f64 = rule.iter().map(|&(x, w)| w * x.powi(k as i32)).sum();
            if k < 2 * n {
                assert!(
                    (sum - exact).abs() < 1e-13,
                    "n = {n}, x^{k}: {sum} vs {exact}"
                );
            } else if n <= 8 {
                // The error of x^{2n} falls fast with n; up to 8 points it is far above round-off.
                assert!(
                    (sum - exact).abs() > 1e-12,
                    "n = {n} is exact beyond its degree"
                );
            }
        }
    }
    let two = gauss_legendre(2);
    let g = 1.0 / 3.0_f64.sqrt();
    assert!(two
        .iter()
        .all(|&(x, w)| (x.abs() - g).abs() < 1e-15 && (w - 1.0).abs() < 1e-15));
}
