//! The opening's cap: exact derivatives (finite differences), the closed form of a capped
//! capsule, rigid-motion invariance of the closed surface, a quarter as a quarter of the whole,
//! and the pressure kernels' tangent on the capped capsule.

use super::*;
use crate::assembly::testing::check_kernels;
use crate::assembly::total_energy;
use crate::shell::pressure::PressureKernel;
use crate::shell::volume::element_volume;
use crate::shell::ShellMaterial;
use nalgebra::Rotation3;
use softjet_mesh::capsule::{capsule_mesh, CapsuleMesh, CapsuleParams, Sector};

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

fn capsule(refinement: usize, sector: Sector) -> CapsuleMesh {
    capsule_mesh(&CapsuleParams {
        mid_radius: 1.0,
        cylinder_length: 2.0,
        nozzle_radius: 0.4,
        cable_section_x: 0.0,
        n_cables: 4,
        refinement,
        sector,
    })
    .unwrap()
}

fn cap_of(mesh: &CapsuleMesh) -> OpeningCap {
    OpeningCap::try_new(
        &mesh.nozzle_nodes,
        mesh.symmetry_planes.is_empty(),
        &mesh.quads,
    )
    .unwrap()
}

/// Element volumes plus the cap, at node positions `x`.
fn capped_volume(mesh: &CapsuleMesh, cap: &OpeningCap, x: &[Vector3<f64>]) -> f64 {
    let elements: f64 = mesh
        .quads
        .iter()
        .map(|q| element_volume(&q.map(|n| x[n])))
        .sum();
    let y: Vec<Vector3<f64>> = cap.nodes().iter().map(|&n| x[n]).collect();
    elements + cap.volume(&y)
}

#[test]
fn cap_gradient_and_hessian_match_finite_differences() {
    for (closed, seed) in [(true, 3), (false, 8)] {
        let m = 7;
        let nodes: Vec<usize> = (0..m).collect();
        // A wavy loop (arc or whole), as a strip of quads along it for the edge orientation.
        let quads: Vec<[usize; 4]> = (0..if closed { m } else { m - 1 })
            .map(|k| [(k + 1) % m, k, 100 + k, 101 + k])
            .collect();
        let cap = OpeningCap::try_new(&nodes, closed, &quads).unwrap();
        let noise = pseudo_random(3 * m, seed);
        let span = if closed {
            2.0 * std::f64::consts::PI
        } else {
            1.2
        };
        let y: Vec<Vector3<f64>> = (0..m)
            .map(|k| {
                let phi = span * k as f64 / m as f64;
                Vector3::new(
                    -1.3 + 0.1 * noise[3 * k],
                    (0.8 + 0.1 * noise[3 * k + 1]) * phi.cos(),
                    (0.8 + 0.1 * noise[3 * k + 2]) * phi.sin(),
                )
            })
            .collect();
        let g = cap.gradient(&y);
        let h = cap.hessian(&y);
        assert!((&h - h.transpose()).abs().max() < 1e-15);
        let step = 1e-6;
        let (mut gerr, mut herr) = (0.0_f64, 0.0_f64);
        for j in 0..3 * m {
            let (mut plus, mut minus) = (y.clone(), y.clone());
            plus[j / 3][j % 3] += step;
            minus[j / 3][j % 3] -= step;
            let fd = (cap.volume(&plus) - cap.volume(&minus)) / (2.0 * step);
            gerr = gerr.max((fd - g[j / 3][j % 3]).abs());
            let (gp, gm) = (cap.gradient(&plus), cap.gradient(&minus));
            for i in 0..3 * m {
                let fd = (gp[i / 3][i % 3] - gm[i / 3][i % 3]) / (2.0 * step);
                herr = herr.max((fd - h[(i, j)]).abs());
            }
        }
        let gs = g.iter().fold(0.0_f64, |s, v| s.max(v.abs().max()));
        let hs = h.abs().max();
        println!(
            "closed {closed}: gradient {:.1e}, Hessian {:.1e}",
            gerr / gs,
            herr / hs
        );
        assert!(gerr < 1e-9 * gs && herr < 1e-8 * hs);
    }
}

/// The capped mid-surface of a capsule (R = 1, L_c = 2, opening r_n = 0.4) against
/// `π R² L_c + 4/3 π R³ − π a² (3R − a)/3`, `a = R (1 − cos θ_h)` (the spherical cap cut off
/// by the opening's plane), converging at second order; the quarter is a quarter of the whole.
#[test]
fn capped_capsule_volume_converges_to_the_closed_form() {
    let pi = std::f64::consts::PI;
    let (r, lc, rn) = (1.0_f64, 2.0, 0.4_f64);
    let a = r * (1.0 - (1.0 - (rn / r).powi(2)).sqrt());
    let exact = pi * r * r * lc + 4.0 / 3.0 * pi * r.powi(3) - pi * a * a * (3.0 * r - a) / 3.0;
    let mut errors = Vec::new();
    for n in [2, 4, 8] {
        let full = capsule(n, Sector::Full);
        let x: Vec<Vector3<f64>> = full.nodes.iter().map(|p| Vector3::from(*p)).collect();
        let v = capped_volume(&full, &cap_of(&full), &x);
        let quarter = capsule(n, Sector::Quarter);
        let xq: Vec<Vector3<f64>> = quarter.nodes.iter().map(|p| Vector3::from(*p)).collect();
        let vq = 4.0 * capped_volume(&quarter, &cap_of(&quarter), &xq);
        assert!((vq - v).abs() < 1e-12 * v, "quarter {vq} vs full {v}");
        errors.push((v / exact - 1.0).abs());
    }
    let orders: Vec<f64> = errors.windows(2).map(|e| (e[0] / e[1]).log2()).collect();
    println!("capped capsule: errors {errors:?}, orders {orders:?}");
    assert!(errors[2] < 2e-3, "{errors:?}");
    assert!(orders.iter().all(|&p| p > 1.8), "{orders:?}");
}

