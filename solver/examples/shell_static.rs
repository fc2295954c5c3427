//! The shell's `static` sweep of issue 13: the capsule of Table I (210 mm × 80 mm, 5 mm wall,
//! Nozzle-1's 30 mm opening, its edge clamped to the rigid nozzle), four tension-only cables at
//! the middle of the cylinder pulled to the fairlead on the axis, the chamber vented, the inner
//! surface kept off the 6 mm core; the expelled volume `V(0) − V(c)` for c = 0 to 28 mm with no
//! effective width, for each shear modulus of EcoFlex 00-30's range, on a symmetry sector, the
//! cables tied over patches of the given radius (default 5 mm; 0 ties each to one node).
//!
//! ```text
//! cargo run --release -p softjet-solver --example shell_static -- [REFINEMENT] [quarter|full] [ATTACHMENT_RADIUS_MM] [MU_KPA ...]
//! ```

use softjet_mesh::capsule::Sector;
use softjet_solver::analyses::shell_statics::{
    ShellCableModel, ShellCableSweep, ShellStaticParams,
};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let refinement: usize = args.first().map_or(4, |a| a.parse().expect("refinement"));
    let sector = match args.get(1).map(String::as_str) {
        None | Some("quarter") => Sector::Quarter,
        Some("full") => Sector::Full,
        Some(other) => panic!("sector {other}: quarter or full"),
    };
    let radius_mm: f64 = args
        .get(2)
        .map_or(5.0, |a| a.parse().expect("radius in mm"));
    let mus: Vec<f64> = if args.len() > 3 {
        args[3..]
            .iter()
            .map(|a| a.parse().expect("μ in kPa"))
            .collect()
    } else {
        vec![16.0, 23.0, 39.0]
    };
    for mu_kpa in mus {
        let mut params = ShellStaticParams::table_one(refinement, sector);
        params.shear_modulus = 1e3 * mu_kpa;
        params.attachment_radius = 1e-3 * radius_mm;
        let model = ShellCableModel::try_new(&params).expect("Table I capsule");
        let mut sweep = ShellCableSweep::new(&model);
        println!(
            "μ = {mu_kpa} kPa, n = {refinement}, {sector:?}, patch radius {radius_mm} mm ({} nodes): {} nodes, {} unknowns; V(0) = {:.2} ml",
            model.cables[0].attachment.len(),
            model.mesh.n_nodes(),
            model.n_unknowns(),
            sweep.reference_volume() * 1e6
        );
        println!(
            "| c (mm) | V(0) − V(c) (ml) | V/V(0) | T (N) | attachment inward (mm) | midway outward (mm) | core gap (mm) | contacts | closest self approach (mm) | Newton |"
        );
        println!("|---|---|---|---|---|---|---|---|---|---|");
        let start = Instant::now();
        for k in 1..=14 {
            let c = 0.002 * k as f64;
            let p = sweep.advance_to(c).expect("equilibrium");
            println!(
                "| {:.0} | {:.2} | {:.4} | {:.4} | {:.3} | {:+.3} | {:.3} | {} | {:.2} | {} |",
                c * 1e3,
                p.expelled_volume * 1e6,
                p.volume / sweep.reference_volume(),
                p.tensions[0],
                p.attachment_inward_displacement[0] * 1e3,
                p.midway_outward_displacement * 1e3,
                p.smallest_core_gap.unwrap_or(f64::NAN) * 1e3,
                p.core_contacts,
                p.closest_self_approach * 1e3,
                p.newton_iterations
            );
        }
        println!("{:.1} s", start.elapsed().as_secs_f64());
    }
}
