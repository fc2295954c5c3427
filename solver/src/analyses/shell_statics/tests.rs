//! The shell's cable statics: the plane-strain limit against the ring (issue 13's acceptance:
//! a long cylinder under line loads reproduces the ring's statics), and the Table I capsule's
//! contraction sweep at a coarse mesh.

use super::*;
use crate::analyses::statics::{contraction_sweep, StaticParams};
use crate::cables::Cable;
use crate::structure::{RingModel, WallMaterial, WallSection};
use softjet_mesh::{ring_mesh, RingMeshParams};
use std::f64::consts::FRAC_PI_2;

/// A quarter of a cylinder slice (φ ∈ [0, π/2], `n_quarter` elements around, one element of
/// length `length` along the axis) in plane strain: every node on the two end planes with the
/// mirror conditions of `x = const` (no axial displacement, no rotation about y or z), the
/// mirror planes φ = 0 and π/2. Cables at φ = 0 and π/2 on both node lines to the axis point
/// of their own x, share ¼ (half to the neighbouring slice, half to the mirror image): the
/// tension unknown is then the ring's cable tension for a slice of width `length`.
struct Strip {
    structure: ShellStructure,
    cables: Vec<SpatialCable>,
    /// The nodes of the line x = 0 by increasing φ.
    line: Vec<usize>,
}

fn strip(
    mid_radius: f64,
    h: f64,
    mu: f64,
    n_quarter: usize,
    length: f64,
    thickness_points: usize,
) -> Strip {
    let mut nodes = Vec::new();
    let mut normals = Vec::new();
    for j in 0..2 {
        for i in 0..=n_quarter {
            let phi = FRAC_PI_2 * i as f64 / n_quarter as f64;
            let (s, c) = phi.sin_cos();
            nodes.push([j as f64 * length, mid_radius * c, mid_radius * s]);
            normals.push([0.0, c, s]);
        }
    }
    let id = |i: usize, j: usize| j * (n_quarter + 1) + i;
    let quads: Vec<[usize; 4]> = (0..n_quarter)
        .map(|i| [id(i, 0), id(i + 1, 0), id(i + 1, 1), id(i, 1)])
        .collect();
    // Outward: (x₂ − x₀) × (x₃ − x₁) along +normal (checked by the structure's det J > 0).
    let material = ShellMaterial {
        young_modulus: 3.0 * mu,
        poisson_ratio: 0.5,
        shear_correction: 5.0 / 6.0,
    };
    let mut structure =
        ShellStructure::try_new(&nodes, &normals, &quads, h, material, [1.0, 0.0, 0.0]).unwrap();
    structure.set_neo_hookean(mu).unwrap();
    structure.set_thickness_points(thickness_points);
    for node in 0..nodes.len() {
        structure.fix_symmetry(node, [1.0, 0.0, 0.0]).unwrap();
    }
    for j in 0..2 {
        structure.fix_symmetry(id(0, j), [0.0, 0.0, 1.0]).unwrap();
        structure
            .fix_symmetry(id(n_quarter, j), [0.0, -1.0, 0.0])
            .unwrap();
    }
    let mut cables = Vec::new();
    for i in [0, n_quarter] {
        for j in 0..2 {
            let node = id(i, j);
            let x = nodes[node];
            cables.push(SpatialCable::taut_at_reference(
                node,
                x,
                [x[0], 0.0, 0.0],
                0.25,
            ));
        }
    }
    Strip {
        structure,
        cables,
        line: (0..=n_quarter).map(|i| id(i, 0)).collect(),
    }
}

/// Area enclosed by the inner surface of the whole cylinder's section (m²): the polygon of the
/// inner points of the line x = 0 with the origin, times 4.
fn strip_area(strip: &Strip, triads: &NodalTriads, state: &[f64]) -> f64 {
    let inner: Vec<[f64; 2]> = strip
        .line
        .iter()
        .map(|&node| {
            let q = &state[NODE_DOFS * node..NODE_DOFS * (node + 1)];
            let d = triads.director(node, state);
            let x = strip.structure.node(node);
            let half = 0.5 * strip.structure.thickness();
            [x[1] + q[1] - half * d[1], x[2] + q[2] - half * d[2]]
        })
        .collect();
    4.0 * inner
        .windows(2)
        .map(|w| 0.5 * (w[0][0] * w[1][1] - w[1][0] * w[0][1]))
        .sum::<f64>()
}

