//! Linear compliance of a closed thin sphere under internal pressure against the membrane
//! closed form `dV/dp = 2π R⁴ (1 − ν) / (E h)` (uniform expansion `w = p R² (1 − ν)/(2 E h)`,
//! no bending), on the capsule mesh with no cylinder and no opening, a quarter with its
//! symmetry planes and the equator plane. The pressure load is `f = p ∂V/∂x` of the enclosed
//! volume (`volume.rs`) and the volume change `ΔV = ∂V/∂x · u`.

use super::volume::{enclosed_volume, enclosed_volume_gradient};
use super::*;
use crate::linalg::SparseCholesky;
use softjet_mesh::capsule::{capsule_mesh, CapsuleParams, Sector};

/// The closed sphere of radius `r` (thickness `h`, material `e`, `nu`) as a quarter of the
/// capsule mesh at `refinement`, fixed on its two symmetry planes and the equator plane.
pub(super) fn sphere_quarter(
    r: f64,
    h: f64,
    e: f64,
    nu: f64,
    refinement: usize,
) -> (softjet_mesh::capsule::CapsuleMesh, ShellStructure) {
    let mesh = capsule_mesh(&CapsuleParams {
        mid_radius: r,
        cylinder_length: 0.0,
        nozzle_radius: 0.0,
        cable_section_x: 0.0,
        n_cables: 4,
        refinement,
        sector: Sector::Quarter,
    })
    .unwrap();
    let material = ShellMaterial {
        young_modulus: e,
        poisson_ratio: nu,
        shear_correction: 5.0 / 6.0,
    };
    let mut s = ShellStructure::try_new(
        &mesh.nodes,
        &mesh.normals,
        &mesh.quads,
        h,
        material,
        [1.0, 0.0, 0.0],
    )
    .unwrap();
    for plane in &mesh.symmetry_planes {
        for &node in &plane.nodes {
            s.fix_symmetry(node, plane.normal()).unwrap();
        }
    }
    for node in 0..mesh.n_nodes() {
        if mesh.nodes[node][0].abs() < 1e-12 {
            s.fix_symmetry(node, [1.0, 0.0, 0.0]).unwrap();
        }
    }
    (mesh, s)
}

fn sphere_compliance(refinement: usize) -> (f64, f64) {
    let (r, h, e, nu) = (1.0, 0.01, 1.0e6, 0.3);
    let (mesh, s) = sphere_quarter(r, h, e, nu, refinement);
    // The quarter's volume: the symmetry planes pass through the origin, so its cone volume is
    // a quarter of the sphere's.
    let volume = enclosed_volume(&mesh.nodes, &mesh.quads);
    let grad = enclosed_volume_gradient(&mesh.nodes, &mesh.quads);
    let u = s
        .solve_linear(&grad, &mut SparseCholesky::default())
        .unwrap();
    let dv: f64 = (0..mesh.n_nodes())
        .map(|n| (0..3).map(|k| grad[n][k] * u[n][k]).sum::<f64>())
        .sum();
    let exact = 2.0 * std::f64::consts::PI * r.powi(4) * (1.0 - nu) / (e * h);
    (
        4.0 * dv / exact,
        4.0 * volume / (4.0 / 3.0 * std::f64::consts::PI * r.powi(3)),
    )
}

#[test]
fn closed_sphere_compliance_matches_membrane_theory() {
    let results: Vec<(f64, f64)> = [2, 4, 8].iter().map(|&n| sphere_compliance(n)).collect();
    println!("sphere (compliance / membrane, volume / exact) for n = 2, 4, 8: {results:?}");
    let (compliance, volume) = results[2];
    assert!((compliance - 1.0).abs() < 0.01, "{results:?}");
    assert!((volume - 1.0).abs() < 0.01, "{results:?}");
}

/// A long closed thin capsule (L_c = 10 R) under internal pressure: at the middle of the
/// cylinder the radial displacement is the membrane `w = p R² (1 − ν/2)/(E h)` (hoop stress
/// `pR/h`, axial `pR/2h`); the whole volume change against the membrane sum of the cylinder
/// (`2πRL w + πR²L ε_x`, `ε_x = pR(1 − 2ν)/(2Eh)`) and the two hemispheres (`2πR² · 2 w_s`,
/// `w_s = pR²(1 − ν)/(2Eh)`), which ignores the bending layers at the junctions.
fn long_cylinder(refinement: usize) -> (f64, f64) {
    let (r, h, e, nu, length) = (1.0, 0.01, 1.0e6, 0.3, 10.0);
    let mesh = capsule_mesh(&CapsuleParams {
        mid_radius: r,
        cylinder_length: length,
        nozzle_radius: 0.0,
        cable_section_x: 0.0,
        n_cables: 4,
        refinement,
        sector: Sector::Quarter,
    })
    .unwrap();
    let material = ShellMaterial {
        young_modulus: e,
        poisson_ratio: nu,
        shear_correction: 5.0 / 6.0,
    };
    let mut s = ShellStructure::try_new(
        &mesh.nodes,
        &mesh.normals,
        &mesh.quads,
        h,
        material,
        [1.0, 0.0, 0.0],
    )
    .unwrap();
    for plane in &mesh.symmetry_planes {
        for &node in &plane.nodes {
            s.fix_symmetry(node, plane.normal()).unwrap();
        }
    }
    for &node in &mesh.section_nodes {
        s.fix_symmetry(node, [1.0, 0.0, 0.0]).unwrap();
    }
    let grad = enclosed_volume_gradient(&mesh.nodes, &mesh.quads);
    let u = s
        .solve_linear(&grad, &mut SparseCholesky::default())
        .unwrap();
    let dv: f64 = 4.0
        * (0..mesh.n_nodes())
            .map(|n| (0..3).map(|k| grad[n][k] * u[n][k]).sum::<f64>())
            .sum::<f64>();
    let (_, node) = mesh.cable_nodes[0];
    let w_mid = u[node][1];
    let w_membrane = r * r * (1.0 - 0.5 * nu) / (e * h);
    let pi = std::f64::consts::PI;
    let eps_x = r * (1.0 - 2.0 * nu) / (2.0 * e * h);
    let w_sphere = r * r * (1.0 - nu) / (2.0 * e * h);
    let dv_membrane = 2.0 * pi * r * length * w_membrane
        + pi * r * r * length * eps_x
        + 4.0 * pi * r * r * w_sphere;
    (w_mid / w_membrane, dv / dv_membrane)
}

#[test]
fn long_closed_cylinder_compliance_matches_membrane_theory() {
    let results: Vec<(f64, f64)> = [2, 4].iter().map(|&n| long_cylinder(n)).collect();
    println!("long capsule (w_mid / membrane, dV/dp / membrane) for n = 2, 4: {results:?}");
    let (w, dv) = results[1];
    assert!((w - 1.0).abs() < 0.01, "{results:?}");
    assert!((dv - 1.0).abs() < 0.01, "{results:?}");
}
