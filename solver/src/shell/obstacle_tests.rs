//! The linear shell obstacle course (MacNeal & Harder 1985; Belytschko et al. 1985): the
//! Scordelis-Lo roof, the pinched cylinder with rigid diaphragms and the pinched hemisphere
//! with an 18° hole, on uniform N × N meshes of the symmetric part, with the convergence
//! curve. The references are the values the course uses (0.3024, 1.8248e-5, 0.094).

use super::*;
use crate::linalg::SparseCholesky;

/// A structured N_u × N_v grid on `map(u, v) -> (point, unit normal)`, `u, v ∈ [0, 1]`, node
/// `(i, j)` numbered `i (N_v + 1) + j`, quads oriented with the normal.
struct Grid {
    nodes: Vec<[f64; 3]>,
    normals: Vec<[f64; 3]>,
    quads: Vec<[usize; 4]>,
    nv: usize,
}

impl Grid {
    fn new(nu: usize, nv: usize, map: impl Fn(f64, f64) -> ([f64; 3], [f64; 3])) -> Self {
        let mut nodes = Vec::new();
        let mut normals = Vec::new();
        for i in 0..=nu {
            for j in 0..=nv {
                let (p, n) = map(i as f64 / nu as f64, j as f64 / nv as f64);
                nodes.push(p);
                normals.push(n);
            }
        }
        let id = |i: usize, j: usize| i * (nv + 1) + j;
        let mut quads = Vec::new();
        for i in 0..nu {
            for j in 0..nv {
                let mut q = [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)];
                let x = q.map(|k| nalgebra::Vector3::from(nodes[k]));
                let nq = (x[2] - x[0]).cross(&(x[3] - x[1]));
                if nq.dot(&nalgebra::Vector3::from(normals[q[0]])) < 0.0 {
                    q.swap(1, 3);
                }
                quads.push(q);
            }
        }
        Self {
            nodes,
            normals,
            quads,
            nv,
        }
    }

    fn id(&self, i: usize, j: usize) -> usize {
        i * (self.nv + 1) + j
    }
}

const X: [f64; 3] = [1.0, 0.0, 0.0];
const Y: [f64; 3] = [0.0, 1.0, 0.0];
const Z: [f64; 3] = [0.0, 0.0, 1.0];

/// Scordelis-Lo roof: R = 25, L = 50, t = 0.25, E = 4.32e8, ν = 0, self-weight 90 per unit
/// area, rigid diaphragms at the curved ends, free straight edges at ±40°. Quarter
/// `ψ ∈ [0, 40°]` (from the crown), `y ∈ [0, 25]` (from midspan); vertical deflection at the
/// middle of the free edge.
fn scordelis_lo(n: usize) -> f64 {
    let (r, half_l, t) = (25.0, 25.0, 0.25);
    let psi_max = 40f64.to_radians();
    let grid = Grid::new(n, n, |u, v| {
        let psi = psi_max * u;
        let n = [psi.sin(), 0.0, psi.cos()];
        ([r * n[0], half_l * v, r * n[2]], n)
    });
    let material = ShellMaterial {
        young_modulus: 4.32e8,
        poisson_ratio: 0.0,
        shear_correction: 5.0 / 6.0,
    };
    let mut s =
        ShellStructure::try_new(&grid.nodes, &grid.normals, &grid.quads, t, material, Y).unwrap();
    for i in 0..=n {
        // Diaphragm at y = L/2: no displacement in its plane.
        let end = grid.id(i, n);
        s.fix_translation(end, 0);
        s.fix_translation(end, 2);
        s.fix_symmetry(grid.id(i, 0), Y).unwrap();
    }
    for j in 0..=n {
        s.fix_symmetry(grid.id(0, j), X).unwrap();
    }
    let f = s.surface_load([0.0, 0.0, -90.0]);
    let u = s.solve_linear(&f, &mut SparseCholesky::default()).unwrap();
    -u[grid.id(n, 0)][2]
}

