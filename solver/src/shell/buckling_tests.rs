//! The nonlinear pressure path against closed forms: a thin sphere's compliance (Lamé's thick
//! sphere, exact elasticity) and the suction buckling of a long cylinder (the ring limit of von
//! Mises' formula, `p_cr = 3D/R³`), with the follower pressure on the capped inner surface.

use super::cap::OpeningCap;
use super::compliance::{chamber_volume, PressurePath};
use super::*;
use softjet_mesh::capsule::{capsule_mesh, CapsuleParams, Sector};

/// A quarter of a cylinder of mid-radius `r`, `n_phi` elements over 90° and `n_x` over the
/// length `length` from x = 0, between mirror planes at both ends (an infinitely long tube:
/// the ring's plane strain), with the cap of the end x = length.
fn quarter_tube(
    r: f64,
    h: f64,
    length: f64,
    n_phi: usize,
    n_x: usize,
    material: ShellMaterial,
) -> (ShellStructure, OpeningCap) {
    let mut nodes = Vec::new();
    let mut normals = Vec::new();
    let id = |i: usize, j: usize| i * (n_phi + 1) + j;
    for i in 0..=n_x {
        for j in 0..=n_phi {
            let phi = 0.5 * std::f64::consts::PI * j as f64 / n_phi as f64;
            let x = length * i as f64 / n_x as f64;
            nodes.push([x, r * phi.cos(), r * phi.sin()]);
            normals.push([0.0, phi.cos(), phi.sin()]);
        }
    }
    let mut quads = Vec::new();
    for i in 0..n_x {
        for j in 0..n_phi {
            quads.push([id(i, j), id(i, j + 1), id(i + 1, j + 1), id(i + 1, j)]);
        }
    }
    let mut s =
        ShellStructure::try_new(&nodes, &normals, &quads, h, material, [1.0, 0.0, 0.0]).unwrap();
    for i in 0..=n_x {
        s.fix_symmetry(id(i, 0), [0.0, 0.0, 1.0]).unwrap();
        s.fix_symmetry(id(i, n_phi), [0.0, 1.0, 0.0]).unwrap();
    }
    for j in 0..=n_phi {
        s.fix_symmetry(id(0, j), [1.0, 0.0, 0.0]).unwrap();
        s.fix_symmetry(id(n_x, j), [1.0, 0.0, 0.0]).unwrap();
    }
    let end: Vec<usize> = (0..=n_phi).map(|j| id(n_x, j)).collect();
    let cap = OpeningCap::try_new(&end, false, &quads).unwrap();
    (s, cap)
}

/// Suction buckling of a long thin tube (R = 1, h = 0.02, E = 1e6, ν = 0.3): the first loss of
/// positive definiteness along the fundamental path against the ring limit of von Mises'
/// formula for a long cylinder under a follower pressure, `p_cr = 3D/R³ = E h³/(4(1 − ν²)R³)`
/// (Windenburg & Trilling 1934's long-tube limit), within 5 %; converging in the mesh.
#[test]
fn long_tube_buckles_under_suction_at_the_ring_limit() {
    let (r, h, e, nu) = (1.0_f64, 0.02_f64, 1.0e6, 0.3);
    let material = ShellMaterial {
        young_modulus: e,
        poisson_ratio: nu,
        shear_correction: 5.0 / 6.0,
    };
    let exact = e * h.powi(3) / (4.0 * (1.0 - nu * nu) * r.powi(3));
    let mut ratios = Vec::new();
    for n_phi in [8, 16, 32] {
        let (s, cap) = quarter_tube(r, h, 0.1, n_phi, 1, material);
        let mut path = PressurePath::new(&s, Some(&cap));
        let critical = path
            .critical_pressure(-0.1 * exact, 30, 1e-4)
            .unwrap()
            .expect("the tube buckles before 3 p_cr");
        // The fundamental path: the volume falls as the hoop compression grows.
        let volumes: Vec<f64> = critical.path.iter().map(|p| p.volume).collect();
        assert!(volumes.windows(2).all(|v| v[1] < v[0]), "{volumes:?}");
        ratios.push(critical.pressure / -exact);
    }
    println!("tube p_cr / (3D/R³) for 8, 16, 32 elements per quarter: {ratios:?}");
    assert!((ratios[2] - 1.0).abs() < 0.05, "{ratios:?}");
    assert!((ratios[2] - ratios[1]).abs() < (ratios[1] - ratios[0]).abs() + 1e-3);
}