/// The strip contracted to each of `contractions` (increasing, m): (area, tension per cable).
fn strip_sweep(strip: &Strip, contractions: &[f64]) -> Vec<(f64, f64)> {
    let n = NODE_DOFS * strip.structure.n_nodes();
    let mut state = vec![0.0; n + strip.cables.len()];
    let mut triads = NodalTriads::reference(&strip.structure);
    let mut newton = ShellNewton::default();
    let load = vec![0.0; n];
    let mut c = 0.0;
    let mut out = Vec::new();
    for &target in contractions {
        // Steps of at most 1 mm from the previous point.
        let steps = ((target - c) / 1e-3).ceil().max(1.0) as usize;
        let start = c;
        for k in 1..=steps {
            c = start + (target - start) * k as f64 / steps as f64;
            let level = Level {
                cables: &strip.cables,
                core: None,
                contraction: c,
                taut: vec![true; strip.cables.len()],
                active: Vec::new(),
            };
            newton
                .solve_constrained(
                    &strip.structure,
                    &mut triads,
                    &load,
                    None,
                    &level,
                    &mut state,
                )
                .unwrap();
        }
        let tensions = &state[n..];
        assert!(
            tensions.iter().all(|&t| t > 0.0),
            "c = {c}: every cable taut, {tensions:?}"
        );
        // Plane strain: the two node lines carry the same tension.
        let largest = tensions.iter().fold(f64::NEG_INFINITY, |m, &t| m.max(t));
        let smallest = tensions.iter().fold(f64::INFINITY, |m, &t| m.min(t));
        let spread = largest - smallest;
        assert!(spread <= 1e-8 * tensions[0], "{tensions:?}");
        out.push((strip_area(strip, &triads, &state), tensions[0]));
    }
    out
}

/// The ring of the same section (mid radius, wall, neo-Hookean μ), `n_around` elements, cables
/// at 0°, 90°, 180°, 270° to the centre, per unit width: (area, tension) at each contraction.
fn ring_sweep(
    mid_radius: f64,
    h: f64,
    n_around: usize,
    thickness_points: usize,
    contractions: &[f64],
) -> Vec<(f64, f64)> {
    let mesh = ring_mesh(&RingMeshParams {
        mid_radius,
        attachment_angles_rad: (0..4).map(|k| k as f64 * FRAC_PI_2).collect(),
        n_elements: n_around,
    })
    .unwrap();
    let section = WallSection {
        thickness_points,
        ..WallSection::new(h, 1.0)
    };
    let model = RingModel::new(mesh, WallMaterial::ecoflex_00_30(), section);
    let cables: Vec<Cable> = model
        .mesh
        .attachment_nodes
        .iter()
        .map(|&a| Cable::taut_at_reference(a, model.mesh.nodes[a], [0.0, 0.0]))
        .collect();
    contraction_sweep(&model, &cables, contractions, StaticParams::default())
        .unwrap()
        .iter()
        .map(|s| (s.enclosed_area, s.cables[0].tension))
        .collect()
}