/// Pinched cylinder with rigid diaphragms: R = 300, L = 600, t = 3, E = 3e6, ν = 0.3, two
/// opposed radial loads P = 1 at midspan. Octant `ψ ∈ [0, 90°]`, `y ∈ [0, L/2]` (diaphragm at
/// y = 0, midspan at y = L/2), load P/4 at the crown of midspan; deflection under the load.
fn pinched_cylinder(n: usize) -> f64 {
    let (r, half_l, t) = (300.0, 300.0, 3.0);
    let grid = Grid::new(n, n, |u, v| {
        let psi = std::f64::consts::FRAC_PI_2 * u;
        let n = [psi.sin(), 0.0, psi.cos()];
        ([r * n[0], half_l * v, r * n[2]], n)
    });
    let material = ShellMaterial {
        young_modulus: 3.0e6,
        poisson_ratio: 0.3,
        shear_correction: 5.0 / 6.0,
    };
    let mut s =
        ShellStructure::try_new(&grid.nodes, &grid.normals, &grid.quads, t, material, Y).unwrap();
    for i in 0..=n {
        let end = grid.id(i, 0);
        s.fix_translation(end, 0);
        s.fix_translation(end, 2);
        s.fix_symmetry(grid.id(i, n), Y).unwrap();
    }
    for j in 0..=n {
        s.fix_symmetry(grid.id(0, j), X).unwrap();
        s.fix_symmetry(grid.id(n, j), Z).unwrap();
    }
    let mut f = vec![[0.0; 3]; grid.nodes.len()];
    let load = grid.id(0, n);
    f[load][2] = -0.25;
    let u = s.solve_linear(&f, &mut SparseCholesky::default()).unwrap();
    -u[load][2]
}

/// Pinched hemisphere with an 18° hole: R = 10, t = 0.04, E = 6.825e7, ν = 0.3, four radial
/// loads F = 2 alternating in sign on the equator. Quarter `φ ∈ [0, 90°]`, polar angle
/// `θ ∈ [18°, 90°]`; loads F/2 at (R, 0, 0) outward and at (0, R, 0) inward; radial
/// displacement under the load.
fn pinched_hemisphere(n: usize) -> f64 {
    let (r, t) = (10.0, 0.04);
    let theta_hole = 18f64.to_radians();
    let grid = Grid::new(n, n, |u, v| {
        let phi = std::f64::consts::FRAC_PI_2 * u;
        let theta = std::f64::consts::FRAC_PI_2 - (std::f64::consts::FRAC_PI_2 - theta_hole) * v;
        let n = [
            theta.sin() * phi.cos(),
            theta.sin() * phi.sin(),
            theta.cos(),
        ];
        (n.map(|c| r * c), n)
    });
    let material = ShellMaterial {
        young_modulus: 6.825e7,
        poisson_ratio: 0.3,
        shear_correction: 5.0 / 6.0,
    };
    let mut s =
        ShellStructure::try_new(&grid.nodes, &grid.normals, &grid.quads, t, material, Z).unwrap();
    for j in 0..=n {
        s.fix_symmetry(grid.id(0, j), Y).unwrap();
        s.fix_symmetry(grid.id(n, j), X).unwrap();
    }
    // The loads are in equilibrium; one vertical support removes the rigid translation.
    s.fix_translation(grid.id(0, 0), 2);
    let mut f = vec![[0.0; 3]; grid.nodes.len()];
    f[grid.id(0, 0)][0] = 1.0;
    f[grid.id(n, 0)][1] = -1.0;
    let u = s.solve_linear(&f, &mut SparseCholesky::default()).unwrap();
    u[grid.id(0, 0)][0]
}

fn curve(name: &str, reference: f64, meshes: &[usize], solve: fn(usize) -> f64) -> Vec<f64> {
    let ratios: Vec<f64> = meshes.iter().map(|&n| solve(n) / reference).collect();
    println!("{name}: N = {meshes:?}, w/w_ref = {ratios:.4?}");
    ratios
}

#[test]
fn scordelis_lo_roof_converges_to_0_3024() {
    let r = curve("Scordelis-Lo", 0.3024, &[4, 8, 16, 32], scordelis_lo);
    assert!((r[3] - 1.0).abs() < 0.02, "{r:?}");
    assert!((r[2] - 1.0).abs() < 0.03, "{r:?}");
}

#[test]
fn pinched_cylinder_converges_to_1_8248e_5() {
    let r = curve(
        "pinched cylinder",
        1.8248e-5,
        &[4, 8, 16, 32],
        pinched_cylinder,
    );
    // MITC4 approaches from below (stiff), monotonically.
    assert!(r.windows(2).all(|w| w[1] > w[0]), "{r:?}");
    assert!((r[3] - 1.0).abs() < 0.02, "{r:?}");
}

#[test]
fn pinched_hemisphere_converges_to_0_094() {
    let r = curve(
        "pinched hemisphere",
        0.094,
        &[4, 8, 16, 32],
        pinched_hemisphere,
    );
    assert!((r[3] - 1.0).abs() < 0.02, "{r:?}");
}
