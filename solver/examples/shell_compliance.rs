//! The `compliance` study of issue 13 with the nonlinear shell: the chamber of Table I (capsule
//! 210 mm × 80 mm, wall 5 mm, Nozzle-1's 30 mm opening capped), cables slack, the opening's edge
//! clamped to the rigid nozzle, the follower pressure on the inner surface. For each shear
//! modulus of EcoFlex 00-30's documented range (16-39 kPa; the incompressible neo-Hookean law
//! in plane stress through the wall, `ShellLaw::NeoHookean`), the compliance `dV/dp` at rest, the pressure-volume path under internal
//! pressure and under suction up to the first unstable equilibrium (the suction buckling
//! pressure, bracketed by bisection).
//!
//! ```text
//! cargo run --release -p softjet-solver --example shell_compliance -- [REFINEMENT] [MU_KPA ...]
//! ```

use softjet_mesh::capsule::{capsule_mesh, CapsuleParams, Sector};
use softjet_solver::shell::compliance::PressurePath;
use softjet_solver::shell::{OpeningCap, ShellMaterial, ShellStructure, NODE_DOFS};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let refinement: usize = args.first().map_or(2, |a| a.parse().expect("refinement"));
    let mus: Vec<f64> = if args.len() > 1 {
        args[1..]
            .iter()
            .map(|a| a.parse().expect("μ in kPa"))
            .collect()
    } else {
        vec![16.0, 23.0, 39.0]
    };
    let params = CapsuleParams::from_outer(0.210, 0.040, 0.005, 0.030, refinement, Sector::Full);
    let mesh = capsule_mesh(&params).expect("Table I capsule");
    let cap = OpeningCap::try_new(&mesh.nozzle_nodes, true, &mesh.quads).expect("opening");
    println!(
        "capsule n = {refinement}: {} nodes, {} elements, {} unknowns",
        mesh.n_nodes(),
        mesh.n_elements(),
        NODE_DOFS * mesh.n_nodes()
    );
    for mu_kpa in mus {
        let mu = 1e3 * mu_kpa;
        let material = ShellMaterial {
            young_modulus: 3.0 * mu,
            poisson_ratio: 0.5,
            shear_correction: 5.0 / 6.0,
        };
        let mut s = ShellStructure::try_new(
            &mesh.nodes,
            &mesh.normals,
            &mesh.quads,
            0.005,
            material,
            [1.0, 0.0, 0.0],
        )
        .expect("structure");
        s.set_neo_hookean(mu).expect("μ > 0");
        for &node in &mesh.nozzle_nodes {
            s.clamp(node);
        }
        let mut path = PressurePath::new(&s, Some(&cap));
        let start = Instant::now();
        let reference = path.reference();
        let v0 = softjet_solver::shell::compliance::chamber_volume(
            &s,
            &reference.triads,
            Some(&cap),
            &reference.state,
        )
        .expect("volume");
        let dp = 1.0;
        let mut plus = path.reference();
        let vp = path.solve(&mut plus, dp).expect("+dp").volume;
        let mut minus = path.reference();
        let vm = path.solve(&mut minus, -dp).expect("-dp").volume;
        let compliance = (vp - vm) / (2.0 * dp);
        println!(
            "μ = {mu_kpa} kPa: inner volume at rest {:.2} ml, compliance dV/dp = {compliance:.4e} m³/Pa",
            v0 * 1e6
        );
        let mut inflated = path.reference();
        print!("  internal pressure (Pa: ml):");
        for k in 1..=6 {
            let p = 50.0 * k as f64;
            let point = path.solve(&mut inflated, p).expect("inflation");
            print!(" {p:.0}: {:+.2}", (point.volume - v0) * 1e6);
        }
        println!();
        let critical = path
            .critical_pressure(-10.0, 100, 1e-3)
            .expect("suction path");
        match critical {
            Some(c) => {
                print!("  suction (Pa: ml):");
                for point in c.path.iter().step_by(2) {
                    print!(" {:.0}: {:+.2}", point.pressure, (point.volume - v0) * 1e6);
                }
                println!();
                println!(
                    "  suction buckling at p = {:.1} Pa (bracket {:.2} .. {:.2}), ΔV there {:.2} ml; {:.1} s",
                    c.pressure,
                    c.bracket[0],
                    c.bracket[1],
                    (c.volume - v0) * 1e6,
                    start.elapsed().as_secs_f64()
                );
            }
            None => println!("  no instability down to −1000 Pa"),
        }
    }
}
