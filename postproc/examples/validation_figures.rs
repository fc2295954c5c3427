//! The figures of docs/validation.md that are not made from a result file:
//! `cargo run --release -p softjet-postproc --example validation_figures` writes
//! docs/figures/{ring-vs-lumped-area, ring-vs-lumped-shapes, vortex-impulse-ratio}.{png,svg}.

use softjet_postproc::plot::{self, Filmstrip, Frame, Line, Panel, StackedFigure};
use softjet_solver::analyses::{contraction_sweep, StaticParams};
use softjet_solver::case;
use softjet_solver::common::WaterParams;
use softjet_solver::fluid::vortex::{impulsive, Vortex, VortexParams};
use softjet_solver::lumped::lobes::LobeGeometry;
use std::f64::consts::PI;
use std::path::Path;

fn main() {
    plot::register_bundled_font();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let out = root.join("docs/figures");
    std::fs::create_dir_all(&out).expect("docs/figures");
    let ring_case = case::load(&root.join("cases/verification/ring-static-sweep.toml"))
        .expect("bundled case")
        .case;
    let lumped = case::load(&root.join("cases/serchi2013/test1.toml"))
        .expect("bundled case")
        .case;

    // Area and volume versus contraction.
    let cs: Vec<f64> = (0..=28).map(|k| 1e-3 * k as f64).collect();
    let mm: Vec<f64> = cs.iter().map(|c| 1e3 * c).collect();
    let sweep = |elements: usize| {
        let mut c = ring_case.clone();
        c.wall.elements = elements;
        let (ring, cables) = c.ring_model().expect("mesh");
        let sols = contraction_sweep(&ring, &cables, &cs, StaticParams::default()).expect("sweep");
        (ring, sols)
    };
    let (ring64, sols64) = sweep(64);
    let (_, sols128) = sweep(128);
    let lobes = LobeGeometry::new(
        lumped.body.outer_radius,
        &lumped.wall.attachment_angles_rad(),
        [0.0, 0.0],
    );
    let a0 = lobes.reference_area();
    let ratio = |sols: &[softjet_solver::analyses::StaticSolution]| -> Vec<f64> {
        sols.iter()
            .map(|s| s.enclosed_area / s.reference_area)
            .collect()
    };
    let lobe_ratio = |travel: f64| -> Vec<f64> {
        cs.iter()
            .map(|&c| lobes.shape(travel * c).unwrap().area / a0)
            .collect()
    };
    let w = ring_case.wall.effective_width;
    let ring_volume: Vec<f64> = sols128
        .iter()
        .map(|s| 1e6 * w * (s.reference_area - s.enclosed_area))
        .collect();
    let lumped_volume: Vec<f64> = cs
        .iter()
        .map(|&c| 1e6 * 3.0 * c * (a0 - lobes.shape(0.5 * c).unwrap().area))
        .collect();
    let mut lumped_c2 = Line::new("lumped, travel c/2", mm.clone(), lobe_ratio(0.5), 2);
    lumped_c2.dashed = true;
    let mut lumped_c = Line::new("lumped, travel c", mm.clone(), lobe_ratio(1.0), 3);
    lumped_c.dashed = true;
    let mut lumped_v = Line::new("lumped Cs c ΔA (c/2)", mm.clone(), lumped_volume, 2);
    lumped_v.dashed = true;
    let fig = StackedFigure {
        x_label: "cable contraction c (mm)".into(),
        panels: vec![
            Panel {
                y_label: "A / A0".into(),
                lines: vec![
                    Line::new("ring, 64 elements", mm.clone(), ratio(&sols64), 0),
                    Line::new("ring, 128 elements", mm.clone(), ratio(&sols128), 1),
                    lumped_c2,
                    lumped_c,
                ],
                ..Default::default()
            },
            Panel {
                y_label: "expelled volume (ml)".into(),
                lines: vec![
                    Line::new("ring w_eff ΔA", mm.clone(), ring_volume, 1),
                    lumped_v,
                ],
                ..Default::default()
            },
        ],
        pad_x: false,
        legend: plot::Corner::UpperLeft,
    };
    plot::save(&fig, &out, "ring-vs-lumped-area").expect("figure");

    // Shapes: the ring's mid-surface (solid) and the lumped lobes, travel c/2 (dashed).
    let mut frames = Vec::new();
    for &k in &[0usize, 7, 14, 21, 28] {
        let q = &sols64[k].state;
        let ring: Vec<[f64; 2]> = (0..ring64.n_nodes())
            .map(|i| {
                let p = ring64.node_position(q, i);
                [1e3 * p[0], 1e3 * p[1]]
            })
            .collect();
        let shape = lobes.shape(0.5 * cs[k]).unwrap();
        let mut outline = Vec::new();
        lobes.outline_into(&shape, 48, &mut outline);
        let outline: Vec<[f64; 2]> = outline.iter().map(|p| [1e3 * p[0], 1e3 * p[1]]).collect();
        frames.push(Frame {
            caption: format!("c = {k} mm"),
            outlines: vec![ring],
            dashed: vec![outline],
        });
    }
    let strip = Filmstrip {
        columns: 5,
        axis_labels: ("y (mm)".into(), "z (mm)".into()),
        half_width: 42.0,
        frames,
        dashed_label: "lumped arc-of-circle lobes (R = 40 mm, travel c/2); solid: ring mid-surface"
            .into(),
    };
    plot::save(&strip, &out, "ring-vs-lumped-shapes").expect("figure");

    // I/I_slug versus L/D of the impulsive programme.
    let d = 0.030;
    let ld: Vec<f64> = (1..=16).map(f64::from).collect();
    let ratio_for = |params: VortexParams| -> Vec<f64> {
        let v = Vortex::try_new(params, WaterParams::default(), d).expect("vortex");
        ld.iter()
            .map(|&l| {
                impulsive::impulse_ratio(
                    &v,
                    &impulsive::Programme::new(l, d, 1.0, 0.02),
                    1000.0,
                    100_000,
                )
                .0
            })
            .collect()
    };
    let mut lines = vec![
        Line::new(
            "C = 2/(3π), free",
            ld.clone(),
            ratio_for(VortexParams::default()),
            0,
        ),
        Line::new(
            "C = 4/(3π), flat face",
            ld.clone(),
            ratio_for(VortexParams {
                exit_added_mass_coefficient: 4.0 / (3.0 * PI),
                ..VortexParams::default()
            }),
            1,
        ),
        Line::new(
            "κ = 1.3, C = 0",
            ld.clone(),
            ratio_for(VortexParams {
                exit_added_mass_coefficient: 0.0,
                formation_impulse_ratio: 1.3,
                ..VortexParams::default()
            }),
            2,
        ),
        Line::new("term off (slug)", ld.clone(), vec![1.0; ld.len()], 3),
    ];
    for l in &mut lines {
        l.markers = true;
    }
    let fig = StackedFigure {
        x_label: "stroke ratio L/D".into(),
        panels: vec![Panel {
            y_label: "I / I_slug".into(),
            lines,
            ..Default::default()
        }],
        pad_x: true,
        legend: plot::Corner::UpperRight,
    };
    plot::save(&fig, &out, "vortex-impulse-ratio").expect("figure");
    println!("wrote {}", out.display());
}