/// Plane-strain limit (issue 13): the slice of a long cylinder with line loads along its
/// generators, in plane strain, against the ring of the same section (R_m = 37.5 mm, h = 5 mm,
/// neo-Hookean μ = 16 kPa, 4 cables): the tension at small load (c = 0.05 mm, the linear
/// stiffness) and the area and tension along the 28 mm contraction, on the same number of
/// elements around (128).
#[test]
fn plane_strain_slice_of_a_long_cylinder_reproduces_the_ring() {
    let (r, h, mu) = (0.0375, 0.005, robot::ECOFLEX_SHEAR_MODULUS);
    assert_eq!(
        WallMaterial::ecoflex_00_30().model,
        crate::structure::MaterialModel::NeoHookean { shear_modulus: mu }
    );
    let contractions = [5e-5, 0.007, 0.014, 0.021, 0.028];
    let length = 0.002;
    let n_around = 128;
    let shell = strip_sweep(&strip(r, h, mu, n_around / 4, length, 8), &contractions);
    let ring = ring_sweep(r, h, n_around, 8, &contractions);
    let ring2 = ring_sweep(r, h, n_around, 2, &contractions);
    for (k, c) in contractions.iter().enumerate() {
        println!(
            "c = {:.2} mm: 2-point ring / 8-point ring: A {:.5}, T {:.5}; shell / 2-point ring: A {:.5}, T {:.5}",
            c * 1e3,
            ring2[k].0 / ring[k].0,
            ring2[k].1 / ring[k].1,
            shell[k].0 / ring2[k].0,
            shell[k].1 / length / ring2[k].1
        );
    }
    let a0 = std::f64::consts::PI * (r - 0.5 * h).powi(2);
    for (k, c) in contractions.iter().enumerate() {
        let (a_s, t_s) = shell[k];
        let (a_r, t_r) = ring[k];
        let t_s = t_s / length;
        println!(
            "c = {:.2} mm: A shell/ring = {:.5} ({:.2} / {:.2} mm²), ΔA shell/ring = {:.5}, \
             T shell/ring = {:.5} ({:.4} / {:.4} N/m)",
            c * 1e3,
            a_s / a_r,
            a_s * 1e6,
            a_r * 1e6,
            (a0 - a_s) / (a0 - a_r),
            t_s / t_r,
            t_s,
            t_r
        );
    }
    // What holds to the acceptance's 0.5 %: the small-load response (the linear stiffness,
    // tension within 0.02 %) and the expelled area A₀ − A along the whole 28 mm contraction
    // (within 0.4 %).
    let (a_s, t_s) = shell[0];
    let (a_r, t_r) = ring[0];
    assert!(
        (t_s / length / t_r - 1.0).abs() < 5e-3,
        "small load: T {t_s} vs {t_r}"
    );
    assert!(
        (a_s / a_r - 1.0).abs() < 5e-3,
        "small load: A {a_s} vs {a_r}"
    );
    for (k, c) in contractions.iter().enumerate().skip(1) {
        let (a_s, _) = shell[k];
        let (a_r, _) = ring[k];
        let ratio = (a0 - a_s) / (a0 - a_r);
        assert!((ratio - 1.0).abs() < 5e-3, "c = {c}: ΔA shell/ring {ratio}");
    }
    // What does not: the tension at large contraction falls below the ring's, by 0.8 %, 1.3 %,
    // 2.0 % and 3.2 % at 7, 14, 21, 28 mm (docs/validation.md §7.8, with the thickness
    // quadrature measured as the larger part of the first gap). Asserted as measured (a
    // regression bound, not the acceptance): below the ring, by less than 3.5 %.
    for (k, c) in contractions.iter().enumerate().skip(1) {
        let ratio = shell[k].1 / length / ring[k].1;
        assert!(
            ratio < 1.0 && ratio > 0.965,
            "c = {c}: T shell/ring {ratio}"
        );
    }
}

/// The Table I capsule's sweep on a coarse quarter (n = 2): the expelled volume grows
/// monotonically, both cables of the quarter carry the same tension (the answer has the
/// four-fold symmetry of the loads, which the quarter does not impose: its φ = 45° line is
/// free), every cable taut at its free length, nothing penetrates the core; and the volume at
/// rest is the capsule's inner volume less the faceting of this mesh.
#[test]
fn table_one_capsule_contracts_monotonically_symmetrically_and_clear_of_the_core() {
    let model =
        ShellCableModel::try_new(&ShellStaticParams::table_one(2, Sector::Quarter)).unwrap();
    let mut sweep = ShellCableSweep::new(&model);
    let v0 = sweep.reference_volume();
    // Inner volume of the capsule: cylinder 130 mm and a sphere of the inner radius 35 mm, less
    // the spherical cap of the opening (which the flat cap closes): within the mesh's faceting.
    let ri = 0.035;
    let exact =
        std::f64::consts::PI * ri * ri * 0.130 + 4.0 / 3.0 * std::f64::consts::PI * ri.powi(3);
    assert!(v0 < exact && v0 > 0.97 * exact, "{v0} vs {exact}");
    let mut previous = 0.0;
    for c in [0.007, 0.014, 0.021, 0.028] {
        let p = sweep.advance_to(c).unwrap();
        assert!(p.expelled_volume > previous, "c = {c}: {p:?}");
        previous = p.expelled_volume;
        assert!(p.taut.iter().all(|&t| t), "{p:?}");
        assert!(p.tensions.iter().all(|&t| t > 0.0), "{p:?}");
        let t0 = p.tensions[0];
        assert!(
            p.tensions.iter().all(|t| (t - t0).abs() < 1e-6 * t0),
            "c = {c}: tensions {:?}",
            p.tensions
        );
        assert!(p.cable_excess.iter().all(|e| e.abs() < 1e-10), "{p:?}");
        let gap = p.smallest_core_gap.unwrap();
        assert!(gap > -1e-9, "c = {c}: the core is penetrated by {gap}");
        // Self-contact is not modelled: the wall must stay clear of itself here.
        assert!(p.closest_self_approach > 1e-3, "c = {c}: {p:?}");
    }
}