/// A closed thin sphere (R = 1, h = 0.01, ν = 0.3) under internal pressure along the nonlinear
/// path, quarter of the n = 8 capsule mesh with L_c = 0: `dV/dp` of the inner volume (secant
/// over ±10 Pa) against the membrane closed form of this shell with the load on the inner
/// surface, `4π a² w`, `w = p a² (1 − ν)/(2 E h)` at the inner radius `a = R − h/2` (director
/// inextensible), within 1 %; the second-order part of the path is small. Lamé's exact thick
/// sphere, `u(a) = p a [(1 − 2ν) a³ + (1 + ν) b³/2] / (E (b³ − a³))`, differs from the shell
/// theory by O(h/R) (−0.86 % at h/R = 0.01 for ν = 0.3): printed, not asserted.
#[test]
fn closed_sphere_compliance_along_the_nonlinear_path() {
    let (r, h, e, nu): (f64, f64, f64, f64) = (1.0, 0.01, 1.0e6, 0.3);
    let (_, s) = super::compliance_tests::sphere_quarter(r, h, e, nu, 8);
    let mut path = PressurePath::new(&s, None);
    let reference = path.reference();
    let v0 = chamber_volume(&s, &reference.triads, None, &reference.state).unwrap();
    let dp = 10.0;
    let mut plus = path.reference();
    let vp = path.solve(&mut plus, dp).unwrap().volume;
    let mut minus = path.reference();
    let vm = path.solve(&mut minus, -dp).unwrap().volume;
    let compliance = 4.0 * (vp - vm) / (2.0 * dp);
    let pi = std::f64::consts::PI;
    let (a, b) = (r - 0.5 * h, r + 0.5 * h);
    let membrane = 4.0 * pi * a * a * a * a * (1.0 - nu) / (2.0 * e * h);
    let u = a * ((1.0 - 2.0 * nu) * a.powi(3) + 0.5 * (1.0 + nu) * b.powi(3))
        / (e * (b.powi(3) - a.powi(3)));
    let lame = 4.0 * pi * a * a * u;
    let asymmetry = ((vp - v0) + (vm - v0)) / (vp - vm);
    println!(
        "sphere n = 8: dV/dp = {compliance:.5e}, / membrane {:.5}, / Lamé {:.5}, second-order part {asymmetry:.1e}",
        compliance / membrane,
        compliance / lame
    );
    assert!((compliance / membrane - 1.0).abs() < 0.01);
    assert!(asymmetry.abs() < 1e-2);
}

/// The driver's rayon element evaluation gives the serial solve bitwise (the assembler sums in
/// element order either way): a capped capsule quarter (n = 4) under 50 Pa.
#[test]
fn parallel_and_serial_solves_agree_bitwise() {
    let mesh = capsule_mesh(&CapsuleParams {
        mid_radius: 1.0,
        cylinder_length: 2.0,
        nozzle_radius: 0.4,
        cable_section_x: 0.0,
        n_cables: 4,
        refinement: 4,
        sector: Sector::Quarter,
    })
    .unwrap();
    let material = ShellMaterial {
        young_modulus: 1.0e6,
        poisson_ratio: 0.5,
        shear_correction: 5.0 / 6.0,
    };
    let mut s = ShellStructure::try_new(
        &mesh.nodes,
        &mesh.normals,
        &mesh.quads,
        0.05,
        material,
        [1.0, 0.0, 0.0],
    )
    .unwrap();
    s.set_neo_hookean(1.0e4).unwrap();
    for plane in &mesh.symmetry_planes {
        for &node in &plane.nodes {
            s.fix_symmetry(node, plane.normal()).unwrap();
        }
    }
    for &node in &mesh.nozzle_nodes {
        s.clamp(node);
    }
    let cap = OpeningCap::try_new(&mesh.nozzle_nodes, false, &mesh.quads).unwrap();
    assert!(mesh.n_elements() >= 128, "{} elements", mesh.n_elements());
    let mut results = Vec::new();
    for parallel in [false, true] {
        let mut path = PressurePath::new(&s, Some(&cap));
        path.newton.parallel = parallel;
        let mut state = path.reference();
        let point = path.solve(&mut state, 50.0).unwrap();
        results.push((point, state.state));
    }
    assert_eq!(results[0].0, results[1].0);
    assert!(results[0].1 == results[1].1, "states differ");
    assert!(results[0].0.volume > 0.0 && results[0].0.iterations > 1);
}