#[test]
fn a_rigid_motion_of_the_capped_surface_keeps_its_volume() {
    let mesh = capsule(2, Sector::Full);
    let cap = cap_of(&mesh);
    let x: Vec<Vector3<f64>> = mesh.nodes.iter().map(|p| Vector3::from(*p)).collect();
    let v0 = capped_volume(&mesh, &cap, &x);
    let rotation = Rotation3::from_scaled_axis(Vector3::new(0.4, -1.1, 0.7));
    let shift = Vector3::new(0.3, -2.0, 1.5);
    let moved: Vec<Vector3<f64>> = x.iter().map(|p| rotation * p + shift).collect();
    let v1 = capped_volume(&mesh, &cap, &moved);
    assert!((v1 - v0).abs() < 1e-13 * v0, "{v1} vs {v0}");
    // Without the cap a translation changes the cone volume (the opening is not closed).
    let shifted: Vec<Vector3<f64>> = x.iter().map(|p| p + shift).collect();
    let open = |x: &[Vector3<f64>]| -> f64 {
        mesh.quads
            .iter()
            .map(|q| element_volume(&q.map(|n| x[n])))
            .sum()
    };
    assert!((open(&shifted) - open(&x)).abs() > 1e-3 * v0);
}

/// The follower pressure on the elements and the cap of a deformed, rotated capsule quarter:
/// force and tangent are the exact derivatives of `−p V`.
#[test]
fn capped_pressure_tangent_matches_finite_differences() {
    let mesh = capsule(1, Sector::Quarter);
    let material = ShellMaterial {
        young_modulus: 1.0e6,
        poisson_ratio: 0.3,
        shear_correction: 5.0 / 6.0,
    };
    let s = ShellStructure::try_new(
        &mesh.nodes,
        &mesh.normals,
        &mesh.quads,
        0.1,
        material,
        [1.0, 0.0, 0.0],
    )
    .unwrap();
    let cap = cap_of(&mesh);
    let n = NODE_DOFS * s.n_nodes();
    let noise = pseudo_random(n, 21);
    let mut state: Vec<f64> = (0..n)
        .map(|i| if i % NODE_DOFS < 3 { 0.05 } else { 1.0 } * noise[i])
        .collect();
    let mut triads = NodalTriads::reference(&s);
    triads.update(&mut state);
    let noise = pseudo_random(n, 22);
    let state: Vec<f64> = (0..n).map(|i| state[i] + 0.4 * noise[i]).collect();
    let elements = PressureKernel {
        structure: &s,
        triads: &triads,
        pressure: 1.0e3,
    };
    let capk = CapPressureKernel {
        structure: &s,
        triads: &triads,
        cap: &cap,
        pressure: 1.0e3,
    };
    let classes: Vec<usize> = (0..n).map(|i| usize::from(i % NODE_DOFS >= 3)).collect();
    let check = check_kernels(&[&elements, &capk], &state, &vec![1e-6; n], &classes, true);
    println!("capped pressure: {check:?}");
    assert!(
        check.force_error < 1e-7 && check.tangent_error < 1e-7,
        "{check:?}"
    );
    let only_cap = check_kernels(&[&capk], &state, &vec![1e-6; n], &classes, true);
    println!("cap alone: {only_cap:?}");
    assert!(only_cap.force_error < 1e-7 && only_cap.tangent_error < 1e-7);
    // At rest, −E/p is the capped inner volume: below the mid-surface's.
    let zero = vec![0.0; n];
    let reference = NodalTriads::reference(&s);
    let v_inner = -total_energy(
        &[
            &PressureKernel {
                structure: &s,
                triads: &reference,
                pressure: 1.0,
            },
            &CapPressureKernel {
                structure: &s,
                triads: &reference,
                cap: &cap,
                pressure: 1.0,
            },
        ],
        &zero,
    )
    .unwrap();
    let x: Vec<Vector3<f64>> = mesh.nodes.iter().map(|p| Vector3::from(*p)).collect();
    let v_mid = capped_volume(&mesh, &cap, &x);
    assert!(
        v_inner < v_mid && v_inner > 0.8 * v_mid,
        "{v_inner} vs {v_mid}"
    );
}
