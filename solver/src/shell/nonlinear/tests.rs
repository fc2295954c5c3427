//! The nonlinear element: linear limit, exact tangent (finite differences, per class), rigid
//! rotations free of strain, and the cantilever under end moment against the elastica.

use super::*;
use crate::assembly::testing::check_kernels;
use crate::assembly::{assemble_dense_tangent, assemble_residual_into, total_energy};
use nalgebra::{DMatrix, DVector, Rotation3};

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
        let (energy, force, k) = element_response(&g, s.material(), &[0.0; ELEMENT_DOFS], true);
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
    let kernel = NonlinearShellKernel { structure: &s };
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

#[test]
fn a_finite_rigid_rotation_costs_no_energy() {
    let s = patch();
    let kernel = NonlinearShellKernel { structure: &s };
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

/// Newton on the free unknowns of `s` for `force(state) = load`, dense LU, from `state`;
/// the number of iterations, `None` if 30 do not bring the residual below 1e-8 of the load.
fn newton(
    s: &ShellStructure,
    kernel: &NonlinearShellKernel,
    load: &[f64],
    state: &mut [f64],
) -> Option<usize> {
    let free: Vec<usize> = (0..state.len()).filter(|&i| !s.fixed()[i]).collect();
    let load_norm = load.iter().map(|f| f * f).sum::<f64>().sqrt();
    for iteration in 0..30 {
        let mut r = vec![0.0; state.len()];
        assemble_residual_into(&[kernel], state, &mut r).unwrap();
        let residual = DVector::from_iterator(free.len(), free.iter().map(|&i| r[i] - load[i]));
        if std::env::var("SHELL_NEWTON_TRACE").is_ok() {
            eprintln!(
                "iteration {iteration}: residual {:e}",
                residual.norm() / load_norm
            );
        }
        // The round-off floor of the stiff membrane forces is about 2e-9 of the load here.
        if residual.norm() < 1e-8 * load_norm {
            return Some(iteration);
        }
        let k = assemble_dense_tangent(&[kernel], state).unwrap();
        let kf = DMatrix::from_fn(free.len(), free.len(), |a, b| k[(free[a], free[b])]);
        let delta = kf.lu().solve(&(-residual))?;
        for (a, &i) in free.iter().enumerate() {
            state[i] += delta[a];
        }
    }
    None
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
    let kernel = NonlinearShellKernel { structure: &s };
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
        newton(&s, &kernel, &load, &mut state)
            .unwrap_or_else(|| panic!("P = {p}: Newton did not converge"));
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

/// Cantilever strip under end moment (Sze, Liu & Lo 2004 §3.2: L = 12, b = 1, t = 0.1,
/// E = 1.2e6, ν = 0, 16 × 1 elements), Newton on the free unknowns with a dense solve; tip
/// displacements against the elastica `u = L(sin φ/φ − 1)`, `w = L(1 − cos φ)/φ`,
/// `φ = ML/EI`, for tip rotations up to 0.9π (below the parametrisation's limit π).
#[test]
fn cantilever_under_end_moment_follows_the_elastica() {
    let (length, width, t, e) = (12.0, 1.0, 0.1, 1.2e6);
    let n = 16;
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
    let ei = e * width * t.powi(3) / 12.0;
    let m_max = 2.0 * std::f64::consts::PI * ei / length;
    let kernel = NonlinearShellKernel { structure: &s };
    let n_dofs = NODE_DOFS * s.n_nodes();
    // V_1 = e_x × e_z = −e_y: a rotation +ψ about e_y is α = −ψ, so the moment's load on α is −M.
    let tip = [2 * n, 2 * n + 1];
    let mut state = vec![0.0; n_dofs];
    let mut worst = 0.0_f64;
    for step in 1..=9 {
        let moment = 0.05 * step as f64 * m_max;
        let mut load = vec![0.0; n_dofs];
        for &node in &tip {
            load[NODE_DOFS * node + 3] = -0.5 * moment;
        }
        newton(&s, &kernel, &load, &mut state)
            .unwrap_or_else(|| panic!("step {step}: Newton did not converge"));
        let phi = moment * length / ei;
        let (u_exact, w_exact) = (
            length * (phi.sin() / phi - 1.0),
            length * (1.0 - phi.cos()) / phi,
        );
        let u_tip = state[NODE_DOFS * tip[0]];
        let w_tip = -state[NODE_DOFS * tip[0] + 2];
        let error = ((u_tip - u_exact).abs().max((w_tip - w_exact).abs())) / length;
        println!(
            "M/Mmax = {:.2}: u = {u_tip:.5} ({u_exact:.5}), w = {w_tip:.5} ({w_exact:.5}), error/L {error:.2e}",
            moment / m_max
        );
        worst = worst.max(error);
    }
    assert!(worst < 0.02, "{worst}");
}