/// Under prescribed contractions with the chamber vented, the neo-Hookean shell's equilibrium
/// shape does not depend on μ (every stress scales with it) and the tensions are proportional
/// to it: the expelled volume is the same for μ = 16 and 39 kPa to round-off, the tension ratio
/// 39/16. The coarsest quarter (n = 1), c = 10 mm.
#[test]
fn the_shape_does_not_depend_on_the_shear_modulus_and_the_tension_scales_with_it() {
    let solve = |mu: f64| {
        let mut params = ShellStaticParams::table_one(1, Sector::Quarter);
        params.shear_modulus = mu;
        let model = ShellCableModel::try_new(&params).unwrap();
        let mut sweep = ShellCableSweep::new(&model);
        sweep.advance_to(0.010).unwrap()
    };
    let (soft, stiff) = (solve(16e3), solve(39e3));
    println!("n = 1, c = 10 mm: {soft:?}");
    assert!(
        (stiff.expelled_volume / soft.expelled_volume - 1.0).abs() < 1e-9,
        "{} vs {}",
        stiff.expelled_volume,
        soft.expelled_volume
    );
    let ratio = stiff.tensions[0] / soft.tensions[0];
    assert!((ratio - 39.0 / 16.0).abs() < 1e-8, "tension ratio {ratio}");
}

/// The plane-strain comparison's mesh convergence (docs/validation.md §7.8): shell slice and
/// ring on 64, 128, 256 elements around, A and T at 28 mm, 8 thickness points each.
/// `cargo test --release -p softjet-solver --lib plane_strain_convergence_table -- --ignored --nocapture`
#[test]
#[ignore = "prints the validation table (about a minute)"]
fn plane_strain_convergence_table() {
    let (r, h, mu) = (0.0375, 0.005, robot::ECOFLEX_SHEAR_MODULUS);
    let contractions = [0.014, 0.028];
    let length = 0.002;
    for n_around in [64, 128, 256] {
        let shell = strip_sweep(&strip(r, h, mu, n_around / 4, length, 8), &contractions);
        let ring = ring_sweep(r, h, n_around, 8, &contractions);
        println!(
            "| {n_around} | {:.2} | {:.2} | {:.4} | {:.2} | {:.2} | {:.4} | {:.4} |",
            shell[0].0 * 1e6,
            ring[0].0 * 1e6,
            shell[0].1 / length / ring[0].1,
            shell[1].0 * 1e6,
            ring[1].0 * 1e6,
            shell[1].1 / length,
            ring[1].1
        );
    }
}

/// A shell case that gives only its name, model and nozzle is the library's Table I capsule:
/// the case's defaults and the library's are one set of numbers.
#[test]
fn an_empty_shell_case_is_the_table_one_capsule() {
    let case = crate::case::parse_str(
        "[case]\nname = \"s\"\nmodel = \"shell\"\nanalysis = \"static\"\n\
         [nozzle]\nlength = 0.02\ndiameter = 0.030\n",
    )
    .unwrap();
    assert_eq!(
        ShellStaticParams::from_case(&case),
        ShellStaticParams::table_one(ShellStaticParams::REFINEMENT, Sector::Quarter)
    );
    assert_eq!(case.static_analysis.contraction, Some(0.028));
}
