//! Unit tests of the MITC4 element: rigid-body modes, the count of zero-energy modes, and a
//! cantilever against beam theory.

use super::*;
use crate::linalg::SparseCholesky;
use nalgebra::{DMatrix, Vector3};

fn material(nu: f64) -> ShellMaterial {
    ShellMaterial {
        young_modulus: 1.0e7,
        poisson_ratio: nu,
        shear_correction: 5.0 / 6.0,
    }
}

/// One element cut from a cylinder of radius 2 about the y axis (curved, non-planar triads).
fn curved_element() -> ShellStructure {
    let r = 2.0;
    let pts = [(0.1, 0.0), (0.5, 0.05), (0.55, 0.6), (0.05, 0.45)];
    let nodes: Vec<[f64; 3]> = pts
        .iter()
        .map(|&(psi, y)| [r * f64::sin(psi), y, r * f64::cos(psi)])
        .collect();
    let normals: Vec<[f64; 3]> = pts
        .iter()
        .map(|&(psi, _)| [f64::sin(psi), 0.0, f64::cos(psi)])
        .collect();
    ShellStructure::try_new(
        &nodes,
        &normals,
        &[[0, 1, 2, 3]],
        0.1,
        material(0.3),
        [0.0, 1.0, 0.0],
    )
    .unwrap()
}

#[test]
fn rigid_body_motions_cost_no_energy() {
    let s = curved_element();
    let k = s.geometry(0).stiffness(&material(0.3));
    let scale = k.abs().max();
    let omega = Vector3::new(0.3, -0.7, 0.5);
    let shift = Vector3::new(1.0, 2.0, -0.5);
    let mut u = nalgebra::SVector::<f64, ELEMENT_DOFS>::zeros();
    let g = s.geometry(0);
    for a in 0..4 {
        let [v1, v2, _] = s.triad([0, 1, 2, 3][a]);
        let d = shift + omega.cross(&g.x[a]);
        for k in 0..3 {
            u[NODE_DOFS * a + k] = d[k];
        }
        u[NODE_DOFS * a + 3] = omega.dot(&v1);
        u[NODE_DOFS * a + 4] = omega.dot(&v2);
    }
    let f = k * u;
    assert!(
        f.abs().max() < 1e-9 * scale * u.abs().max(),
        "{}",
        f.abs().max() / scale
    );
    // K is symmetric.
    assert!((k - k.transpose()).abs().max() < 1e-12 * scale);
}

#[test]
fn exactly_six_zero_energy_modes() {
    let s = curved_element();
    let k = s.geometry(0).stiffness(&material(0.3));
    let eig = DMatrix::from_iterator(20, 20, k.iter().cloned())
        .symmetric_eigen()
        .eigenvalues;
    let max = eig.abs().max();
    let zeros = eig.iter().filter(|l| l.abs() < 1e-9 * max).count();
    assert_eq!(zeros, 6, "eigenvalues {eig:?}");
    assert!(eig.min() > -1e-9 * max);
}

#[test]
fn thin_cantilever_matches_beam_theory_without_shear_locking() {
    // Strip L × b × t in the xy plane, clamped at x = 0, end shear P along z.
    let (length, width, t, p) = (1.0, 0.1, 0.001, 1e-3);
    let m = material(0.0);
    let mut errors = Vec::new();
    for n in [4, 8, 16] {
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
        let mut s =
            ShellStructure::try_new(&nodes, &normals, &quads, t, m, [1.0, 0.0, 0.0]).unwrap();
        for node in [0, 1] {
            for c in 0..3 {
                s.fix_translation(node, c);
            }
            s.fix_rotation_about(node, [1.0, 0.0, 0.0]).unwrap();
            s.fix_rotation_about(node, [0.0, 1.0, 0.0]).unwrap();
        }
        let mut f = vec![[0.0; 3]; nodes.len()];
        f[2 * n][2] = 0.5 * p;
        f[2 * n + 1][2] = 0.5 * p;
        let u = s.solve_linear(&f, &mut SparseCholesky::default()).unwrap();
        let e = m.young_modulus;
        let inertia = width * t.powi(3) / 12.0;
        let shear = p * length / (m.shear_correction * 0.5 * e * width * t);
        let exact = p * length.powi(3) / (3.0 * e * inertia) + shear;
        errors.push((u[2 * n][2] / exact - 1.0).abs());
    }
    println!("cantilever relative errors {errors:?}");
    // L/t = 1000: a locking element would be stiff by orders of magnitude.
    assert!(errors[2] < 5e-3, "{errors:?}");
    assert!(errors[2] < errors[0]);
}

#[test]
fn bad_structures_are_typed_errors() {
    let nodes = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ];
    let normals = [[0.0, 0.0, 1.0]; 4];
    let m = material(0.3);
    let make = |t: f64, q: [usize; 4]| {
        ShellStructure::try_new(&nodes, &normals, &[q], t, m, [1.0, 0.0, 0.0])
    };
    assert_eq!(
        make(0.0, [0, 1, 2, 3]).unwrap_err(),
        ShellError::BadThickness(0.0)
    );
    assert!(matches!(
        make(0.1, [0, 3, 2, 1]),
        Err(ShellError::InvertedElement { .. })
    ));
    assert!(matches!(
        make(0.1, [0, 1, 2, 4]),
        Err(ShellError::BadConnectivity { node: 4, .. })
    ));
    // Unconstrained: not positive definite, a typed error, no panic.
    let s = make(0.1, [0, 1, 2, 3]).unwrap();
    assert!(matches!(
        s.solve_linear(&[[0.0; 3]; 4], &mut SparseCholesky::default()),
        Err(ShellError::Solve(_))
    ));
}
